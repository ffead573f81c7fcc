"""Does a policy stuck on one action kill the AR4E module? One fixed stream of very sparse MyWayHome transitions
(a uniform policy for --rollouts rollouts of 8 x 20 steps, then TURN_RIGHT 98% of the time for a fifth as many,
then uniform again) is replayed to modules that differ in one option, one update of 160 transitions per rollout
as in `train`; every 10 rollouts it logs, on 800 held-out uniform transitions, inverse accuracy, mean
||phi||^2, the share of it that differs between states, and each action's raw prediction error. A dead module has
a huge ||phi||^2 and errors near 1e-9. ``--task maze`` records the stream on the 3x3 maze instead.

    python docs/results/probes/skewed_policy.py --seed 0 --rollouts 300 --variants plain,balanced

The module is the one very sparse `--preset sil` runs train: lr 1e-3, eta 0.01, normalize_features="reward",
normalize_reward="action". `--cache FILE` keeps the recorded stream (about 380 MB at 300 rollouts).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import pickle
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from random_transitions import run_settings_module

from sb3_ar4e import AR4EModule
from sb3_ar4e.curiosity.encoding import Encoding
from sb3_ar4e.curiosity.loss import CuriosityLoss, feature_spread
from sb3_ar4e.envs import make_maze_vec_env, make_my_way_home_vec_env

N_ENVS, N_STEPS, SKEWED_ACTION, SKEW = 8, 20, 1, 0.98  # action 1 is TURN_RIGHT
#: the module options each variant changes: L_I weighted by the actions' shares, or one Table III row alone
VARIANTS: dict[str, dict] = {
    "plain": {},
    "balanced": {"balance_inverse": True},
    "L_I": {"losses": "L_I"},
    "L_F": {"losses": "L_F"},
    # a penalty on ||phi||^2 above 1 (phi starts below 0.6), weighted 1 or 0.1; or above 30, which leaves the
    # 10-24 of the healthy modules of the very sparse runs alone
    "hinge": {"feature_norm_coef": 1.0},
    "hinge0.1": {"feature_norm_coef": 0.1},
    "hinge30": {"feature_norm_coef": 1.0, "feature_norm_level": 30.0},
    # a penalty on the part of ||phi||^2 that every state shares, ||batch mean of phi||^2, above 1: the dead
    # module's phi is that part alone, while a learning module's grows the part that differs between states
    "shared1": {"shared_norm_coef": 1.0},
}
SHARED_NORM_LEVEL = 1.0

Rollout = tuple[str, np.ndarray, np.ndarray, np.ndarray]


def record(
    seed: int, rollouts: int, task: str = "mywayhome"
) -> tuple[list[Rollout], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The phases' rollouts (phase, s_t, a_t, s_t+1) and 100 held-out uniform steps of 8 envs, on very sparse
    MyWayHome or the 3x3 maze (the second task's counterpart of very sparse)."""
    if task == "maze":
        venv = make_maze_vec_env(N_ENVS, seed=seed, size="medium")
    else:
        venv = make_my_way_home_vec_env("very_sparse", n_envs=N_ENVS, seed=seed, env_kwargs={"living_reward": 0})
    rng = np.random.default_rng(seed)
    observation = venv.reset()

    def step(skewed: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        nonlocal observation
        if skewed:
            stuck = rng.random(N_ENVS) < SKEW
            actions = np.where(stuck, SKEWED_ACTION, rng.integers(0, 4, N_ENVS))
        else:
            actions = rng.integers(0, 4, N_ENVS)
        next_observation, _, dones, infos = venv.step(actions)
        target = next_observation.copy()
        for i in np.flatnonzero(dones):
            target[i] = infos[i]["terminal_observation"]
        transition = (observation, actions, target)
        observation = next_observation
        return transition

    def steps(n: int, skewed: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return tuple(np.concatenate(part) for part in zip(*[step(skewed) for _ in range(n)], strict=True))

    try:
        phases = [("uniform", rollouts), ("skew", rollouts // 5), ("uniform", rollouts)]
        stream = [(phase, *steps(N_STEPS, phase == "skew")) for phase, n in phases for _ in range(n)]
        return stream, steps(100, False)
    finally:
        venv.close()


class SharedNormBoundedAR4E(AR4EModule):
    """AR4E with ``shared_norm_coef`` x relu(||batch mean of phi||^2 - SHARED_NORM_LEVEL) added to its loss."""

    def __init__(self, *args: Any, shared_norm_coef: float, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.shared_norm_coef = shared_norm_coef

    def training_loss(self, encoded: Encoding, actions: th.Tensor, next_encoded: Encoding) -> CuriosityLoss:
        loss = super().training_loss(encoded, actions, next_encoded)
        shared = th.cat([self.features(encoded), self.features(next_encoded)]).mean(dim=0).pow(2).sum()
        penalty = self.shared_norm_coef * th.relu(shared - SHARED_NORM_LEVEL)
        return dataclasses.replace(loss, total=loss.total + penalty)


def replay(options: dict, seed: int, stream: list[Rollout], held_out: tuple) -> list[dict]:
    """Train a fresh module on the stream; the held-out diagnostics every 10 rollouts."""
    th.manual_seed(seed)
    module_class = SharedNormBoundedAR4E if "shared_norm_coef" in options else AR4EModule
    module = run_settings_module(module_class=module_class, **options)
    rng, log = np.random.default_rng(seed), []
    observations, actions, next_observations = held_out
    for k, (phase, obs, act, next_obs) in enumerate(stream, start=1):
        order = rng.permutation(len(act))
        module.train_step(obs[order], act[order], next_obs[order])
        if k % 10:
            continue
        module.eval()
        with th.no_grad():
            encoded = module.encode_observations(observations)
            phi = module.features(encoded)
            norm, spread = float(phi.pow(2).sum(dim=1).mean()), float(feature_spread(phi))
            error = module.prediction_error(
                encoded, module.action_tensor(actions), module.encode_observations(next_observations)
            ).numpy()
        accuracy = module.loss(observations, actions, next_observations)["inverse_accuracy"]
        per_action = [float(error[actions == a].mean()) for a in range(4)]
        log.append(
            {
                "rollout": k,
                "phase": phase,
                "accuracy": accuracy,
                "feature_norm": norm,
                "spread": spread,
                "error": per_action,
            }
        )
    return log


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seed", type=int, default=0, help="seed of the envs, the actions and the module")
    parser.add_argument("--rollouts", type=int, default=300, help="uniform rollouts before and after the skew")
    parser.add_argument("--variants", default="plain,balanced", help=f"comma-separated, of {', '.join(VARIANTS)}")
    parser.add_argument("--task", choices=("mywayhome", "maze"), default="mywayhome", help="where the stream is")
    parser.add_argument("--cache", type=Path, help="pickle of the recorded stream: read if it exists, else written")
    parser.add_argument("--json", type=Path, help="write the logs here")
    args = parser.parse_args()
    variants = args.variants.split(",")
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        parser.error(f"unknown variants {unknown}; valid: {', '.join(VARIANTS)}")
    th.set_num_threads(1)
    if args.cache and args.cache.exists():
        stream, held_out = pickle.loads(args.cache.read_bytes())
    else:
        stream, held_out = record(args.seed, args.rollouts, args.task)
        if args.cache:
            args.cache.write_bytes(pickle.dumps((stream, held_out)))
    logs = {}
    for name in variants:
        start = time.time()
        logs[name] = replay(VARIANTS[name], args.seed, stream, held_out)
        columns = "rollout, phase, inverse accuracy, ||phi||^2, spread, error per action"
        print(f"{name} ({time.time() - start:.0f} s): {columns}")
        for row in logs[name]:
            if row["rollout"] % 60 == 0 or row["phase"] == "skew":
                errors = " ".join(f"{e:.2g}" for e in row["error"])
                reading = f"{row['accuracy']:.3f} {row['feature_norm']:8.3g} {row['spread']:.3f}"
                print(f"  {row['rollout']:4d} {row['phase']:7s} {reading} {errors}")
    if args.json:
        args.json.write_text(json.dumps(logs))


if __name__ == "__main__":
    main()
