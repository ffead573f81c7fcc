"""Where runs went on MyWayHome, side by side: each run's sampled positions (positions.csv) over a span of env
steps, as a log-scaled map of 32-unit cells on the floor plan, the armour as a star.

    python docs/results/probes/visit_maps.py docs/results/seed0-visits.png --steps 50000 180000 \
        /work/runs/ar4e-vsparse-sil-rewarded-u8-reach-u4-s0 /work/runs/ar4e-vsparse-search-pos-s0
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

CELL = 32.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=Path, help="the PNG to write")
    parser.add_argument("runs", nargs="+", type=Path, help="MyWayHome run directories with positions.csv")
    parser.add_argument("--steps", type=int, nargs=2, default=(0, None), metavar=("FROM", "TO"), help="env steps")
    args = parser.parse_args()
    start, stop = args.steps
    geometry = read_map_geometry()
    (x_low, y_low), (x_high, y_high) = geometry.vertices.min(0) - CELL, geometry.vertices.max(0) + CELL
    x_edges, y_edges = np.arange(x_low, x_high + CELL, CELL), np.arange(y_low, y_high + CELL, CELL)
    figure = Figure(figsize=(5 * len(args.runs), 4.8), layout="constrained")
    for axes, run in zip(np.atleast_1d(figure.subplots(1, len(args.runs))), args.runs, strict=True):
        positions = read_positions(run / "positions.csv")
        span = (positions["step"] >= start) & (positions["step"] < (stop or np.inf))
        counts, _, _ = np.histogram2d(positions["x"][span], positions["y"][span], bins=(x_edges, y_edges))
        norm = LogNorm(1, max(counts.max(), 2))
        axes.pcolormesh(x_edges, y_edges, np.ma.masked_equal(counts.T, 0), cmap="plasma", norm=norm)
        draw_floor_plan(axes, geometry)
        axes.scatter(*geometry.armour_position, marker="*", s=200, color="lime", edgecolor="k")
        axes.set_aspect("equal")
        until = f"{stop // 1000}k" if stop else "end"
        axes.set_title(f"{run.name}\nsteps {start // 1000}k-{until}, {int(span.sum()):,} positions", fontsize=8)
        axes.tick_params(labelsize=7)
    figure.savefig(args.out, dpi=80, pad_inches=0.2, bbox_inches="tight")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
