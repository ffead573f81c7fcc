"""A run's checkpoint folders: the files one holds, its ``state.json``, which folder is the latest, and which
ones a resume from an earlier step discards. What the files contain is written and read by
:mod:`~sb3_ar4e.experiments.checkpoints`.
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sb3_ar4e.experiments.run_dir import RunDirError, RunPaths

MODEL_FILE, MODULE_FILE, RNG_FILE, STATE_FILE = "model.zip", "curiosity.pt", "rng.pt", "state.json"
NOVELTY_FILE, FADE_FILE, SELF_IMITATION_FILE = "novelty.pt", "success_fade.pt", "self_imitation.npz"
ABLATION_FILE = "novelty_ablation.pt"
LATEST_FILE = "latest"


@dataclass
class CheckpointState:
    """What a checkpoint records besides the networks.

    :param num_timesteps: the agent's env steps
    :param episodes_bytes: size of the per-episode CSV when it was written
    :param positions_bytes: size of the positions CSV when it was written
    :param elapsed_s: wall seconds of training so far
    :param config: the run's config (as a dict)
    """

    num_timesteps: int
    episodes_bytes: int = 0
    positions_bytes: int = 0
    elapsed_s: float = 0.0
    config: dict[str, Any] | None = None


def read_checkpoint_state(directory: str | os.PathLike) -> CheckpointState:
    """:param directory: a checkpoint folder
    :raises RunDirError: if it is not a complete checkpoint"""
    try:
        return CheckpointState(**json.loads((Path(directory) / STATE_FILE).read_text()))
    except (OSError, ValueError, TypeError) as error:
        raise RunDirError(f"{directory} is not a complete checkpoint: {error}") from error


def checkpoint_name(num_timesteps: int) -> str:
    """:param num_timesteps: the step count
    :return: the folder name of a run's checkpoint at that step"""
    return f"step-{num_timesteps:010d}"


def latest_checkpoint(run_dir: str | os.PathLike) -> Path | None:
    """The newest complete checkpoint of a run: the ``latest`` pointer, else the highest complete step.

    :param run_dir: the run directory
    :return: the checkpoint folder, or None when the run has none
    """
    folder = RunPaths.of(run_dir).checkpoints
    pointer = folder / LATEST_FILE
    if pointer.is_file():
        target = folder / pointer.read_text().strip()
        if (target / STATE_FILE).is_file():
            return target
    complete = sorted(p for p in folder.glob("step-*") if (p / STATE_FILE).is_file())
    return complete[-1] if complete else None


def resolve_checkpoint(path: str | os.PathLike) -> Path:
    """A checkpoint folder from a run directory (its latest) or a checkpoint folder.

    :param path: either
    :raises RunDirError: naming ``path`` when it holds no complete checkpoint
    """
    path = Path(path)
    if (path / STATE_FILE).is_file():
        return path
    found = latest_checkpoint(path)
    if found is None:
        raise RunDirError(f"{path} holds no complete checkpoint (neither a run directory with one nor a checkpoint)")
    return found


def discard_checkpoints_after(run_dir: str | os.PathLike, num_timesteps: int) -> list[Path]:
    """Delete the checkpoints of steps after ``num_timesteps`` and unfinished temporary folders: a run
    resumed from an older checkpoint replays those steps, and its logs are cut back to that checkpoint.

    :param run_dir: the run directory
    :param num_timesteps: the step resumed from
    :return: the folders deleted
    """
    folder = RunPaths.of(run_dir).checkpoints
    doomed = [p for p in folder.glob(".tmp-step-*")]
    doomed += [p for p in folder.glob("step-*") if p.name > checkpoint_name(num_timesteps)]
    for path in doomed:
        shutil.rmtree(path, ignore_errors=True)
    return doomed
