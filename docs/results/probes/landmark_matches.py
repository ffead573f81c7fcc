"""Does a run's landmark memory (``lifelong_novelty=true`` with reachability) know the places the run has been?
A random walk from the very sparse start meets states; for each, the checkpoint's reachability network gives
its highest similarity to any landmark: below the threshold it would become a new landmark, paid as never
visited. Reported by the walk's distance from the start, where the run spent most of its steps.

    python docs/results/probes/landmark_matches.py \
        /work/runs/ar4e-vsparse-search-landmarks-s0/checkpoints/step-0000170720/novelty.pt
"""

from __future__ import annotations

import argparse

import numpy as np
import torch as th

from sb3_ar4e.curiosity.reachability import EpisodicReachability
from sb3_ar4e.envs import make_my_way_home_vec_env
from sb3_ar4e.experiments.coverage import DEFAULT_CELL_SIZE


def random_walk(setting: str, n_envs: int, steps: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Frames (N, C, H, W) and positions (N, 2) of uniformly random steps from the setting's start."""
    venv = make_my_way_home_vec_env(setting, n_envs=n_envs, seed=seed)
    rng = np.random.default_rng(seed)
    frames, positions = [], []
    try:
        venv.reset()
        for _ in range(steps):
            observations, _, _, infos = venv.step(rng.integers(0, venv.action_space.n, n_envs))
            frames.append(observations)
            positions.append([info["position"] for info in infos])
    finally:
        venv.close()
    return np.concatenate(frames), np.asarray(positions, dtype=np.float64).reshape(-1, 2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("novelty", help="a checkpoint's novelty.pt")
    parser.add_argument("--setting", default="very_sparse")
    parser.add_argument("--steps", type=int, default=400, help="random steps of each of 8 envs")
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args()
    th.set_num_threads(1)
    novelty = EpisodicReachability(lifelong=True, landmark_start_updates=0)
    novelty.set_state(th.load(args.novelty, weights_only=False))
    landmarks, network = novelty.landmarks, novelty.network
    frames, positions = random_walk(args.setting, 8, args.steps, args.seed)
    with th.no_grad():
        states = network.state_side(network.embedding(th.as_tensor(frames, dtype=th.float32) / 255.0))
    similarity = np.concatenate([landmarks.similarity(network, part[:, None, :]) for part in states.split(256)])
    best, visits = similarity.max(axis=1), landmarks.counts[similarity.argmax(axis=1)]
    cells = np.linalg.norm(positions - positions[0], axis=1) / DEFAULT_CELL_SIZE
    print(f"{len(landmarks)} landmarks, {landmarks.counts[: len(landmarks)].sum()} visits; {len(best)} walk states")
    for low, high in ((0, 2), (2, 5), (5, 10), (10, 1000)):
        rows = (cells >= low) & (cells < high)
        if rows.any():
            print(
                f"  {low}-{high} cells from the start: {rows.sum():5d} states, judged new "
                f"{np.mean(best[rows] < landmarks.novelty_threshold):.2f}, similarity median "
                f"{np.median(best[rows]):.2f}, the nearest landmark's visits median {np.median(visits[rows]):.0f}"
            )


if __name__ == "__main__":
    main()
