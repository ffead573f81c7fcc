"""What a trial hands to Ray Tune as a checkpoint, and how a trial is rebuilt from one.

A Tune checkpoint holds a run checkpoint's files (policy and optimizer, curiosity module and optimizer, RNG
states, ``state.json`` with the step count and config) plus ``episodes.csv`` up to that step. On a node
that sees the run directory (one machine, or a shared file system) a restored trial resumes from the run's
own checkpoint at that step; elsewhere the bundle rebuilds the run directory first, so no episode is lost.
``positions.csv`` stays out of it: it grows with every step, and only the exploration maps read it.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from sb3_ar4e.experiments.checkpoint_folders import STATE_FILE, checkpoint_name, read_checkpoint_state
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.experiments.run_dir import RunPaths, write_run_config

BUNDLE_EPISODES = "episodes.csv"


def _link_or_copy(source: Path, target: Path) -> None:
    try:
        os.link(source, target)  # the files are never rewritten in place, so a hard link is a safe copy
    except OSError:
        shutil.copy2(source, target)


def _copy_head(source: Path, target: Path, size: int) -> None:
    """Copy the first ``size`` bytes of ``source`` (a log cut back to a checkpoint's step)."""
    with source.open("rb") as reader, target.open("wb") as writer:
        writer.write(reader.read(size))


def pack_bundle(checkpoint: str | os.PathLike, run_dir: str | os.PathLike) -> Path:
    """A temporary folder inside ``run_dir`` holding a Tune checkpoint of the run at ``checkpoint``; the
    caller reports it to Tune (which copies it to the study's storage) and then deletes it.

    :param checkpoint: a complete checkpoint folder of the run
    :param run_dir: the run directory
    :return: the folder
    """
    checkpoint, paths = Path(checkpoint), RunPaths.of(run_dir)
    state = read_checkpoint_state(checkpoint)
    folder = Path(tempfile.mkdtemp(prefix=".tune-checkpoint-", dir=paths.root))
    for source in checkpoint.iterdir():
        if source.is_file() and source.name != STATE_FILE:
            _link_or_copy(source, folder / source.name)
    if paths.episodes.is_file():
        _copy_head(paths.episodes, folder / BUNDLE_EPISODES, state.episodes_bytes)
    shutil.copy2(checkpoint / STATE_FILE, folder / STATE_FILE)  # last: a bundle with it is complete
    return folder


def unpack_bundle(bundle: str | os.PathLike, run_dir: str | os.PathLike) -> Path:
    """The run checkpoint a restored trial resumes from: the run's own at the bundle's step when this node
    has it, else one rebuilt from the bundle (with ``config.json`` and ``episodes.csv`` when missing).

    :param bundle: a folder :func:`pack_bundle` made, as Tune hands it back
    :param run_dir: the trial's run directory
    :return: a complete checkpoint folder inside ``run_dir``
    """
    bundle, paths = Path(bundle), RunPaths.of(run_dir)
    state = read_checkpoint_state(bundle)
    target = paths.checkpoints / checkpoint_name(state.num_timesteps)
    if (target / STATE_FILE).is_file():
        return target
    if not paths.config.is_file() and state.config is not None:
        write_run_config(paths.root, TrainConfig.from_saved(state.config))
    episodes = bundle / BUNDLE_EPISODES
    have = paths.episodes.stat().st_size if paths.episodes.is_file() else 0
    if episodes.is_file() and have < state.episodes_bytes:
        shutil.copy2(episodes, paths.episodes)
    paths.checkpoints.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{target.name}-", dir=paths.checkpoints))
    for source in bundle.iterdir():
        if source.is_file() and source.name not in (BUNDLE_EPISODES, STATE_FILE):
            shutil.copy2(source, tmp / source.name)
    shutil.copy2(bundle / STATE_FILE, tmp / STATE_FILE)
    shutil.rmtree(target, ignore_errors=True)  # an incomplete folder of a killed earlier try
    os.replace(tmp, target)
    return target
