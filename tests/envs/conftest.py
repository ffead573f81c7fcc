"""Fixtures for the MyWayHome tests: every env opened through them is closed afterwards, since each
DoomGame is an engine process of its own and would otherwise outlive the test."""

from __future__ import annotations

import glob
import os
from collections.abc import Callable, Iterator

import pytest

from sb3_ar4e.envs import MyWayHomeEnv


@pytest.fixture
def make_env() -> Iterator[Callable[..., MyWayHomeEnv]]:
    """Factory of MyWayHomeEnv that closes every env it made when the test ends."""
    envs: list[MyWayHomeEnv] = []

    def factory(*args, **kwargs) -> MyWayHomeEnv:
        env = MyWayHomeEnv(*args, **kwargs)
        envs.append(env)
        return env

    yield factory
    for env in envs:
        env.close()


@pytest.fixture(scope="module")
def dense_env() -> Iterator[MyWayHomeEnv]:
    """One dense env shared by a module's read-only checks (saves an engine start per test)."""
    env = MyWayHomeEnv("dense")
    yield env
    env.close()


def _child_pids() -> set[int]:
    pids: set[int] = set()
    for path in glob.glob(f"/proc/{os.getpid()}/task/*/children"):
        with open(path) as children:
            pids.update(int(pid) for pid in children.read().split())
    return pids


@pytest.fixture
def child_pids() -> Callable[[], set[int]]:
    """Function returning the pids of this process's live children (the ViZDoom engines it started)."""
    if not os.path.isdir(f"/proc/{os.getpid()}/task"):
        pytest.skip("needs Linux /proc to see the engine processes")
    return _child_pids
