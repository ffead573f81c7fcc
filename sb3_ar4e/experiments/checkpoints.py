"""Checkpoints of a run: policy and its optimizer, curiosity module and its optimizer, step count, log file
positions and RNG states, written to a temporary folder that is renamed into place, with a ``latest`` pointer
(the folders' names and which is the latest: :mod:`~sb3_ar4e.experiments.checkpoint_folders`).

A checkpoint folder holds ``model.zip`` (SB3's ``save``: policy weights and optimizer, step count),
``curiosity.pt`` (the module's ``save``: weights, Adam state, reward statistics), ``novelty.pt`` (the state of
the wrapper's episodic factor, when it keeps one: lifelong visit counts, or the reachability network),
``self_imitation.npz`` (RecurrentA2C's self-imitation buffer, in the latest checkpoint only: it is up to a few
hundred MB), ``rng.pt`` and ``state.json``; ``state.json`` is written last, so a folder without it is
incomplete and never used.
"""

from __future__ import annotations

import json
import os
import random
import shutil
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv

from sb3_ar4e.atomic import write_atomic
from sb3_ar4e.callback import find_reward_wrapper
from sb3_ar4e.curiosity import CuriosityModule
from sb3_ar4e.curiosity.lifelong import EpisodicAndLifelong
from sb3_ar4e.curiosity.novelty import EpisodicNovelty
from sb3_ar4e.curiosity.reachability import EpisodicReachability
from sb3_ar4e.experiments.builders import algorithm_class
from sb3_ar4e.experiments.checkpoint_folders import (
    ABLATION_FILE,
    FADE_FILE,
    LATEST_FILE,
    MODEL_FILE,
    MODULE_FILE,
    NOVELTY_FILE,
    RNG_FILE,
    SELF_IMITATION_FILE,
    STATE_FILE,
    CheckpointState,
    checkpoint_name,
    discard_checkpoints_after,
    latest_checkpoint,
    read_checkpoint_state,
    resolve_checkpoint,
)
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.experiments.episodes import EpisodeLogCallback
from sb3_ar4e.experiments.run_dir import RunDirError, RunPaths
from sb3_ar4e.experiments.signals import interrupts_held
from sb3_ar4e.novelty_ablation import ActionMeanReward
from sb3_ar4e.success_fade import SuccessFade
from sb3_ar4e.wrapper import AR4ERewardWrapper

# the folder names and helpers stay importable from here, where the code that reads and writes checkpoints is
__all__ = [
    "ABLATION_FILE",
    "FADE_FILE",
    "LATEST_FILE",
    "MODEL_FILE",
    "MODULE_FILE",
    "NOVELTY_FILE",
    "RNG_FILE",
    "SELF_IMITATION_FILE",
    "STATE_FILE",
    "WRAPPER_STATE_FILES",
    "CheckpointState",
    "RunCheckpointCallback",
    "checkpoint_name",
    "discard_checkpoints_after",
    "latest_checkpoint",
    "load_checkpoint",
    "novelty_with_state",
    "read_checkpoint_state",
    "resolve_checkpoint",
    "rng_state",
    "save_checkpoint",
    "set_rng_state",
    "wrapper_state_parts",
    "write_run_checkpoint",
]

#: The curiosity wrapper's attributes that keep a run's state, when set, and the checkpoint file of each.
WRAPPER_STATE_FILES = {"success_fade": FADE_FILE, "novelty_ablation": ABLATION_FILE}


def rng_state() -> dict[str, Any]:
    """The global python, numpy and torch RNG states (torch's draws the actions and AR4E's triplet a~)."""
    state: dict[str, Any] = {"python": random.getstate(), "numpy": np.random.get_state(), "torch": th.get_rng_state()}
    if th.cuda.is_available():
        state["cuda"] = th.cuda.get_rng_state_all()
    return state


def set_rng_state(state: dict[str, Any]) -> None:
    """Restore what :func:`rng_state` returned.

    :param state: the states
    """
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    th.set_rng_state(state["torch"])
    if "cuda" in state and th.cuda.is_available():
        th.cuda.set_rng_state_all(state["cuda"])


def save_checkpoint(
    directory: str | os.PathLike, model: BaseAlgorithm, module: CuriosityModule | None, state: CheckpointState
) -> Path:
    """Write a checkpoint folder atomically: into a hidden temporary sibling, then renamed to ``directory``.

    :param directory: the checkpoint folder to create; an existing complete one is kept as it is
    :param model: the agent (policy and optimizer)
    :param module: the curiosity module, or None
    :param state: step count, log sizes and config
    :return: ``directory``
    """
    directory = Path(directory)
    if (directory / STATE_FILE).exists():
        return directory  # the same step was saved already (e.g. Ctrl-C right after a periodic checkpoint)
    directory.parent.mkdir(parents=True, exist_ok=True)
    tmp = directory.parent / f".tmp-{directory.name}-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        with interrupts_held():  # Ctrl-C or SIGTERM lands after the folder is complete
            model.save(tmp / MODEL_FILE)
            if module is not None:
                module.save(tmp / MODULE_FILE)
            novelty = novelty_with_state(model.get_env())
            if novelty is not None:
                th.save(novelty.get_state(), tmp / NOVELTY_FILE)
            for part, file_name in wrapper_state_parts(model.get_env()):
                th.save(part.get_state(), tmp / file_name)
            if getattr(model, "self_imitation", None) is not None:
                model.save_self_imitation_buffer(tmp / SELF_IMITATION_FILE)  # type: ignore[attr-defined]
            th.save(rng_state(), tmp / RNG_FILE)
            write_atomic(tmp / STATE_FILE, json.dumps(asdict(state), indent=2) + "\n")
            shutil.rmtree(directory, ignore_errors=True)  # an incomplete folder of a killed earlier try
            os.replace(tmp, directory)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return directory


def novelty_with_state(env: VecEnv | None) -> EpisodicNovelty | EpisodicReachability | EpisodicAndLifelong | None:
    """The episodic factor of the env's curiosity wrapper when it keeps state across episodes (lifelong counts,
    a trained reachability network, a lifelong RND predictor): part of a run's state.

    :param env: a VecEnv chain, or None
    """
    wrapper = _reward_wrapper(env)
    novelty = wrapper.episodic_novelty if wrapper is not None else None
    return novelty if novelty is not None and novelty.keeps_run_state else None


def wrapper_state_parts(env: VecEnv | None) -> list[tuple[SuccessFade | ActionMeanReward, str]]:
    """The parts of the env's curiosity wrapper that keep a run's state (the success fade's recent outcomes, the
    novelty ablation's means), each with its checkpoint file name; none for a run without curiosity.

    :param env: a VecEnv chain, or None
    """
    wrapper = _reward_wrapper(env)
    parts = ((getattr(wrapper, name, None), file_name) for name, file_name in WRAPPER_STATE_FILES.items())
    return [(part, file_name) for part, file_name in parts if part is not None]


def _reward_wrapper(env: VecEnv | None) -> AR4ERewardWrapper | None:
    """The env's curiosity wrapper, or None for a run without curiosity."""
    try:
        return find_reward_wrapper(env)
    except ValueError:
        return None


def write_run_checkpoint(
    run_dir: str | os.PathLike,
    model: BaseAlgorithm,
    module: CuriosityModule | None,
    episode_log: EpisodeLogCallback,
    config: TrainConfig,
    keep: int,
) -> Path:
    """Checkpoint a run at its current step, point ``latest`` at it and delete all but the ``keep`` newest.

    :param run_dir: the run directory
    :param model: the agent
    :param module: the curiosity module, or None
    :param episode_log: the run's episode log (flushed so its sizes match the checkpoint)
    :param config: the run's config
    :param keep: checkpoints to keep
    :return: the checkpoint folder
    """
    folder = RunPaths.of(run_dir).checkpoints
    episodes_bytes, positions_bytes = episode_log.flush()
    state = CheckpointState(model.num_timesteps, episodes_bytes, positions_bytes, episode_log.elapsed, config.to_dict())
    directory = save_checkpoint(folder / checkpoint_name(model.num_timesteps), model, module, state)
    write_atomic(folder / LATEST_FILE, directory.name + "\n")
    for old in sorted(folder.glob("step-*"))[:-keep]:
        if old != directory:
            shutil.rmtree(old, ignore_errors=True)
    for older in folder.glob("step-*"):  # only the latest keeps the buffer: it is the size of the rest together
        if older != directory:
            (older / SELF_IMITATION_FILE).unlink(missing_ok=True)
    return directory


def load_checkpoint(
    directory: str | os.PathLike,
    config: TrainConfig,
    env: VecEnv | None,
    module: CuriosityModule | None,
    restore_rng: bool = True,
) -> tuple[BaseAlgorithm, CheckpointState]:
    """Load a checkpoint's agent onto ``env`` and its curiosity state into ``module``.

    :param directory: a checkpoint folder
    :param config: the run's config (algorithm and device)
    :param env: the env to train or act on (curiosity wrapper included), or None
    :param module: the module to restore (built from the config); None skips it
    :param restore_rng: also restore the global RNG states
    :return: the agent and the checkpoint's state
    """
    directory = Path(directory)
    state = read_checkpoint_state(directory)
    model = algorithm_class(config.algo).load(directory / MODEL_FILE, env=env, device=config.device)
    if module is not None:
        if not (directory / MODULE_FILE).is_file():
            raise RunDirError(f"{directory} has no {MODULE_FILE}: it comes from a run without curiosity")
        module.restore(directory / MODULE_FILE)
    novelty = novelty_with_state(env)
    if novelty is not None:
        if not (directory / NOVELTY_FILE).is_file():
            raise RunDirError(f"{directory} has no {NOVELTY_FILE}: its run's episodic factor kept no state")
        novelty.set_state(th.load(directory / NOVELTY_FILE, weights_only=False))
    for part, file_name in wrapper_state_parts(env):
        if (directory / file_name).is_file():  # a checkpoint from before the part was saved: it starts anew
            part.set_state(th.load(directory / file_name, weights_only=False))
    # a checkpoint from before the buffer was saved, or an older one (only the latest keeps it): it starts empty
    if getattr(model, "self_imitation", None) is not None and (directory / SELF_IMITATION_FILE).is_file():
        model.load_self_imitation_buffer(directory / SELF_IMITATION_FILE)  # type: ignore[attr-defined]
    if restore_rng and (directory / RNG_FILE).is_file():
        set_rng_state(th.load(directory / RNG_FILE, weights_only=False))
    return model, state


class RunCheckpointCallback(BaseCallback):
    """Checkpoints the run every ``save_freq`` env steps at a rollout boundary (after the policy update of
    the previous rollout and the module update at its end, so nothing is half-trained) and at the end.

    SB3's ``CheckpointCallback`` saves the policy alone mid-rollout; a run also needs the curiosity module
    and the log positions, consistent with one another.

    :param save: writes a checkpoint of the run's current state and returns its folder
    :param save_freq: env steps between checkpoints
    :param on_checkpoint: called with each checkpoint folder (e.g. to hand it to Ray Tune)
    """

    def __init__(
        self, save: Callable[[], Path], save_freq: int, on_checkpoint: Callable[[Path], None] | None = None
    ) -> None:
        super().__init__()
        self.save, self.save_freq, self.on_checkpoint = save, save_freq, on_checkpoint
        self.next_step = 0
        self.last_path: Path | None = None

    def _on_training_start(self) -> None:
        self.next_step = (self.num_timesteps // self.save_freq + 1) * self.save_freq

    def _on_rollout_start(self) -> None:
        if self.num_timesteps >= self.next_step:
            self.checkpoint()
            self.next_step = (self.num_timesteps // self.save_freq + 1) * self.save_freq

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self.checkpoint()

    def checkpoint(self) -> Path:
        """Write a checkpoint now.

        :return: its folder
        """
        self.last_path = self.save()
        if self.on_checkpoint is not None:
            self.on_checkpoint(self.last_path)
        return self.last_path
