"""Continuing intrinsic returns: the advantages by hand, the critic learns a stream of r_i that episode ends do
not cut while the head learns r_e, the policy follows r_e through the head's advantage, and bad input."""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback

from sb3_ar4e import RecurrentA2C
from sb3_ar4e.recurrent_a2c.extrinsic_value import extrinsic_value_head
from sb3_ar4e.recurrent_a2c.intrinsic_returns import continuing_advantages

from .recurrent_a2c_helpers import EpisodeClockEnv
from .test_self_imitation import CuriosityBonus


def test_continuing_advantages_run_through_what_would_be_an_episode_end() -> None:
    rewards = np.array([[1.0], [0.0], [2.0]])
    values = np.array([[0.5], [1.0], [0.0]])
    advantages, returns = continuing_advantages(rewards, values, np.array([10.0]), gamma=0.5, gae_lambda=1.0)
    # n-step returns of one stream, bootstrapped with 10 after the rollout
    np.testing.assert_allclose(returns[:, 0], [1.0 + 0.5 * 0.0 + 0.25 * 2.0 + 0.125 * 10.0, 0.0 + 0.5 * 7.0, 7.0])
    np.testing.assert_allclose(advantages, returns - values)
    lambda_0, _ = continuing_advantages(rewards, values, np.array([10.0]), gamma=0.5, gae_lambda=0.0)
    np.testing.assert_allclose(lambda_0[:, 0], [1.0 + 0.5 * 1.0 - 0.5, 0.0 + 0.5 * 0.0 - 1.0, 2.0 + 5.0 - 0.0])


def one_step_model(make_vec_env, env_class: Callable[[], gym.Env] | None = None, **kwargs) -> RecurrentA2C:
    """One-step episodes, a bonus of 0.5 on every reward as a curiosity wrapper gives, gamma 0.5."""
    venv = CuriosityBonus(make_vec_env(env_class or (lambda: EpisodeClockEnv(episode_length=1)), n_envs=2))
    return RecurrentA2C(
        "MlpLstmPolicy",
        venv,
        n_steps=3,
        gamma=0.5,
        learning_rate=1e-2,
        policy_kwargs=dict(lstm_hidden_size=8),
        seed=0,
        intrinsic_returns="continuing",
        **kwargs,
    )


def test_the_critic_learns_the_unbroken_stream_of_r_i_and_the_head_r_e(make_vec_env) -> None:
    model = one_step_model(make_vec_env)
    model.learn(3 * 2 * 2)
    np.testing.assert_allclose(model.rollout_buffer.rewards, 0.5)  # the critic's reward is r_i alone
    model.learn(3 * 2 * 300)
    head = extrinsic_value_head(model.policy)
    assert head is not None
    with th.no_grad():
        _, latent_vf, _ = model.policy._latents(th.ones(1, 2), (th.zeros(1, 1, 8), th.zeros(1, 1, 8)), th.ones(1))
        critic, extrinsic = float(model.policy.value_net(latent_vf)), float(head(latent_vf))
    # every episode ends after one step: cut there, r_i would be worth 0.5 and r_e + r_i 1.5
    assert critic == pytest.approx(0.5 / (1 - 0.5), abs=0.15)
    assert extrinsic == pytest.approx(1.0, abs=0.1)


class RecomputeReturns(BaseCallback):
    """Recomputes the buffer's returns at each rollout end, as AR4ECallback does once it has paid deferred r_i."""

    def __init__(self) -> None:
        super().__init__()
        self.returns_before: list[np.ndarray] = []
        self.returns_after: list[np.ndarray] = []

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        buffer = self.model.rollout_buffer
        self.returns_before.append(buffer.returns.copy())
        buffer.compute_returns_and_advantage(last_values=self.locals["values"], dones=self.locals["dones"])
        self.returns_after.append(buffer.returns.copy())


def test_returns_recomputed_by_a_callback_stay_continuing(make_vec_env) -> None:
    model = one_step_model(make_vec_env)
    assert model.rollout_buffer.continuing_returns
    callback = RecomputeReturns()
    model.learn(3 * 2 * 3, callback=callback)
    for before, after in zip(callback.returns_before, callback.returns_after, strict=True):
        np.testing.assert_allclose(after, before)
    # every step ends an episode, so cut returns would be the reward alone
    assert not np.allclose(callback.returns_after[-1], model.rollout_buffer.rewards)


class ActionPaysEnv(gym.Env):
    """One-step episodes whose reward is the action taken (0 or 1)."""

    observation_space = spaces.Box(0.0, 1.0, (2,), np.float32)
    action_space = spaces.Discrete(2)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return np.ones(2, dtype=np.float32), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        return np.ones(2, dtype=np.float32), float(action), True, False, {}


def test_the_policy_follows_r_e_through_the_heads_advantage(make_vec_env) -> None:
    # r_i is the same for both actions, so only the head's advantage can teach the paying one
    model = one_step_model(make_vec_env, env_class=ActionPaysEnv, ent_coef=0.0)
    model.learn(3 * 2 * 200)
    with th.no_grad():
        distribution = model.policy.get_distribution(th.ones(1, 2), (th.zeros(1, 1, 8), th.zeros(1, 1, 8)), th.ones(1))[
            0
        ]
        p_paying = float(distribution.distribution.probs[0, 1])
    assert p_paying > 0.9


def test_the_choice_is_saved_with_the_model(make_vec_env, tmp_path) -> None:
    model = one_step_model(make_vec_env)
    model.learn(3 * 2 * 2)
    model.save(tmp_path / "model")
    loaded = RecurrentA2C.load(tmp_path / "model", env=model.get_env())
    assert loaded.intrinsic_returns == "continuing"
    assert extrinsic_value_head(loaded.policy) is not None
    loaded.learn(3 * 2 * 2, reset_num_timesteps=False)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            dict(intrinsic_returns="lifelong"),
            r"intrinsic_returns must be one of \('episodic', 'continuing'\), got 'lifelong'",
        ),
        (
            dict(intrinsic_returns="continuing", sil_updates=1),
            r"intrinsic_returns='continuing' makes the critic a value of r_i alone.*sil_reward='total'.*"
            r"use sil_reward='extrinsic'",
        ),
    ],
)
def test_bad_intrinsic_returns_are_refused(make_vec_env, kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        RecurrentA2C("MlpLstmPolicy", make_vec_env(EpisodeClockEnv), n_steps=3, **kwargs)
