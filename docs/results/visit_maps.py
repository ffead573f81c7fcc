"""Where runs went within a window of steps: their sampled positions over the MyWayHome floor plan, side by
side, and per 100k steps the share of those positions east of a line (the east column holds the armour's room).

    python docs/results/visit_maps.py --runs RUN ... --since 300000 --until 400000 --out docs/results/X.png
    python docs/results/visit_maps.py --runs RUN ... --east 960      # the shares only (no --out)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from sb3_ar4e.envs import read_map_geometry
from sb3_ar4e.experiments.episodes import read_positions
from sb3_ar4e.experiments.plotting.exploration import draw_floor_plan

CELL = 32.0  # map units per square of the heat map


def east_shares(run: Path, east: float, window: int = 100_000) -> list[tuple[int, float, float]]:
    """:return: (window start, share of positions east of ``east``, share east and south of y=-100) per window"""
    positions = read_positions(run / "positions.csv")
    shares = []
    for start in range(0, int(positions["step"].max()) + 1, window):
        keep = (positions["step"] >= start) & (positions["step"] < start + window)
        x, y = positions["x"][keep], positions["y"][keep]
        shares.append((start, float(np.mean(x > east)), float(np.mean((x > east) & (y < -100)))))
    return shares


def draw(runs: list[Path], since: int, until: int, out: Path) -> None:
    """Heat maps of the positions sampled at ``since <= step < until``, one panel per run."""
    geometry = read_map_geometry()
    (x_low, y_low), (x_high, y_high) = geometry.vertices.min(0) - CELL, geometry.vertices.max(0) + CELL
    x_edges, y_edges = np.arange(x_low, x_high + CELL, CELL), np.arange(y_low, y_high + CELL, CELL)
    figure = Figure(figsize=(5 * len(runs), 4.4), layout="constrained")
    for axis, run in zip(np.atleast_1d(figure.subplots(1, len(runs))), runs, strict=True):
        positions = read_positions(run / "positions.csv")
        keep = (positions["step"] >= since) & (positions["step"] < until)
        counts, _, _ = np.histogram2d(positions["x"][keep], positions["y"][keep], bins=(x_edges, y_edges))
        axis.pcolormesh(
            x_edges, y_edges, np.ma.masked_equal(counts.T, 0), cmap="plasma", norm=LogNorm(1, max(counts.max(), 2))
        )
        draw_floor_plan(axis, geometry)
        axis.scatter(*geometry.armour_position, marker="*", s=200, color="lime", edgecolor="black")
        axis.set_aspect("equal")
        axis.set_title(f"{run.name}, {since // 1000}-{until // 1000}k steps", fontsize=9)
    figure.savefig(out, dpi=80)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", type=Path, required=True, help="run directories with positions.csv")
    parser.add_argument("--since", type=int, default=0, help="first env step of the maps' window")
    parser.add_argument("--until", type=int, default=10**9, help="env step the maps' window ends before")
    parser.add_argument("--east", type=float, default=960.0, help="x of the line the shares count east of")
    parser.add_argument("--out", type=Path, help="PNG of the maps (none: print the shares only)")
    args = parser.parse_args()
    for run in args.runs:
        shares = " | ".join(
            f"{start // 1000}k {100 * e:.1f}% / {100 * s:.1f}%" for start, e, s in east_shares(run, args.east)
        )
        print(f"{run.name}: east / its room, per 100k: {shares}")
    if args.out:
        draw(args.runs, args.since, args.until, args.out)


if __name__ == "__main__":
    main()
