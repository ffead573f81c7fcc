"""How does a trained policy turn? Its action shares over a few sampled episodes, and how often a turn follows
an opposite turn (left then right or right then left) against how often it would if the policy drew each
action independently with those shares. A share of turns above 60% may be a spin in place, a search that
looks around, or a jitter from side to side; this tells the last apart.

    python docs/results/probes/gait.py /work/runs/ar4e-vsparse-search-rnd-s0 --checkpoint \
        /work/runs/ar4e-vsparse-search-rnd-s0/checkpoints/step-0000245280
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th

from sb3_ar4e.envs import action_names
from sb3_ar4e.experiments.builders import make_env
from sb3_ar4e.experiments.checkpoints import load_checkpoint, resolve_checkpoint
from sb3_ar4e.experiments.run_dir import read_run_config


def sampled_actions(run: str, checkpoint: str | None, n_envs: int, steps: int, seed: int) -> tuple[list, list]:
    """Each env's action sequence under the sampled policy, episode by episode, and the action names."""
    config = read_run_config(run)
    venv = make_env(config, config.setting if config.task == "mywayhome" else None, n_envs, seed, None)
    try:
        model, _ = load_checkpoint(resolve_checkpoint(checkpoint or run), config, None, None, restore_rng=False)
        model.set_random_seed(seed)
        observations, state, starts = venv.reset(), None, np.ones(n_envs, dtype=bool)
        episodes, current = [], [[] for _ in range(n_envs)]
        for _ in range(steps):
            actions, state = model.predict(observations, state=state, episode_start=starts, deterministic=False)
            observations, _, starts, _ = venv.step(actions)
            for i in range(n_envs):
                current[i].append(int(actions[i]))
                if starts[i]:
                    episodes.append(current[i])
                    current[i] = []
        return episodes + current, action_names(venv)
    finally:
        venv.close()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", help="a run directory")
    parser.add_argument("--checkpoint", help="a checkpoint folder (default: the latest)")
    parser.add_argument("--n-envs", type=int, default=4)
    parser.add_argument("--steps", type=int, default=1050, help="VecEnv steps (1050: two 525-step episodes)")
    parser.add_argument("--seed", type=int, default=777)
    args = parser.parse_args()
    th.set_num_threads(1)
    sequences, names = sampled_actions(args.run, args.checkpoint, args.n_envs, args.steps, args.seed)
    actions = np.concatenate([np.asarray(s) for s in sequences if s])
    shares = np.bincount(actions, minlength=len(names)) / len(actions)
    left, right = names.index("TURN_LEFT"), names.index("TURN_RIGHT")
    turns = (left, right)
    pairs = [(a, b) for s in sequences for a, b in zip(s[:-1], s[1:], strict=True) if a in turns and b in turns]
    reversals = np.mean([a != b for a, b in pairs]) if pairs else float("nan")
    independent = 2 * shares[left] * shares[right] / (shares[left] + shares[right]) ** 2
    print(", ".join(f"{name} {share:.2f}" for name, share in zip(names, shares, strict=True)))
    print(f"turn then turn: {len(pairs)} pairs, reversed {reversals:.2f} (independent draws: {independent:.2f})")


if __name__ == "__main__":
    main()
