"""RecurrentA2C solves a memory task that A2C's feed-forward policy cannot, in the same budget, also
behind VecNormalize; both are scored with SB3's evaluate_policy."""

from __future__ import annotations

from stable_baselines3 import A2C
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from sb3_ar4e import RecurrentA2C

from .recurrent_a2c_helpers import CueMemoryEnv

BUDGET = 15_000
# same hyper-parameters for both; n_steps = episode length (delay 4), so the cue and the decision share
# a rollout and the gradient reaches back to the cue
SHARED = dict(learning_rate=1e-2, n_steps=5, ent_coef=0.01, max_grad_norm=40.0, seed=0, device="cpu")


def mean_reward(model: RecurrentA2C | A2C, venv) -> float:
    reward, _ = evaluate_policy(model, venv, n_eval_episodes=200, deterministic=True)
    return reward


def test_recurrent_a2c_remembers_the_cue_and_a2c_does_not(make_vec_env) -> None:
    recurrent = RecurrentA2C(
        "MlpLstmPolicy", make_vec_env(CueMemoryEnv, n_envs=16), policy_kwargs=dict(lstm_hidden_size=32), **SHARED
    )
    recurrent.learn(BUDGET)
    feed_forward = A2C("MlpPolicy", make_vec_env(CueMemoryEnv, n_envs=16), use_rms_prop=False, **SHARED)
    feed_forward.learn(BUDGET)

    eval_venv = VecMonitor(make_vec_env(CueMemoryEnv, n_envs=4, seed=100))
    assert mean_reward(recurrent, eval_venv) >= 0.95
    # without memory the decision step looks the same for both cues: 0.5 at best
    assert mean_reward(feed_forward, eval_venv) <= 0.65


def test_recurrent_a2c_learns_behind_vec_normalize(make_vec_env) -> None:
    venv = VecNormalize(make_vec_env(CueMemoryEnv, n_envs=16), gamma=0.99)
    model = RecurrentA2C("MlpLstmPolicy", venv, policy_kwargs=dict(lstm_hidden_size=32), **SHARED)
    model.learn(BUDGET)
    assert venv.obs_rms.count > BUDGET

    eval_venv = VecNormalize(
        VecMonitor(make_vec_env(CueMemoryEnv, n_envs=4, seed=100)), training=False, norm_reward=False
    )
    eval_venv.obs_rms = venv.obs_rms
    assert mean_reward(model, eval_venv) >= 0.95
