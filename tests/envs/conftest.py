"""Fixtures for the MyWayHome and maze tests: every env opened through them is closed afterwards, since each
DoomGame is an engine process of its own and would otherwise outlive the test."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest

from sb3_ar4e.envs import MazeEnv, MyWayHomeEnv
from sb3_ar4e.envs.doom_env import DoomEnv


def _closing_factory(env_class: type[DoomEnv]) -> Iterator[Callable[..., DoomEnv]]:
    """A factory of ``env_class`` that closes every env it made when the test ends."""
    envs: list[DoomEnv] = []

    def factory(*args, **kwargs) -> DoomEnv:
        envs.append(env_class(*args, **kwargs))
        return envs[-1]

    yield factory
    for env in envs:
        env.close()


@pytest.fixture
def make_env() -> Iterator[Callable[..., MyWayHomeEnv]]:
    """Factory of MyWayHomeEnv that closes every env it made when the test ends."""
    yield from _closing_factory(MyWayHomeEnv)


@pytest.fixture(scope="module")
def dense_env() -> Iterator[MyWayHomeEnv]:
    """One dense env shared by a module's read-only checks (saves an engine start per test)."""
    env = MyWayHomeEnv("dense")
    yield env
    env.close()


@pytest.fixture
def make_maze_env() -> Iterator[Callable[..., MazeEnv]]:
    """Factory of MazeEnv that closes every env it made when the test ends."""
    yield from _closing_factory(MazeEnv)


@pytest.fixture(scope="module")
def maze_env() -> Iterator[MazeEnv]:
    """One medium maze (seed 0) shared by a module's checks (saves an engine start per test)."""
    env = MazeEnv("medium", maze_seed=0)
    yield env
    env.close()
