# RecurrentA2C with no curiosity (the paper's A3C row) on the MyWayHome settings and the maze: the values of
# `python -m sb3_ar4e train --method none --algo recurrent_a2c --preset base` (the paper's A3C values where it has them;
# train's default --preset search adds self-imitation and discounts r_e at 0.999, which this file does not set).
#   python -m sb3_ar4e.zoo train --algo recurrent_a2c --curiosity none --env sb3_ar4e/MyWayHome-Sparse-v0
sb3_ar4e/MyWayHome-Dense-v0: &defaults
  policy: CnnLstmPolicy
  policy_kwargs: "dict(features_extractor_class=__import__('sb3_ar4e').UniverseHeadExtractor, lstm_hidden_size=256, optimizer_kwargs=dict(eps=1e-8))"
  n_envs: 8
  n_timesteps: !!float 3e6
  n_steps: 20  # A3C's rollout length
  learning_rate: !!float 1e-4
  gamma: 0.99
  gae_lambda: 1.0  # A3C's n-step returns
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 40.0
  sil_updates: 0  # self-imitation steps per rollout (beyond the paper; train --set sil_updates=N)
  monitor_kwargs: "dict(info_keywords=('is_success',))"
  vec_env_wrapper:
    - sb3_ar4e.VecTimeoutAsTerminal  # a timeout ends the return, as in the reference
sb3_ar4e/MyWayHome-Sparse-v0: *defaults
sb3_ar4e/MyWayHome-VerySparse-v0: *defaults
sb3_ar4e/Maze-v0: *defaults
