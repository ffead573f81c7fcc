"""Checkpoints keep RecurrentA2C's self-imitation buffer: the latest checkpoint holds it, older ones drop it,
and a resumed run starts from it (a run that reaches its goal rarely would otherwise lose its finds)."""

from __future__ import annotations

import dataclasses

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_ar4e.experiments import latest_checkpoint, train
from sb3_ar4e.experiments.checkpoints import SELF_IMITATION_FILE
from sb3_ar4e.experiments.run_dir import RunPaths
from tests.experiments.conftest import tiny_config


class BufferAt(BaseCallback):
    """Copies the self-imitation buffer's stored sequences when training starts and when it ends."""

    def _copy(self) -> dict[str, np.ndarray]:
        buffer = self.model.self_imitation
        return {name: getattr(buffer, name)[: len(buffer)].copy() for name in buffer.STORED}

    def _on_training_start(self) -> None:
        self.at_start = self._copy()

    def _on_training_end(self) -> None:
        self.at_end = self._copy()

    def _on_step(self) -> bool:
        return True


def test_the_latest_checkpoint_keeps_the_self_imitation_buffer_and_a_resume_starts_from_it(tmp_path):
    # 30-step episodes, 20-step rollouts of 2 envs: by step 120 each env's steps 0-59 are stored
    config = tiny_config(tmp_path, total_timesteps=120, sil_updates=1)
    first = BufferAt()
    run_dir = train(config, progress="none", callbacks=[first])
    checkpoints = sorted(RunPaths.of(run_dir).checkpoints.glob("step-*"))
    latest = latest_checkpoint(run_dir)
    assert [c.name for c in checkpoints if (c / SELF_IMITATION_FILE).is_file()] == [latest.name]
    assert len(checkpoints) == 3 and len(first.at_end["observations"]) == 6  # 3 sequences per env
    assert first.at_end["observations"].any()  # frames, not the zeros of an empty buffer

    resumed = BufferAt()
    train(dataclasses.replace(config, total_timesteps=200), run_dir, resume=True, progress="none", callbacks=[resumed])
    assert resumed.at_start.keys() == first.at_end.keys()
    for name, stored in first.at_end.items():
        np.testing.assert_array_equal(resumed.at_start[name], stored, err_msg=name)
    # and it goes on: the resumed envs' first episodes end at their step 30, storing one more sequence each
    assert len(resumed.at_end["observations"]) == 8
