"""The three MyWayHome reward settings of the ICM and AR4E papers and their spawn ranges."""

from __future__ import annotations

from sb3_ar4e.envs.wad import (
    SPARSE_SPAWN_TID,
    SPAWN_TID_COUNT,
    SPAWN_TID_START,
    VERY_SPARSE_SPAWN_TID,
)

# setting -> (map_point_start_id, map_points); dense keeps the shipped WAD's values.
SPAWN_RANGES: dict[str, tuple[int, int]] = {
    "dense": (SPAWN_TID_START, SPAWN_TID_COUNT),
    "sparse": (SPARSE_SPAWN_TID, 1),
    "very_sparse": (VERY_SPARSE_SPAWN_TID, 1),
}
SETTINGS: tuple[str, ...] = tuple(SPAWN_RANGES)

# Gymnasium id suffix of each setting.
ENV_ID_NAMES: dict[str, str] = {"dense": "Dense", "sparse": "Sparse", "very_sparse": "VerySparse"}


def normalize_setting(setting: str) -> str:
    """Canonical name of a setting; accepts e.g. ``"very_sparse"``, ``"very-sparse"``, ``"VerySparse"``.

    :param setting: setting name
    :raises ValueError: listing the valid settings if ``setting`` is not one of them
    """
    if isinstance(setting, str):
        key = setting.strip().lower().replace("-", "").replace("_", "").replace(" ", "")
        for name in SETTINGS:
            if name.replace("_", "") == key:
                return name
    raise ValueError(f"unknown MyWayHome setting {setting!r}; expected one of {', '.join(map(repr, SETTINGS))}")
