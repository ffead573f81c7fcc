"""A run's ``summary.json``: success, exploration and the curiosity diagnostics per window of env steps, the
numbers that tell whether curiosity leads the agent somewhere or teaches it to spin."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from sb3_ar4e.atomic import write_atomic
from sb3_ar4e.experiments.coverage import cells_per_episode
from sb3_ar4e.experiments.episodes import EPISODE_COLUMNS, read_csv_columns, read_episodes

SUMMARY_FILE = "summary.json"
#: TensorBoard scalars averaged per window (prefix match: every action's share and r_i).
WINDOW_SCALARS: tuple[str, ...] = (
    "rollout/action_share/",
    "curiosity/intrinsic_reward_by_action/",
    "curiosity/intrinsic_reward_mean",
    "curiosity/inverse_accuracy",
    "curiosity/feature_norm",
    "curiosity/feature_spread",
    "curiosity/relative_forward_error",
    "train/entropy_loss",
    # self-imitation's pull: its loss, and the share of replayed steps whose return still beat their value
    "train/sil_policy_loss",
    "train/sil_valid_fraction",
)


def tensorboard_scalars(run_dir: str | os.PathLike, prefixes: tuple[str, ...] = WINDOW_SCALARS) -> dict:
    """The run's logged scalars whose tag starts with one of ``prefixes``.

    :param run_dir: a run directory with ``tensorboard/`` events
    :param prefixes: tag prefixes to keep
    :return: tag -> (steps, values) arrays, in step order
    """
    series: dict[str, list[tuple[int, float]]] = {}
    for events in sorted((Path(run_dir) / "tensorboard").rglob("events.out.tfevents.*")):
        accumulator = EventAccumulator(str(events), size_guidance={"scalars": 0})
        accumulator.Reload()
        for tag in accumulator.Tags()["scalars"]:
            if tag.startswith(prefixes):
                series.setdefault(tag, []).extend((e.step, e.value) for e in accumulator.Scalars(tag))
    return {tag: tuple(np.array(c) for c in zip(*sorted(points), strict=True)) for tag, points in series.items()}


def _mean(values: np.ndarray) -> float | None:
    values = values[np.isfinite(values)]
    return float(values.mean()) if len(values) else None


def _correlation(x: np.ndarray, y: np.ndarray) -> float | None:
    keep = np.isfinite(x) & np.isfinite(y)
    x, y = x[keep], y[keep]
    return float(np.corrcoef(x, y)[0, 1]) if len(x) >= 3 and x.std() > 0 and y.std() > 0 else None


def window_rows(run_dir: str | os.PathLike, window: int = 100_000) -> list[dict[str, Any]]:
    """One row per ``window`` env steps: episodes that ended in it, their success ratio, mean extrinsic and
    intrinsic return, distinct map cells per episode, the correlation of an episode's cells with its mean r_i
    per step (``cells_intrinsic_reward_correlation``: above 0 when the episodes that cover more of the map are
    paid more, so curiosity pays exploring; None with fewer than 3 episodes or no spread), and the mean of every
    TensorBoard diagnostic over it.

    :param run_dir: a run directory
    :param window: env steps per row
    :return: rows with ``until_step`` (the window's end) first
    """
    if window < 1:
        raise ValueError(f"window must be a positive number of env steps, got {window}")
    run_dir = Path(run_dir)
    # one read of episodes.csv for both, so an episode a live run logs meanwhile is in neither
    episodes = read_csv_columns(run_dir / "episodes.csv", EPISODE_COLUMNS[:5] + ("env",))
    cells = cells_per_episode(run_dir / "positions.csv", episodes)
    scalars = tensorboard_scalars(run_dir)
    last_step = max(
        [int(episodes["step"].max()) if len(episodes["step"]) else 0] + [int(s[-1]) for s, _ in scalars.values()]
    )
    # per step, so that a short (successful) episode's smaller intrinsic return does not count against it
    intrinsic_per_step = episodes["intrinsic_return"] / np.maximum(episodes["length"], 1)
    rows = []
    for end in range(window, last_step + window, window):
        ended = (episodes["step"] > end - window) & (episodes["step"] <= end)
        with_cells = ended[: len(cells)]
        row: dict[str, Any] = {
            "until_step": end,
            "episodes": int(ended.sum()),
            "success": _mean(episodes["success"][ended]),
            "extrinsic_return": _mean(episodes["extrinsic_return"][ended]),
            "intrinsic_return": _mean(episodes["intrinsic_return"][ended]),
            "cells_per_episode": _mean(cells[with_cells]) if len(cells) else None,
            "cells_intrinsic_reward_correlation": _correlation(
                cells[with_cells], intrinsic_per_step[: len(cells)][with_cells]
            ),
        }
        for tag, (steps, values) in sorted(scalars.items()):
            row[tag] = _mean(values[(steps > end - window) & (steps <= end)])
        rows.append(row)
    return rows


def write_summary(run_dir: str | os.PathLike, window: int = 100_000) -> Path:
    """Write ``summary.json``: success over all and the last 200 episodes, and :func:`window_rows`.

    :param run_dir: a run directory
    :param window: env steps per row
    :return: the file written
    """
    run_dir = Path(run_dir)
    episodes = read_episodes(run_dir / "episodes.csv")
    success = episodes["success"]
    summary = {
        "episodes": len(success),
        "success_all": _mean(success),
        "success_last_200": _mean(success[-200:]),
        "window_steps": window,
        "windows": window_rows(run_dir, window),
    }
    path = run_dir / SUMMARY_FILE
    # every mean is None rather than NaN (see _mean), so the file stays strict JSON
    write_atomic(path, json.dumps(summary, indent=1, allow_nan=False) + "\n")
    return path
