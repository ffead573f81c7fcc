"""The one-sided exact rank test the results page uses to compare two arms' steps to a target (fewer is better):
the share of all ways to split the pooled runs into groups of these sizes whose first group's rank sum is at most
the observed one. A run that never reached the target is written ``never``: it ranks after every run that did, and
a first-arm ``never`` after a second-arm one too (the least favourable reading for the first arm). A value can also
be a run directory (a kept copy under docs/results/remedies/ or a live run): its first step, in thousands, at which
the last 200 episodes' success reached ``--threshold``, or ``never``.

    python docs/results/rank_test.py --first 121 187 204 208 --second 197 217 271 383 never
    python docs/results/rank_test.py --first docs/results/remedies/ar4e-sparse-search-s* \
        --second docs/results/remedies/none-sparse-search-s*
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from sb3_ar4e.experiments.episodes import read_episodes
from sb3_ar4e.experiments.plotting.curves import rolling_mean

NEVER = "never"
#: episodes in the trailing success ratio the page's "25% at 382k" counts
EPISODES = 200


def ranks(first: list[float], second: list[float]) -> list[float]:
    """Ranks 1..n of the pooled runs, first arm's first, ties sharing their mean rank.

    :param first: the first arm's steps (``inf`` for never; placed after the second arm's ``inf``)
    :param second: the second arm's steps
    """
    keys = [(value, 1 if value == float("inf") else 0) for value in first] + [(value, 0) for value in second]
    order = sorted(range(len(keys)), key=lambda i: keys[i])
    pooled = [0.0] * len(keys)
    start = 0
    while start < len(order):
        end = start
        while end + 1 < len(order) and keys[order[end + 1]] == keys[order[start]]:
            end += 1
        for position in range(start, end + 1):
            pooled[order[position]] = (start + end) / 2 + 1
        start = end + 1
    return pooled


def p_value(first: list[float], second: list[float]) -> tuple[int, int]:
    """:return: how many splits have a first group whose rank sum is at most the first arm's, and how many
    splits there are (exact, enumerated)"""
    pooled = ranks(first, second)
    observed = sum(pooled[: len(first)])
    splits = list(itertools.combinations(pooled, len(first)))
    return sum(1 for split in splits if sum(split) <= observed + 1e-9), len(splits)


def first_step_reaching(
    steps: np.ndarray, success: np.ndarray, threshold: float = 0.25, episodes: int = EPISODES
) -> float | None:
    """:param steps: the env step of each episode end
    :param success: each episode's success (0 or 1)
    :param threshold: the success ratio to reach
    :param episodes: how many of the last episodes the ratio is over (it counts only once that many have ended)
    :return: the env step of the first episode end at which the ratio reached ``threshold``, or None if it never did
    """
    hits = np.flatnonzero(rolling_mean(success, episodes)[episodes - 1 :] >= threshold)
    return float(steps[episodes - 1 + hits[0]]) if len(hits) else None


def first_step_at(run: str | Path, threshold: float = 0.25) -> float | None:
    """:param run: a run directory with an episodes.csv
    :param threshold: the success ratio of the last 200 episodes to reach
    :return: :func:`first_step_reaching` of the run's episodes
    """
    logged = read_episodes(Path(run) / "episodes.csv")
    return first_step_reaching(logged["step"], logged["success"], threshold)


def steps(values: list[str], threshold: float = 0.25) -> list[float]:
    """:param values: step counts (in thousands), ``never``, or run directories
    :param threshold: a run directory's success ratio to reach
    :return: the steps in thousands, ``inf`` for never"""
    out = []
    for value in values:
        if value == NEVER:
            out.append(float("inf"))
        elif Path(value, "episodes.csv").is_file():
            step = first_step_at(value, threshold)
            out.append(float("inf") if step is None else step / 1000)
        else:
            try:
                out.append(float(value))
            except ValueError:
                raise SystemExit(f"{value!r}: expected a step count in thousands, 'never' or a run directory") from None
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first", nargs="+", required=True, help="the arm tested for fewer steps; 'never' allowed")
    parser.add_argument("--second", nargs="+", required=True, help="the arm it is compared with")
    parser.add_argument("--threshold", type=float, default=0.25, help="success ratio a run directory must reach")
    args = parser.parse_args()
    first, second = steps(args.first, args.threshold), steps(args.second, args.threshold)
    for name, values, given in (("first", first, args.first), ("second", second, args.second)):
        if any(Path(value, "episodes.csv").is_file() for value in given):
            read = [NEVER if value == float("inf") else f"{value:.0f}" for value in values]
            print(f"{name}: {' '.join(read)}")
    count, splits = p_value(first, second)
    print(f"one-sided p = {count}/{splits} = {count / splits:.3f}")


if __name__ == "__main__":
    main()
