"""The pictures of ``python -m sb3_ar4e plot``: learning curves (Fig. 6), ARM responses (Fig. 3) and
exploration maps."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from sb3_ar4e.experiments.plotting.arm import plot_arm_responses
from sb3_ar4e.experiments.plotting.curves import plot_learning_curves
from sb3_ar4e.experiments.plotting.exploration import plot_exploration_map

PLOT_KINDS: tuple[str, ...] = ("curves", "arm", "map")


def plot_runs(
    run_dirs: Sequence[str | os.PathLike],
    out_dir: str | os.PathLike,
    kinds: Sequence[str] = PLOT_KINDS,
    window: int = 100,
) -> list[Path]:
    """Every picture of a set of runs: ``curves.png`` over all of them, and per run ``arm-<run>.png``
    (AR4E runs) and ``map-<run>.png``.

    :param run_dirs: run directories
    :param out_dir: folder of the PNGs
    :param kinds: which pictures, among ``PLOT_KINDS``
    :param window: episodes in the curves' rolling mean
    :return: the files written
    """
    unknown = [kind for kind in kinds if kind not in PLOT_KINDS]
    if unknown:
        raise ValueError(f"unknown plot kind(s) {', '.join(unknown)}; valid: {', '.join(PLOT_KINDS)}")
    out_dir = Path(out_dir)
    written: list[Path] = []
    if "curves" in kinds:
        written.append(plot_learning_curves(run_dirs, out_dir / "curves.png", window))
    for run_dir in run_dirs:
        name = Path(run_dir).name
        if "arm" in kinds and (path := plot_arm_responses(run_dir, out_dir / f"arm-{name}.png")) is not None:
            written.append(path)
        if "map" in kinds:
            written.append(plot_exploration_map(run_dir, out_dir / f"map-{name}.png"))
    return written


__all__ = ["PLOT_KINDS", "plot_arm_responses", "plot_exploration_map", "plot_learning_curves", "plot_runs"]
