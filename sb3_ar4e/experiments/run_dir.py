"""The layout of a run directory, and reading one back with errors that name it."""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

from sb3_ar4e.atomic import write_atomic
from sb3_ar4e.experiments.config import TrainConfig


class RunDirError(ValueError):
    """A path is not a readable run directory (no or broken ``config.json``, no checkpoint, ...)."""


@dataclass(frozen=True)
class RunPaths:
    """Where a run keeps each of its files.

    :param root: the run directory
    """

    root: Path

    @classmethod
    def of(cls, run_dir: str | os.PathLike) -> RunPaths:
        """:param run_dir: the run directory
        :return: its paths"""
        return cls(Path(run_dir))

    @property
    def config(self) -> Path:
        """The run's full :class:`TrainConfig`, as JSON."""
        return self.root / "config.json"

    @property
    def episodes(self) -> Path:
        """One CSV row per finished training episode."""
        return self.root / "episodes.csv"

    @property
    def positions(self) -> Path:
        """Agent positions sampled during training (CSV: step, env, x, y)."""
        return self.root / "positions.csv"

    @property
    def checkpoints(self) -> Path:
        """Folder of ``step-<n>`` checkpoints and the ``latest`` pointer."""
        return self.root / "checkpoints"

    @property
    def tensorboard(self) -> Path:
        """TensorBoard event files (``tensorboard --logdir <run>/tensorboard``)."""
        return self.root / "tensorboard"

    def evaluation(self, setting: str, deterministic: bool) -> Path:
        """The JSON result of ``evaluate`` on a setting.

        :param setting: the setting evaluated on
        :param deterministic: greedy or sampled actions
        """
        return self.root / f"evaluation-{setting}-{'deterministic' if deterministic else 'stochastic'}.json"


def write_run_config(run_dir: str | os.PathLike, config: TrainConfig) -> Path:
    """Write ``config.json`` of a run.

    :param run_dir: the run directory (created if needed)
    :param config: the run's config
    :return: the file written
    """
    path = RunPaths.of(run_dir).config
    write_atomic(path, config.to_json())
    return path


def check_writable(run_dir: str | os.PathLike) -> None:
    """Write and delete a probe file where the run directory is or will be, so that an unwritable or full
    logdir is named before any env starts (permission bits alone say nothing to root).

    :param run_dir: the run directory, existing or not
    :raises RunDirError: naming the folder and the system's reason
    """
    folder = Path(run_dir).absolute()
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-probe-") as probe:
            probe.write(b"\0" * 4096)
            probe.flush()
            os.fsync(probe.fileno())
    except OSError as error:
        raise RunDirError(f"cannot write the run directory {run_dir} (in {folder}): {error}") from error


def read_run_config(run_dir: str | os.PathLike) -> TrainConfig:
    """The config a run was made with.

    :param run_dir: the run directory
    :raises RunDirError: naming the directory when it is missing or holds no readable ``config.json``
    """
    paths = RunPaths.of(run_dir)
    if not paths.root.is_dir():
        raise RunDirError(f"{run_dir} is not a run directory: no such directory")
    try:
        values = json.loads(paths.config.read_text())
    except FileNotFoundError:
        runs = sorted(child.name for child in paths.root.iterdir() if (child / paths.config.name).is_file())
        hint = f"; it holds runs ({', '.join(runs[:3])}{', ...' if len(runs) > 3 else ''}): pass them, e.g. {run_dir}/*"
        raise RunDirError(f"{run_dir} is not a run directory: it has no config.json{hint if runs else ''}") from None
    except (OSError, json.JSONDecodeError) as error:
        raise RunDirError(f"{run_dir}: cannot read {paths.config.name}: {error}") from error
    try:
        return TrainConfig.from_saved(values)
    except (TypeError, ValueError) as error:
        raise RunDirError(f"{run_dir}: {paths.config.name} is not a valid TrainConfig: {error}") from error
