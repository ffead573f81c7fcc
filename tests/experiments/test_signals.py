"""Tests for sb3_ar4e.experiments.signals: interrupts never cut a checkpoint write in half."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest

from sb3_ar4e.experiments.checkpoints import MODEL_FILE, CheckpointState, read_checkpoint_state, save_checkpoint
from sb3_ar4e.experiments.signals import interrupts_held, sigterm_as_interrupt


@pytest.fixture(autouse=True)
def python_sigint_handler():
    """Python's own Ctrl-C handler, even when pytest runs as a background job (whose shell ignores SIGINT)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_a_held_ctrl_c_arrives_after_the_block_and_the_handlers_come_back():
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    finished = False
    with pytest.raises(KeyboardInterrupt), interrupts_held():
        signal.raise_signal(signal.SIGINT)
        finished = True
    assert finished
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_a_held_sigterm_reaches_the_training_handler():
    finished = False
    with sigterm_as_interrupt(), pytest.raises(KeyboardInterrupt, match="signal 15"), interrupts_held():
        signal.raise_signal(signal.SIGTERM)
        finished = True
    assert finished


class SignalledMidSave:
    """A model whose ``save`` gets SIGTERM half-way through its file, as the CI run's trainer did."""

    def get_env(self) -> None:
        return None

    def save(self, path: Path) -> None:
        with open(path, "wb") as file:
            file.write(b"first half ")
            signal.raise_signal(signal.SIGTERM)
            file.write(b"second half")


def test_sigterm_during_a_checkpoint_write_leaves_a_complete_checkpoint(tmp_path):
    state = CheckpointState(num_timesteps=40, elapsed_s=1.0)
    with sigterm_as_interrupt(), pytest.raises(KeyboardInterrupt):
        save_checkpoint(tmp_path / "step-0000000040", SignalledMidSave(), None, state)
    assert read_checkpoint_state(tmp_path / "step-0000000040").num_timesteps == 40
    assert (tmp_path / "step-0000000040" / MODEL_FILE).read_bytes() == b"first half second half"
    assert [p.name for p in tmp_path.iterdir()] == ["step-0000000040"]  # no temporary folder left
