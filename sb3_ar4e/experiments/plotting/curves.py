"""Fig. 6-style learning curves: extrinsic return and success ratio against env steps, one line per method
(mean over seeds, with a band of one standard deviation), one column per setting."""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import EngFormatter, MaxNLocator

from sb3_ar4e.envs import SETTINGS
from sb3_ar4e.experiments.episodes import read_episodes
from sb3_ar4e.experiments.labels import distinguishing_labels
from sb3_ar4e.experiments.run_dir import RunDirError, RunPaths, read_run_config

#: Line colours of the methods; other labels take the next colours of matplotlib's cycle.
METHOD_COLOURS: dict[str, str] = {"ar4e": "tab:red", "icm": "tab:blue", "none": "tab:green"}
_OTHER_COLOURS = ("tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray")


@dataclass
class RunCurves:
    """A run's rolling per-episode statistics.

    :param name: the run directory's name
    :param label: the method label its group is drawn under
    :param method: the run's method (for its colour)
    :param setting: the run's setting
    :param steps: env step at each episode end
    :param returns: rolling mean extrinsic return at each episode end
    :param successes: rolling success ratio at each episode end
    """

    name: str
    label: str
    method: str
    setting: str
    steps: np.ndarray
    returns: np.ndarray
    successes: np.ndarray


def rolling_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Mean of each value and the ``window - 1`` before it (fewer at the start).

    :param values: one value per episode
    :param window: episodes averaged
    """
    sums = np.cumsum(np.concatenate([[0.0], values]))
    ends = np.arange(1, len(values) + 1)
    starts = np.maximum(0, ends - window)
    return (sums[ends] - sums[starts]) / (ends - starts)


def read_run_curves(run_dir: str | os.PathLike, window: int = 100) -> RunCurves:
    """:param run_dir: a run directory
    :param window: episodes in the rolling mean
    :raises RunDirError: naming the directory when it is not a readable run"""
    config = read_run_config(run_dir)
    try:
        episodes = read_episodes(RunPaths.of(run_dir).episodes)
    except (OSError, ValueError) as error:
        raise RunDirError(f"{run_dir}: cannot read episodes.csv: {error}") from error
    return RunCurves(
        name=Path(run_dir).name,
        label=config.label(),
        method=config.method,
        setting=config.setting if config.task == "mywayhome" else config.task,
        steps=episodes["step"],
        returns=rolling_mean(episodes["extrinsic_return"], window),
        successes=rolling_mean(episodes["success"], window),
    )


def on_grid(steps: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The latest value at or before each grid step; NaN before the first episode and after the last, so a
    seed that stopped sooner leaves the mean of a group instead of holding its last value there.

    :param steps: increasing episode-end steps
    :param values: a value per episode
    :param grid: steps to read the curve at
    """
    if not len(values):
        return np.full(len(grid), np.nan)
    index = np.searchsorted(steps, grid, side="right") - 1
    return np.where((index >= 0) & (grid <= steps[-1]), values[np.clip(index, 0, None)], np.nan)


def plot_learning_curves(
    run_dirs: Sequence[str | os.PathLike], out_path: str | os.PathLike, window: int = 100, n_points: int = 200
) -> Path:
    """Draw extrinsic return (top) and success ratio (bottom) against steps for many runs, grouped by method
    label, mean over the runs of a group with a +/- one std band where it has several seeds, like Fig. 6.

    :param run_dirs: run directories (any methods, settings and seeds)
    :param out_path: the PNG to write
    :param window: episodes in each run's rolling mean
    :param n_points: grid steps the seeds are averaged at
    :return: ``out_path``
    """
    figure = learning_curves_figure(run_dirs, window, n_points)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out_path, dpi=110)
    return out_path


def learning_curves_figure(run_dirs: Sequence[str | os.PathLike], window: int = 100, n_points: int = 200) -> Figure:
    """The figure of :func:`plot_learning_curves`.

    :param run_dirs: run directories (any methods, settings and seeds)
    :param window: episodes in each run's rolling mean
    :param n_points: grid steps the seeds are averaged at
    """
    runs = [read_run_curves(run_dir, window) for run_dir in run_dirs]
    for run, label in zip(runs, distinguishing_labels([read_run_config(d) for d in run_dirs]), strict=True):
        run.label = label
    if not runs:
        raise ValueError("plot_learning_curves needs at least one run directory")
    settings = [s for s in (*SETTINGS, "maze") if any(run.setting == s for run in runs)]
    labels = list(dict.fromkeys(run.label for run in runs))
    colours: dict[str, str] = {}
    styles: dict[str, str] = {}
    spare = iter(_OTHER_COLOURS)
    for label in labels:
        method = next(run.method for run in runs if run.label == label)
        base = METHOD_COLOURS[method]
        colours[label] = base if base not in colours.values() else next(spare, "black")
        # a method's variants (loss rows, fine-tuning) are dashed, so equal curves stay told apart
        styles[label] = "-" if colours[label] == base else "--"
    figure = Figure(figsize=(4.8 * len(settings) + 0.6, 6.8), layout="constrained")
    axes = figure.subplots(2, len(settings), squeeze=False, sharex="col")
    for column, setting in enumerate(settings):
        top, bottom = axes[0, column], axes[1, column]
        for label in labels:
            group = [run for run in runs if run.setting == setting and run.label == label and len(run.steps)]
            if not group:
                continue
            grid = np.linspace(0, max(run.steps[-1] for run in group), n_points)
            for axis, attribute in ((top, "returns"), (bottom, "successes")):
                curves = np.array([on_grid(run.steps, getattr(run, attribute), grid) for run in group])
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns before the first episode
                    mean, std = np.nanmean(curves, axis=0), np.nanstd(curves, axis=0)
                seeds = f" ({len(group)} seeds)" if len(group) > 1 else ""
                axis.plot(grid, mean, color=colours[label], linestyle=styles[label], label=label + seeds, linewidth=1.6)
                if len(group) > 1:
                    low, high = mean - std, mean + std
                    if attribute == "successes":  # a ratio's band stays in [0, 1]
                        low, high = np.clip(low, 0, 1), np.clip(high, 0, 1)
                    axis.fill_between(grid, low, high, color=colours[label], alpha=0.2, linewidth=0)
        top.set_title(f"({'abcd'[column]}) {setting.replace('_', ' ')}")
        top.set_ylabel("extrinsic return per episode")
        longest = max((len(run.steps) for run in runs if run.setting == setting), default=0)
        bottom.set_ylabel(f"success ratio (last {min(window, longest) or window} episodes)")
        bottom.set_ylim(-0.02, 1.02)
        bottom.set_xlabel("env steps")
        bottom.set_xlim(left=0)
        for axis in (top, bottom):
            axis.grid(alpha=0.3)
            axis.xaxis.set_major_formatter(EngFormatter(sep=""))  # 20k, 2M
            axis.xaxis.set_major_locator(MaxNLocator(5, integer=True))  # no "200m" steps on a short run
        if not top.lines:
            top.text(0.5, 0.5, "no finished episode yet", transform=top.transAxes, ha="center", color="0.4")
    handles = {line.get_label(): line for axis in axes[0] for line in axis.lines}  # each label once
    # as many columns as the longest label leaves room for (about 11 characters per inch at this size)
    fit = int(figure.get_figwidth() * 11 / max([len(label) + 4 for label in handles] or [1]))
    if handles:  # no empty legend box when no run has finished an episode
        figure.legend(
            handles.values(), handles.keys(), loc="outside lower center", ncols=max(1, min(len(handles), fit))
        )
    return figure
