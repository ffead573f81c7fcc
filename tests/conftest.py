"""Fixtures shared by the core tests: a scripted image env whose every frame is known."""

from __future__ import annotations

import glob
import os
from collections.abc import Callable, Iterator
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_ar4e.envs.wad_cache import CACHE_ENV_VAR


@pytest.fixture(autouse=True, scope="session")
def isolated_wad_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Keep the patched sparse WADs in a temporary folder for the session, leaving ~/.cache alone."""
    cache_dir = tmp_path_factory.mktemp("wad_cache")
    previous = os.environ.get(CACHE_ENV_VAR)
    os.environ[CACHE_ENV_VAR] = str(cache_dir)
    yield cache_dir
    if previous is None:
        os.environ.pop(CACHE_ENV_VAR, None)
    else:
        os.environ[CACHE_ENV_VAR] = previous


@pytest.fixture
def child_pids() -> Callable[[], set[int]]:
    """Function returning the pids of this process's live children (the ViZDoom engines it started)."""
    if not os.path.isdir(f"/proc/{os.getpid()}/task"):
        pytest.skip("needs Linux /proc to see the engine processes")

    def pids() -> set[int]:
        found: set[int] = set()
        for path in glob.glob(f"/proc/{os.getpid()}/task/*/children"):
            with open(path) as children:
                found.update(int(pid) for pid in children.read().split())
        return found

    return pids


class ScriptedImageEnv(gym.Env):
    """Frames are constant images whose pixel value encodes (env, episode, step): 100 * env + 10 * episode + t
    (mod 256). Episodes end after ``episode_length`` steps (terminated), reward = the action taken.

    :param env_index: which env of the VecEnv this is
    :param episode_length: steps per episode
    :param shape: frame shape
    """

    def __init__(self, env_index: int = 0, episode_length: int = 3, shape: tuple[int, ...] = (1, 16, 16)) -> None:
        self.observation_space = spaces.Box(0, 255, shape, np.uint8)
        self.action_space = spaces.Discrete(4)
        self.noop_action = 3
        self.env_index, self.episode_length = env_index, episode_length
        self.episode, self.t = -1, 0

    def code(self) -> int:
        return (100 * self.env_index + 10 * self.episode + self.t) % 256

    def frame(self) -> np.ndarray:
        return np.full(self.observation_space.shape, self.code(), dtype=np.uint8)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.episode, self.t = self.episode + 1, 0
        return self.frame(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.t += 1
        return self.frame(), float(action), self.t >= self.episode_length, False, {}


def make_scripted_venv(n_envs: int = 2, shape: tuple[int, ...] = (1, 16, 16)) -> DummyVecEnv:
    """A DummyVecEnv of ScriptedImageEnvs with episode lengths 3, 4, ..."""
    return DummyVecEnv([lambda i=i: ScriptedImageEnv(i, 3 + i, shape) for i in range(n_envs)])


@pytest.fixture
def make_venv():
    """A factory of scripted VecEnvs (``make_scripted_venv``'s arguments); closes them all afterwards."""
    made: list[DummyVecEnv] = []

    def make(n_envs: int = 2, shape: tuple[int, ...] = (1, 16, 16)) -> DummyVecEnv:
        made.append(make_scripted_venv(n_envs, shape))
        return made[-1]

    yield make
    for venv in made:
        venv.close()


@pytest.fixture
def scripted_venv(make_venv):
    return make_venv()
