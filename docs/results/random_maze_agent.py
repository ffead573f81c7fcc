"""A random agent's success ratio on a maze: the baseline of the maze rows in docs/results.md.

python docs/results/random_maze_agent.py --size small --episodes 120
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from sb3_ar4e.envs.maze_env import MazeEnv
from sb3_ar4e.experiments.signals import sigterm_as_interrupt


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="small", help='"small", "medium", "large" or JSON [rows, cols]')
    parser.add_argument("--episodes", type=int, default=120)
    parser.add_argument("--seed", type=int, default=0, help="seed of the actions; episode i resets with seed i")
    args = parser.parse_args()
    size = tuple(json.loads(args.size)) if args.size.startswith("[") else args.size
    env = MazeEnv(size=size)
    rng = np.random.default_rng(args.seed)
    successes, lengths = [], []
    try:
        for episode in range(args.episodes):
            env.reset(seed=episode)
            length, done, info = 0, False, {}
            while not done:
                _, _, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
                length, done = length + 1, terminated or truncated
            successes.append(bool(info.get("success")))
            lengths.append(length)
    finally:
        env.close()
    print(
        f"maze {env.size}: success {np.mean(successes):.1%} ({sum(successes)} of {args.episodes} episodes), "
        f"mean length {np.mean(lengths):.0f} steps"
    )


if __name__ == "__main__":
    with sigterm_as_interrupt():  # a killed probe closes its engines too
        main()
