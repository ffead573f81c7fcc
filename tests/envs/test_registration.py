"""Gymnasium registration, setting names and make_my_way_home_vec_env."""

from __future__ import annotations

import math
from collections.abc import Iterator

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

import sb3_ar4e
from sb3_ar4e.envs import (
    ENV_IDS,
    SPARSE_SPAWN_POSITION,
    VERY_SPARSE_SPAWN_POSITION,
    make_my_way_home_vec_env,
    normalize_setting,
    register_envs,
)


@pytest.fixture
def vec_envs() -> Iterator[list[VecEnv]]:
    """Collects the VecEnvs a test makes and closes them all afterwards."""
    made: list[VecEnv] = []
    yield made
    for venv in made:
        venv.close()


def test_importing_the_package_registers_three_ids() -> None:
    assert "envs" in sb3_ar4e.__all__
    assert set(ENV_IDS.values()) == {
        "sb3_ar4e/MyWayHome-Dense-v0",
        "sb3_ar4e/MyWayHome-Sparse-v0",
        "sb3_ar4e/MyWayHome-VerySparse-v0",
    }
    assert all(env_id in gym.registry for env_id in ENV_IDS.values())


def test_register_envs_is_idempotent() -> None:
    specs_before = {env_id: gym.registry[env_id] for env_id in ENV_IDS.values()}
    register_envs()
    register_envs()
    assert {env_id: gym.registry[env_id] for env_id in ENV_IDS.values()} == specs_before


@pytest.mark.parametrize(
    "setting, spawn", [("sparse", SPARSE_SPAWN_POSITION), ("very_sparse", VERY_SPARSE_SPAWN_POSITION)]
)
def test_gym_make_gives_the_setting(setting: str, spawn: tuple[float, float]) -> None:
    env = gym.make(ENV_IDS[setting])
    try:
        assert env.unwrapped.setting == setting
        assert env.get_wrapper_attr("noop_action") == 3
        _, info = env.reset(seed=0)
        assert math.dist(info["position"], spawn) < 2.0
    finally:
        env.close()


@pytest.mark.parametrize("alias", ["very_sparse", "very-sparse", "VerySparse", "VERY_SPARSE"])
def test_setting_aliases(alias: str) -> None:
    assert normalize_setting(alias) == "very_sparse"


@pytest.mark.parametrize("bad", ["medium", "", "densely", None])
def test_unknown_setting_lists_the_valid_ones(bad) -> None:
    with pytest.raises(ValueError, match="expected one of 'dense', 'sparse', 'very_sparse'"):
        normalize_setting(bad)
    with pytest.raises(ValueError, match="'dense', 'sparse', 'very_sparse'"):
        make_my_way_home_vec_env(bad)


def test_vec_env_defaults_to_dummy_and_is_seeded(vec_envs: list[VecEnv]) -> None:
    first = make_my_way_home_vec_env("dense", n_envs=2, seed=5)
    second = make_my_way_home_vec_env("dense", n_envs=2, seed=5)
    vec_envs += [first, second]
    assert isinstance(first, DummyVecEnv) and first.num_envs == 2
    assert first.get_attr("noop_action") == [3, 3]
    observations = first.reset()
    assert observations.shape == (2, 1, 42, 42) and observations.dtype == np.uint8
    np.testing.assert_array_equal(observations, second.reset())
    assert not np.array_equal(observations[0], observations[1])  # seeds 5 and 6 differ


def test_monitor_reports_success_and_truncation(vec_envs: list[VecEnv], tmp_path) -> None:
    # A 40-tic timeout ends the episode after 10 steps.
    venv = make_my_way_home_vec_env(
        "very-sparse", n_envs=1, seed=0, monitor_dir=str(tmp_path), env_kwargs={"episode_timeout": 40}
    )
    vec_envs.append(venv)
    venv.reset()
    for step in range(10):
        _, rewards, dones, infos = venv.step(np.array([3]))
        assert dones[0] == (step == 9)
    assert infos[0]["episode"]["l"] == 10
    assert infos[0]["episode"]["success"] is False
    assert infos[0]["TimeLimit.truncated"] is True
    assert infos[0]["terminal_observation"].shape == (1, 42, 42)
    assert "success" in (tmp_path / "0.monitor.csv").read_text().splitlines()[1]


def test_subproc_vec_env_works(vec_envs: list[VecEnv]) -> None:
    # fork: forkserver children would re-import torch and SB3 (seconds on two cores).
    venv = make_my_way_home_vec_env(
        "sparse", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv, vec_env_kwargs={"start_method": "fork"}
    )
    vec_envs.append(venv)
    assert venv.reset().shape == (2, 1, 42, 42)
    assert venv.get_attr("setting") == ["sparse", "sparse"]
    _, rewards, _, infos = venv.step(np.array([0, 1]))
    assert rewards == pytest.approx([-0.0004, -0.0004])
    assert all(math.dist(info["position"], SPARSE_SPAWN_POSITION) < 40 for info in infos)


def test_setting_in_env_kwargs_is_rejected() -> None:
    with pytest.raises(ValueError, match="first argument"):
        make_my_way_home_vec_env("dense", env_kwargs={"setting": "sparse"})
