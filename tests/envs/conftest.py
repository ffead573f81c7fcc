"""Fixtures for the MyWayHome tests: every env opened through them is closed afterwards, since each
DoomGame is an engine process of its own and would otherwise outlive the test."""

from __future__ import annotations

import glob
import os
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from sb3_ar4e.envs import MyWayHomeEnv
from sb3_ar4e.envs.wad_cache import CACHE_ENV_VAR


@pytest.fixture(autouse=True, scope="session")
def isolated_wad_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """Point the WAD cache at a temporary folder for the whole session, leaving ~/.cache alone."""
    cache_dir = tmp_path_factory.mktemp("wad_cache")
    previous = os.environ.get(CACHE_ENV_VAR)
    os.environ[CACHE_ENV_VAR] = str(cache_dir)
    yield cache_dir
    if previous is None:
        os.environ.pop(CACHE_ENV_VAR, None)
    else:
        os.environ[CACHE_ENV_VAR] = previous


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
