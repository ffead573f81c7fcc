"""Exploration coverage: how much of the map a run's agents visited, a signal that moves long before success does."""

from __future__ import annotations

import os

import numpy as np

from sb3_ar4e.experiments.episodes import read_csv_columns, read_positions

#: Map units per side of a coverage cell: about the width of MyWayHome's corridors (the map spans ~1,500 units).
DEFAULT_CELL_SIZE = 64.0


def _cells(x: np.ndarray, y: np.ndarray, cell_size: float) -> np.ndarray:
    """Integer (column, row) of the cell under each position, shape (N, 2)."""
    if not cell_size > 0:
        raise ValueError(f"cell_size must be a positive number of map units, got {cell_size!r}")
    return np.floor(np.stack([x, y], axis=1) / cell_size).astype(np.int64)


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
    positions = read_positions(positions_path)
    keep = positions["step"] >= since_step
    if until_step is not None:
        keep &= positions["step"] < until_step
    cells = _cells(positions["x"][keep], positions["y"][keep], cell_size)
    return len(np.unique(cells, axis=0)) if len(cells) else 0


def cells_per_episode(
    positions_path: str | os.PathLike,
    episodes: str | os.PathLike | dict[str, np.ndarray],
    cell_size: float = DEFAULT_CELL_SIZE,
) -> np.ndarray:
    """Distinct map cells each finished episode visited, in the order of the per-episode CSV.

    A position sampled at env step ``s`` in env ``e`` belongs to ``e``'s first episode that ends at ``s`` or
    later; samples after an env's last finished episode are left out.

    :param positions_path: a run's ``positions.csv``
    :param episodes: the same run's ``episodes.csv``, or its ``step`` and ``env`` columns already read (so that
        a caller reading the file for more gets counts for exactly the episodes it read)
    :param cell_size: side of a cell in map units; must be positive
    :return: int64 array, one count per episode
    """
    _cells(np.zeros(0), np.zeros(0), cell_size)  # checks cell_size before any file is read
    positions = read_positions(positions_path)
    if not isinstance(episodes, dict):
        episodes = read_csv_columns(episodes, ("step", "env"))
    counts = np.zeros(len(episodes["step"]), dtype=np.int64)
    for env in np.unique(episodes["env"]):
        rows = np.flatnonzero(episodes["env"] == env)  # this env's episodes, in end order
        mine = positions["env"] == env
        steps, x, y = positions["step"][mine], positions["x"][mine], positions["y"][mine]
        episode = np.searchsorted(episodes["step"][rows], steps, side="left")
        kept = episode < len(rows)
        cells = np.column_stack([episode[kept], _cells(x[kept], y[kept], cell_size)])
        unique_episodes = np.unique(cells, axis=0)[:, 0]
        counts[rows] = np.bincount(unique_episodes, minlength=len(rows))
    return counts
