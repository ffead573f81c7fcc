"""The reward-remedy screen of docs/results.md: per 50k steps, the share of turns, map cells per episode, r_i of a
turn over r_i of a forward move, and success, for the runs kept under docs/results/remedies/.

    python docs/results/remedies.py collect RUN_DIR ...   # keep config.json, episodes.csv, summary.json (50k windows)
    python docs/results/remedies.py table                 # the markdown table of docs/results.md
    python docs/results/remedies.py figure                # docs/results/remedies.png
    python docs/results/remedies.py figure --prefix ar4e-sparse-act-ep-s0 ar4e-sparse-act-ep-s1 ar4e-sparse-act-s \
        ar4e-sparse-bal ar4e-sparse-life --out docs/results/coverage.png   # the coverage screens
    python docs/results/remedies.py success --prefix none-dense-lr7e-4-eps1e-8 none-dense-a3crate \
        --out docs/results/dense-learner.png                              # success and entropy of the dense learners
    python docs/results/remedies.py milestones --prefix none-maze2x2-sil ar4e-maze2x2-silext-s \
        --at 100000 200000 300000                                          # the maze table: success by step
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from rank_test import first_step_reaching  # docs/results/rank_test.py, beside this script

from sb3_ar4e.experiments import read_run_config
from sb3_ar4e.experiments.episodes import read_episodes
from sb3_ar4e.experiments.plotting.curves import rolling_mean
from sb3_ar4e.experiments.summary import write_summary

HERE = Path(__file__).resolve().parent / "remedies"
WINDOW = 50_000
#: A random agent's map cells per episode (docs/results.md) on each task; very sparse from 96 episodes of an
#: untrained policy (``train --method none --setting very_sparse --set learning_rate=0 --timesteps 50400``,
#: where the same on sparse gives 10.28).
RANDOM_CELLS = {"dense": 11.0, "sparse": 10.5, "very_sparse": 9.84, "maze": 16.1}
#: A random agent's success ratio (%) on dense MyWayHome (docs/results.md); on sparse and the maze it is ~0.
RANDOM_SUCCESS = {"dense": 9.0}


def collect(run_dir: Path) -> Path:
    """Keep a run's small files, with a summary.json of 50k-step windows.

    :param run_dir: a finished run directory
    :return: the folder written
    """
    write_summary(run_dir, WINDOW)
    out = HERE / run_dir.name
    out.mkdir(parents=True, exist_ok=True)
    for name in ("config.json", "episodes.csv", "summary.json"):
        shutil.copy2(run_dir / name, out / name)
    return out


def windows(run: Path) -> list[dict]:
    """:param run: a kept run
    :return: its summary windows with the derived ``turn_share`` and ``turn_over_forward``"""
    rows = json.loads((run / "summary.json").read_text())["windows"]
    for row in rows:
        shares = [row.get(f"rollout/action_share/{name}") for name in ("TURN_LEFT", "TURN_RIGHT")]
        row["turn_share"] = sum(shares) if None not in shares else None
        turn = row.get("curiosity/intrinsic_reward_by_action/TURN_LEFT")
        forward = row.get("curiosity/intrinsic_reward_by_action/MOVE_FORWARD")
        row["turn_over_forward"] = turn / forward if turn is not None and forward else None
    return rows


def task(run: Path) -> str:
    """:param run: a kept run
    :return: ``maze`` or the MyWayHome setting"""
    config = read_run_config(run)
    return "maze" if config.task == "maze" else config.setting


def _cell(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


def kept_runs(prefixes: tuple[str, ...] = ("",)) -> list[Path]:
    """:param prefixes: keep the runs whose name starts with any of them
    :return: the kept runs, sorted by name"""
    return sorted(r for r in HERE.iterdir() if r.name.startswith(prefixes))


def table(prefixes: tuple[str, ...] = ("",)) -> str:
    """:param prefixes: only the runs whose name starts with one of them
    :return: one markdown row per run and 100k steps"""
    lines = [
        "| run | task | steps | success | cells / ep (x random) | turns | r_i turn / forward | r_i per step "
        "| inverse acc. |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for run in kept_runs(prefixes):
        where = task(run)
        for row in windows(run):
            if row["until_step"] % 100_000:
                continue
            cells = row["cells_per_episode"]
            ratio = f"{cells:.1f} ({cells / RANDOM_CELLS[where]:.2f})" if cells is not None else "-"
            lines.append(
                f"| {run.name} | {where} | {row['until_step'] // 1000}k | {_cell(row['success'], 3)} | {ratio} | "
                f"{_cell(row['turn_share'])} | {_cell(row['turn_over_forward'])} | "
                f"{_cell(row.get('curiosity/intrinsic_reward_mean'), 4)} | "
                f"{_cell(row.get('curiosity/inverse_accuracy'))} |"
            )
    return "\n".join(lines)


def milestones(
    prefixes: tuple[str, ...], at: tuple[int, ...] = (100_000, 200_000, 300_000), threshold: float = 0.5
) -> str:
    """:param prefixes: only the runs whose name starts with one of them
    :param at: the steps at which to give the success of the last 200 episodes
    :param threshold: the success ratio whose first step (over a full 200 episodes) to give
    :return: one markdown row per run: successes before ``at[0]``, the last 200's success at each of ``at``,
        the first step at ``threshold``, the run's last step"""
    head = " | ".join(f"last 200 at {step // 1000}k" for step in at)
    lines = [
        f"| run | successes in the first {at[0] // 1000}k | {head} | first at {threshold:.0%} | last step |",
        "|---" * (len(at) + 4) + "|",
    ]
    for run in kept_runs(prefixes):
        episodes = read_episodes(run / "episodes.csv")
        steps, success = episodes["step"], episodes["success"]
        if not len(steps):
            lines.append(f"| {run.name} | 0 of 0 |{' |' * len(at)} - | - |")
            continue
        ratios = rolling_mean(success, 200)
        early = success[steps <= at[0]]
        # episodes.csv logs episode ends only: a run that trained to a step logged its last episode up to one
        # gap between episode ends before it
        gap = np.diff(steps).max(initial=0)
        cells = []
        for step in at:
            before = np.flatnonzero(steps <= step)
            cells.append(f"{100 * ratios[before[-1]]:.1f}%" if len(before) and steps[-1] + gap >= step else "")
        first = first_step_reaching(steps, success, threshold)
        reached = f"{round(first / 1000)}k" if first is not None else f"not by {round(steps[-1] / 1000)}k"
        lines.append(
            f"| {run.name} | {int(early.sum())} of {len(early)} | {' | '.join(cells)} | {reached} | "
            f"{round(steps[-1] / 1000)}k |"
        )
    return "\n".join(lines)


def full_windows(run: Path) -> list[dict]:
    """A kept run's 50k windows, less the last one where the run stopped inside it: its few episodes would plot
    as a full window's.

    :param run: a kept run's folder
    """
    last_step = read_episodes(run / "episodes.csv")["step"][-1]
    return [row for row in windows(run) if row["until_step"] <= last_step + WINDOW // 10]


def figure(path: Path, prefixes: tuple[str, ...] = ("ar4e",)) -> Path:
    """Turn share, cells per episode over a random agent's and r_i turn/forward against steps, a line per run.

    :param path: the PNG to write
    :param prefixes: draw the runs whose name starts with one of them
    :return: ``path``
    """
    panels = (
        ("turn_share", "share of turns"),
        ("cells_ratio", "map cells per episode / random agent's"),
        ("turn_over_forward", "r_i of a turn / of a forward move"),
    )
    fig = Figure(figsize=(15, 4.2), layout="constrained")
    axes = fig.subplots(1, len(panels))
    for run in kept_runs(prefixes):
        rows = full_windows(run)
        for row in rows:
            cells = row["cells_per_episode"]
            row["cells_ratio"] = cells / RANDOM_CELLS[task(run)] if cells is not None else None
        for ax, (key, title) in zip(axes, panels, strict=True):
            points = [(row["until_step"] / 1e3, row[key]) for row in rows if row.get(key) is not None]
            if points:
                ax.plot(*zip(*points, strict=True), marker="o", markersize=3, label=run.name)
            ax.set_title(title)
            ax.set_xlabel("env steps (k)")
    axes[0].axhline(0.6, color="grey", linestyle=":", linewidth=1)
    axes[1].axhline(1.5, color="grey", linestyle=":", linewidth=1)
    axes[2].axhline(1.0, color="grey", linestyle=":", linewidth=1)
    axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=110)
    return path


def success_figure(path: Path, prefixes: tuple[str, ...], window: int = 100_000) -> Path:
    """Success ratio and policy entropy per ``window`` steps against steps, a line per run: one colour per
    prefix (an arm), one line style per run of it.

    :param path: the PNG to write
    :param prefixes: draw the runs whose name starts with one of them
    :param window: steps per point (a multiple of the summaries' 50k)
    :return: ``path``
    :raises ValueError: if ``window`` is not a positive multiple of 50k
    """
    if window < WINDOW or window % WINDOW:
        raise ValueError(f"--window must be a positive multiple of the summaries' {WINDOW} steps, got {window}")
    fig = Figure(figsize=(12, 4.2), layout="constrained")
    success_ax, entropy_ax = fig.subplots(1, 2)
    drawn: dict[str, int] = {}
    for run in kept_runs(prefixes):
        # the longest matching prefix names the arm, so "x-s" and "x-eta" are told apart
        arm = max((prefix for prefix in prefixes if run.name.startswith(prefix)), key=len)
        style = {
            "color": f"C{prefixes.index(arm) % 10}",
            "linestyle": ("-", "--", ":", "-.")[drawn.get(arm, 0) % 4],
            "marker": ("o", "s", "^")[drawn.get(arm, 0) // 4 % 3],  # a fifth seed of an arm gets other marks
            "markersize": 3,
        }
        drawn[arm] = drawn.get(arm, 0) + 1
        rows = full_windows(run)
        points, entropy = [], []
        for first in range(0, len(rows) - window // WINDOW + 1, window // WINDOW):
            group = rows[first : first + window // WINDOW]
            episodes = sum(row["episodes"] for row in group)
            if episodes:
                wins = sum(row["success"] * row["episodes"] for row in group if row["success"] is not None)
                points.append((group[-1]["until_step"] / 1e6, 100 * wins / episodes))
            values = [-row["train/entropy_loss"] for row in group if row.get("train/entropy_loss") is not None]
            if values:
                entropy.append((group[-1]["until_step"] / 1e6, sum(values) / len(values)))
        if points:
            success_ax.plot(*zip(*points, strict=True), label=run.name, **style)
        if entropy:
            entropy_ax.plot(*zip(*entropy, strict=True), **style)
    tasks = {task(run) for run in kept_runs(prefixes)}
    if len(tasks) == 1 and (level := RANDOM_SUCCESS.get(tasks.pop())) is not None:
        success_ax.axhline(level, color="grey", linestyle=":", linewidth=1, label="random agent")
    success_ax.set_title(f"success ratio per {window // 1000}k steps (%)")
    entropy_ax.set_title("policy entropy (ln 4 = 1.386: uniform)")
    for ax in (success_ax, entropy_ax):
        ax.set_xlabel("env steps (M)")
    fig.legend(loc="outside right upper", fontsize=7)
    fig.savefig(path, dpi=110)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("command", choices=("collect", "table", "figure", "success", "milestones"))
    parser.add_argument("runs", nargs="*", type=Path)
    parser.add_argument("--prefix", nargs="+", default=None, help="only runs whose name starts with one of these")
    parser.add_argument("--out", type=Path, default=HERE.parent / "remedies.png", help="figure: the PNG to write")
    parser.add_argument("--window", type=int, default=100_000, help="success: steps per point, a multiple of 50k")
    parser.add_argument("--at", type=int, nargs="+", default=[100_000, 200_000, 300_000], help="milestones: steps")
    parser.add_argument("--threshold", type=float, default=0.5, help="milestones: success ratio of the last 200")
    args = parser.parse_args()
    if args.command == "collect":
        for run in args.runs:
            print(collect(run))
    elif args.command == "table":
        print(table(tuple(args.prefix or ("",))))
    elif args.command == "milestones":
        print(milestones(tuple(args.prefix or ("",)), tuple(args.at), args.threshold))
    elif args.command == "success":
        print(success_figure(args.out, tuple(args.prefix or ("none",)), args.window))
    else:
        print(figure(args.out, tuple(args.prefix or ("ar4e",))))


if __name__ == "__main__":
    main()
