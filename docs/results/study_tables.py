"""Keep finished runs under docs/results/ and print the tables of docs/results.md from them.

    python -m sb3_ar4e evaluate runs/ar4e-dense-s0 --episodes 16         # optional: adds the action shares
    python docs/results/study_tables.py collect runs/ar4e-dense-s0 ...   # copy config, episodes, summary, map
    python docs/results/study_tables.py tables                           # markdown tables of every kept run
    python docs/results/study_tables.py figures                          # curves-<setting>.png, diagnostics-...

``collect`` keeps what git can hold (no checkpoints, no positions): ``config.json``, ``episodes.csv``, the
exploration map and ``summary.json`` with what only the full run has (map coverage from positions.csv: distinct
64x64-unit cells per episode, and the
last TensorBoard values that tell whether the module and the policy learned).
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from sb3_ar4e.experiments import (
    plot_exploration_map,
    plot_learning_curves,
    read_episodes,
    read_run_config,
    visited_cells,
)
from sb3_ar4e.experiments.coverage import cells_per_episode
from sb3_ar4e.experiments.episodes import read_csv_columns
from sb3_ar4e.experiments.labels import distinguishing_labels
from sb3_ar4e.experiments.plotting.curves import rolling_mean
from sb3_ar4e.experiments.study.tables import cell_rows, read_run_row, success_markdown

HERE = Path(__file__).resolve().parent
#: TensorBoard scalars kept: mean of the last ``TAIL`` values.
SCALARS = ("curiosity/inverse_accuracy", "curiosity/intrinsic_reward_mean", "train/entropy_loss")
TAIL = 10


def last_scalars(run_dir: Path) -> dict[str, float]:
    """:param run_dir: a run directory with tensorboard/ events
    :return: tag -> mean of its last ``TAIL`` values, for the tags in ``SCALARS`` the run logged"""
    values: dict[str, list[float]] = {}
    for events in sorted((run_dir / "tensorboard").rglob("events.out.tfevents.*")):
        accumulator = EventAccumulator(str(events))
        accumulator.Reload()
        for tag in set(SCALARS) & set(accumulator.Tags()["scalars"]):
            values.setdefault(tag, []).extend(event.value for event in accumulator.Scalars(tag))
    return {tag: float(np.mean(v[-TAIL:])) for tag, v in values.items()}


def wall_time_s(run_dir: Path) -> float:
    """:param run_dir: a run directory
    :return: seconds from its start to its last episode (NaN without episodes)"""
    times = read_csv_columns(run_dir / "episodes.csv", ("time_s",))["time_s"]
    return float(times[-1]) if len(times) else float("nan")


def collect(run_dir: Path) -> Path:
    """Copy one finished run's small files to docs/results/<name>/ and write its summary.json.

    :param run_dir: the run directory
    :return: the folder written
    """
    out = HERE / run_dir.name
    out.mkdir(exist_ok=True)
    for name in ("config.json", "episodes.csv"):
        shutil.copy2(run_dir / name, out / name)
    for evaluation in run_dir.glob("evaluation-*.json"):  # python -m sb3_ar4e evaluate RUN, if it was run
        shutil.copy2(evaluation, out / evaluation.name)
    cells = cells_per_episode(run_dir / "positions.csv", run_dir / "episodes.csv")
    summary = {
        "wall_time_s": wall_time_s(run_dir),
        "visited_cells": visited_cells(run_dir / "positions.csv"),
        "cells_per_episode_mean": float(cells.mean()) if len(cells) else None,
        "cells_per_episode_last_200": float(cells[-200:].mean()) if len(cells) else None,
        "cells_per_episode": [int(n) for n in cells],
        "tensorboard_last": last_scalars(run_dir),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plot_exploration_map(run_dir, out / "map.png")
    return out


def _scalar(last: dict[str, float], tag: str, spec: str) -> str:
    if tag not in last or np.isnan(last[tag]) or (tag.endswith("inverse_accuracy") and last[tag] == 0):
        return "-"  # not logged, or a Table III row without the inverse model (older runs logged 0 for it)
    return format(abs(last[tag]), spec)  # entropy is logged as its negative


def _action_shares(run_dir: Path, setting: str) -> str:
    path = run_dir / f"evaluation-{setting}-stochastic.json"
    if not path.is_file():
        return "-"
    counts = np.asarray(json.loads(path.read_text())["action_counts"], dtype=np.float64)
    return "/".join(f"{100 * c / counts.sum():.0f}" for c in counts)


def run_table(run_dirs: list[Path]) -> str:
    """:param run_dirs: kept run folders
    :return: one markdown row per run with what summary.json holds"""
    lines = [
        "| run | label | steps | wall time | success % (all / last 200) | cells per episode (all / last 200) "
        "| r_i per step | inverse accuracy | policy entropy | actions F/R/L/N % |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for run_dir in run_dirs:
        config, episodes = read_run_config(run_dir), read_episodes(run_dir / "episodes.csv")
        summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
        last = summary.get("tensorboard_last", {})
        wall = summary.get("wall_time_s") or wall_time_s(run_dir)
        success = episodes["success"]
        cells = (
            f"{summary['cells_per_episode_mean']:.1f} / {summary['cells_per_episode_last_200']:.1f}"
            if summary.get("cells_per_episode_mean") is not None
            else "-"
        )

        reward = np.sum(episodes["intrinsic_return"][-200:]) / max(1.0, np.sum(episodes["length"][-200:]))
        lines.append(
            f"| `{run_dir.name}` | {config.label()} | {config.total_timesteps:,} | {wall / 60:.0f} min "
            f"| {100 * success.mean():.1f} / {100 * success[-200:].mean():.1f} | {cells} "
            f"| {format(reward, '.1e') if config.curiosity else '-'} "
            f"| {_scalar(last, 'curiosity/inverse_accuracy', '.2f')} | {_scalar(last, 'train/entropy_loss', '.2f')} "
            f"| {_action_shares(run_dir, config.setting)} |"
        )
    return "\n".join(lines) + "\n"


def diagnostics_figure(run_dirs: list[Path], setting: str, out: Path, window: int = 50) -> Path:
    """Success, r_i per step and map cells per episode against env steps, one line per run of a setting.

    :param run_dirs: kept run folders (other settings are left out)
    :param setting: the setting drawn
    :param out: the PNG written
    :param window: episodes in each rolling mean
    :return: ``out``
    """
    figure = Figure(figsize=(7.5, 8.5), layout="constrained")
    axes = figure.subplots(3, 1, sharex=True)
    runs = [run_dir for run_dir in run_dirs if read_run_config(run_dir).setting == setting]
    for index, run_dir in enumerate(runs):
        config = read_run_config(run_dir)
        colour = f"C{index % 10}"  # one colour per run in all three panels
        episodes = read_episodes(run_dir / "episodes.csv")
        summary = json.loads((run_dir / "summary.json").read_text()) if (run_dir / "summary.json").is_file() else {}
        steps = episodes["step"]
        series = [
            episodes["success"],
            episodes["intrinsic_return"] / np.maximum(1.0, episodes["length"]) if config.curiosity else None,
            np.asarray(summary["cells_per_episode"], dtype=np.float64) if "cells_per_episode" in summary else None,
        ]
        for axis, values in zip(axes, series, strict=True):
            if values is not None and len(values) == len(steps):
                axis.plot(steps, rolling_mean(values, window), label=f"{run_dir.name}: {config.label()}", color=colour)
    axes[0].set_ylabel(f"success ratio (last {window} ep)")
    axes[1].set_ylabel("r_i per step (episode mean)")
    axes[1].set_yscale("log")
    axes[2].set_ylabel("64x64 map cells per episode")
    axes[2].set_xlabel("env steps")
    axes[0].set_title(f"MyWayHome {setting.replace('_', ' ')}: what moves before success does")
    for axis in axes:
        axis.grid(alpha=0.3)
    handles = {line.get_label(): line for axis in axes for line in axis.lines}
    figure.legend(handles.values(), handles.keys(), loc="outside lower center", ncols=1, fontsize=8)
    figure.savefig(out, dpi=110)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("collect", help="keep finished runs").add_argument("runs", nargs="+", type=Path)
    commands.add_parser("tables", help="print the markdown tables of the kept runs")
    commands.add_parser("figures", help="draw the curves and diagnostics of the kept runs next to this script")
    args = parser.parse_args()
    if args.command == "collect":
        for run_dir in args.runs:
            print(collect(run_dir))
        return
    run_dirs = sorted(path.parent for path in HERE.glob("*/config.json"))
    if args.command == "figures":
        for setting in sorted({read_run_config(run_dir).setting for run_dir in run_dirs}):
            group = [run_dir for run_dir in run_dirs if read_run_config(run_dir).setting == setting]
            print(plot_learning_curves(group, HERE / f"curves-{setting}.png"))
            print(diagnostics_figure(group, setting, HERE / f"diagnostics-{setting}.png"))
        return
    rows = [read_run_row(run_dir, window=200) for run_dir in run_dirs]
    labels = distinguishing_labels([read_run_config(run_dir) for run_dir in run_dirs])
    for row, label in zip(rows, labels, strict=True):  # different budgets are not seeds of one cell
        row.label = f"{label}, {row.total_timesteps / 1000:,.0f}k steps"
    print(success_markdown(cell_rows(rows), window=200))
    print(run_table(run_dirs))


if __name__ == "__main__":
    main()
