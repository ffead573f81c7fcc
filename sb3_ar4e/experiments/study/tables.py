"""The success-ratio tables of a study: per run, and per method x setting over seeds, with the env steps a
run took to reach 50% and 90% rolling success."""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from sb3_ar4e.envs import SETTINGS
from sb3_ar4e.experiments.checkpoint_folders import latest_checkpoint, read_checkpoint_state
from sb3_ar4e.experiments.episodes import read_episodes
from sb3_ar4e.experiments.plotting.curves import rolling_mean
from sb3_ar4e.experiments.run_dir import RunPaths, read_run_config

#: Rolling success ratios whose first crossing the tables report.
THRESHOLDS: tuple[float, ...] = (0.5, 0.9)


def steps_to_success(steps: np.ndarray, success: np.ndarray, threshold: float, window: int) -> int | None:
    """The env step at the first episode end where the success ratio of the last ``window`` episodes
    reaches ``threshold``; the first ``window - 1`` episodes never count (one lucky episode is not 100%).

    :param steps: env step at each episode end
    :param success: 1 where the episode reached the armour
    :param threshold: the ratio, e.g. 0.9
    :param window: episodes in the rolling ratio
    :return: the step, or None when the run never got there
    """
    if len(success) < window:
        return None
    rolling = rolling_mean(np.asarray(success, dtype=np.float64), window)
    hits = np.flatnonzero(rolling[window - 1 :] >= threshold - 1e-12)
    return int(steps[hits[0] + window - 1]) if len(hits) else None


@dataclass
class RunRow:
    """One run's figures.

    :param name: the run directory's name
    :param label: its method label (as in the plots)
    :param setting: its setting
    :param seed: its seed
    :param steps: env steps of its latest checkpoint (of its last episode when it has none)
    :param total_timesteps: its budget
    :param episodes: training episodes finished
    :param success_ratio: fraction of all its training episodes that reached the armour (the paper's)
    :param final_success: the same over its last ``window`` episodes
    :param steps_to: threshold -> the step it first reached that rolling success, or None
    :param eval_success: success ratio of ``evaluate`` on its own setting (sampled actions), when run
    """

    name: str
    label: str
    setting: str
    seed: int
    steps: int
    total_timesteps: int
    episodes: int
    success_ratio: float
    final_success: float
    steps_to: dict[float, int | None] = field(default_factory=dict)
    eval_success: float | None = None


def read_run_row(run_dir: str | os.PathLike, window: int = 100) -> RunRow:
    """:param run_dir: a run directory
    :param window: episodes in the rolling success ratio
    :raises RunDirError: when it is not a readable run"""
    config, paths = read_run_config(run_dir), RunPaths.of(run_dir)
    episodes = read_episodes(paths.episodes)
    steps, success = episodes["step"], episodes["success"]
    checkpoint = latest_checkpoint(run_dir)
    done = read_checkpoint_state(checkpoint).num_timesteps if checkpoint else int(steps[-1]) if len(steps) else 0
    evaluation = paths.evaluation(config.setting, deterministic=False)
    return RunRow(
        name=Path(run_dir).name,
        label=config.label(),
        setting=config.setting,
        seed=config.seed,
        steps=done,
        total_timesteps=config.total_timesteps,
        episodes=len(success),
        success_ratio=float(success.mean()) if len(success) else math.nan,
        final_success=float(success[-window:].mean()) if len(success) else math.nan,
        steps_to={t: steps_to_success(steps, success, t, window) for t in THRESHOLDS},
        eval_success=json.loads(evaluation.read_text())["summary"]["success_ratio"] if evaluation.is_file() else None,
    )


@dataclass
class CellRow:
    """A method x setting over its seeds.

    :param label: the method label
    :param setting: the setting
    :param runs: the seeds' rows
    """

    label: str
    setting: str
    runs: list[RunRow]

    def mean_std(self, attribute: str) -> tuple[float, float]:
        """:param attribute: a float field of :class:`RunRow`
        :return: mean and std over the runs that have a value (NaN, NaN when none has)"""
        values = [v for v in (getattr(run, attribute) for run in self.runs) if v is not None and not math.isnan(v)]
        return (float(np.mean(values)), float(np.std(values))) if values else (math.nan, math.nan)

    def steps_to(self, threshold: float) -> tuple[float, int]:
        """:param threshold: one of :data:`THRESHOLDS`
        :return: median step over the seeds that reached it (NaN when none did), and how many did"""
        reached = [run.steps_to[threshold] for run in self.runs if run.steps_to.get(threshold) is not None]
        return (float(np.median(reached)) if reached else math.nan), len(reached)


def cell_rows(runs: Sequence[RunRow]) -> list[CellRow]:
    """Group runs by method label and setting, in settings order, then labels in order of appearance.

    :param runs: run rows
    """
    labels = list(dict.fromkeys(run.label for run in runs))
    cells = []
    for setting in SETTINGS:
        for label in labels:
            group = [run for run in runs if run.setting == setting and run.label == label]
            if group:
                cells.append(CellRow(label, setting, group))
    return cells


def _pct(mean: float, std: float | None = None) -> str:
    if math.isnan(mean):
        return "-"
    return f"{100 * mean:.1f}" + (f" ± {100 * std:.1f}" if std is not None and not math.isnan(std) else "")


def _cell_pct(cell: CellRow, attribute: str) -> str:
    mean, std = cell.mean_std(attribute)
    return _pct(mean, std if len(cell.runs) > 1 else None)  # no spread to show with one seed


def _steps(median: float, reached: int, total: int) -> str:
    return f"not reached (0/{total})" if math.isnan(median) else f"{median:,.0f} ({reached}/{total})"


def success_markdown(cells: Sequence[CellRow], window: int) -> str:
    """The matrix (method rows, setting columns) of training success and the table per method x setting.

    :param cells: the method x setting rows
    :param window: episodes of the rolling ratio, for the headers
    """
    settings = [s for s in SETTINGS if any(cell.setting == s for cell in cells)]
    labels = list(dict.fromkeys(cell.label for cell in cells))
    by_key = {(cell.label, cell.setting): cell for cell in cells}
    lines = [
        "Success ratio (%) over all training episodes (mean ± std over seeds where there are several):",
        "",
        "| method | " + " | ".join(s.replace("_", " ") for s in settings) + " |",
        "|---|" + "---|" * len(settings),
    ]
    for label in labels:
        values = [_cell_pct(by_key[label, s], "success_ratio") if (label, s) in by_key else "" for s in settings]
        lines.append(f"| {label} | " + " | ".join(values) + " |")
    headers = ["method", "setting", "seeds", "steps", "episodes", "success %", f"last {window} %"]
    headers += [f"steps to {100 * t:.0f}%" for t in THRESHOLDS]
    with_eval = any(run.eval_success is not None for cell in cells for run in cell.runs)
    headers += ["evaluate %"] if with_eval else []
    lines += [
        "",
        f"Per method and setting (steps to X%: first step where the last {window} episodes' success ratio "
        "reaches X, median over the seeds that reached it):",
        "",
        "| " + " | ".join(headers) + " |",
        "|" + "---|" * len(headers),
    ]
    for cell in cells:
        n = len(cell.runs)
        row = [
            cell.label,
            cell.setting.replace("_", " "),
            str(n),
            f"{cell.mean_std('steps')[0]:,.0f}",
            f"{cell.mean_std('episodes')[0]:,.0f}",
            _cell_pct(cell, "success_ratio"),
            _cell_pct(cell, "final_success"),
        ]
        row += [_steps(*cell.steps_to(t), n) for t in THRESHOLDS]
        row += [_cell_pct(cell, "eval_success")] if with_eval else []
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def _csv(header: list[str], rows: list[list[object]]) -> str:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([["" if v is None or (isinstance(v, float) and math.isnan(v)) else v for v in r] for r in rows])
    return buffer.getvalue()


def success_csv(cells: Sequence[CellRow]) -> str:
    """The per method x setting table as CSV (ratios as fractions, empty cells where there is no value).

    :param cells: the method x setting rows
    """
    header = [
        "method",
        "setting",
        "seeds",
        "steps_mean",
        "episodes_mean",
        "success_ratio_mean",
        "success_ratio_std",
        "final_success_mean",
        "final_success_std",
    ]
    for t in THRESHOLDS:
        header += [f"steps_to_{100 * t:.0f}_median", f"steps_to_{100 * t:.0f}_reached"]
    header += ["eval_success_mean"]
    rows = []
    for cell in cells:
        row: list[object] = [
            cell.label,
            cell.setting,
            len(cell.runs),
            cell.mean_std("steps")[0],
            cell.mean_std("episodes")[0],
            *cell.mean_std("success_ratio"),
            *cell.mean_std("final_success"),
        ]
        for t in THRESHOLDS:
            row += list(cell.steps_to(t))
        rows.append([*row, cell.mean_std("eval_success")[0]])
    return _csv(header, rows)


def runs_csv(runs: Sequence[RunRow]) -> str:
    """One row per run (per seed) as CSV.

    :param runs: run rows
    """
    header = [name for name in asdict(runs[0]) if name != "steps_to"] if runs else ["name"]
    header += [f"steps_to_{100 * t:.0f}" for t in THRESHOLDS]
    rows = [
        [getattr(run, name) for name in header[: -len(THRESHOLDS)]] + [run.steps_to.get(t) for t in THRESHOLDS]
        for run in runs
    ]
    return _csv(header, rows)
