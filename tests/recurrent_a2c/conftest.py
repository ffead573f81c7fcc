"""Fixtures of the RecurrentA2C tests: one torch thread, and a VecEnv factory that closes what it made."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence

import gymnasium as gym
import pytest
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv

VecEnvFactory = Callable[..., DummyVecEnv]


@pytest.fixture(autouse=True)
def single_torch_thread() -> Iterator[None]:
    """Tiny networks run faster on one thread, and far faster on a machine shared with other jobs."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)


@pytest.fixture
def make_vec_env() -> Iterator[VecEnvFactory]:
    """``make(env_fns, seed=0)``: a seeded DummyVecEnv of ``env_fns``; every VecEnv made is closed afterwards.

    ``env_fns`` is a sequence of env constructors, or one constructor and ``n_envs``.
    """
    made: list[DummyVecEnv] = []

    def make(
        env_fns: Sequence[Callable[[], gym.Env]] | Callable[[], gym.Env], n_envs: int = 1, seed: int = 0
    ) -> DummyVecEnv:
        fns = list(env_fns) if isinstance(env_fns, Sequence) else [env_fns] * n_envs
        venv = DummyVecEnv(fns)
        venv.seed(seed)
        made.append(venv)
        return venv

    yield make
    for venv in made:
        venv.close()
