"""``python -m sb3_ar4e.zoo train|enjoy|hyperparams``: rl-zoo3's own commands, with RecurrentA2C registered,
the shipped hyper-parameter files as the default ``--conf-file`` and ``--optimize`` over curiosity."""

from __future__ import annotations

import argparse
import functools
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rl_zoo3.enjoy
import rl_zoo3.train
from stable_baselines3.common.vec_env import VecEnv

import sb3_ar4e
from sb3_ar4e.callback import find_reward_wrapper
from sb3_ar4e.zoo.hyperparameter_files import HYPERPARAMS_METHODS, hyperparams_path
from sb3_ar4e.zoo.registration import register_algorithms
from sb3_ar4e.zoo.tuning import CuriosityExperimentManager

COMMANDS = ("train", "enjoy", "hyperparams")
PACKAGE_DIR = Path(sb3_ar4e.__file__).resolve().parent
USAGE = """python -m sb3_ar4e.zoo train [--curiosity {ar4e,icm,none}] [--tune {curiosity,all}] <rl_zoo3.train arguments>
       python -m sb3_ar4e.zoo enjoy <rl_zoo3.enjoy arguments>
       python -m sb3_ar4e.zoo hyperparams [--algo ALGO] [--curiosity {ar4e,icm,none}]"""


def _our_options(command: str) -> argparse.ArgumentParser:
    """The options this entry point adds to ``command``; everything else goes to the zoo's command."""
    parser = argparse.ArgumentParser(prog=f"python -m sb3_ar4e.zoo {command}", add_help=False)
    parser.add_argument("--algo", default="ppo", help="the zoo's algorithm (default ppo)")
    if command == "enjoy":
        return parser
    parser.add_argument(
        "--curiosity",
        choices=HYPERPARAMS_METHODS,
        default="ar4e",
        help="which shipped hyper-parameter file is the default --conf-file (default ar4e)",
    )
    if command == "train":
        parser.add_argument(
            "--tune",
            choices=("curiosity", "all"),
            default="curiosity",
            help="with -optimize: draw the curiosity values only (default), or the algorithm's too",
        )
        parser.add_argument("-conf", "--conf-file", help="the zoo's hyper-parameter file (default: the shipped one)")
    return parser


def _watching_env(*args: Any, **kwargs: Any) -> VecEnv:
    """rl-zoo3's test env, whose rebuilt curiosity wrapper pays the game's reward only: its module is untrained,
    and enjoy's "Episode Reward" is then the agent's score."""
    env = _zoo_test_env(*args, **kwargs)
    try:
        wrapper = find_reward_wrapper(env)
    except ValueError:  # trained without curiosity
        return env
    wrapper.extrinsic_only, wrapper.record_transitions = True, False
    return env


_zoo_test_env = rl_zoo3.enjoy.create_test_env


def _raised_by_plugin(error: BaseException) -> bool:
    """Whether an error was raised inside sb3_ar4e (a bad value in a hyper-parameter file), not in the zoo."""
    frames = traceback.extract_tb(error.__traceback__)
    return bool(frames) and Path(frames[-1].filename).resolve().is_relative_to(PACKAGE_DIR)


def main(argv: Sequence[str] | None = None) -> int:
    """Run a zoo command; errors of the plugin (an unknown curiosity method, a non-image env) print one line.

    :param argv: the command and its arguments; default ``sys.argv[1:]``
    :return: the exit status
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in COMMANDS:
        print(f"usage: {USAGE}", file=sys.stderr if argv and argv[0] not in ("-h", "--help") else sys.stdout)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    command, arguments = argv[0], argv[1:]
    parser = _our_options(command)
    ours, rest = parser.parse_known_args(arguments)
    prog = f"python -m sb3_ar4e.zoo {command}"
    if "-h" in rest or "--help" in rest:  # ours first, then the zoo's own
        print(parser.format_help().replace("usage:", "sb3_ar4e.zoo options:", 1))
    register_algorithms()
    saved_argv, saved_manager, saved_test_env = sys.argv, rl_zoo3.train.ExperimentManager, rl_zoo3.enjoy.create_test_env
    try:
        if command == "hyperparams":
            if rest:
                parser.error(f"unrecognized arguments: {' '.join(rest)}")
            print(hyperparams_path(ours.algo, ours.curiosity))
            return 0
        zoo_arguments = ["--algo", ours.algo, *rest]
        if command == "train":
            conf_file = ours.conf_file or hyperparams_path(ours.algo, ours.curiosity)
            zoo_arguments += ["--conf-file", str(conf_file)]
            rl_zoo3.train.ExperimentManager = functools.partial(
                CuriosityExperimentManager, tune_algorithm=ours.tune == "all"
            )
            sys.argv = [prog, *zoo_arguments]
            rl_zoo3.train.train()
        else:
            zoo_arguments.append("--no-render")  # the engines run headless: there is no window to render into
            rl_zoo3.enjoy.create_test_env = _watching_env
            sys.argv = [prog, *zoo_arguments]
            rl_zoo3.enjoy.enjoy()
    except (ValueError, TypeError, KeyError) as error:
        if not _raised_by_plugin(error):
            raise
        print(f"{prog}: error: {error}", file=sys.stderr)
        return 2
    finally:
        sys.argv, rl_zoo3.train.ExperimentManager, rl_zoo3.enjoy.create_test_env = (
            saved_argv,
            saved_manager,
            saved_test_env,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
