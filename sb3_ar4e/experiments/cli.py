"""``python -m sb3_ar4e``: the train, evaluate and plot commands over :mod:`sb3_ar4e.experiments`."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import sb3_ar4e
from sb3_ar4e.curiosity import LOSS_ROWS
from sb3_ar4e.envs import SETTINGS, EngineError
from sb3_ar4e.experiments.config import ConfigMismatchError, TrainConfig
from sb3_ar4e.experiments.evaluate import evaluate_run
from sb3_ar4e.experiments.fields import ALGORITHMS, METHODS, TASKS, canonical_loss_row
from sb3_ar4e.experiments.plotting import PLOT_KINDS, plot_runs
from sb3_ar4e.experiments.presets import DEFAULT_PRESET, PRESETS, default_preset, with_preset
from sb3_ar4e.experiments.progress import PROGRESS_MODES
from sb3_ar4e.experiments.run_dir import RunDirError, RunPaths, read_run_config
from sb3_ar4e.experiments.signals import sigterm_as_interrupt
from sb3_ar4e.experiments.train import default_run_dir, train

DEFAULTS = TrainConfig()
EPILOG = """examples:
  python -m sb3_ar4e train --method ar4e --setting dense --timesteps 20000
  python -m sb3_ar4e evaluate runs/ar4e-dense-s0 --episodes 100 --setting sparse
  python -m sb3_ar4e plot runs/*-dense-* --out plots/

Each train run writes runs/<method>-<setting>-s<seed>/: config.json, episodes.csv,
positions.csv, checkpoints/ and tensorboard/ (tensorboard --logdir runs)."""


def _setting(value: str) -> str:
    return value.strip().lower().replace("-", "_")


def _loss_row(value: str) -> str:
    try:
        return canonical_loss_row(value)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _assignment(value: str) -> tuple[str, Any]:
    name, sep, raw = value.partition("=")
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    if not sep or name not in fields:
        raise argparse.ArgumentTypeError(f"expected FIELD=VALUE with FIELD one of: {', '.join(sorted(fields))}")
    try:
        return name, json.loads(raw)
    except json.JSONDecodeError:
        return name, raw  # a bare string, e.g. device=cuda:1


def _default(name: str) -> str:
    return f"(default: {getattr(DEFAULTS, name)})"


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    """The TrainConfig options shared by ``train`` (and later commands that launch runs).

    Every option defaults to None so that ``--resume`` can tell the options given from the run's own.

    :param parser: the (sub)parser to add them to
    """
    what = parser.add_argument_group("what to train")
    what.add_argument("--method", choices=METHODS, help=f"curiosity module; none = the A3C row {_default('method')}")
    what.add_argument("--setting", type=_setting, choices=SETTINGS, help=f"reward sparsity {_default('setting')}")
    what.add_argument(
        "--task", choices=TASKS, help=f"mywayhome, or maze (a second sparse task; --setting n/a) {_default('task')}"
    )
    what.add_argument("--algo", choices=ALGORITHMS, help=f"RL algorithm {_default('algo')}")
    what.add_argument(
        "--losses",
        type=_loss_row,
        metavar="ROW",
        help=f"AR4E's Table III row: {', '.join(LOSS_ROWS)} {_default('losses')}",
    )
    what.add_argument("--intrinsic-only", action="store_true", default=None, help="reward r_i only (pre-training)")
    what.add_argument("--init-from", metavar="RUN", help="start from a run's latest checkpoint (fine-tuning)")
    what.add_argument(
        "--eta",
        type=float,
        help="intrinsic reward scale (default: 0.01 for a normalised reward, a tenth with --init-from; "
        "with --preset paper AR4E 10, 1 with --init-from; ICM 0.01)",
    )
    what.add_argument("--beta", type=float, help="forward vs inverse loss weight (default: AR4E 0.4, ICM 0.2)")
    how = parser.add_argument_group("budget and bookkeeping")
    how.add_argument(
        "--timesteps",
        type=int,
        dest="total_timesteps",
        metavar="N",
        help=f"total env steps of the run, a resume's included {_default('total_timesteps')}",
    )
    how.add_argument("--n-envs", type=int, metavar="N", help=f"envs stepped together {_default('n_envs')}")
    how.add_argument("--seed", type=int, metavar="N", help=f"seed of networks, actions and envs {_default('seed')}")
    how.add_argument("--device", metavar="DEVICE", help=f"torch device {_default('device')}")
    how.add_argument("--logdir", metavar="DIR", help=f"parent folder of run directories {_default('logdir')}")
    how.add_argument(
        "--checkpoint-freq",
        type=int,
        metavar="STEPS",
        help=f"env steps between checkpoints {_default('checkpoint_freq')}",
    )
    what.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help=f"start from a named set of values (default: {DEFAULT_PRESET} for a new recurrent_a2c run, base for "
        "another --algo; a resumed run keeps its own): search = the learner that found a goal far from the start "
        "most often (very sparse, a maze; see README); sil = the self-imitation learner that reached the goal on "
        "dense; base = TrainConfig's field defaults (the reward remedies, no self-imitation); paper = the "
        "paper's exact setup; --set and the options above still apply on top; a dict given with --set "
        "(env_kwargs) adds its keys to the preset's, and another episodic_novelty drops the preset's "
        "novelty_kwargs",
    )
    how.add_argument(
        "--set",
        type=_assignment,
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="any other TrainConfig field, VALUE as JSON (e.g. --set learning_rate=7e-4 "
        "--set 'env_kwargs={\"episode_timeout\": 1050}'); see sb3_ar4e.experiments.TrainConfig",
    )


def config_overrides(args: argparse.Namespace, new_run: bool = False) -> dict[str, Any]:
    """The TrainConfig fields given on the command line, over the preset's where ``--preset`` is given, or for
    a new run the default preset (a dict field adds its keys to the preset's dict; a field the user sets drops
    the preset's settings tied to it, see :data:`~sb3_ar4e.experiments.presets.TIED_FIELDS`).

    :param args: parsed arguments of a parser with :func:`add_train_arguments`
    :param new_run: whether they start a run, which then starts from
        :func:`~sb3_ar4e.experiments.presets.default_preset` where no ``--preset`` is given
    """
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    given = {name: value for name, value in vars(args).items() if name in fields and value is not None}
    given.update(dict(args.set))
    preset = getattr(args, "preset", None)
    if preset is None and new_run:
        preset = default_preset(given.get("algo", DEFAULTS.algo))
    return with_preset(preset, given) if preset else given


def run_train(args: argparse.Namespace) -> int:
    """The ``train`` command.

    :param args: its parsed arguments
    :return: the exit status
    """
    overrides = config_overrides(args, new_run=not args.resume)
    if args.resume:
        base = read_run_config(args.resume).to_dict()
        config = TrainConfig.from_dict({**base, **overrides})
        run_dir = Path(args.resume)
    else:
        config = TrainConfig.from_dict(overrides).resolved()
        run_dir = Path(config.logdir) / args.name if args.name else default_run_dir(config)
    where = config.setting if config.task == "mywayhome" else config.task  # the maze has no reward setting
    action = f"Resuming {run_dir}" if args.resume else f"Training {config.label()} on {where} into {run_dir}"
    print(f"{action} ({config.total_timesteps:,} steps, {config.n_envs} envs, seed {config.seed})", flush=True)
    try:
        with sigterm_as_interrupt():
            train(config, run_dir, resume=bool(args.resume), progress=args.progress, verbose=args.verbose)
    except KeyboardInterrupt:
        print(f"Resume with: python -m sb3_ar4e train --resume {run_dir}", file=sys.stderr)
        return 130
    except EngineError as error:
        print(f"error: {error}\nResume with: python -m sb3_ar4e train --resume {run_dir}", file=sys.stderr)
        return 1
    paths = RunPaths.of(run_dir)
    print(
        f"Done. Run directory: {run_dir}/\n"
        f"  {paths.episodes.name} (one row per episode), {paths.positions.name}, {paths.config.name},\n"
        f"  {paths.checkpoints.name}/ (latest: {(paths.checkpoints / 'latest').read_text().strip()}), "
        f"{paths.tensorboard.name}/ (tensorboard --logdir {paths.tensorboard})\n"
        f"Next: python -m sb3_ar4e plot {run_dir} --out plots/"
    )
    return 0


def run_evaluate(args: argparse.Namespace) -> int:
    """The ``evaluate`` command.

    :param args: its parsed arguments
    :return: the exit status
    """
    env_kwargs = {"episode_timeout": args.episode_timeout} if args.episode_timeout else None
    result = evaluate_run(
        args.run,
        n_episodes=args.episodes,
        setting=args.setting,
        deterministic=args.deterministic,
        n_envs=args.n_envs,
        seed=args.seed,
        checkpoint=args.checkpoint,
        env_kwargs=env_kwargs,
        device=args.device,
        write=not args.no_write,
        progress=args.progress,
    )
    print(f"{args.run} ({Path(result.checkpoint or '').name}): {result.describe()}")
    if not args.no_write:
        print(f"Written to {RunPaths.of(args.run).evaluation(result.setting or '', args.deterministic)}")
    return 0


def run_plot(args: argparse.Namespace) -> int:
    """The ``plot`` command.

    :param args: its parsed arguments
    :return: the exit status
    """
    kinds = [kind.strip() for kind in args.what.split(",") if kind.strip()]
    written = plot_runs(args.runs, args.out, kinds=kinds, window=args.window)
    print(f"Wrote {len(written)} picture(s) to {args.out}:")
    for path in written:
        print(f"  {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m sb3_ar4e`` parser with its subcommands."""
    parser = argparse.ArgumentParser(
        prog="python -m sb3_ar4e",
        description="AR4E curiosity (Oh & Cavallaro) for Stable-Baselines3: train, evaluate and plot\n"
        "the paper's AR4E / ICM / A2C comparison on VizDoom MyWayHome.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"sb3-ar4e {sb3_ar4e.__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    train_parser = commands.add_parser(
        "train",
        help="train one run and write its run directory",
        description="Train one run (method x setting x seed). A new run starts from --preset search, the learner "
        "that reached sparse goals here; --preset paper gives the paper's exact setup.\n"
        "Checkpoints every --checkpoint-freq steps, at the end and on Ctrl-C or SIGTERM; --resume continues one.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_train_arguments(train_parser)
    runs = train_parser.add_argument_group("run directory")
    runs.add_argument("--name", help="run directory name under --logdir (default: <method>-<setting>-s<seed>)")
    runs.add_argument(
        "--resume",
        metavar="RUN",
        help="continue RUN from its latest checkpoint; other options may only raise "
        "--timesteps or change --device/--checkpoint-freq",
    )
    runs.add_argument("--progress", choices=PROGRESS_MODES, default="auto", help="bar on a terminal, else lines")
    runs.add_argument("-v", "--verbose", action="count", default=0, help="also print SB3's log tables")
    train_parser.set_defaults(handler=run_train)

    eval_parser = commands.add_parser(
        "evaluate",
        help="success ratio, return and length of a run over N episodes",
        description="Evaluate a run's latest checkpoint: success ratio as the paper reports it (mean and std of "
        "the per-episode success indicator), mean return and length. The curiosity bonus plays no part.",
    )
    eval_parser.add_argument("run", metavar="RUN", help="a run directory")
    eval_parser.add_argument("--episodes", type=int, default=100, metavar="N", help="episodes (default: 100)")
    eval_parser.add_argument(
        "--setting", type=_setting, choices=SETTINGS, help="setting to evaluate on (default: the run's own)"
    )
    eval_parser.add_argument("--deterministic", action="store_true", help="greedy actions (default: sampled)")
    eval_parser.add_argument("--n-envs", type=int, default=4, metavar="N", help="envs stepped together (default: 4)")
    eval_parser.add_argument("--seed", type=int, metavar="N", help="env seed (default: the run's seed + 1000)")
    eval_parser.add_argument("--checkpoint", metavar="DIR", help="a checkpoint folder (default: the latest)")
    eval_parser.add_argument("--episode-timeout", type=int, metavar="TICS", help="episode length (default: 2100)")
    eval_parser.add_argument("--device", metavar="DEVICE", help="torch device (default: the run's)")
    eval_parser.add_argument("--no-write", action="store_true", help="do not write evaluation-*.json into RUN")
    eval_parser.add_argument(
        "--progress",
        choices=PROGRESS_MODES,
        default="auto",
        help="a bar on a terminal, a line every 10%% of the episodes otherwise (default: auto)",
    )
    eval_parser.set_defaults(handler=run_evaluate)

    plot_parser = commands.add_parser(
        "plot",
        help="learning curves, ARM responses and exploration maps of runs",
        description="curves.png: extrinsic return and success ratio vs steps, grouped by method, mean and std "
        "band over seeds, one column per setting (Fig. 6); arm-<run>.png: AR4E's action representations "
        "(Fig. 3); map-<run>.png: visited positions over the MyWayHome floor plan.",
    )
    plot_parser.add_argument("runs", nargs="+", metavar="RUN", help="run directories (e.g. runs/*-sparse-*)")
    plot_parser.add_argument("--out", default="plots", metavar="DIR", help="folder of the PNGs (default: plots)")
    plot_parser.add_argument(
        "--what",
        default=",".join(PLOT_KINDS),
        metavar="KINDS",
        help=f"comma-separated, among {', '.join(PLOT_KINDS)} (default: all)",
    )
    plot_parser.add_argument(
        "--window", type=int, default=100, metavar="N", help="episodes in the rolling mean (default: 100)"
    )
    plot_parser.set_defaults(handler=run_plot)

    from sb3_ar4e.experiments.study.cli import add_study_parser  # here: the study CLI reuses this module's types

    add_study_parser(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    :param argv: arguments (default ``sys.argv[1:]``)
    :return: the exit status
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except (ConfigMismatchError, RunDirError, FileExistsError, ValueError) as error:
        parser.exit(2, f"{parser.prog} {args.command}: error: {error}\n")
    return 2
