"""Training steps per second on MyWayHome: RecurrentA2C against RecurrentPPO and SB3's A2C, side by side.

Usage::

    python benchmarks/algo_throughput.py --seconds 10 --repeats 3 --n-envs 8

Every model is built first on its own ``make_my_way_home_vec_env`` (DummyVecEnv) and warmed up with one
rollout and update; then ``--repeats`` rounds train each model in turn (A B C A B C ...) for about
``--seconds``, so that load from other work on a shared machine hits all of them alike. A round times
whole rollouts plus their updates only: from the start of its first rollout to the start of the first
rollout after the time is up. The table gives the median round and the range, and the ratios of
RecurrentA2C's rate to the others', taken within each round (side by side), then the median.
On a small CPU shared with other jobs, torch's intra-op threads wait for each other at every parallel
op whenever a core is taken; ``--torch-threads 1`` then gives steadier (and higher) rates.

The models, each as a user would make it with ``n_steps=20``:

- RecurrentA2C("CnnLstmPolicy"): the paper's agent (universe head, LSTM 256, Adam 1e-4)
- RecurrentPPO("CnnLstmPolicy", n_epochs=1, batch_size=n_steps * n_envs): sb3-contrib's defaults otherwise
  (NatureCNN, separate actor and critic LSTMs of 256)
- A2C("CnnPolicy"): SB3's defaults otherwise (NatureCNN, no LSTM, RMSprop)
- RecurrentPPO-UH (only with ``--models``): RecurrentPPO as above on RecurrentA2C's network (universe head,
  one LSTM shared by linear heads), which leaves only the algorithms' and buffers' costs to compare
- RecurrentA2C-A3C (only with ``--models``): RecurrentA2C with ``batch_size=n_steps``, A3C's update rate (one
  Adam step per env's sequence, ``n_envs`` per rollout)
- RecurrentA2C-SIL (only with ``--models``): RecurrentA2C with ``sil_updates=2``, two self-imitation steps of
  twice the rollout after each update. Its buffer keeps a sequence only once its episode ends (525 steps on
  MyWayHome's timeouts), so give it ``--seconds`` of 30 or more, or it is timed before it replays anything
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch as th
from sb3_contrib import RecurrentPPO
from stable_baselines3 import A2C
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm
from stable_baselines3.common.vec_env import VecEnv

# the checkout beside this script first: an installed copy of sb3_ar4e may be another version
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sb3_ar4e import RecurrentA2C, UniverseHeadExtractor  # noqa: E402
from sb3_ar4e.envs import SETTINGS, make_my_way_home_vec_env  # noqa: E402

OURS = "RecurrentA2C"
#: the targets of issue 4: RecurrentA2C's rate over each baseline's
TARGET_RATIOS = {"RecurrentPPO": 8.0, "A2C": 0.5}
DEFAULT_MODELS = ("RecurrentA2C", "RecurrentPPO", "A2C")
#: RecurrentPPO policy_kwargs giving it RecurrentA2C's network (contrib detaches the critic's gradient)
SAME_NETWORK = dict(
    features_extractor_class=UniverseHeadExtractor, net_arch=[], shared_lstm=True, enable_critic_lstm=False
)


def build_models(n_steps: int, n_envs: int, device: str) -> dict[str, Callable[[VecEnv], OnPolicyAlgorithm]]:
    """Constructors of the compared models, by name.

    :param n_steps: steps per env in a rollout, for all of them
    :param n_envs: number of envs (RecurrentPPO's batch is the whole rollout)
    :param device: torch device
    :return: name -> function of the VecEnv that builds the model
    """
    return {
        OURS: lambda venv: RecurrentA2C("CnnLstmPolicy", venv, n_steps=n_steps, device=device),
        "RecurrentPPO": lambda venv: RecurrentPPO(
            "CnnLstmPolicy", venv, n_steps=n_steps, batch_size=n_steps * n_envs, n_epochs=1, device=device
        ),
        "A2C": lambda venv: A2C("CnnPolicy", venv, n_steps=n_steps, device=device),
        "RecurrentA2C-A3C": lambda venv: RecurrentA2C(
            "CnnLstmPolicy", venv, n_steps=n_steps, batch_size=n_steps, device=device
        ),
        "RecurrentA2C-SIL": lambda venv: RecurrentA2C(
            "CnnLstmPolicy", venv, n_steps=n_steps, sil_updates=2, device=device
        ),
        "RecurrentPPO-UH": lambda venv: RecurrentPPO(
            "CnnLstmPolicy",
            venv,
            n_steps=n_steps,
            batch_size=n_steps * n_envs,
            n_epochs=1,
            policy_kwargs=SAME_NETWORK,
            device=device,
        ),
    }


class RolloutTimer(BaseCallback):
    """Stops ``learn()`` at the first rollout start after ``seconds``, having timed whole rollouts and updates.

    :param seconds: wall time to train for
    """

    def __init__(self, seconds: float) -> None:
        super().__init__()
        self.seconds = seconds
        self.start_time: float | None = None
        self.start_steps = 0
        self.elapsed = 0.0
        self.steps = 0
        self.done = False

    def _on_rollout_start(self) -> None:
        now = time.perf_counter()
        if self.start_time is None:
            self.start_time, self.start_steps = now, self.model.num_timesteps
        elif now - self.start_time >= self.seconds:
            self.elapsed, self.steps = now - self.start_time, self.model.num_timesteps - self.start_steps
            self.done = True

    def _on_step(self) -> bool:
        return not self.done


def measure(model: OnPolicyAlgorithm, seconds: float, callback: BaseCallback | None = None) -> float:
    """Training steps per second (env steps summed over envs) over about ``seconds``.

    :param model: a model that has already learned (so its env is reset)
    :param seconds: wall time of the measurement
    :param callback: trained along, e.g. an ``AR4ECallback`` (its cost is part of the rate)
    :return: steps per second
    """
    timer = RolloutTimer(seconds)
    callbacks = CallbackList([callback, timer]) if callback is not None else timer
    model.learn(10**12, callback=callbacks, reset_num_timesteps=False, log_interval=None)  # type: ignore[arg-type]
    return timer.steps / timer.elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument(
        "--models", nargs="+", default=list(DEFAULT_MODELS), help="models to compare with RecurrentA2C, in order"
    )
    parser.add_argument("--seconds", type=float, default=10.0, help="training time per model and round")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved timing rounds")
    parser.add_argument("--n-envs", type=int, default=8)
    parser.add_argument("--n-steps", type=int, default=20, help="rollout length of every model")
    parser.add_argument("--setting", choices=SETTINGS, default="dense")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--torch-threads", type=int, default=None, help="torch threads (torch's default if unset)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.seconds <= 0 or args.repeats < 1 or args.n_envs < 1 or args.n_steps < 1:
        parser.error("--seconds, --repeats, --n-envs and --n-steps must be positive")
    builders = build_models(args.n_steps, args.n_envs, args.device)
    if set(args.models) - set(builders):
        parser.error(f"unknown models {sorted(set(args.models) - set(builders))}; choose from {list(builders)}")
    if args.torch_threads is not None:
        th.set_num_threads(args.torch_threads)

    venvs: list[VecEnv] = []
    try:
        models: dict[str, OnPolicyAlgorithm] = {}
        for name in dict.fromkeys([OURS, *args.models]):
            build = builders[name]
            venvs.append(make_my_way_home_vec_env(args.setting, n_envs=args.n_envs, seed=args.seed))
            models[name] = build(venvs[-1])
            models[name].learn(args.n_steps * args.n_envs)  # warm-up: reset, one rollout, one update
        rates: dict[str, list[float]] = {name: [] for name in models}
        for round_index in range(args.repeats):
            for name, model in models.items():
                rates[name].append(measure(model, args.seconds))
                print(f"  round {round_index + 1}: {name:<15} {rates[name][-1]:8.1f} steps/s", flush=True)
    finally:
        for venv in venvs:
            venv.close()

    print(
        f"\nMyWayHome-{args.setting}, {args.n_envs} envs (DummyVecEnv), n_steps {args.n_steps}, device "
        f"{args.device}, {th.get_num_threads()} torch threads, {args.repeats} rounds of ~{args.seconds:g} s"
    )
    print(f"| {'algorithm':<15} | {'median steps/s':>14} | {'range':>13} | {OURS + ' / this':>19} | {'target':>6} |")
    print(f"|{'-' * 17}|{'-' * 16}|{'-' * 15}|{'-' * 21}|{'-' * 8}|")
    ours = np.array(rates[OURS])
    for name, samples in rates.items():
        spread = f"{min(samples):.1f}-{max(samples):.1f}"
        ratio = np.median(ours / np.array(samples))
        target = f">= {TARGET_RATIOS[name]:g}" if name in TARGET_RATIOS else ""
        print(f"| {name:<15} | {np.median(samples):>14.1f} | {spread:>13} | {ratio:>19.2f} | {target:>6} |")


if __name__ == "__main__":
    main()
