"""Does a run's r_i point to where its agent has not been? Its curiosity module's prediction errors on
random-walk transitions all over MyWayHome (dense spawns), per map cell, against how often the run's own agents
had visited that cell by the checkpoint's step.

    python docs/results/probes/novelty_by_visits.py /work/runs/ar4e-vsparse-sil-rewarded-u8-s2 [more runs]

Each error is divided by the mean error of the same action over the whole walk, as ``normalize_reward="action"``
pays it (1 on average). A curious agent is drawn outward only if the cells it rarely or never visits pay more
than the ones it lives in: the table gives the mean of that ratio for cells never visited and for each quartile
of the visited cells (fewest visits first), the rank correlation of a cell's ratio with its visits (below 0
when rare places pay more), and per action the ratio of rarely to often visited cells (split at the median).
A run dir gives its latest checkpoint; a checkpoint folder gives that one.
"""

from __future__ import annotations

import sys

import numpy as np
from novelty_by_region import errors_by_place
from scipy.stats import spearmanr

from sb3_ar4e import CuriosityModule
from sb3_ar4e.experiments.checkpoints import MODULE_FILE, read_checkpoint_state, resolve_checkpoint
from sb3_ar4e.experiments.coverage import DEFAULT_CELL_SIZE
from sb3_ar4e.experiments.episodes import read_positions

ACTIONS = ("MOVE_FORWARD", "TURN_RIGHT", "TURN_LEFT", "NOOP")  # the default action set's order
MIN_TRANSITIONS = 20  # a cell's mean needs this many walk transitions in it


def cell_keys(positions: np.ndarray) -> np.ndarray:
    """One integer per 64-unit map cell (the coverage measure's cells) of each (x, y) position."""
    cells = np.floor(np.asarray(positions, dtype=np.float64) / DEFAULT_CELL_SIZE).astype(np.int64)
    return cells[:, 0] * 100_000 + cells[:, 1]


def main() -> None:
    for path in sys.argv[1:] or ["/work/runs/ar4e-vsparse-sil-rewarded-u8-s2"]:
        checkpoint = resolve_checkpoint(path)
        run_dir, step = checkpoint.parent.parent, read_checkpoint_state(checkpoint).num_timesteps
        module = CuriosityModule.load(checkpoint / MODULE_FILE, device="cpu")
        errors, actions, positions = errors_by_place(module, steps=1500, seed=0)
        ratio = errors / np.array([errors[actions == a].mean() for a in range(len(ACTIONS))])[actions]
        visited = read_positions(run_dir / "positions.csv")
        before = visited["step"] <= step
        keys, counts = np.unique(
            cell_keys(np.stack([visited["x"][before], visited["y"][before]], 1)), return_counts=True
        )
        visits_of = dict(zip(keys.tolist(), counts.tolist(), strict=True))
        walk_cells = cell_keys(positions)
        cells = [k for k in np.unique(walk_cells) if (walk_cells == k).sum() >= MIN_TRANSITIONS]
        cell_ratio = np.array([ratio[walk_cells == k].mean() for k in cells])
        cell_visits = np.array([visits_of.get(int(k), 0) for k in cells])
        never, seen = cell_visits == 0, np.flatnonzero(cell_visits > 0)
        quartiles = np.array_split(seen[np.argsort(cell_visits[seen])], 4)
        median = np.median(cell_visits)
        rare = np.isin(walk_cells, [k for k, v in zip(cells, cell_visits, strict=True) if v <= median])
        often = np.isin(walk_cells, [k for k, v in zip(cells, cell_visits, strict=True) if v > median])
        print(f"\n{run_dir.name} at {step:,} steps: {len(cells)} cells walked, {never.sum()} never visited by the run")
        print(
            "| never visited | visits Q1 | Q2 | Q3 | Q4 (most) | rank corr. with visits | "
            + " | ".join(f"{name} rare/often" for name in ACTIONS)
            + " |"
        )
        print("|---|---|---|---|---|---|" + "---|" * len(ACTIONS))
        by_class = [cell_ratio[never].mean() if never.any() else np.nan] + [cell_ratio[q].mean() for q in quartiles]
        per_action = [
            ratio[rare & (actions == a)].mean() / ratio[often & (actions == a)].mean() for a in range(len(ACTIONS))
        ]
        print(
            "| "
            + " | ".join(f"{value:.2f}" for value in by_class)
            + f" | {spearmanr(cell_ratio, cell_visits).statistic:+.2f} | "
            + " | ".join(f"{value:.2f}" for value in per_action)
            + " |"
        )


if __name__ == "__main__":
    main()
