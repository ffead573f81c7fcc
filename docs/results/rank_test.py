"""The one-sided exact rank test the results page uses to compare two arms' steps to a target (fewer is better):
the share of all ways to split the pooled runs into groups of these sizes whose first group's rank sum is at most
the observed one. A run that never reached the target is written ``never``: it ranks after every run that did, and
a first-arm ``never`` after a second-arm one too (the least favourable reading for the first arm).

    python docs/results/rank_test.py --first 121 187 204 208 --second 197 217 271 383 never
"""

from __future__ import annotations

import argparse
import itertools

NEVER = "never"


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


def steps(values: list[str]) -> list[float]:
    """:param values: step counts or ``never``"""
    return [float("inf") if value == NEVER else float(value) for value in values]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first", nargs="+", required=True, help="the arm tested for fewer steps; 'never' allowed")
    parser.add_argument("--second", nargs="+", required=True, help="the arm it is compared with")
    args = parser.parse_args()
    count, splits = p_value(steps(args.first), steps(args.second))
    print(f"one-sided p = {count}/{splits} = {count / splits:.3f}")


if __name__ == "__main__":
    main()
