"""Vectorised MyWayHome and maze envs for SB3."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from sb3_ar4e.envs.maze import check_maze_seed, parse_maze_size
from sb3_ar4e.envs.maze_env import MazeEnv
from sb3_ar4e.envs.my_way_home import MyWayHomeEnv
from sb3_ar4e.envs.settings import normalize_setting


def make_my_way_home_vec_env(
    setting: str,
    n_envs: int = 1,
    seed: int | None = None,
    vec_env_cls: type[DummyVecEnv] | type[SubprocVecEnv] | None = None,
    monitor_dir: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    vec_env_kwargs: dict[str, Any] | None = None,
) -> VecEnv:
    """``n_envs`` monitored MyWayHome envs, with ``success`` in Monitor's episode info.

    The default is :class:`DummyVecEnv`, from measurements (``benchmarks/env_throughput.py``): every
    ``DoomGame`` runs in its own engine process and steps fast, so SubprocVecEnv's pipes cost more than
    its parallelism gains on a small machine (about 1,070 against 2,460 steps/s with 8 envs on 2 cores).

    :param setting: ``"dense"``, ``"sparse"`` or ``"very_sparse"``
    :param n_envs: number of envs
    :param seed: env ``i`` is reset with ``seed + i`` on the first reset; ``None`` for random
    :param vec_env_cls: ``DummyVecEnv`` (default) or ``SubprocVecEnv``
    :param monitor_dir: folder for the Monitor CSV files; ``None`` for none
    :param env_kwargs: extra keyword arguments of :class:`MyWayHomeEnv`
    :param vec_env_kwargs: keyword arguments of the VecEnv class
    """
    setting = normalize_setting(setting)
    if not isinstance(n_envs, int) or n_envs < 1:
        raise ValueError(f"n_envs must be a positive int, got {n_envs!r}")
    env_kwargs = dict(env_kwargs or {})
    if "setting" in env_kwargs:
        raise ValueError("pass the setting as make_my_way_home_vec_env's first argument, not in env_kwargs")
    env_kwargs = {"setting": setting, **env_kwargs}
    return _monitored_vec_env(MyWayHomeEnv, n_envs, seed, vec_env_cls, monitor_dir, env_kwargs, vec_env_kwargs)


def make_maze_vec_env(
    n_envs: int = 1,
    seed: int | None = None,
    size: str | tuple[int, int] = "medium",
    maze_seed: int = 0,
    vec_env_cls: type[DummyVecEnv] | type[SubprocVecEnv] | None = None,
    monitor_dir: str | None = None,
    env_kwargs: dict[str, Any] | None = None,
    vec_env_kwargs: dict[str, Any] | None = None,
) -> VecEnv:
    """``n_envs`` monitored :class:`MazeEnv` on one maze, with ``success`` in Monitor's episode info.

    :param n_envs: number of envs
    :param seed: env ``i`` is reset with ``seed + i`` on the first reset; ``None`` for random
    :param size: ``"small"``, ``"medium"``, ``"large"`` or ``(rows, cols)``
    :param maze_seed: seed of the maze layout, shared by all envs
    :param vec_env_cls: ``DummyVecEnv`` (default, as for MyWayHome) or ``SubprocVecEnv``
    :param monitor_dir: folder for the Monitor CSV files; ``None`` for none
    :param env_kwargs: extra keyword arguments of :class:`MazeEnv`
    :param vec_env_kwargs: keyword arguments of the VecEnv class
    """
    size, maze_seed = parse_maze_size(size), check_maze_seed(maze_seed)
    if not isinstance(n_envs, int) or n_envs < 1:
        raise ValueError(f"n_envs must be a positive int, got {n_envs!r}")
    env_kwargs = dict(env_kwargs or {})
    if {"size", "maze_seed"} & set(env_kwargs):
        raise ValueError("pass size and maze_seed as make_maze_vec_env's arguments, not in env_kwargs")
    env_kwargs = {"size": size, "maze_seed": maze_seed, **env_kwargs}
    return _monitored_vec_env(MazeEnv, n_envs, seed, vec_env_cls, monitor_dir, env_kwargs, vec_env_kwargs)


def _monitored_vec_env(
    env_cls: type[gym.Env],
    n_envs: int,
    seed: int | None,
    vec_env_cls: type[DummyVecEnv] | type[SubprocVecEnv] | None,
    monitor_dir: str | None,
    env_kwargs: dict[str, Any],
    vec_env_kwargs: dict[str, Any] | None,
) -> VecEnv:
    """SB3's make_vec_env with Monitor recording each episode's last ``success``."""
    return make_vec_env(
        env_cls,
        n_envs=n_envs,
        seed=seed,
        env_kwargs=env_kwargs,
        vec_env_cls=vec_env_cls or DummyVecEnv,
        vec_env_kwargs=vec_env_kwargs,
        monitor_dir=monitor_dir,
        monitor_kwargs={"info_keywords": ("success",)},
    )


def action_names(venv: VecEnv) -> list[str]:
    """The names of a VecEnv's discrete actions: its envs' ``action_names`` (as :class:`MyWayHomeEnv` has them)
    where they have them, else ``"0"``, ``"1"``, ...

    :param venv: a VecEnv with a ``Discrete`` action space
    :raises ValueError: for another action space
    """
    if not hasattr(venv.action_space, "n"):
        raise ValueError(f"action names need a Discrete action space, got {venv.action_space}")
    if venv.has_attr("action_names"):
        return [str(name) for name in venv.get_attr("action_names", [0])[0]]
    return [str(i) for i in range(int(venv.action_space.n))]
