"""Agent steps per second of MyWayHome under DummyVecEnv, ThreadedVecEnv and SubprocVecEnv, random actions.

Usage::

    python benchmarks/env_throughput.py --steps 8000 --n-envs 1 4 8

Every configuration is built first and kept open; then ``--repeats`` rounds time each configuration
in turn (``--steps`` agent steps per round), so that load from other work on a shared machine hits
all configurations alike; the table gives the median round and the range. Only ``VecEnv.step``
calls are timed, after an untimed reset and warm-up. An agent step is one action repeated
``--frame-skip`` tics; with ``n`` envs one ``step`` call makes ``n`` agent steps. Episode
auto-resets inside the timed loop are counted, as they are in training.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

# the checkout beside this script first: an installed copy of sb3_ar4e may be another version
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sb3_ar4e import ThreadedVecEnv  # noqa: E402
from sb3_ar4e.envs import SETTINGS, make_my_way_home_vec_env  # noqa: E402

VEC_ENV_CLASSES: dict[str, type[DummyVecEnv] | type[SubprocVecEnv]] = {
    "DummyVecEnv": DummyVecEnv,
    "ThreadedVecEnv": ThreadedVecEnv,
    "SubprocVecEnv": SubprocVecEnv,
}


def measure(venv: VecEnv, total_steps: int, warmup_calls: int, seed: int) -> float:
    """Agent steps per second of random actions.

    :param venv: the vectorised env, already built
    :param total_steps: agent steps to time (summed over envs)
    :param warmup_calls: untimed ``step`` calls first
    :param seed: seed of the random actions
    """
    rng = np.random.default_rng(seed)
    n_actions = int(venv.action_space.n)
    calls = max(1, total_steps // venv.num_envs)
    actions = rng.integers(n_actions, size=(warmup_calls + calls, venv.num_envs))
    venv.reset()
    for row in actions[:warmup_calls]:
        venv.step(row)
    start = time.perf_counter()
    for row in actions[warmup_calls:]:
        venv.step(row)
    elapsed = time.perf_counter() - start
    return calls * venv.num_envs / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=4000, help="timed agent steps per configuration and round")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved timing rounds")
    parser.add_argument("--n-envs", type=int, nargs="+", default=[1, 4, 8], help="numbers of envs to try")
    parser.add_argument("--vec-env", nargs="+", choices=list(VEC_ENV_CLASSES), default=list(VEC_ENV_CLASSES))
    parser.add_argument("--setting", choices=SETTINGS, default="dense")
    parser.add_argument("--frame-skip", type=int, default=4)
    parser.add_argument("--screen-resolution", default="RES_160X120")
    parser.add_argument("--warmup", type=int, default=20, help="untimed step calls before timing")
    parser.add_argument("--start-method", default=None, help="SubprocVecEnv start method (SB3's default if unset)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    if args.steps < 1 or args.repeats < 1:
        parser.error("--steps and --repeats must be positive")

    env_kwargs = {"frame_skip": args.frame_skip, "screen_resolution": args.screen_resolution}
    configurations: dict[tuple[str, int], VecEnv] = {}
    try:
        for vec_env_name in args.vec_env:
            for n_envs in args.n_envs:
                vec_env_kwargs = {"start_method": args.start_method} if vec_env_name == "SubprocVecEnv" else None
                configurations[(vec_env_name, n_envs)] = make_my_way_home_vec_env(
                    args.setting,
                    n_envs=n_envs,
                    seed=args.seed,
                    vec_env_cls=VEC_ENV_CLASSES[vec_env_name],
                    env_kwargs=env_kwargs,
                    vec_env_kwargs=vec_env_kwargs,
                )
        rates: dict[tuple[str, int], list[float]] = {key: [] for key in configurations}
        for round_index in range(args.repeats):
            for (vec_env_name, n_envs), venv in configurations.items():
                rate = measure(venv, args.steps, args.warmup, args.seed + round_index)
                rates[(vec_env_name, n_envs)].append(rate)
                print(
                    f"  round {round_index + 1}: {vec_env_name:<14} n_envs={n_envs:<2} {rate:8.0f} steps/s", flush=True
                )
    finally:
        for venv in configurations.values():
            venv.close()

    print(
        f"\nMyWayHome-{args.setting}, {args.screen_resolution}, frame skip {args.frame_skip}, "
        f"{args.repeats} rounds of {args.steps} timed agent steps"
    )
    print(f"| {'vec env':<14} | {'n_envs':>6} | {'median steps/s':>14} | {'range':>11} |")
    print(f"|{'-' * 16}|{'-' * 8}|{'-' * 16}|{'-' * 13}|")
    for (vec_env_name, n_envs), samples in rates.items():
        spread = f"{min(samples):.0f}-{max(samples):.0f}"
        print(f"| {vec_env_name:<14} | {n_envs:>6} | {np.median(samples):>14.0f} | {spread:>11} |")


if __name__ == "__main__":
    main()
