"""What does a run pay a forward move that walks into a wall, against one that reaches ground? A run's checkpoint
(agent, module, episodic factor, reward normalisation) acts on fresh envs of its own setting through the run's own
reward wrapper, with nothing training; each forward move is classed by the map distance it covered and by when its
episode first entered the map cell it ends in: *new ground* under ``--recent`` steps before (the step itself
included), *old ground* earlier.

    python docs/results/paid_moves_probe.py RUN[:STEP] [RUN[:STEP] ...] [--steps 4000]

RUN:STEP names a checkpoint folder (step-000STEP); a bare RUN its latest. A forward move is *blocked* when it
covered under ``--blocked-below`` map units (a free forward move on from another covers 15-30 in MyWayHome and
the maze; a random agent's, often from a standstill, 7.7-9.7 at the median, ``frame_measures.py``).
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th
from reachability_probe import checkpoint_of  # this folder's: RUN[:STEP] to a checkpoint

from sb3_ar4e.callback import find_reward_wrapper
from sb3_ar4e.experiments.builders import make_curiosity_module, make_env, make_training_env
from sb3_ar4e.experiments.checkpoints import load_checkpoint
from sb3_ar4e.experiments.coverage import DEFAULT_CELL_SIZE
from sb3_ar4e.experiments.run_dir import read_run_config
from sb3_ar4e.experiments.signals import sigterm_as_interrupt

CLASSES = ("blocked", "old ground", "new ground")


def probe(spec: str, steps: int, blocked_below: float, recent: int, seed: int) -> dict[str, tuple[float, float]]:
    """Share of forward moves and their mean paid r_i per class, over ``steps`` steps of each of 8 envs."""
    run, folder = checkpoint_of(spec)
    config = read_run_config(run)
    venv = make_env(config, None, 8, seed)
    try:
        module = make_curiosity_module(config, venv)
        env = make_training_env(config, venv, module)
        model, _ = load_checkpoint(folder, config, env, module, restore_rng=False)
        wrapper = find_reward_wrapper(env)
        if hasattr(wrapper.episodic_novelty, "updates"):
            wrapper.episodic_novelty.updates = 0  # frozen, as the checkpoint left it
        forward = list(venv.get_attr("action_names", indices=[0])[0]).index("MOVE_FORWARD")
        obs, state = env.reset(), None
        starts = np.ones(env.num_envs, dtype=bool)
        positions = np.full((env.num_envs, 2), np.nan)  # known from each episode's first step on
        first_entered: list[dict[tuple[int, int], int]] = [{} for _ in range(env.num_envs)]  # cell: episode step
        length = np.zeros(env.num_envs, dtype=np.int64)
        paid: dict[str, list[float]] = {name: [] for name in CLASSES}
        for _ in range(steps):
            actions, state = model.predict(obs, state=state, episode_start=starts, deterministic=False)
            obs, _, starts, infos = env.step(actions)
            for i, info in enumerate(infos):
                position = np.asarray(info["position"], dtype=float)
                cell = (int(position[0] // DEFAULT_CELL_SIZE), int(position[1] // DEFAULT_CELL_SIZE))
                first_entered[i].setdefault(cell, length[i])
                if actions[i] == forward and not starts[i] and np.isfinite(positions[i]).all():
                    if np.linalg.norm(position - positions[i]) < blocked_below:
                        kind = "blocked"
                    else:
                        kind = "new ground" if length[i] - first_entered[i][cell] < recent else "old ground"
                    paid[kind].append(info["intrinsic_reward"])
                positions[i], length[i] = position, length[i] + 1
                if starts[i]:  # the next step starts a new episode, at a position not yet seen
                    first_entered[i], positions[i], length[i] = {}, np.nan, 0
        total = sum(len(v) for v in paid.values())
        return {k: (len(v) / max(total, 1), float(np.mean(v)) if v else float("nan")) for k, v in paid.items()}
    finally:
        venv.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="RUN[:STEP] checkpoints to probe")
    parser.add_argument("--steps", type=int, default=4000, help="steps of each of the 8 envs (default 4000)")
    parser.add_argument("--blocked-below", type=float, default=4.0, help="map units a blocked move stays under")
    parser.add_argument("--recent", type=int, default=20, help="steps within which a cell is new ground")
    parser.add_argument("--seed", type=int, default=4242, help="seed of the envs")
    args = parser.parse_args()
    th.set_num_threads(1)
    print("| checkpoint | " + " | ".join(f"{k}: share · r_i" for k in CLASSES) + " |")
    print("|---" * (1 + len(CLASSES)) + "|")
    for spec in args.runs:
        row = probe(spec, args.steps, args.blocked_below, args.recent, args.seed)
        cells = " | ".join(f"{share:.2f} · {paid:.4f}" for share, paid in row.values())
        print(f"| {spec} | {cells} |", flush=True)


if __name__ == "__main__":
    with sigterm_as_interrupt():  # a killed probe closes its engines too
        main()
