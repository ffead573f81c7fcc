"""``python -m sb3_ar4e study``: a methods x settings x seeds grid on Ray Tune, its resume and its report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from sb3_ar4e.curiosity import LOSS_ROWS
from sb3_ar4e.envs import SETTINGS
from sb3_ar4e.experiments.cli import _assignment, config_overrides
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.experiments.fields import ALGORITHMS, DEFAULT_LOSSES, METHODS
from sb3_ar4e.experiments.plotting import PLOT_KINDS
from sb3_ar4e.experiments.presets import DEFAULT_PRESET, PRESETS
from sb3_ar4e.experiments.study.grid import build_grid, parse_list, parse_seeds
from sb3_ar4e.experiments.study.spec import DEFAULT_REPORT_INTERVAL, StudyError, StudyPaths, StudySpec, read_spec

EPILOG = """examples:
  python -m sb3_ar4e study --methods ar4e,icm,none --settings dense,sparse,very_sparse \\
      --seeds 0,1,2 --timesteps 20000000 --out studies/paper       # local: an embedded Ray
  python -m sb3_ar4e study ... --address auto                        # on a Ray cluster's head node
  python -m sb3_ar4e study --resume studies/paper                    # after a crash or Ctrl-C
  python -m sb3_ar4e study --report studies/paper                    # plots and tables, now

A study folder holds study.json (the grid), runs/<run>/ (one run directory per cell, as train writes
them), tune/ (Ray Tune's state and checkpoints) and report/ (curves.png, success.md/.csv, runs.csv).
On a cluster, --out must be a path every node mounts (e.g. NFS) and sb3-ar4e installed on every node."""

#: Grid and training options: a resumed study keeps its own.
_GRID_OPTIONS = (
    "methods",
    "settings",
    "seeds",
    "loss_rows",
    "total_timesteps",
    "n_envs",
    "algo",
    "device",
    "checkpoint_freq",
    "preset",
    "set",
    "cpus_per_trial",
    "gpus_per_trial",
    "max_concurrent",
    "max_failures",
    "report_interval",
)


def add_study_parser(commands: Any) -> argparse.ArgumentParser:
    """Add the ``study`` subcommand.

    :param commands: the subparsers of ``python -m sb3_ar4e``
    :return: its parser
    """
    parser = commands.add_parser(
        "study",
        help="a methods x settings x seeds grid of train runs on Ray Tune (needs sb3-ar4e[study])",
        description="Run every cell of a methods x settings x seeds grid as a Ray Tune trial of train (same "
        "code path, one run directory per cell), on a local Ray or a cluster; resume it trial by trial; "
        "report Fig. 6-style curves and success tables over the grid.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--out", metavar="DIR", help="start a new study in DIR")
    what.add_argument("--resume", metavar="DIR", help="continue DIR: finished trials stay, the others resume")
    what.add_argument("--report", metavar="DIR", help="only write DIR/report/ from the runs so far")
    grid = parser.add_argument_group("the grid")
    grid.add_argument("--methods", help=f"comma-separated, among {', '.join(METHODS)} (default: all)")
    grid.add_argument("--settings", help=f"comma-separated, among {', '.join(SETTINGS)} (default: all)")
    grid.add_argument("--seeds", help="comma-separated, or a range like 0-4 (default: 0,1,2)")
    grid.add_argument(
        "--losses",
        dest="loss_rows",
        metavar="ROWS",
        help=f"AR4E's Table III rows, comma-separated, each its own AR4E cells: {', '.join(LOSS_ROWS)} "
        f"(default: {DEFAULT_LOSSES})",
    )
    train = parser.add_argument_group("every cell's training (train's options)")
    train.add_argument(
        "--timesteps",
        type=int,
        dest="total_timesteps",
        metavar="N",
        help=f"env steps per run (default: {TrainConfig.total_timesteps:,})",
    )
    train.add_argument("--n-envs", type=int, metavar="N", help=f"envs per run (default: {TrainConfig.n_envs})")
    train.add_argument("--algo", choices=ALGORITHMS, help=f"RL algorithm (default: {TrainConfig.algo})")
    train.add_argument("--device", help="torch device (default: auto, a trial's GPU when it has one)")
    train.add_argument(
        "--checkpoint-freq",
        type=int,
        metavar="STEPS",
        help=f"env steps between checkpoints (default: {TrainConfig.checkpoint_freq})",
    )
    train.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help=f"every cell starts from this preset, as train's --preset, for its own method (default: "
        f"{DEFAULT_PRESET} with recurrent_a2c, base with another --algo)",
    )
    train.add_argument(
        "--set",
        type=_assignment,
        action="append",
        default=None,
        metavar="FIELD=VALUE",
        help="any other TrainConfig field for every cell, VALUE as JSON (as train's --set)",
    )
    tune = parser.add_argument_group("Ray Tune")
    tune.add_argument("--address", help="Ray cluster (auto, ray://head:10001; default: RAY_ADDRESS or a local Ray)")
    tune.add_argument("--num-cpus", type=int, metavar="N", help="CPUs of a local Ray (default: all cores)")
    tune.add_argument(
        "--cpus-per-trial",
        type=float,
        metavar="N",
        help="CPUs reserved per trial (default: the torch threads, 1: a trial's ViZDoom engines "
        "take turns with its trainer, so one core runs it; a local Ray runs one trial per core)",
    )
    tune.add_argument("--gpus-per-trial", type=float, metavar="N", help="GPUs per trial, fractions share (default: 0)")
    tune.add_argument("--max-concurrent", type=int, metavar="N", help="trials at once (default: as resources allow)")
    tune.add_argument(
        "--max-failures", type=int, metavar="N", help="retries of a failing trial from its last checkpoint (default: 0)"
    )
    tune.add_argument(
        "--report-interval",
        type=int,
        metavar="STEPS",
        help=f"env steps between Tune reports (default: {DEFAULT_REPORT_INTERVAL:,}; checkpoints report too)",
    )
    tune.add_argument("--restart-errored", action="store_true", help="with --resume: failed trials start over")
    tune.add_argument("--dry-run", action="store_true", help="print the grid and exit (needs no Ray)")
    out = parser.add_argument_group("report")
    out.add_argument("--window", type=int, metavar="N", help="episodes of the rolling success ratio (default: 100)")
    out.add_argument(
        "--plots",
        default="curves",
        metavar="KINDS",
        help=f"plot kinds, among {', '.join(PLOT_KINDS)} (default: curves)",
    )
    parser.set_defaults(handler=run_study_command)
    return parser


def spec_from_args(args: argparse.Namespace) -> StudySpec:
    """The study the options describe.

    :param args: parsed ``study`` options
    :raises ValueError: on a bad value, naming the cell it breaks
    """
    methods = parse_list(args.methods or ",".join(METHODS))
    # each method from its own preset values: a run without curiosity takes no module field (preset_values)
    bases = {}
    for method in methods:
        options = argparse.Namespace(**{**vars(args), "set": args.set or [], "method": method})
        try:
            base = TrainConfig.from_dict(config_overrides(options, new_run=True))
        except ValueError as error:
            raise ValueError(f"the cells of method {method}: {error}") from error
        bases[base.method] = base  # as build_grid spells it: --methods AR4E is ar4e
    configs = build_grid(
        methods,
        parse_list(args.settings or ",".join(SETTINGS)),
        parse_seeds(args.seeds or "0,1,2"),
        bases,
        parse_list(args.loss_rows or DEFAULT_LOSSES),
    )
    given = {name: getattr(args, name) for name in ("cpus_per_trial", "max_concurrent", "report_interval", "window")}
    given.update(gpus_per_trial=args.gpus_per_trial or 0.0, max_failures=args.max_failures or 0)
    return StudySpec(configs, **{name: value for name, value in given.items() if value is not None})


def describe(spec: StudySpec) -> str:
    """:param spec: a study
    :return: its grid and resources in a few lines"""
    first = spec.configs[0]
    lines = [
        f"{len(spec.configs)} trials, {first.total_timesteps:,} steps and {first.n_envs} envs each, "
        f"{spec.cpus_per_trial:g} CPU and {spec.gpus_per_trial:g} GPU per trial"
        + (f", at most {spec.max_concurrent} at once" if spec.max_concurrent else "")
    ]
    lines += [f"  {name}" for name in spec.names()]
    return "\n".join(lines)


def _print_report(study_dir: str, args: argparse.Namespace) -> None:
    from sb3_ar4e.experiments.study.report import write_report

    report = write_report(study_dir, args.window, parse_list(args.plots))
    states = report.trials
    print(f"Report of {len(states)} trials in {StudyPaths(Path(study_dir)).report}:")
    for path in report.files:
        print(f"  {path}")
    for name, state in states.items():
        print(f"  {name}: {state}")


def run_study_command(args: argparse.Namespace) -> int:
    """The ``study`` command.

    :param args: parsed options
    :return: 0 when every trial finished, 1 when one failed or is unfinished, 2 on bad input
    """
    from sb3_ar4e.experiments.study.runner import require_ray, run_study

    if args.report:
        _print_report(args.report, args)
        return 0
    if args.resume:
        given = [name for name in _GRID_OPTIONS if getattr(args, name) not in (None, False)]
        if given:
            raise StudyError(f"--resume continues the study as its study.json defines it; drop {', '.join(given)}")
        spec, study_dir = None, args.resume
        print(f"Resuming the study in {study_dir}: " + describe(read_spec(study_dir)), flush=True)
    else:
        spec, study_dir = spec_from_args(args), args.out
        print(("Dry run: " if args.dry_run else f"Study in {study_dir}: ") + describe(spec), flush=True)
        if args.dry_run:
            return 0
    try:
        require_ray()
    except ImportError as error:
        print(f"python -m sb3_ar4e study: error: {error}", file=sys.stderr)
        return 2
    try:
        outcomes = run_study(
            study_dir,
            spec,
            resume=bool(args.resume),
            restart_errored=args.restart_errored,
            address=args.address,
            num_cpus=args.num_cpus,
        )
    except KeyboardInterrupt:
        print(f"Interrupted. Resume with: python -m sb3_ar4e study --resume {study_dir}", file=sys.stderr)
        return 130
    _print_report(study_dir, args)
    failed = [o for o in outcomes if o.status != "finished"]
    for outcome in failed:
        where = f" (traceback: {outcome.error_file})" if outcome.error_file else ""
        print(
            f"{outcome.name}: {outcome.status}{': ' + outcome.error if outcome.error else ''}{where}", file=sys.stderr
        )
    if failed:
        errors = sum(o.status == "error" for o in failed)
        print(
            f"{len(failed)} of {len(outcomes)} trials did not finish ({errors} failed); "
            f"resume with: python -m sb3_ar4e study --resume {study_dir}",
            file=sys.stderr,
        )
    return 1 if failed else 0
