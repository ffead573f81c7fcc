"""Tests for sb3_ar4e.threaded_vec_env: the same steps as DummyVecEnv, on the real engine."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_ar4e import ThreadedVecEnv
from sb3_ar4e.envs import make_my_way_home_vec_env


def rollout(vec_env_cls: type[DummyVecEnv], actions: np.ndarray) -> list[tuple]:
    """Every step's (obs, rewards, dones, infos) of 3 dense envs with 20-step episodes, seeded."""
    venv = make_my_way_home_vec_env(
        "dense", n_envs=3, seed=7, vec_env_cls=vec_env_cls, env_kwargs={"episode_timeout": 80}
    )
    try:
        steps = [(venv.reset(), None, None, None)]
        steps += [venv.step(step_actions) for step_actions in actions]
        return steps
    finally:
        venv.close()


def test_threaded_steps_equal_dummy_vec_envs_across_episode_ends():
    actions = np.random.default_rng(0).integers(0, 4, size=(45, 3))
    threaded, dummy = rollout(ThreadedVecEnv, actions), rollout(DummyVecEnv, actions)
    ends = 0
    for (obs, rewards, dones, infos), (obs_d, rewards_d, dones_d, infos_d) in zip(threaded, dummy, strict=True):
        np.testing.assert_array_equal(obs, obs_d)
        if rewards is None:
            continue
        np.testing.assert_array_equal(rewards, rewards_d)
        np.testing.assert_array_equal(dones, dones_d)
        for i, (info, info_d) in enumerate(zip(infos, infos_d, strict=True)):
            assert info.keys() == info_d.keys() and info["TimeLimit.truncated"] == info_d["TimeLimit.truncated"]
            if "terminal_observation" in info:
                np.testing.assert_array_equal(info["terminal_observation"], info_d["terminal_observation"])
                assert not np.array_equal(info["terminal_observation"], obs[i])  # not the reset frame
                ends += 1
    assert ends >= 6  # every env ended at least two episodes


def test_bad_thread_counts_are_refused():
    with pytest.raises(ValueError, match="n_threads must be a positive int"):
        ThreadedVecEnv([], n_threads=0)
