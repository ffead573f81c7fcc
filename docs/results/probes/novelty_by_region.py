"""Does a trained module find the start room familiar? Prediction errors of a run's curiosity module on
random-walk transitions all over MyWayHome (dense spawns), by distance from the sparse start and by action.

    python docs/results/probes/novelty_by_region.py /work/runs/ar4e-sparse-act-ep-s0 [more runs]

For each run, the error of every transition over the mean error of the same action within 150 units of the
sparse start (the start room): above 1 where the module finds a place new. An agent that never leaves the
start room can only be lured out if the rooms it has not seen pay more than the one it lives in.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import torch as th

from sb3_ar4e import CuriosityModule
from sb3_ar4e.envs import make_my_way_home_vec_env
from sb3_ar4e.experiments.checkpoints import MODULE_FILE, latest_checkpoint

SPARSE_START = (240.0, -176.0)
BANDS = [(0, 150), (150, 400), (400, 700), (700, 2000)]  # distance from the sparse start, map units
FORWARD_BIAS = [0.55, 0.15, 0.15, 0.15]  # a walk that travels, so every band gets transitions


def errors_by_place(
    module: CuriosityModule, steps: int, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Prediction errors, actions, (x, y) positions after the step, and the action before (-1 at an episode's
    first step) of a random walk's transitions."""
    venv = make_my_way_home_vec_env("dense", n_envs=8, seed=seed)
    names = venv.get_attr("action_names", [0])[0]
    order = [names.index(name) for name in ("MOVE_FORWARD", "TURN_RIGHT", "TURN_LEFT", "NOOP")]
    probabilities = np.zeros(len(names))
    probabilities[order] = FORWARD_BIAS
    rng = np.random.default_rng(seed)
    errors, actions, positions, previous_actions = [], [], [], []
    previous = np.full(8, -1)
    try:
        observations = venv.reset()
        for _ in range(steps):
            action = rng.choice(len(names), size=8, p=probabilities)
            new_observations, _, dones, infos = venv.step(action)
            next_observations = new_observations.copy()
            for i in np.flatnonzero(dones):
                next_observations[i] = infos[i]["terminal_observation"]
            with th.inference_mode():
                encoded, action_tensor, next_encoded = module._encode_transitions(
                    observations, action, next_observations
                )
                errors.append(module.prediction_error(encoded, action_tensor, next_encoded).cpu().numpy())
            actions.append(action)
            previous_actions.append(previous)
            previous = np.where(dones, -1, action)
            positions.append([info["position"] for info in infos])
            observations = new_observations
    finally:
        venv.close()
    return tuple(np.concatenate(parts) for parts in (errors, actions, positions, previous_actions))


def main() -> None:
    runs = [Path(run) for run in sys.argv[1:]] or [Path("/work/runs/ar4e-sparse-act-ep-s0")]
    for run in runs:
        checkpoint = latest_checkpoint(run)
        module = CuriosityModule.load(checkpoint / MODULE_FILE, device="cpu")
        errors, actions, positions, _ = errors_by_place(module, steps=1500, seed=0)
        distances = np.hypot(*(positions - SPARSE_START).T)
        start = distances < BANDS[0][1]
        print(f"\n{run.name} ({checkpoint.name}): error / start-room error of the same action")
        print("| band (units from start) | transitions | " + " | ".join(f"action {a}" for a in range(4)) + " |")
        print("|---|---|" + "---|" * 4)
        for low, high in BANDS:
            band = (distances >= low) & (distances < high)
            ratios = []
            for action in range(4):
                here, home = band & (actions == action), start & (actions == action)
                ratios.append(errors[here].mean() / errors[home].mean() if here.any() and home.any() else np.nan)
            print(f"| {low}-{high} | {band.sum()} | " + " | ".join(f"{r:.2f}" for r in ratios) + " |")


if __name__ == "__main__":
    main()
