"""Run a study on Ray Tune: one trial per cell, on an embedded local Ray or a cluster, resumable trial by
trial; the outcome of every trial is saved to ``trials.json`` for the report."""

from __future__ import annotations

import json
import os
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from sb3_ar4e.atomic import write_atomic
from sb3_ar4e.experiments.signals import handlers_restored
from sb3_ar4e.experiments.study.spec import StudyError, StudyPaths, StudySpec, read_spec, write_spec

INSTALL_HINT = 'pip install "sb3-ar4e[study]"  (or: pip install "ray[tune]>=2.41")'


def require_ray() -> Any:
    """Import Ray, or say how to install it.

    :raises ImportError: with the install command, when Ray Tune is missing or older than 2.41 (the first
        with ``ray.tune.report``, ``ray.tune.Checkpoint`` and ``ray.tune.RunConfig``)
    :return: the ``ray`` module
    """
    try:
        import ray
        import ray.tune  # ray[tune]'s extra dependencies, not only ray's core
    except ImportError as error:
        raise ImportError(
            f"studies run on Ray Tune, which is not installed ({error}). Install it with: {INSTALL_HINT}"
        ) from error
    if not all(hasattr(ray.tune, name) for name in ("report", "Checkpoint", "get_checkpoint", "RunConfig")):
        raise ImportError(f"studies need Ray Tune 2.41 or later, this is Ray {ray.__version__}: {INSTALL_HINT}")
    return ray


@dataclass
class TrialOutcome:
    """How a trial ended, as Tune recorded it.

    :param name: the cell's run name
    :param status: ``finished``, ``error`` or ``unfinished`` (stopped, or not started yet)
    :param error: the error a failed trial raised (type and message)
    :param error_file: Tune's file with that error's traceback
    :param metrics: its last report (steps, extrinsic_return, success_ratio, steps_per_second, ...)
    """

    name: str
    status: str
    error: str | None = None
    error_file: str | None = None
    metrics: dict[str, Any] = field(default_factory=dict)


@contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[None]:
    """Connect to Ray: the running session if there is one, else ``address`` (a cluster, ``ray://host:10001``
    or ``auto``), else a local Ray started here and shut down at the end.

    :param address: the cluster; None: ``RAY_ADDRESS`` if set, else a new local Ray
    :param num_cpus: CPUs of a local Ray (default: all cores)
    """
    ray = require_ray()
    if ray.is_initialized():
        yield
        return
    local = address is None and not os.environ.get("RAY_ADDRESS")
    with handlers_restored():  # ray.init installs a SIGTERM handler that outlives ray.shutdown
        ray.init(address=address, num_cpus=num_cpus if local else None, include_dashboard=False if local else None)
        try:
            yield
        finally:
            ray.shutdown()


def _trainable(paths: StudyPaths, spec: StudySpec) -> Any:
    from ray import tune

    from sb3_ar4e.experiments.study.trainable import run_trial

    function = tune.with_parameters(
        run_trial, study_dir=str(paths.root), cells=spec.cells(), interval=spec.report_interval
    )
    return tune.with_resources(function, spec.resources())


def _new_tuner(paths: StudyPaths, spec: StudySpec) -> Any:
    from ray import tune

    from sb3_ar4e.experiments.study.trainable import trial_name

    return tune.Tuner(
        _trainable(paths, spec),
        param_space={"run": tune.grid_search(spec.names())},
        tune_config=tune.TuneConfig(
            max_concurrent_trials=spec.max_concurrent,
            trial_name_creator=trial_name,
            trial_dirname_creator=trial_name,
            reuse_actors=spec.reuse_actors,
        ),
        run_config=tune.RunConfig(
            name=paths.tune.name,
            storage_path=str(paths.root),
            checkpoint_config=tune.CheckpointConfig(num_to_keep=spec.keep_tune_checkpoints),
            failure_config=tune.FailureConfig(max_failures=spec.max_failures),
            verbose=1,
        ),
    )


def _outcome(result: Any, budgets: dict[str, int]) -> TrialOutcome:
    name = str(result.config.get("run", Path(result.path).name)) if result.config else Path(result.path).name
    metrics = {key: value for key, value in (result.metrics or {}).items() if not isinstance(value, dict)}
    if result.error is not None:
        cause = getattr(result.error, "cause", None) or result.error  # Ray wraps the trial's own exception
        message = "".join(traceback.format_exception_only(type(cause), cause)).strip()
        error_file = Path(result.path) / "error.txt"
        return TrialOutcome(name, "error", message, str(error_file) if error_file.is_file() else None, metrics)
    # by its step count: Tune's "done" flag is not in the state a restored experiment reads back
    finished = int(metrics.get("steps", -1)) >= budgets.get(name, 0)
    return TrialOutcome(name, "finished" if finished else "unfinished", metrics=metrics)


def write_outcomes(paths: StudyPaths, outcomes: list[TrialOutcome]) -> Path:
    """Save the trials' outcomes to ``trials.json``.

    :param paths: the study's layout
    :param outcomes: one per trial
    :return: the file written
    """
    write_atomic(paths.trials, json.dumps([asdict(o) for o in outcomes], indent=2, default=str) + "\n")
    return paths.trials


def read_outcomes(study_dir: str | os.PathLike) -> dict[str, TrialOutcome]:
    """The outcomes the last ``study`` call saved (empty when it saved none).

    :param study_dir: the study folder
    :return: run name -> outcome
    """
    path = StudyPaths(Path(study_dir)).trials
    if not path.is_file():
        return {}
    return {values["name"]: TrialOutcome(**values) for values in json.loads(path.read_text())}


def run_study(
    study_dir: str | os.PathLike,
    spec: StudySpec | None = None,
    *,
    resume: bool = False,
    restart_errored: bool = False,
    address: str | None = None,
    num_cpus: int | None = None,
) -> list[TrialOutcome]:
    """Run a new study, or resume one: finished trials stay as they are, unfinished and failed ones continue
    from their latest Tune checkpoint (``restart_errored``: failed ones start over).

    :param study_dir: the study folder (on a cluster: a path every node mounts, e.g. NFS)
    :param spec: the study to start; None with ``resume``: the folder's own ``study.json``
    :param resume: continue the study in ``study_dir``
    :param restart_errored: on a resume, start failed trials from scratch instead of their last checkpoint
    :param address: Ray cluster address (None: a local Ray, or ``RAY_ADDRESS``)
    :param num_cpus: CPUs of a local Ray (default: all cores)
    :raises StudyError: when a new study's folder already holds one, or a resumed one holds none
    :return: one outcome per trial
    """
    paths = StudyPaths(Path(study_dir).resolve())
    if resume:
        saved = read_spec(paths.root)
        if spec is not None and spec.names() != saved.names():
            raise StudyError(f"{study_dir} holds another grid; resume it as it is (--resume DIR alone)")
        spec = saved
    elif spec is None:
        raise ValueError("run_study needs a spec for a new study")
    elif paths.spec.exists() or paths.tune.exists():
        raise StudyError(f"{study_dir} already holds a study; resume it (--resume {study_dir}) or pick another --out")
    require_ray()
    with ray_session(address, num_cpus):
        from ray import tune

        if resume and tune.Tuner.can_restore(str(paths.tune)):
            tuner = tune.Tuner.restore(
                str(paths.tune),
                _trainable(paths, spec),
                resume_unfinished=True,
                resume_errored=not restart_errored,
                restart_errored=restart_errored,
            )
        else:  # a new study, or one stopped before Tune saved its first state
            write_spec(paths.root, spec)
            tuner = _new_tuner(paths, spec)
        with handlers_restored():
            results = tuner.fit()
    budgets = {name: config.total_timesteps for name, config in zip(spec.names(), spec.configs, strict=True)}
    outcomes = [_outcome(result, budgets) for result in results]
    order = {name: index for index, name in enumerate(spec.names())}
    outcomes.sort(key=lambda outcome: order.get(outcome.name, len(order)))
    write_outcomes(paths, outcomes)
    return outcomes
