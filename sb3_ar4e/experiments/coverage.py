"""Exploration coverage: how much of the map a run's agents visited, a signal that moves long before success does."""

from __future__ import annotations

import os

import numpy as np

from sb3_ar4e.experiments.episodes import read_positions

#: Map units per side of a coverage cell: about the width of MyWayHome's corridors (the map spans ~1,500 units).
DEFAULT_CELL_SIZE = 64.0


def visited_cells(
    positions_path: str | os.PathLike,
    cell_size: float = DEFAULT_CELL_SIZE,
    since_step: int = 0,
    until_step: int | None = None,
) -> int:
    """Distinct ``cell_size`` x ``cell_size`` map cells among a run's sampled positions.

    :param positions_path: a run's ``positions.csv`` (``RunPaths.positions``)
    :param cell_size: side of a cell in map units; must be positive
    :param since_step: count only positions sampled at this env step or later
    :param until_step: and before this env step (None: to the end)
    :return: the number of cells with at least one sampled position
    """
    if not cell_size > 0:
        raise ValueError(f"cell_size must be a positive number of map units, got {cell_size!r}")
    positions = read_positions(positions_path)
    keep = positions["step"] >= since_step
    if until_step is not None:
        keep &= positions["step"] < until_step
    cells = np.floor(np.stack([positions["x"][keep], positions["y"][keep]], axis=1) / cell_size).astype(np.int64)
    return len(np.unique(cells, axis=0)) if len(cells) else 0
