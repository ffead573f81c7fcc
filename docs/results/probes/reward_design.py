"""How each module design pays turns against forward moves, and whether its features learn, on random-policy
sparse MyWayHome transitions: a screen of the reward remedies that runs in minutes instead of a training run.

    python docs/results/probes/reward_design.py --steps 400 --updates 600

For each design: every 200 updates, held-out inverse accuracy (chance 0.25), mean ||phi||^2, and the raw
prediction error (eta = 1, no normalisation) of forward moves and of turns, with its 99th percentile over the
median (a heavy tail makes a spread-normalised reward tiny for typical steps).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch as th
from gymnasium import spaces
from random_transitions import random_transitions

from sb3_ar4e import AR4EModule

DESIGNS: dict[str, dict] = {
    "paper (mean)": {},
    "unit phi, mean": {"normalize_features": True},
    "unit phi, sum": {"normalize_features": True, "feature_reduction": "sum"},
    "unit phi, sum, detached target": {"normalize_features": True, "feature_reduction": "sum", "detach_target": True},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=400, help="random-policy steps of 8 sparse envs")
    parser.add_argument("--updates", type=int, default=600, help="module updates of 160 transitions")
    parser.add_argument("--learning-rate", type=float, default=1e-3, help="the module's Adam learning rate")
    args = parser.parse_args()
    th.set_num_threads(1)
    rng = np.random.default_rng(0)
    observations, actions, next_observations, names = random_transitions("sparse", 8, args.steps, 0, rng)
    order = rng.permutation(len(actions))
    held_out, train = order[: len(order) // 5], order[len(order) // 5 :]
    forward = actions[held_out] == names.index("MOVE_FORWARD")
    turns = np.isin(actions[held_out], [names.index("TURN_LEFT"), names.index("TURN_RIGHT")])
    space = spaces.Box(0, 255, (1, 42, 42), np.uint8)
    print(
        f"{len(actions)} transitions, action counts {dict(zip(names, np.bincount(actions, minlength=4), strict=True))}"
    )
    for name, kwargs in DESIGNS.items():
        th.manual_seed(0)
        module = AR4EModule(
            space, spaces.Discrete(4), noop_action=3, learning_rate=args.learning_rate, eta=1.0, **kwargs
        )
        start, marks = time.time(), []
        for update in range(args.updates + 1):
            if update % 200 == 0:
                held = (observations[held_out], actions[held_out], next_observations[held_out])
                parts = module.loss(*held)
                error = module.intrinsic_reward(*held)
                ratio = error[turns].mean() / max(error[forward].mean(), 1e-30)
                tail = np.percentile(error, 99) / max(np.median(error), 1e-30)
                marks.append(
                    f"{update}: acc {parts['inverse_accuracy']:.2f} |phi|^2 {parts['feature_norm']:.3g} "
                    f"fwd {error[forward].mean():.2e} turn/fwd {ratio:.2f} p99/p50 {tail:.0f}"
                )
            batch = rng.choice(train, 160)
            module.train_step(observations[batch], actions[batch], next_observations[batch])
        print(f"{name} ({time.time() - start:.0f} s)\n  " + "\n  ".join(marks), flush=True)


if __name__ == "__main__":
    main()
