"""Does a one-sided turn keep a curious run from its goal? Among kept runs that found nothing by a step, their
left-minus-right turn share in the 50k window ending there, against their finds in the steps after.

A curious run without a find drifts into a one-sided turn (left minus right 0.15-0.45 by 200k on many sparse runs,
docs/results.md), where the control keeps its turns even; read across runs from their first find, the drift
looks like the failure. Taken at one step, among the runs still without a find, it tells whether the drift
predicts what follows. Reads ``summary.json`` (50k windows) and ``episodes.csv`` of each run.

    python docs/results/turn_bias.py --runs 'docs/results/remedies/ar4e-sparse-*' --at 200000 --after 400000
"""

from __future__ import annotations

import argparse
import glob
import json
from pathlib import Path

from sb3_ar4e.experiments.episodes import read_episodes

LEFT, RIGHT = "rollout/action_share/TURN_LEFT", "rollout/action_share/TURN_RIGHT"


def turn_bias_rows(pattern: str, at: int, after: int) -> list[tuple[str, float, float, int, int | None]]:
    """Each run of ``pattern`` that has no find by ``at`` and ran to ``at + after``: its name, left-minus-right
    share and turn share in the 50k window ending at ``at``, its finds in the ``after`` steps that follow and
    the step of the first.

    :param pattern: a glob of run directories
    :param at: the env step the runs are taken at
    :param after: env steps after it in which finds are counted
    """
    rows = []
    for run in sorted(Path(p) for p in glob.glob(pattern)):
        summary = json.loads((run / "summary.json").read_text())
        episodes = read_episodes(run / "episodes.csv")
        if summary.get("window_steps") != 50_000 or not len(episodes["step"]) or episodes["step"][-1] < at + after:
            continue
        finds = [int(step) for step in episodes["step"][episodes["success"] > 0]]
        window = [w for w in summary["windows"] if w["until_step"] == at and w.get(LEFT) is not None]
        if any(step <= at for step in finds) or not window:
            continue
        later = [step for step in finds if step <= at + after]
        bias, turns = window[0][LEFT] - window[0][RIGHT], window[0][LEFT] + window[0][RIGHT]
        rows.append((run.name, bias, turns, len(later), later[0] if later else None))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", required=True, help="globs of run directories (quoted)")
    parser.add_argument("--at", type=int, default=200_000, help="the step the runs are taken at")
    parser.add_argument("--after", type=int, default=400_000, help="steps after it in which finds are counted")
    parser.add_argument("--split", type=float, default=0.1, help="|left - right| that counts as one-sided")
    args = parser.parse_args()
    rows = [row for pattern in args.runs for row in turn_bias_rows(pattern, args.at, args.after)]
    for name, bias, turns, finds, first in sorted(rows, key=lambda row: abs(row[1])):
        print(
            f"{name:44s} left - right {bias:+.2f}  turns {turns:.2f}  finds in the next {args.after // 1000}k: "
            f"{finds}" + (f" (first at {first})" if first else "")
        )
    for label, group in (
        ("even", [r for r in rows if abs(r[1]) < args.split]),
        ("one-sided", [r for r in rows if abs(r[1]) >= args.split]),
    ):
        print(
            f"{label} (|left - right| {'<' if label == 'even' else '>='} {args.split}): "
            f"{sum(r[3] > 0 for r in group)} of {len(group)} runs found the goal in the next {args.after // 1000}k"
        )


if __name__ == "__main__":
    main()
