"""Held-out inverse-model accuracy against updates, for AR4E and ICM at several module learning rates, on
random-policy MyWayHome transitions: how many updates a module needs before its features mean anything.

    python docs/results/probes/inverse_learning.py --steps 400 --updates 1000 --learning-rates 1e-4,1e-3

Prints, every 200 updates, the accuracy on a held-out fifth of the transitions (chance is 0.25) and L_F1.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch as th
from gymnasium import spaces
from random_transitions import random_transitions

from sb3_ar4e import AR4EModule, ICMModule


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=400, help="random-policy steps of 8 dense envs")
    parser.add_argument("--updates", type=int, default=1000, help="module updates of 160 transitions")
    parser.add_argument("--learning-rates", default="1e-4,1e-3", help="comma-separated Adam learning rates")
    args = parser.parse_args()
    th.set_num_threads(1)
    rng = np.random.default_rng(0)
    observations, actions, next_observations, _ = random_transitions("dense", 8, args.steps, 0, rng)
    order = rng.permutation(len(actions))
    held_out, train = order[: len(order) // 5], order[len(order) // 5 :]
    space = spaces.Box(0, 255, (1, 42, 42), np.uint8)
    print(f"{len(actions)} transitions, action counts {np.bincount(actions, minlength=4)}")
    for module_class in (AR4EModule, ICMModule):
        for learning_rate in map(float, args.learning_rates.split(",")):
            th.manual_seed(0)
            module = module_class(space, spaces.Discrete(4), learning_rate=learning_rate)
            start, marks = time.time(), []
            for update in range(args.updates + 1):
                if update % 200 == 0:
                    parts = module.loss(observations[held_out], actions[held_out], next_observations[held_out])
                    marks.append(f"{update}:{parts['inverse_accuracy']:.2f}/{parts['forward_regression']:.1e}")
                batch = rng.choice(train, 160)
                module.train_step(observations[batch], actions[batch], next_observations[batch])
            print(
                f"{module_class.__name__} lr {learning_rate:g}  updates:accuracy/L_F1  {' '.join(marks)}  "
                f"({time.time() - start:.0f} s)",
                flush=True,
            )


if __name__ == "__main__":
    main()
