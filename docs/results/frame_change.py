"""How much does a frame change after a forward move into a wall, one that covers ground, a turn and a no-op? A
random agent (1/2 forward, 1/5 each turn, 1/10 no-op) acts in 4 fresh envs of a task; the quantiles of
:func:`~sb3_ar4e.paid_transitions.frame_change` per kind of step are what ``min_frame_change`` is chosen from.

    python docs/results/frame_change.py --task maze --set 'env_kwargs={"size": [2, 3]}'
    python docs/results/frame_change.py --setting sparse
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from sb3_ar4e.envs import SETTINGS
from sb3_ar4e.experiments.builders import make_env
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.experiments.fields import TASKS
from sb3_ar4e.paid_transitions import frame_change

QUANTILES = (0.0, 0.05, 0.25, 0.5, 0.75, 0.95)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=TASKS, default="mywayhome")
    parser.add_argument("--setting", choices=SETTINGS, default="sparse")
    parser.add_argument("--set", dest="env_kwargs", default="{}", help="env_kwargs as JSON, e.g. the maze's size")
    parser.add_argument("--steps", type=int, default=800, help="steps of each of the 4 envs")
    parser.add_argument("--blocked-below", type=float, default=4.0, help="map units a blocked move stays under")
    parser.add_argument("--threshold", type=float, default=2.5, help="a min_frame_change whose share to count")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    env_kwargs = json.loads(args.env_kwargs.removeprefix("env_kwargs="))
    venv = make_env(TrainConfig(task=args.task, setting=args.setting, env_kwargs=env_kwargs), None, 4, args.seed)
    try:
        names = list(venv.get_attr("action_names", indices=[0])[0])
        p = [0.5 if n == "MOVE_FORWARD" else 0.2 if n.startswith("TURN") else 0.1 for n in names]
        rng = np.random.default_rng(args.seed)
        observations, positions = venv.reset(), np.full((venv.num_envs, 2), np.nan)
        kinds: dict[str, list[float]] = {"forward, blocked": [], "forward, covered ground": [], "turn": [], "no-op": []}
        for _ in range(args.steps):
            actions = rng.choice(len(names), size=venv.num_envs, p=np.array(p) / sum(p))
            next_observations, _, dones, infos = venv.step(actions)
            changes = frame_change(observations, next_observations)
            for i, info in enumerate(infos):
                position = np.asarray(info["position"], dtype=float)
                if not dones[i] and np.isfinite(positions[i]).all():  # across a reset the frames are two episodes'
                    name = names[actions[i]]
                    if name == "MOVE_FORWARD":
                        moved = np.linalg.norm(position - positions[i]) >= args.blocked_below
                        kind = "forward, covered ground" if moved else "forward, blocked"
                    else:
                        kind = "turn" if name.startswith("TURN") else "no-op"
                    kinds[kind].append(changes[i])
                positions[i] = np.nan if dones[i] else position
            observations = next_observations
    finally:
        venv.close()
    print("| step | n | " + " | ".join(f"q{q:g}" for q in QUANTILES) + f" | share under {args.threshold:g} |")
    print("|---" * (3 + len(QUANTILES)) + "|")
    for kind, values in kinds.items():
        quantiles = np.quantile(values, QUANTILES) if values else [np.nan] * len(QUANTILES)
        under = np.mean(np.asarray(values) < args.threshold) if values else np.nan
        print(f"| {kind} | {len(values)} | " + " | ".join(f"{v:.2f}" for v in quantiles) + f" | {under:.3f} |")


if __name__ == "__main__":
    main()
