"""A run's checkpoint folders: which is the latest, what a path resolves to, and what a resume discards."""

from __future__ import annotations

import json

import pytest

from sb3_ar4e.experiments.checkpoint_folders import (
    LATEST_FILE,
    STATE_FILE,
    checkpoint_name,
    discard_checkpoints_after,
    latest_checkpoint,
    read_checkpoint_state,
    resolve_checkpoint,
)
from sb3_ar4e.experiments.run_dir import RunDirError, RunPaths


def make_checkpoint(run_dir, step: int, complete: bool = True):
    folder = RunPaths.of(run_dir).checkpoints / checkpoint_name(step)
    folder.mkdir(parents=True)
    if complete:
        (folder / STATE_FILE).write_text(json.dumps({"num_timesteps": step}))
    return folder


def test_the_latest_is_the_pointers_target_else_the_highest_complete_step(tmp_path):
    assert latest_checkpoint(tmp_path) is None
    make_checkpoint(tmp_path, 40)
    make_checkpoint(tmp_path, 80)
    make_checkpoint(tmp_path, 120, complete=False)  # killed while it was written: never used
    assert latest_checkpoint(tmp_path).name == checkpoint_name(80)
    (RunPaths.of(tmp_path).checkpoints / LATEST_FILE).write_text(checkpoint_name(40) + "\n")
    assert latest_checkpoint(tmp_path).name == checkpoint_name(40)
    # a pointer to a folder that is not complete falls back on the highest complete step
    (RunPaths.of(tmp_path).checkpoints / LATEST_FILE).write_text(checkpoint_name(120) + "\n")
    assert latest_checkpoint(tmp_path).name == checkpoint_name(80)


def test_a_path_resolves_to_itself_or_its_runs_latest_and_an_empty_one_is_named(tmp_path):
    folder = make_checkpoint(tmp_path, 40)
    assert resolve_checkpoint(folder) == folder
    assert resolve_checkpoint(tmp_path) == folder
    assert read_checkpoint_state(folder).num_timesteps == 40
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(RunDirError, match="empty holds no complete checkpoint"):
        resolve_checkpoint(empty)
    with pytest.raises(RunDirError, match="is not a complete checkpoint"):
        read_checkpoint_state(empty)


def test_a_resume_discards_the_later_steps_and_unfinished_folders_only(tmp_path):
    kept = [make_checkpoint(tmp_path, step) for step in (40, 80)]
    later = make_checkpoint(tmp_path, 120)
    unfinished = RunPaths.of(tmp_path).checkpoints / f".tmp-{checkpoint_name(160)}-1"
    unfinished.mkdir()
    assert sorted(discard_checkpoints_after(tmp_path, 80)) == sorted([later, unfinished])
    assert all(folder.is_dir() for folder in kept) and not later.exists() and not unfinished.exists()
