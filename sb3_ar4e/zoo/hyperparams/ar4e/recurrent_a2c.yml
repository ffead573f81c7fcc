# RecurrentA2C with AR4E curiosity on the MyWayHome settings and the maze: the values of
# `python -m sb3_ar4e train --method ar4e --algo recurrent_a2c --preset base` (the paper's A3C values where it has them;
# train's default --preset search adds self-imitation and the reachability factor, which this file does not set).
#   python -m sb3_ar4e.zoo train --algo recurrent_a2c --curiosity ar4e --env sb3_ar4e/MyWayHome-Sparse-v0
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
    - sb3_ar4e.AR4ERewardWrapper:
        module: ar4e
        module_kwargs:
          eta: 0.01  # of the normalised reward, against +1 at the goal (paper: 10, unnormalised)
          beta: 0.4  # paper: L_F vs L_I
          gamma: 1.0  # paper: triplet vs regression within L_F
          margin: 3.0e-05  # paper: triplet margin
          losses: L_F+L_I
          learning_rate: 0.001  # paper 1e-4 over 20M steps; too slow at a few million (docs/results.md)
          normalize_features: reward  # L2-normalised phi in the reward
          normalize_reward: action  # r_i over a running spread per action: turning stops paying more
          reward_gamma: 0.99
        episodic_novelty: frame  # beyond the paper: 1/sqrt(visits) of a coarse frame in the episode
    - sb3_ar4e.VecTimeoutAsTerminal  # a timeout ends the return, as in the reference
  callback:
    - sb3_ar4e.AR4ECallback
sb3_ar4e/MyWayHome-Sparse-v0: *defaults
sb3_ar4e/MyWayHome-VerySparse-v0: *defaults
sb3_ar4e/Maze-v0: *defaults
