"""VizDoom MyWayHome in the dense, sparse and very sparse settings, and generated mazes, as gymnasium envs.

``import sb3_ar4e`` registers ``sb3_ar4e/MyWayHome-Dense-v0``, ``-Sparse-v0`` and ``-VerySparse-v0``, and
``sb3_ar4e/Maze-v0`` (3x3 rooms), ``sb3_ar4e/Maze-Small-v0`` (2x2) and ``sb3_ar4e/Maze-Large-v0`` (4x4),
which take ``maze_seed`` (and any other :class:`MazeEnv` argument) through ``gym.make``.
"""

from __future__ import annotations

import gymnasium as gym

from sb3_ar4e.envs.doom_env import DEFAULT_ACTIONS, EPISODE_TIMEOUT_TICS, DoomEnv, EngineError
from sb3_ar4e.envs.maze import MAZE_SIZES, MazeLayout, make_maze_layout, maze_wad_path, parse_maze_size
from sb3_ar4e.envs.maze_env import MazeEnv
from sb3_ar4e.envs.my_way_home import MyWayHomeEnv
from sb3_ar4e.envs.settings import ENV_ID_NAMES, SETTINGS, SPAWN_RANGES, normalize_setting
from sb3_ar4e.envs.vec_env import action_names, make_maze_vec_env, make_my_way_home_vec_env
from sb3_ar4e.envs.wad import (
    ARMOUR_POSITION,
    ARMOUR_TID,
    SPARSE_SPAWN_POSITION,
    SPARSE_SPAWN_TID,
    SPAWN_TID_COUNT,
    SPAWN_TID_START,
    VERY_SPARSE_SPAWN_POSITION,
    VERY_SPARSE_SPAWN_TID,
    MapGeometry,
    MapThing,
    WadFormatError,
    read_map_geometry,
)
from sb3_ar4e.envs.wad_cache import patched_wad_path

ENV_IDS: dict[str, str] = {setting: f"sb3_ar4e/MyWayHome-{name}-v0" for setting, name in ENV_ID_NAMES.items()}
#: Maze size -> gymnasium id.
MAZE_ENV_IDS: dict[str, str] = {
    "medium": "sb3_ar4e/Maze-v0",
    "small": "sb3_ar4e/Maze-Small-v0",
    "large": "sb3_ar4e/Maze-Large-v0",
}


def register_envs() -> None:
    """Register the MyWayHome and maze ids with gymnasium; calling it again does nothing."""
    # No TimeLimit wrapper: the envs truncate themselves at the 2100-tic timeout.
    for setting, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(
                id=env_id,
                entry_point="sb3_ar4e.envs.my_way_home:MyWayHomeEnv",
                kwargs={"setting": setting},
            )
    for size, env_id in MAZE_ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="sb3_ar4e.envs.maze_env:MazeEnv", kwargs={"size": size})


__all__ = [
    "ARMOUR_POSITION",
    "ARMOUR_TID",
    "DEFAULT_ACTIONS",
    "ENV_IDS",
    "MAZE_ENV_IDS",
    "MAZE_SIZES",
    "EPISODE_TIMEOUT_TICS",
    "SETTINGS",
    "SPARSE_SPAWN_POSITION",
    "SPARSE_SPAWN_TID",
    "SPAWN_RANGES",
    "SPAWN_TID_COUNT",
    "SPAWN_TID_START",
    "VERY_SPARSE_SPAWN_POSITION",
    "VERY_SPARSE_SPAWN_TID",
    "DoomEnv",
    "EngineError",
    "MapGeometry",
    "MapThing",
    "MazeEnv",
    "MazeLayout",
    "MyWayHomeEnv",
    "WadFormatError",
    "action_names",
    "make_maze_layout",
    "make_maze_vec_env",
    "make_my_way_home_vec_env",
    "maze_wad_path",
    "normalize_setting",
    "parse_maze_size",
    "patched_wad_path",
    "read_map_geometry",
    "register_envs",
]
