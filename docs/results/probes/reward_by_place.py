"""What a trained agent is paid where it goes: a run's policy and curiosity module (its latest checkpoint, with
the reward wrapper the run trained with) on the run's own task, every step's r_i by distance from the start,
and how an episode's intrinsic return goes with the map cells it visits; with ``--no-episodic`` the same
trajectories (r_i does not steer the policy here) are paid without the episodic factor.

    python docs/results/probes/reward_by_place.py /work/runs/ar4e-sparse-act-ep-s0 [--no-episodic]

An agent can only be lured out of its start room if leaving pays more than staying, and if episodes that
visit more cells earn more.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th

from sb3_ar4e.callback import find_reward_wrapper
from sb3_ar4e.experiments.builders import make_curiosity_module, make_env, make_training_env
from sb3_ar4e.experiments.checkpoints import latest_checkpoint, load_checkpoint
from sb3_ar4e.experiments.coverage import DEFAULT_CELL_SIZE
from sb3_ar4e.experiments.run_dir import read_run_config

SPARSE_START = (240.0, -176.0)
BANDS = [(0, 150), (150, 300), (300, 600), (600, 3000)]  # map units from the sparse start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", help="a run directory with a checkpoint")
    parser.add_argument("--steps", type=int, default=1600, help="vec-env steps (8 envs each)")
    parser.add_argument("--no-episodic", action="store_true", help="pay the same steps without the factor")
    args = parser.parse_args()
    th.set_num_threads(1)
    config = read_run_config(args.run).resolved()
    venv = make_env(config, seed=123)  # not the training seeds
    module = make_curiosity_module(config, venv)
    env = make_training_env(config, venv, module)
    model, _ = load_checkpoint(latest_checkpoint(args.run), config, env, module, restore_rng=False)
    if args.no_episodic:
        find_reward_wrapper(env).reward_stream.novelty = None
    rows = []  # env, r_i, x, y, done
    observations, state, starts = env.reset(), None, np.ones(env.num_envs, dtype=bool)
    try:
        for _ in range(args.steps):
            actions, state = model.predict(observations, state=state, episode_start=starts, deterministic=False)
            observations, _, starts, infos = env.step(actions)
            for i, info in enumerate(infos):
                rows.append((i, info["intrinsic_reward"], *info["position"], starts[i]))
    finally:
        env.close()
    rows = np.array(rows, dtype=np.float64)
    episodes = []  # (cells, intrinsic return)
    for i in range(int(rows[:, 0].max()) + 1):
        mine = rows[rows[:, 0] == i]
        start = 0
        for end in np.flatnonzero(mine[:, 4]):
            cells = {(int(x // DEFAULT_CELL_SIZE), int(y // DEFAULT_CELL_SIZE)) for x, y in mine[start : end + 1, 2:4]}
            episodes.append((len(cells), mine[start : end + 1, 1].sum()))
            start = end + 1
    episodes = np.array(episodes)
    factor = "without" if args.no_episodic else "with"
    print(f"{args.run} ({factor} the episodic factor): {len(episodes)} episodes, {episodes[:, 0].mean():.1f} cells")
    print(f"correlation of an episode's cells with its intrinsic return: {np.corrcoef(episodes.T)[0, 1]:+.2f}")
    distance = np.hypot(rows[:, 2] - SPARSE_START[0], rows[:, 3] - SPARSE_START[1])
    print("| units from the sparse start | share of steps | mean r_i |\n|---|---|---|")
    for low, high in BANDS:
        band = (distance >= low) & (distance < high)
        mean = f"{rows[band, 1].mean():.4f}" if band.any() else "-"
        print(f"| {low}-{high} | {band.mean():.3f} | {mean} |")


if __name__ == "__main__":
    main()
