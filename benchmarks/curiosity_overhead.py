"""What curiosity costs: every comparison of the performance issue, side by side, in one run.

Usage::

    python benchmarks/curiosity_overhead.py --seconds 8 --repeats 3 --json benchmarks/results.json

Rows, each timed in interleaved rounds (A B A B ...) so that load from other work hits them alike; the
table gives medians over rounds and ratios taken within each round, then their median:

- training steps/s of RecurrentA2C + AR4E, RecurrentA2C alone, and the env alone (random actions), on
  MyWayHome with ``--n-envs`` envs in a DummyVecEnv, and the same with the envs in a ThreadedVecEnv
  ("threaded"), the module trained in a second thread (AR4ECallback's ``train_in_background``) or both,
  and with A3C's module update rate per env step (8 updates of 40 transitions per rollout);
- the curiosity module's cost per transition of one rollout (``n_steps`` x ``n_envs`` real frames):
  per-step rewards plus one training pass, for AR4E and ICM, each on the optimised path (encodings reused
  across steps, each distinct frame encoded once in training) and on the plain one (every transition's
  s_t and s_t+1 encoded from scratch), so the table also shows what the optimisations bring;
- bytes the wrapper keeps per recorded transition against two float32 copies of every frame.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch as th
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

# the checkout beside this script first: an installed copy of sb3_ar4e may be another version
sys.path[:0] = [str(Path(__file__).resolve().parents[1]), str(Path(__file__).resolve().parent)]

from algo_throughput import measure as training_rate  # noqa: E402

from sb3_ar4e import (  # noqa: E402
    AR4ECallback,
    AR4EModule,
    AR4ERewardWrapper,
    CuriosityModule,
    ICMModule,
    RecurrentA2C,
    ThreadedVecEnv,
)
from sb3_ar4e.curiosity.stream import IntrinsicRewardStream  # noqa: E402
from sb3_ar4e.envs import make_my_way_home_vec_env  # noqa: E402
from sb3_ar4e.transitions import Transitions  # noqa: E402

#: A3C's module update rate per env step: 8 updates of 40 transitions per 8 x 20-step rollout
A3C_MODULE_UPDATES = {"n_epochs": 2, "batch_size": 40}
#: training rows: (name, ThreadedVecEnv, AR4ECallback's keyword arguments; None: no curiosity)
TRAINING_ROWS: list[tuple[str, bool, dict | None]] = [
    ("RecurrentA2C + AR4E", False, {}),
    ("RecurrentA2C + AR4E, threaded", True, {}),
    ("RecurrentA2C + AR4E, background", False, {"train_in_background": True}),
    ("RecurrentA2C + AR4E, both", True, {"train_in_background": True}),
    ("RecurrentA2C + AR4E, 8 module updates", False, A3C_MODULE_UPDATES),
    ("RecurrentA2C + AR4E, background, 8 module updates", False, {"train_in_background": True, **A3C_MODULE_UPDATES}),
    ("RecurrentA2C", False, None),
    ("RecurrentA2C, threaded", True, None),
]
#: env-only rows: (name, ThreadedVecEnv)
ENV_ROWS = [("env only", False), ("env only, threaded", True)]
#: (numerator, denominator, target) of the performance issues' ratios
TARGETS = [
    ("RecurrentA2C + AR4E", "RecurrentA2C", ""),
    ("RecurrentA2C + AR4E", "env only", ""),
    ("RecurrentA2C + AR4E, both", "RecurrentA2C", ">= 0.8"),
    ("RecurrentA2C + AR4E, both", "env only", ">= 0.45"),
    ("RecurrentA2C + AR4E, both", "RecurrentA2C + AR4E", ">= 2"),
    ("RecurrentA2C + AR4E, threaded", "RecurrentA2C + AR4E", ""),
    ("RecurrentA2C + AR4E, background", "RecurrentA2C + AR4E", ""),
    ("RecurrentA2C + AR4E, 8 module updates", "RecurrentA2C + AR4E", ""),
    ("RecurrentA2C + AR4E, background, 8 module updates", "RecurrentA2C + AR4E, background", ""),
    ("AR4E module", "ICM module", "<= 1.6"),
    ("AR4E module", "AR4E module, plain", ""),
    ("ICM module", "ICM module, plain", ""),
]


def env_only_rate(venv, seconds: float) -> float:
    """Agent steps/s of random actions.

    :param venv: a reset VecEnv
    :param seconds: wall time to step for
    """
    rng = np.random.default_rng(0)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        venv.step(rng.integers(0, venv.action_space.n, venv.num_envs))
        steps += venv.num_envs
    return steps / (time.perf_counter() - start)


def record_rollout(n_steps: int, n_envs: int, seed: int) -> tuple[list[tuple], Transitions]:
    """A random-policy rollout of real frames: per step (s_t, a_t, s_t+1, new obs, done rows), and the
    recorded transitions."""
    venv = make_my_way_home_vec_env("dense", n_envs=n_envs, seed=seed)
    env = AR4ERewardWrapper(venv)
    rng = np.random.default_rng(seed)
    observations, steps = env.reset(), []
    for _ in range(n_steps):
        actions = rng.integers(0, 4, n_envs)
        new_observations, _, dones, infos = env.step(actions)
        next_observations = new_observations.copy()
        done_rows = np.flatnonzero(dones)
        for i in done_rows:
            next_observations[i] = infos[i]["terminal_observation"]
        steps.append((observations, actions, next_observations, new_observations, done_rows))
        observations = new_observations
    venv.close()
    return steps, env.pop_transitions()


def module_cost(module: CuriosityModule, steps: list[tuple], transitions: Transitions, plain: bool) -> float:
    """Seconds per transition of a rollout's rewards plus one training pass on it.

    :param module: the curiosity module
    :param steps: the rollout's steps, from :func:`record_rollout`
    :param transitions: the same rollout's recorded transitions
    :param plain: encode s_t and s_t+1 of every transition from scratch, for rewards and training
    """
    start = time.perf_counter()
    stream = IntrinsicRewardStream(module)
    for observations, actions, next_observations, new_observations, done_rows in steps:
        if plain:
            module.intrinsic_reward(observations, actions, next_observations)
        else:
            stream.step(observations, actions, next_observations, new_observations, done_rows)
    if plain:
        module.train_step(*transitions.batch())
    else:
        module.train_step_on_frames(*transitions.frame_batch())
    return (time.perf_counter() - start) / len(transitions)


def interleave(rows: dict[str, Callable[[], float]], repeats: int) -> dict[str, list[float]]:
    """Run every row once per round, rounds in turn.

    :param rows: name -> one measurement
    :param repeats: rounds
    """
    samples: dict[str, list[float]] = {name: [] for name in rows}
    for round_index in range(repeats):
        for name, run in rows.items():
            samples[name].append(run())
            print(f"  round {round_index + 1}: {name:<34} {samples[name][-1]:.6g}", flush=True)
    return samples


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=8.0, help="training time per row and round")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved rounds")
    parser.add_argument("--n-envs", type=int, default=8)
    parser.add_argument("--n-steps", type=int, default=20, help="rollout length")
    parser.add_argument("--torch-threads", type=int, default=None, help="torch threads (torch's default if unset)")
    parser.add_argument("--json", type=Path, default=None, help="also write the table there")
    args = parser.parse_args()
    if args.torch_threads is not None:
        th.set_num_threads(args.torch_threads)

    def venv(threaded: bool) -> VecEnv:
        vec_env_cls = ThreadedVecEnv if threaded else DummyVecEnv
        venvs.append(make_my_way_home_vec_env("dense", n_envs=args.n_envs, seed=len(venvs), vec_env_cls=vec_env_cls))
        return venvs[-1]

    venvs: list[VecEnv] = []
    try:
        rows: dict[str, Callable[[], float]] = {}
        for name, threaded, callback_kwargs in TRAINING_ROWS:
            curious = callback_kwargs is not None
            env = AR4ERewardWrapper(venv(threaded)) if curious else venv(threaded)
            model = RecurrentA2C("CnnLstmPolicy", env, n_steps=args.n_steps, device="cpu")
            callback = AR4ECallback(**callback_kwargs) if curious else None
            model.learn(args.n_steps * args.n_envs, callback=callback)  # warm-up: reset, one rollout, one update
            rows[name] = lambda m=model, c=callback: training_rate(m, args.seconds, callback=c)
        for name, threaded in ENV_ROWS:
            env = venv(threaded)
            env.reset()
            rows[name] = lambda e=env: env_only_rate(e, args.seconds)
        rates = interleave(rows, args.repeats)
    finally:
        for env in venvs:
            env.close()

    steps, transitions = record_rollout(args.n_steps, args.n_envs, seed=0)
    space, actions = venvs[0].observation_space, venvs[0].action_space  # closed, but the spaces stay
    modules = {"AR4E": AR4EModule(space, actions, noop_action=3), "ICM": ICMModule(space, actions)}
    costs = interleave(
        {
            f"{name} module{', plain' if plain else ''}": (
                lambda m=module, p=plain: module_cost(m, steps, transitions, p)
            )
            for plain in (False, True)
            for name, module in modules.items()
        },
        args.repeats * 3,
    )
    stored = transitions.frames.nbytes + transitions.actions.nbytes
    two_float_copies = 2 * len(transitions) * int(np.prod(space.shape)) * 4
    report(args, rates, costs, stored / len(transitions), two_float_copies / len(transitions))


def report(args, rates, costs, stored_bytes: float, float_bytes: float) -> None:
    """Print the table and the ratios; write them as JSON when asked."""
    samples = {**rates, **costs}
    print(
        f"\nMyWayHome-dense, {args.n_envs} envs (DummyVecEnv), n_steps {args.n_steps}, "
        f"{th.get_num_threads()} torch threads, {args.repeats} rounds"
    )
    print("| row | median | unit |\n|---|---|---|")
    for name, values in rates.items():
        print(f"| {name} | {np.median(values):.0f} | steps/s |")
    for name, values in costs.items():
        print(f"| {name} | {np.median(values) * 1e3:.3f} | ms per transition (rewards + training) |")
    print(f"| recorded transition | {stored_bytes:.0f} | bytes (two float32 copies: {float_bytes:.0f}) |")
    print("\n| ratio | median | target |\n|---|---|---|")
    ratios = {}
    for top, bottom, target in TARGETS:
        ratio = float(np.median(np.array(samples[top]) / np.array(samples[bottom])))
        ratios[f"{top} / {bottom}"] = {"median": ratio, "target": target}
        print(f"| {top} / {bottom} | {ratio:.2f} | {target} |")
    if args.json is not None:
        table = {name: {"median": float(np.median(v)), "samples": list(map(float, v))} for name, v in samples.items()}
        result = {
            "setup": {"n_envs": args.n_envs, "n_steps": args.n_steps, "torch_threads": th.get_num_threads()},
            "rows": table,
            "ratios": ratios,
            "bytes_per_transition": {"recorded": stored_bytes, "two_float32_copies": float_bytes},
        }
        args.json.write_text(json.dumps(result, indent=2))
        print(f"\nwritten to {args.json}")


if __name__ == "__main__":
    main()
