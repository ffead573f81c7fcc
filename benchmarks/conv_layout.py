"""What channels-last conv weights bring: training steps/s of ``train``'s default setup, side by side.

Usage::

    python benchmarks/conv_layout.py --seconds 30 --repeats 4 --methods ar4e none

Every network the library trains (the policy, the curiosity module, the reachability network, RND) keeps
its conv weights channels-last (:func:`sb3_ar4e.networks.to_channels_last`), so that oneDNN runs the convs
channels-last on CPU. For each method this builds two copies of a ``train`` run's model under its default
preset (``--preset search``) on MyWayHome, converts every network of the second back to the
contiguous (NCHW) layout, and trains them in interleaved rounds (A B A B ...) so that load from other work
hits both alike. The table gives the median rate of each and the median of the ratios taken within each
round. The setting is very sparse by default because a find changes the cost: once a copy has a rewarded
episode, self-imitation replays it at every update (2.4x the time per step); each round prints the
transitions each copy's replay buffer holds, and a ratio is only a layout's when both are 0.
A first part times one forward and backward pass of the universe head alone, alternating the two layouts
pass by pass.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import torch as th
from torch import nn

# the checkout's own package first, even where another copy is installed: the layouts compared are its code's
sys.path[:0] = [str(Path(__file__).resolve().parents[1]), str(Path(__file__).resolve().parent)]

from algo_throughput import measure  # noqa: E402

from sb3_ar4e.experiments.builders import (  # noqa: E402
    make_curiosity_callback,
    make_curiosity_module,
    make_env,
    make_model,
    make_training_env,
)
from sb3_ar4e.experiments.config import TrainConfig  # noqa: E402
from sb3_ar4e.networks import UniverseHead, to_channels_last  # noqa: E402

LAYOUTS = ("channels_last", "contiguous")


def novelty_networks(env: object) -> list[nn.Module]:
    """The networks of the env's episodic factor (reachability, RND), once built by a first rollout.

    :param env: the training env (an ``AR4ERewardWrapper`` or the bare VecEnv)
    :return: the networks, possibly none
    """
    factor = getattr(env, "episodic_novelty", None)
    parts = [factor, getattr(factor, "episodic", None), getattr(factor, "lifelong", None)]
    names = ("network", "predictor", "target")
    return [getattr(part, name) for part in parts for name in names if isinstance(getattr(part, name, None), nn.Module)]


def head_pass_ratio(batch_sizes: list[int], passes: int) -> dict[int, tuple[float, float]]:
    """Median time of one forward and backward pass of the universe head in each layout, alternating.

    :param batch_sizes: images per pass
    :param passes: timed passes per layout and batch size
    :return: batch size -> (channels-last ms, contiguous ms)
    """
    channels_last = to_channels_last(UniverseHead(1, 42, 42))
    contiguous = UniverseHead(1, 42, 42)
    contiguous.load_state_dict(channels_last.state_dict())
    times: dict[int, tuple[float, float]] = {}
    for batch in batch_sizes:
        images = th.rand(batch, 1, 42, 42)
        samples: dict[nn.Module, list[float]] = {channels_last: [], contiguous: []}
        for index in range(passes + 3):
            for head in samples:
                start = time.perf_counter()
                head(images).sum().backward()
                if index >= 3:  # the first passes warm oneDNN's kernels up
                    samples[head].append(1e3 * (time.perf_counter() - start))
        times[batch] = (statistics.median(samples[channels_last]), statistics.median(samples[contiguous]))
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=30.0, help="training time per copy and round")
    parser.add_argument("--repeats", type=int, default=4, help="interleaved timing rounds")
    parser.add_argument("--methods", nargs="+", default=["ar4e", "none"], choices=["ar4e", "icm", "none"])
    parser.add_argument("--setting", default="very_sparse", help="MyWayHome setting (see the docstring)")
    parser.add_argument("--passes", type=int, default=40, help="timed universe-head passes per layout")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.seconds <= 0 or args.repeats < 1 or args.passes < 1:
        parser.error("--seconds, --repeats and --passes must be positive")
    th.set_num_threads(1)

    print("Universe head, one forward and backward pass, 1 torch thread (median ms):")
    print("| batch | channels-last | contiguous | ratio |\n|---|---|---|---|")
    for batch, (last, plain) in head_pass_ratio([8, 40, 160], args.passes).items():
        print(f"| {batch} | {last:.2f} | {plain:.2f} | {last / plain:.2f} |")

    rows = []
    for method in args.methods:
        config = TrainConfig.from_preset(None, setting=args.setting, seed=args.seed, method=method).resolved()
        th.set_num_threads(config.torch_threads)
        copies = {}
        try:
            for layout in LAYOUTS:
                venv = make_env(config, seed=args.seed)
                module = make_curiosity_module(config, venv)
                env = make_training_env(config, venv, module)
                model = make_model(config, env, module)
                callback = make_curiosity_callback(config, module)
                copies[layout] = (model, callback, env)
                measure(model, 5, callback)  # warm-up: builds the episodic factor's networks
                networks = [model.policy, *([module] if module is not None else []), *novelty_networks(env)]
                if layout == "contiguous":
                    for network in networks:
                        network.to(memory_format=th.contiguous_format)
            rates: dict[str, list[float]] = {layout: [] for layout in LAYOUTS}
            for round_index in range(args.repeats):
                for layout, (model, callback, _) in copies.items():
                    rates[layout].append(measure(model, args.seconds, callback))
                print(
                    f"  {method} round {round_index + 1}: "
                    + ", ".join(f"{layout} {rates[layout][-1]:.1f}" for layout in LAYOUTS)
                    + " steps/s; replayed transitions "
                    + ", ".join(
                        str(len(getattr(model, "self_imitation", None) or ())) for model, _, _ in copies.values()
                    ),
                    flush=True,
                )
        finally:
            for _, _, env in copies.values():
                env.close()
        ratios = [last / plain for last, plain in zip(rates["channels_last"], rates["contiguous"], strict=True)]
        rows.append((method, *(statistics.median(rates[layout]) for layout in LAYOUTS), statistics.median(ratios)))

    print(f"\nTraining under train's default preset on {args.setting}, {args.repeats} rounds of ~{args.seconds:g} s:")
    print("| method | channels-last steps/s | contiguous steps/s | ratio (median of rounds) |\n|---|---|---|---|")
    for method, last, plain, ratio in rows:
        print(f"| {method} | {last:.1f} | {plain:.1f} | {ratio:.3f} |")


if __name__ == "__main__":
    main()
