"""Does a frame-change measure other than the mean change per pixel tell a forward move into a wall from one that
covers ground better, on all three tasks at once? A random agent's transitions (as in ``frame_change.py``) on the
2x3 maze, sparse and very sparse; for each measure, the threshold that does best on the worst of the three tasks,
either one number for all or a multiple of each task's own median change. Each cell: the share of blocked moves
the threshold zeroes · the share of moves over ground it zeroes too.

    python docs/results/frame_measures.py
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np
from frame_change import random_agent_transitions

from sb3_ar4e.paid_transitions import frame_change

TASKS = {
    "2x3 maze": ("maze", "sparse", {"size": [2, 3]}),
    "sparse": ("mywayhome", "sparse", {}),
    "very sparse": ("mywayhome", "very_sparse", {}),
}


def relative_change(frames: np.ndarray, next_frames: np.ndarray) -> np.ndarray:
    """The mean change per pixel over the two frames' mean brightness (a dim room changes less in grey levels).

    :param frames: s_t, shape (B, *frame_shape)
    :param next_frames: s_t+1, same shape
    """
    brightness = (frames.astype(np.float64) + next_frames).reshape(len(frames), -1).mean(axis=1) / 2
    return frame_change(frames, next_frames) / np.maximum(brightness, 1.0)


def pixels_changed(frames: np.ndarray, next_frames: np.ndarray, by: float = 8.0) -> np.ndarray:
    """The share of pixels that changed by more than ``by`` grey levels.

    :param frames: s_t, shape (B, *frame_shape)
    :param next_frames: s_t+1, same shape
    :param by: grey levels a pixel must change by to count
    """
    change = np.abs(next_frames.astype(np.float32) - frames.astype(np.float32))
    return (change > by).reshape(len(frames), -1).mean(axis=1)


MEASURES: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    "mean change per pixel (min_frame_change)": frame_change,
    "mean change ÷ brightness": relative_change,
    "share of pixels changed by more than 8": pixels_changed,
}


def zeroed(values: dict[str, np.ndarray], kinds: dict[str, np.ndarray], thresholds: dict[str, float]) -> dict:
    """Per task, the shares of blocked moves (kind 0) and of moves over ground (kind 1) under its threshold.

    :param values: per task, each transition's measured change
    :param kinds: per task, each transition's index in ``frame_change.KINDS``
    :param thresholds: per task, the threshold
    """
    return {
        task: (np.mean(values[task][kinds[task] == 0] < t), np.mean(values[task][kinds[task] == 1] < t))
        for task, t in thresholds.items()
    }


def best(values: dict, kinds: dict, candidates: np.ndarray, per_task: Callable[[float], dict]) -> tuple[float, dict]:
    """The candidate whose worst task has the largest gap between blocked moves zeroed and moves over ground zeroed.

    :param values: per task, each transition's measured change
    :param kinds: per task, each transition's kind
    :param candidates: the values of the threshold's parameter to try
    :param per_task: a candidate to each task's threshold
    :return: the best candidate and its :func:`zeroed` shares
    """
    scored = [(c, zeroed(values, kinds, per_task(c))) for c in candidates]
    return max(scored, key=lambda item: min(b - m for b, m in item[1].values()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=800, help="steps of each of the 4 envs per task")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    transitions = {name: random_agent_transitions(*task, args.steps, args.seed) for name, task in TASKS.items()}
    kinds = {name: k for name, (_, _, k, _) in transitions.items()}
    print("| measure | threshold | " + " | ".join(TASKS) + " |")
    print("|---" * (2 + len(TASKS)) + "|")
    for label, measure in MEASURES.items():
        values = {name: measure(s, s1) for name, (s, s1, _, _) in transitions.items()}
        rows = []
        if measure is frame_change:
            rows.append(("2.5, the screens'", zeroed(values, kinds, dict.fromkeys(TASKS, 2.5))))
        pooled = np.concatenate(list(values.values()))
        one, shares = best(
            values, kinds, np.quantile(pooled, np.linspace(0.01, 0.99, 197)), lambda c: dict.fromkeys(TASKS, c)
        )
        rows.append((f"{one:.3g} for all", shares))
        medians = {name: float(np.median(v)) for name, v in values.items()}
        c, shares = best(
            values, kinds, np.linspace(0.02, 1.5, 149), lambda c, m=medians: {n: c * v for n, v in m.items()}
        )
        rows.append((f"{c:.2f} x the task's median", shares))
        for threshold, shares in rows:
            cells = " | ".join(f"{b:.2f} · {m:.2f}" for b, m in shares.values())
            print(f"| {label} | {threshold} | {cells} |")
    print(
        "\nMoves over ground whose frame changed less than 2.5: map units moved and mean grey level, against all moves"
    )
    for name, (frames, next_frames, kind, moved) in transitions.items():
        over_ground = kind == 1
        lost = over_ground & (frame_change(frames, next_frames) < 2.5)
        if lost.any():
            grey = frames.reshape(len(frames), -1).mean(axis=1)
            print(
                f"{name}: {lost.sum()} of {over_ground.sum()}, median {np.median(moved[lost]):.1f} map units "
                f"(all: {np.median(moved[over_ground]):.1f}), grey {grey[lost].mean():.0f} "
                f"(all: {grey[over_ground].mean():.0f})"
            )
        else:
            print(f"{name}: 0 of {over_ground.sum()}")


if __name__ == "__main__":
    main()
