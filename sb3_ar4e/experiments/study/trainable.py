"""The Tune trial of a study cell: :func:`~sb3_ar4e.experiments.train` on the cell's config, reporting to
Tune as it goes and handing every checkpoint to Tune, so that a restored trial resumes where it stopped.

This module imports Ray; only the study runner imports it.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from ray import tune

from sb3_ar4e.experiments.checkpoint_folders import read_checkpoint_state
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.experiments.reporting import TrainingReport
from sb3_ar4e.experiments.study.bundle import pack_bundle, unpack_bundle
from sb3_ar4e.experiments.study.spec import StudyPaths
from sb3_ar4e.experiments.train import train


class TuneReporter:
    """Sends a run's :class:`TrainingReport` to Tune every ``interval`` env steps, and each checkpoint with
    the latest figures.

    :param run_dir: the trial's run directory (checkpoint bundles are staged inside it)
    :param interval: minimum env steps between two reports without a checkpoint
    """

    def __init__(self, run_dir: Path, interval: int) -> None:
        self.run_dir, self.interval = run_dir, interval
        self.latest: dict[str, Any] = {}
        self.last_sent: int | None = None

    def report(self, report: TrainingReport) -> None:
        """``train``'s ``report`` hook, called at every rollout end.

        :param report: the run's figures
        """
        self.latest = report.to_dict()
        if self.last_sent is None or report.steps - self.last_sent >= self.interval:
            self._send(self.latest)

    def checkpoint(self, path: Path) -> None:
        """``train``'s ``on_checkpoint`` hook: report the checkpoint to Tune, which copies it to storage.

        :param path: the run checkpoint just written
        """
        metrics = {**self.latest, "steps": read_checkpoint_state(path).num_timesteps}
        bundle = pack_bundle(path, self.run_dir)
        try:
            self._send(metrics, tune.Checkpoint.from_directory(str(bundle)))
        finally:
            shutil.rmtree(bundle, ignore_errors=True)  # Tune has persisted its copy by now

    def _send(self, metrics: dict[str, Any], checkpoint: tune.Checkpoint | None = None) -> None:
        tune.report(dict(metrics), checkpoint=checkpoint)
        self.last_sent = int(metrics["steps"])


def prepare_run(run_dir: Path, checkpoint: tune.Checkpoint | None) -> bool | Path:
    """What ``train``'s ``resume`` gets: the checkpoint Tune restored, or a fresh start in an empty folder.

    :param run_dir: the trial's run directory
    :param checkpoint: Tune's latest checkpoint of the trial, or None
    :return: False for a fresh run, else the run checkpoint to resume from
    """
    if checkpoint is None:
        # a retried trial that failed before its first checkpoint: Tune has nothing, so neither do we
        shutil.rmtree(run_dir, ignore_errors=True)
        return False
    with checkpoint.as_directory() as folder:
        return unpack_bundle(folder, run_dir)


def run_trial(params: dict[str, Any], *, study_dir: str, cells: dict[str, dict[str, Any]], interval: int) -> None:
    """The function trainable: train the cell ``params["run"]`` into its run directory in the study.

    :param params: the trial's Tune config, ``{"run": <run name>}``
    :param study_dir: the study folder (a path every node sees for runs on a cluster)
    :param cells: run name -> config dict of every cell
    :param interval: env steps between two Tune reports
    """
    name = params["run"]
    config = TrainConfig.from_saved(cells[name])
    run_dir = StudyPaths(Path(study_dir)).run(name)
    resume = prepare_run(run_dir, tune.get_checkpoint())
    reporter = TuneReporter(run_dir, interval)
    train(config, run_dir, resume=resume, report=reporter.report, on_checkpoint=reporter.checkpoint, progress="none")


def trial_name(trial: Any) -> str:
    """Tune's trial name and folder: the cell's run name.

    :param trial: a Tune trial
    """
    return str(trial.config["run"])
