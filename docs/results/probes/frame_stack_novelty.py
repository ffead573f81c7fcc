"""Does a stack of 4 frames (``--set frame_stack=4``, what the ICM reference's A3C sees) sharpen r_i's
pointer to new places? A single frame does not show the agent's speed, and Doom's player keeps sliding after
a forward move, so part of a step's prediction error is motion the module cannot see, not novelty.

    python docs/results/probes/frame_stack_novelty.py --stacks 1,4 --seeds 0

Trains AR4E modules with the run settings (eta 0.01, the module's learning rate 1e-3, 8 updates of 40 per
160-transition rollout, as ``curiosity_epochs=2 --set curiosity_batch_size=40``) on a uniform random agent's
very sparse transitions, where an agent lives before it searches, with 1 or 4 frames (zeros before an episode's
first frame, as SB3's ``VecFrameStack``). Then it reads each module's error, over the mean error of the same
action on its training transitions (``normalize_reward="action"``), on a random walk's transitions over the
whole map (dense spawns), by distance from the very sparse start. The streams are cached (about 800 MB).
"""

from __future__ import annotations

import argparse
import pickle
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from random_transitions import run_settings_module

import sb3_ar4e  # noqa: F401  (registers the envs)
from sb3_ar4e.curiosity.base import CuriosityModule
from sb3_ar4e.envs import VERY_SPARSE_SPAWN_POSITION

STACK = 4  # frames kept per state; a 1-frame module reads the last of them
BANDS = [(0, 150), (150, 400), (400, 800), (800, 5000)]  # map units from the very sparse start
ACTIONS = ("MOVE_FORWARD", "TURN_RIGHT", "TURN_LEFT", "NOOP")
Stream = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def collect(env_id: str, steps: int, seed: int) -> Stream:
    """A uniform random agent's transitions: stacked frames, rows of s_t and s_t+1, actions, positions after."""
    env = gym.make(env_id)
    rng = np.random.default_rng(seed)
    frames, observation_rows, next_rows, actions, positions = [], [], [], [], []
    frame, _ = env.reset(seed=seed)
    history = [np.zeros_like(frame)] * (STACK - 1) + [frame]
    frames.append(np.concatenate(history))
    try:
        for _ in range(steps):
            action = int(rng.integers(env.action_space.n))
            frame, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:  # the episode's last transition is left out: only whole stacks
                frame, _ = env.reset()
                history = [np.zeros_like(frame)] * (STACK - 1) + [frame]
                frames.append(np.concatenate(history))
                continue
            history = history[1:] + [frame]
            frames.append(np.concatenate(history))
            observation_rows.append(len(frames) - 2)
            next_rows.append(len(frames) - 1)
            actions.append(action)
            positions.append(info["position"])
    finally:
        env.close()
    return np.stack(frames), np.array(observation_rows), np.array(next_rows), np.array(actions), np.array(positions)


def transitions(stream: Stream, rows: slice | np.ndarray, stack: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s_t, a_t and s_t+1 of the stream's transitions at ``rows``, each state its last ``stack`` frames."""
    frames, observation_rows, next_rows, actions, _ = stream
    channels = slice(STACK - stack, STACK)
    return frames[observation_rows[rows], channels], actions[rows], frames[next_rows[rows], channels]


def errors(module: CuriosityModule, stream: Stream, stack: int) -> np.ndarray:
    """The module's prediction error on every transition of the stream, from its last ``stack`` frames."""
    parts = []
    with th.inference_mode():
        for i in range(0, len(stream[3]), 2000):
            encoded, action_tensor, next_encoded = module._encode_transitions(
                *transitions(stream, slice(i, i + 2000), stack)
            )
            parts.append(module.prediction_error(encoded, action_tensor, next_encoded).cpu().numpy())
    return np.concatenate(parts)


def trained_module(home: Stream, stack: int, seed: int) -> CuriosityModule:
    """An AR4E module trained on ``home`` in 160-transition rollouts, 2 epochs of batches of 40 each."""
    th.manual_seed(seed)
    module = run_settings_module(frames=stack)
    rng = np.random.default_rng(seed)
    for start in range(0, len(home[3]) - 159, 160):
        for _ in range(2):
            order = rng.permutation(np.arange(start, start + 160))
            for batch in np.split(order, 4):
                module.train_step(*transitions(home, batch, stack))
    module.eval()
    return module


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stacks", default="1,4", help="frames per state to compare, comma-separated")
    parser.add_argument("--seeds", default="0", help="module seeds, comma-separated")
    parser.add_argument("--home-steps", type=int, default=80_000, help="very sparse steps the modules train on")
    parser.add_argument("--map-steps", type=int, default=30_000, help="dense steps the modules are read on")
    parser.add_argument("--cache", type=Path, default=Path("/tmp/frame-stack-streams.pkl"))
    args = parser.parse_args()
    th.set_num_threads(1)
    if args.cache.is_file():
        home, walk = pickle.loads(args.cache.read_bytes())
    else:
        home = collect("sb3_ar4e/MyWayHome-VerySparse-v0", args.home_steps, seed=1)
        walk = collect("sb3_ar4e/MyWayHome-Dense-v0", args.map_steps, seed=2)
        args.cache.write_bytes(pickle.dumps((home, walk), protocol=4))
    near_start = np.linalg.norm(home[4] - VERY_SPARSE_SPAWN_POSITION, axis=1) < BANDS[0][1]
    print(f"training transitions within {BANDS[0][1]} units of the start: {near_start.mean():.2f}")
    distance = np.linalg.norm(walk[4] - VERY_SPARSE_SPAWN_POSITION, axis=1)
    far, near = distance >= BANDS[2][0], distance < BANDS[0][1]
    walk_actions = walk[3]
    print(
        "| frames | seed | inverse accuracy | "
        + " | ".join(f"{low}-{high} units" for low, high in BANDS)
        + " | "
        + " | ".join(f"{name} far/near" for name in ACTIONS)
        + " |"
    )
    print("|---|---|---|" + "---|" * (len(BANDS) + len(ACTIONS)))
    for stack in map(int, args.stacks.split(",")):
        for seed in map(int, args.seeds.split(",")):
            started = time.time()
            module = trained_module(home, stack, seed)
            home_errors = errors(module, home, stack)
            action_means = np.array([home_errors[home[3] == a].mean() for a in range(len(ACTIONS))])
            ratio = errors(module, walk, stack) / action_means[walk_actions]
            accuracy = module.loss(*transitions(home, slice(-2000, None), stack))["inverse_accuracy"]
            by_band = [ratio[(distance >= low) & (distance < high)].mean() for low, high in BANDS]
            by_action = [
                ratio[far & (walk_actions == a)].mean() / ratio[near & (walk_actions == a)].mean()
                for a in range(len(ACTIONS))
            ]
            print(
                f"| {stack} | {seed} | {accuracy:.2f} | "
                + " | ".join(f"{v:.2f}" for v in by_band + by_action)
                + f" |  ({time.time() - started:.0f} s)"
            )


if __name__ == "__main__":
    main()
