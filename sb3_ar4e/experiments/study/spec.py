"""A study's definition (its cells, resources and Tune options, kept in ``study.json``) and its folder layout."""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from sb3_ar4e.atomic import write_atomic
from sb3_ar4e.experiments.config import TrainConfig

#: Env steps between two Tune reports without a checkpoint (a checkpoint always reports too).
DEFAULT_REPORT_INTERVAL = 5_000


class StudyError(ValueError):
    """A folder is not a study, or already holds one."""


@dataclass(frozen=True)
class StudyPaths:
    """Where a study keeps each of its parts.

    :param root: the study folder
    """

    root: Path

    @property
    def spec(self) -> Path:
        """The study's definition: every cell's config, resources and Tune options."""
        return self.root / "study.json"

    @property
    def runs(self) -> Path:
        """Parent of the run directories, one per cell, as ``train`` writes them."""
        return self.root / "runs"

    @property
    def tune(self) -> Path:
        """Ray Tune's experiment folder (its state, trial logs and checkpoints): what ``--resume`` restores."""
        return self.root / "tune"

    @property
    def report(self) -> Path:
        """Plots and tables of the report."""
        return self.root / "report"

    @property
    def trials(self) -> Path:
        """Outcome of each trial (status, error, last metrics) as the last ``study`` call saw it."""
        return self.root / "trials.json"

    def run(self, name: str) -> Path:
        """:param name: a cell's run name
        :return: that cell's run directory"""
        return self.runs / name


def default_cpus_per_trial(config: TrainConfig) -> float:
    """CPUs Tune reserves for a trial: its torch threads, 1 by default. The ViZDoom engines need no core of
    their own: ``make_action`` blocks, so a DummyVecEnv steps its games one after another while the trainer
    waits. Measured on a 2-core machine (time on a CPU plus time runnable, from ``/proc/*/schedstat``, so
    other load does not hide demand): an AR4E run demands 1.04, 1.07, 1.04 and 0.99 cores with 1, 2, 8 and
    16 envs (engines 4-12% of its CPU time), a run without curiosity 0.8. One trial per core, then.

    :param config: the trial's config
    """
    return float(config.torch_threads)


@dataclass
class StudySpec:
    """Everything a study runs: one :class:`TrainConfig` per cell, and how Tune schedules them.

    :param configs: the cells, each run as one Tune trial (run names must differ)
    :param cpus_per_trial: CPUs reserved per trial; None: :func:`default_cpus_per_trial` of the first cell
    :param gpus_per_trial: GPUs reserved per trial (fractions share one GPU)
    :param max_concurrent: at most this many trials at once; None: as many as the resources allow
    :param report_interval: env steps between two Tune reports (checkpoints report as well)
    :param max_failures: Tune retries of a failing trial, each from its latest checkpoint
    :param keep_tune_checkpoints: Tune checkpoints kept per trial
    :param window: episodes in the report's rolling success ratio
    :param reuse_actors: run a trial in the process of a finished one (saves its start and imports; ``train``
        builds everything else anew)
    """

    configs: list[TrainConfig]
    cpus_per_trial: float | None = None
    gpus_per_trial: float = 0.0
    max_concurrent: int | None = None
    report_interval: int = DEFAULT_REPORT_INTERVAL
    max_failures: int = 0
    keep_tune_checkpoints: int = 2
    window: int = 100
    reuse_actors: bool = True

    def __post_init__(self) -> None:
        if not self.configs:
            raise ValueError("a study needs at least one cell")
        names = self.names()
        duplicates = sorted({name for name in names if names.count(name) > 1})
        if duplicates:
            raise ValueError(f"cells share run name(s) {', '.join(duplicates)}; each cell needs its own")
        if self.cpus_per_trial is None:
            self.cpus_per_trial = default_cpus_per_trial(self.configs[0])
        if self.cpus_per_trial <= 0 or self.gpus_per_trial < 0:
            raise ValueError(
                f"cpus_per_trial must be > 0 and gpus_per_trial >= 0, got {self.cpus_per_trial}, {self.gpus_per_trial}"
            )
        for name in ("report_interval", "max_failures", "window", "keep_tune_checkpoints"):
            if getattr(self, name) < (1 if name in ("window", "keep_tune_checkpoints") else 0):
                raise ValueError(f"{name} is too small: {getattr(self, name)}")
        if self.max_concurrent is not None and self.max_concurrent < 1:
            raise ValueError(f"max_concurrent must be at least 1, got {self.max_concurrent}")

    def names(self) -> list[str]:
        """:return: the cells' run names, in grid order"""
        return [config.resolved().run_name() for config in self.configs]

    def cells(self) -> dict[str, dict[str, Any]]:
        """:return: run name -> config dict, what each trial trains"""
        return {name: config.to_dict() for name, config in zip(self.names(), self.configs, strict=True)}

    def resources(self) -> dict[str, float]:
        """:return: what Tune reserves per trial"""
        return {"cpu": float(self.cpus_per_trial or 1), "gpu": float(self.gpus_per_trial)}

    def to_json(self) -> str:
        """:return: the spec as JSON (configs as dicts)"""
        values = asdict(self)
        values["configs"] = [config.to_dict() for config in self.configs]
        return json.dumps(values, indent=2) + "\n"

    @classmethod
    def from_json(cls, text: str) -> StudySpec:
        """:param text: what :meth:`to_json` wrote
        :return: the spec"""
        values = json.loads(text)
        values["configs"] = [TrainConfig.from_saved(config) for config in values["configs"]]
        return cls(**values)


def write_spec(study_dir: str | os.PathLike, spec: StudySpec) -> Path:
    """Write ``study.json``.

    :param study_dir: the study folder (created if needed)
    :param spec: the study
    :return: the file written
    """
    path = StudyPaths(Path(study_dir)).spec
    write_atomic(path, spec.to_json())
    return path


def read_spec(study_dir: str | os.PathLike) -> StudySpec:
    """The definition of an existing study.

    :param study_dir: the study folder
    :raises StudyError: naming the folder when it has no readable ``study.json``
    """
    path = StudyPaths(Path(study_dir)).spec
    try:
        return StudySpec.from_json(path.read_text())
    except FileNotFoundError:
        raise StudyError(f"{study_dir} is not a study: it has no {path.name}") from None
    except (OSError, ValueError, TypeError, KeyError) as error:
        raise StudyError(f"{study_dir}: cannot read {path.name}: {error}") from error
