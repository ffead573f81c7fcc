"""Does a trained AR4E forward model use the action? Its prediction error on random-policy transitions with
the action taken and with every other action code; the error with the true code, per action, is what r_i
pays for that action.

    python docs/results/probes/action_use.py runs/ar4e-sparse-mlr1e-3-s0/checkpoints/step-0000300000/curiosity.pt sparse
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th
from random_transitions import random_transitions

from sb3_ar4e import CuriosityModule


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("module", help="a curiosity.pt of a checkpoint")
    parser.add_argument("setting", help="dense, sparse or very_sparse")
    parser.add_argument("--steps", type=int, default=150, help="random-policy steps of 4 envs")
    args = parser.parse_args()
    th.set_num_threads(1)
    module = CuriosityModule.load(args.module)
    rng = np.random.default_rng(0)
    observations, actions, next_observations, names = random_transitions(args.setting, 4, args.steps, 7, rng, module)
    with th.no_grad():
        encoded, next_encoded = module.encode_observations(observations), module.encode_observations(next_observations)
        errors = np.stack(
            [
                module.prediction_error(encoded, th.full((len(actions),), code), next_encoded).numpy()
                for code in range(module.n_actions)
            ],
            axis=1,
        )
    print(f"mean squared feature error (r_i = eta x this, eta = {module.eta:g}); rows: action taken")
    print(" " * 14 + "".join(f"{'code ' + name:>20}" for name in names))
    for code, name in enumerate(names):
        taken = actions == code
        print(f"{name:>14}" + "".join(f"{value:20.4f}" for value in errors[taken].mean(axis=0)))


if __name__ == "__main__":
    main()
