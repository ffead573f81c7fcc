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


KINDS = ("forward, blocked", "forward, covered ground", "turn", "no-op")


def random_agent_transitions(
    task: str, setting: str, env_kwargs: dict, steps: int, seed: int, blocked_below: float = 4.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Step a random agent in 4 fresh envs of a task and keep its transitions within episodes.

    :param task: a TASKS name
    :param setting: a SETTINGS name
    :param env_kwargs: the task's env_kwargs
    :param steps: steps of each env
    :param seed: the envs' and the agent's seed
    :param blocked_below: map units a blocked forward move stays under
    :return: s_t, s_t+1 (uint8 frames), each transition's index in KINDS and the map units it moved
    """
    venv = make_env(TrainConfig(task=task, setting=setting, env_kwargs=env_kwargs), None, 4, seed)
    frames, next_frames, kinds, distances = [], [], [], []
    try:
        names = list(venv.get_attr("action_names", indices=[0])[0])
        p = np.array([0.5 if n == "MOVE_FORWARD" else 0.2 if n.startswith("TURN") else 0.1 for n in names])
        rng = np.random.default_rng(seed)
        observations, positions = venv.reset(), np.full((venv.num_envs, 2), np.nan)
        for _ in range(steps):
            actions = rng.choice(len(names), size=venv.num_envs, p=p / p.sum())
            next_observations, _, dones, infos = venv.step(actions)
            for i, info in enumerate(infos):
                position = np.asarray(info["position"], dtype=float)
                if not dones[i] and np.isfinite(positions[i]).all():  # across a reset the frames are two episodes'
                    name, distance = names[actions[i]], float(np.linalg.norm(position - positions[i]))
                    if name == "MOVE_FORWARD":
                        kind = 1 if distance >= blocked_below else 0
                    else:
                        kind = 2 if name.startswith("TURN") else 3
                    frames.append(observations[i])
                    next_frames.append(next_observations[i])
                    kinds.append(kind)
                    distances.append(distance)
                positions[i] = np.nan if dones[i] else position
            observations = next_observations
    finally:
        venv.close()
    return np.asarray(frames), np.asarray(next_frames), np.asarray(kinds), np.asarray(distances)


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
    frames, next_frames, kinds, _ = random_agent_transitions(
        args.task, args.setting, env_kwargs, args.steps, args.seed, args.blocked_below
    )
    changes = frame_change(frames, next_frames)
    print("| step | n | " + " | ".join(f"q{q:g}" for q in QUANTILES) + f" | share under {args.threshold:g} |")
    print("|---" * (3 + len(QUANTILES)) + "|")
    for index, kind in enumerate(KINDS):
        values = changes[kinds == index]
        quantiles = np.quantile(values, QUANTILES) if len(values) else [np.nan] * len(QUANTILES)
        under = np.mean(values < args.threshold) if len(values) else np.nan
        print(f"| {kind} | {len(values)} | " + " | ".join(f"{v:.2f}" for v in quantiles) + f" | {under:.3f} |")


if __name__ == "__main__":
    main()
