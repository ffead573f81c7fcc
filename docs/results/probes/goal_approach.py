"""Where did a run search? The share of its sampled positions (positions.csv) within k map cells of the goal,
per window of env steps: a run that searches as wide as another but in the wrong rooms shows here, where cells
per episode cannot tell them apart. The goal cell is where successful episodes end (the most common cell of
their last sampled position), taken from ``--goal-from`` (a run that found it) for runs that never did.

    python docs/results/probes/goal_approach.py /work/runs/ar4e-vsparse-sil-rewarded-u8-reach-u4-s{0,1,2} \
        --goal-from /work/runs/ar4e-vsparse-sil-rewarded-u8-reach-u4-s1
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sb3_ar4e.experiments.coverage import DEFAULT_CELL_SIZE
from sb3_ar4e.experiments.episodes import read_csv_columns, read_positions


def cell_of(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(column, row) of 64-unit map cells, shape (N, 2)."""
    return np.floor(np.stack([x, y], axis=1) / DEFAULT_CELL_SIZE).astype(np.int64)


def goal_cell(run: Path) -> tuple[int, int]:
    """The most common cell of the last position sampled before each successful episode's end."""
    positions = read_positions(run / "positions.csv")
    episodes = read_csv_columns(run / "episodes.csv", ("step", "env", "success"))
    ends = []
    for step, env, success in zip(episodes["step"], episodes["env"], episodes["success"], strict=True):
        before = np.flatnonzero((positions["env"] == env) & (positions["step"] <= step))
        if success and len(before):
            ends.append(before[-1])
    if not ends:
        raise SystemExit(f"{run} has no successful episode to locate the goal; pass --goal-from a run that has")
    cells, counts = np.unique(cell_of(positions["x"][ends], positions["y"][ends]), axis=0, return_counts=True)
    return tuple(int(c) for c in cells[counts.argmax()])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="run directories with positions.csv")
    parser.add_argument("--goal-from", type=Path, help="a run with successes (default: the first run)")
    parser.add_argument("--window", type=int, default=50_000, help="env steps per row")
    parser.add_argument("--radius", type=int, nargs="+", default=[2, 5], help="Manhattan distances in cells")
    args = parser.parse_args()
    goal = np.array(goal_cell(args.goal_from or args.runs[0]))
    where = tuple(int(g) for g in goal)
    print(f"goal cell {where}; share of sampled positions within {args.radius} cells, per {args.window:,} steps")
    for run in args.runs:
        positions = read_positions(run / "positions.csv")
        distance = np.abs(cell_of(positions["x"], positions["y"]) - goal).sum(axis=1)
        cells = []
        for start in range(0, int(positions["step"].max()) + 1, args.window):
            here = (positions["step"] >= start) & (positions["step"] < start + args.window)
            shares = " / ".join(f"{(distance[here] <= r).mean():.4f}" for r in args.radius)
            cells.append(f"{(start + args.window) // 1000}k {shares}")
        print(f"{run.name}: " + ", ".join(cells))


if __name__ == "__main__":
    main()
