"""Does a run's r_i point to where its agent has not been? Its curiosity module's prediction errors on
random-walk transitions all over MyWayHome (dense spawns), per map cell, against how often the run's own agents
had visited that cell by the checkpoint's step.

    python docs/results/probes/novelty_by_visits.py /work/runs/ar4e-vsparse-sil-rewarded-u8-s2 [more runs]

Each error is divided by the mean error of the same action over the whole walk, as ``normalize_reward="action"``
pays it (1 on average). A curious agent is drawn outward only if the cells it rarely or never visits pay more
than the ones it lives in. Three tables per run:

- by visits: the mean ratio for cells never visited and for each quartile of the visited cells (fewest visits
  first), the rank correlation of a cell's ratio with its visits (below 0 when rare places pay more), and per
  action the ratio of rarely to often visited cells (split at the median);
- signal and noise: the rare/often contrast against the spread of the ratio within a cell, with the reward
  clipped at a few multiples of its mean (a clip that keeps the contrast but cuts the noise would help a policy
  follow it);
- the action before: each action's ratio after each previous action. A single frame does not show the agent's
  speed, and Doom's player keeps sliding after a forward move, so what a step reveals depends on the steps before.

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
CLIPS = (None, 5.0, 3.0, 2.0, 1.5)  # multiples of the mean ratio


def cell_keys(positions: np.ndarray) -> np.ndarray:
    """One integer per 64-unit map cell (the coverage measure's cells) of each (x, y) position."""
    cells = np.floor(np.asarray(positions, dtype=np.float64) / DEFAULT_CELL_SIZE).astype(np.int64)
    return cells[:, 0] * 100_000 + cells[:, 1]


def table(header: list[str], rows: list[list[str]]) -> None:
    print("| " + " | ".join(header) + " |\n|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(row) + " |")


def main() -> None:
    for path in sys.argv[1:] or ["/work/runs/ar4e-vsparse-sil-rewarded-u8-s2"]:
        checkpoint = resolve_checkpoint(path)
        run_dir, step = checkpoint.parent.parent, read_checkpoint_state(checkpoint).num_timesteps
        module = CuriosityModule.load(checkpoint / MODULE_FILE, device="cpu")
        errors, actions, positions, previous = errors_by_place(module, steps=1500, seed=0)
        ratio = errors / np.array([errors[actions == a].mean() for a in range(len(ACTIONS))])[actions]

        visited = read_positions(run_dir / "positions.csv")
        before = visited["step"] <= step
        keys, counts = np.unique(
            cell_keys(np.stack([visited["x"][before], visited["y"][before]], 1)), return_counts=True
        )
        visits_of = dict(zip(keys.tolist(), counts.tolist(), strict=True))
        walk_cells = cell_keys(positions)
        cells = [k for k in np.unique(walk_cells) if (walk_cells == k).sum() >= MIN_TRANSITIONS]
        in_cell = [walk_cells == k for k in cells]
        cell_visits = np.array([visits_of.get(int(k), 0) for k in cells])
        median = np.median(cell_visits)
        rare = np.isin(walk_cells, [k for k, v in zip(cells, cell_visits, strict=True) if v <= median])
        often = np.isin(walk_cells, [k for k, v in zip(cells, cell_visits, strict=True) if v > median])
        print(
            f"\n{run_dir.name} at {step:,} steps: {len(cells)} cells walked, {(cell_visits == 0).sum()} never visited"
        )

        cell_ratio = np.array([ratio[here].mean() for here in in_cell])
        never, seen = cell_visits == 0, np.flatnonzero(cell_visits > 0)
        quartiles = np.array_split(seen[np.argsort(cell_visits[seen])], 4)
        by_class = [cell_ratio[never].mean() if never.any() else np.nan] + [cell_ratio[q].mean() for q in quartiles]
        per_action = [ratio[rare & (actions == a)].mean() / ratio[often & (actions == a)].mean() for a in range(4)]
        correlation = spearmanr(cell_ratio, cell_visits).statistic
        table(
            ["never visited", "visits Q1", "Q2", "Q3", "Q4 (most)", "rank corr. with visits"]
            + [f"{name} rare/often" for name in ACTIONS],
            [[f"{v:.2f}" for v in by_class] + [f"{correlation:+.2f}"] + [f"{v:.2f}" for v in per_action]],
        )

        rows = []
        for clip in CLIPS:
            clipped = ratio if clip is None else np.minimum(ratio, clip)
            clipped = clipped / clipped.mean()
            contrast = clipped[rare].mean() / clipped[often].mean()
            within = np.mean([clipped[here].std() for here in in_cell])
            rows.append([str(clip), f"{contrast:.2f}", f"{within:.2f}", f"{(contrast - 1) / within:.2f}"])
        table(["clip (x mean)", "rare/often", "std within a cell", "(rare/often - 1) / std"], rows)

        rows, explained, total = [], 0.0, 0.0
        for a, name in enumerate(ACTIONS):
            taken = (actions == a) & (previous >= 0)
            mean = ratio[taken].mean()
            total += ((ratio[taken] - mean) ** 2).sum()
            row = [name]
            for b in range(len(ACTIONS)):
                after = taken & (previous == b)
                explained += after.sum() * (ratio[after].mean() - mean) ** 2
                row.append(f"{ratio[after].mean():.2f}")
            rows.append(row)
        table(["action", *(f"after {name}" for name in ACTIONS)], rows)
        print(f"share of each action's variance the action before explains: {explained / total:.3f}")


if __name__ == "__main__":
    main()
