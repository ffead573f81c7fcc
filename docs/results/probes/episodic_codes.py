"""How coarse each episodic-novelty code is: distinct codes in 300 steps of sparse MyWayHome for an agent that
turns in place, a random one and a mostly-forward one (an untrained AR4E module gives phi).

    python docs/results/probes/episodic_codes.py

A useful code gives a spin few codes (its views repeat) and a moving agent many.
"""

from __future__ import annotations

import numpy as np
import torch as th

from sb3_ar4e import AR4EModule
from sb3_ar4e.curiosity.novelty import EpisodicNovelty
from sb3_ar4e.envs import MyWayHomeEnv

CODES: dict[str, EpisodicNovelty] = {
    "frame 4x4, 4 levels (default)": EpisodicNovelty("frame"),
    "frame 6x6, 8 levels": EpisodicNovelty("frame", frame_size=(6, 6), levels=8),
    "phi, 16 bits": EpisodicNovelty("phi", bits=16),
    "phi, 8 bits": EpisodicNovelty("phi", bits=8),
}
#: action probabilities (forward, right, left, no-op) of each policy
POLICIES: dict[str, list[float]] = {
    "turn in place": [0.0, 0.0, 1.0, 0.0],
    "random": [0.25, 0.25, 0.25, 0.25],
    "mostly forward": [0.7, 0.1, 0.1, 0.1],
}


def main() -> None:
    th.manual_seed(0)
    rng = np.random.default_rng(0)
    env = MyWayHomeEnv("sparse")
    try:
        module = AR4EModule(env.observation_space, env.action_space, noop_action=3)
        for policy, probabilities in POLICIES.items():
            frames = [env.reset(seed=1)[0]]
            for _ in range(300):
                frames.append(env.step(int(rng.choice(4, p=probabilities)))[0])
            frames = np.stack(frames)
            with th.no_grad():
                phi = module.features(module.encode_observations(frames)).numpy()
            counts = {name: len(set(code.codes(phi, frames))) for name, code in CODES.items()}
            print(f"{policy:15s} " + ", ".join(f"{name}: {count}" for name, count in counts.items()))
    finally:
        env.close()


if __name__ == "__main__":
    main()
