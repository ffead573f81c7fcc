"""VizDoom MyWayHome in the dense, sparse and very sparse settings, as gymnasium envs.

``import sb3_ar4e`` registers ``sb3_ar4e/MyWayHome-Dense-v0``, ``-Sparse-v0`` and ``-VerySparse-v0``.
"""

from __future__ import annotations

import gymnasium as gym

from sb3_ar4e.envs.my_way_home import DEFAULT_ACTIONS, EPISODE_TIMEOUT_TICS, MyWayHomeEnv
from sb3_ar4e.envs.settings import ENV_ID_NAMES, SETTINGS, SPAWN_RANGES, normalize_setting
from sb3_ar4e.envs.vec_env import action_names, make_my_way_home_vec_env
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


def register_envs() -> None:
    """Register the three MyWayHome ids with gymnasium; calling it again does nothing."""
    for setting, env_id in ENV_IDS.items():
        if env_id not in gym.registry:
            # No TimeLimit wrapper: the env truncates itself at the 2100-tic timeout.
            gym.register(
                id=env_id,
                entry_point="sb3_ar4e.envs.my_way_home:MyWayHomeEnv",
                kwargs={"setting": setting},
            )


__all__ = [
    "ARMOUR_POSITION",
    "ARMOUR_TID",
    "DEFAULT_ACTIONS",
    "ENV_IDS",
    "EPISODE_TIMEOUT_TICS",
    "SETTINGS",
    "SPARSE_SPAWN_POSITION",
    "SPARSE_SPAWN_TID",
    "SPAWN_RANGES",
    "SPAWN_TID_COUNT",
    "SPAWN_TID_START",
    "VERY_SPARSE_SPAWN_POSITION",
    "VERY_SPARSE_SPAWN_TID",
    "MapGeometry",
    "MapThing",
    "MyWayHomeEnv",
    "WadFormatError",
    "action_names",
    "make_my_way_home_vec_env",
    "normalize_setting",
    "patched_wad_path",
    "read_map_geometry",
    "register_envs",
]
