"""action_names: a VecEnv's action names from its envs, index names otherwise, an error for a Box space."""

from __future__ import annotations

import gymnasium as gym
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_ar4e.envs import DEFAULT_ACTIONS, action_names, make_my_way_home_vec_env


def test_names_come_from_the_envs_or_from_the_indices():
    venv = make_my_way_home_vec_env("dense", n_envs=1, seed=0)
    try:
        assert action_names(venv) == list(DEFAULT_ACTIONS)
    finally:
        venv.close()
    plain = DummyVecEnv([lambda: gym.make("CartPole-v1")])
    assert action_names(plain) == ["0", "1"]
    plain.close()


def test_a_continuous_action_space_is_refused():
    venv = DummyVecEnv([lambda: gym.make("Pendulum-v1")])
    with pytest.raises(ValueError, match="Discrete action space"):
        action_names(venv)
    venv.close()
