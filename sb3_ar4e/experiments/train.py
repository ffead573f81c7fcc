"""train(): the one code path of every training run (the CLI, the examples and studies call it)."""

from __future__ import annotations

import functools
import os
import shutil
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import configure
from stable_baselines3.common.save_util import load_from_zip_file

from sb3_ar4e.callback import AR4ECallback
from sb3_ar4e.curiosity import CuriosityModule
from sb3_ar4e.envs import EngineError
from sb3_ar4e.experiments.builders import (
    make_curiosity_callback,
    make_curiosity_module,
    make_env,
    make_model,
    make_training_env,
)
from sb3_ar4e.experiments.checkpoints import (
    MODEL_FILE,
    MODULE_FILE,
    RunCheckpointCallback,
    discard_checkpoints_after,
    latest_checkpoint,
    load_checkpoint,
    read_checkpoint_state,
    resolve_checkpoint,
    write_run_checkpoint,
)
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.experiments.episodes import EpisodeLogCallback
from sb3_ar4e.experiments.progress import make_progress_callback
from sb3_ar4e.experiments.reporting import ReportCallback, ReportFn
from sb3_ar4e.experiments.run_dir import RunPaths, check_writable, read_run_config, write_run_config
from sb3_ar4e.experiments.summary import SUMMARY_FILE, write_summary
from sb3_ar4e.recurrent_a2c.extrinsic_value import with_new_extrinsic_value_head
from sb3_ar4e.shared_features import share_forward_model


def default_run_dir(config: TrainConfig) -> Path:
    """``<logdir>/<run name>``, e.g. ``runs/ar4e-dense-s0``.

    :param config: the run's config
    """
    return Path(config.logdir) / config.resolved().run_name()


def resume_seed(seed: int, num_timesteps: int) -> int:
    """The env seed of a run resumed at ``num_timesteps``: new episodes, not a replay of the first ones.

    :param seed: the run's seed
    :param num_timesteps: the step the run resumes at
    """
    return int(np.random.SeedSequence([seed, num_timesteps]).generate_state(1)[0] % 2**31)


def initialise_from(model: BaseAlgorithm, module: CuriosityModule | None, config: TrainConfig) -> Path:
    """Load the policy (and the curiosity module, when both runs have the same kind) of ``config.init_from``
    into a new run: Table II's fine-tuning of a pre-trained model. The module keeps this run's ``eta`` and
    learning rate.

    :param model: the new run's agent
    :param module: the new run's curiosity module, or None
    :param config: the new run's (resolved) config
    :return: the checkpoint loaded
    """
    assert config.init_from is not None
    source = resolve_checkpoint(config.init_from)
    source_values = read_checkpoint_state(source).config or read_run_config(source.parent.parent).to_dict()
    source_config = TrainConfig.from_saved(source_values)
    if source_config.algo != config.algo:
        raise ValueError(f"init_from {config.init_from} trained a {source_config.algo} policy, not {config.algo}")
    _, params, _ = load_from_zip_file(str(source / MODEL_FILE), device=model.device, load_data=False)
    params = with_new_extrinsic_value_head(params, model.policy)  # a run that adds self-imitation's r_e head
    model.set_parameters(params, exact_match=True, device=model.device)
    if module is not None and (source / MODULE_FILE).is_file():
        if source_config.method != config.method:
            raise ValueError(
                f"init_from {config.init_from} trained a {source_config.method} module; this run uses {config.method}"
            )
        module.restore(source / MODULE_FILE)
        module.eta = config.eta
        for group in module.optimizer.param_groups:
            group["lr"] = config.curiosity_learning_rate
    return source


def _checkpoint_to_resume(config: TrainConfig, paths: RunPaths, resume: bool | str | os.PathLike) -> Path | None:
    """Check the run directory for a new run or a resume, before anything else is written; return the
    checkpoint to resume from (None for a new run, or for a resume of a run stopped before its first
    checkpoint, whose logs are then cleared so it starts over)."""
    if resume is False:
        if paths.root.is_dir() and any(paths.root.iterdir()):
            state = (
                "" if latest_checkpoint(paths.root) else ", stopped before its first checkpoint (resume starts it over)"
            )
            raise FileExistsError(
                f"{paths.root} already holds a run{state}; resume it (resume=True, --resume) or pick another directory"
            )
        if config.init_from:
            resolve_checkpoint(config.init_from)  # names a bad --init-from before the new run exists
        return None
    read_run_config(paths.root).check_resumable(config, paths.root)
    if resume is not True:
        return resolve_checkpoint(resume)
    start = latest_checkpoint(paths.root)
    if start is None:  # stopped before its first checkpoint: nothing to keep, so it starts over
        for log in (paths.episodes, paths.positions, paths.root / SUMMARY_FILE):
            log.unlink(missing_ok=True)
        shutil.rmtree(paths.tensorboard, ignore_errors=True)
        shutil.rmtree(paths.checkpoints, ignore_errors=True)  # unfinished temporary folders only
    return start


def _callback_chain(
    curiosity: AR4ECallback | None,
    config: TrainConfig,
    episode_log: EpisodeLogCallback,
    checkpointer: RunCheckpointCallback,
    progress: str,
    report: ReportFn | None,
    report_interval: int,
) -> list[BaseCallback]:
    """The run's callbacks, in order: the module trains at a rollout end before the log flushes and the
    report reads it; checkpoints come at the next rollout start, after the policy update."""
    chain: list[BaseCallback] = [curiosity] if curiosity is not None else []
    chain += [episode_log, checkpointer]
    shown = make_progress_callback(progress, episode_log, config.total_timesteps)
    chain += [shown] if shown is not None else []
    chain += [ReportCallback(report, episode_log, report_interval)] if report is not None else []
    return chain


def train(
    config: TrainConfig,
    run_dir: str | os.PathLike | None = None,
    *,
    resume: bool | str | os.PathLike = False,
    report: ReportFn | None = None,
    report_interval: int = 0,
    on_checkpoint: Callable[[Path], None] | None = None,
    progress: str = "auto",
    callbacks: Sequence[BaseCallback] = (),
    verbose: int = 0,
) -> Path:
    """Train one run and write its directory: ``config.json``, ``episodes.csv``, ``positions.csv``,
    ``tensorboard/``, ``checkpoints/`` (every ``config.checkpoint_freq`` steps, at the end, on Ctrl-C) and, when
    it stops, ``summary.json`` (success, map cells and the curiosity diagnostics per 100k steps).

    Method ``none`` trains the agent on the Monitor-wrapped envs; ``ar4e`` and ``icm`` wrap them in an
    :class:`~sb3_ar4e.AR4ERewardWrapper` (Monitor inside, so logged returns are extrinsic) and train the
    module with an :class:`~sb3_ar4e.AR4ECallback`.

    :param config: the run's config
    :param run_dir: the run directory (default ``<config.logdir>/<config.run_name()>``)
    :param resume: True continues from the run's latest checkpoint, a path from that checkpoint: same step
        count, policy, curiosity module, both optimizers and RNG states; the envs start new episodes
    :param report: called with a :class:`TrainingReport` at rollout ends; returning False stops the run
    :param report_interval: minimum env steps between two reports (0: every rollout)
    :param on_checkpoint: called with every checkpoint folder written
    :param progress: ``"auto"`` (bar on a terminal, lines otherwise), ``"bar"``, ``"lines"`` or ``"none"``
    :param callbacks: further SB3 callbacks
    :param verbose: 1 also prints SB3's log tables
    :raises ConfigMismatchError: on a resume whose config differs in a field that changes what is learnt
    :raises KeyboardInterrupt: after writing a checkpoint
    :raises EngineError: when an env's ViZDoom engine died, after writing a checkpoint (``resume`` goes on)
    :return: the run directory
    """
    config = config.resolved()
    if str(config.device).startswith("cuda") and not th.cuda.is_available():
        raise ValueError(
            f"device={config.device!r}, but torch sees no CUDA GPU here (torch.cuda.is_available() is False); "
            "use device 'cpu' or 'auto'"
        )
    paths = RunPaths.of(run_dir if run_dir is not None else default_run_dir(config))
    start = _checkpoint_to_resume(config, paths, resume)
    check_writable(paths.root)
    th.set_num_threads(config.torch_threads)
    state = read_checkpoint_state(start) if start is not None else None
    if state is not None and config.total_timesteps < state.num_timesteps:
        raise ValueError(
            f"{paths.root} is at step {state.num_timesteps:,}; total_timesteps (--timesteps) is the run's total, "
            f"not more steps: give at least {state.num_timesteps:,} to resume it"
        )
    env_seed = config.seed if state is None else resume_seed(config.seed, state.num_timesteps)
    venv = make_env(config, seed=env_seed)
    env = venv
    episode_log: EpisodeLogCallback | None = None
    try:
        module = make_curiosity_module(config, venv)
        env = make_training_env(config, venv, module)
        if start is not None:
            model, state = load_checkpoint(start, config, env, module)
            if config.share_features:  # the loaded policy holds its own copy of the forward model
                share_forward_model(model, module)
            env.seed(env_seed)  # SB3's load re-seeds the envs with the run's seed
            # the steps after the checkpoint are replayed: their logs and checkpoints go
            EpisodeLogCallback.truncate(paths.episodes, state.episodes_bytes)
            EpisodeLogCallback.truncate(paths.positions, state.positions_bytes)
            discard_checkpoints_after(paths.root, state.num_timesteps)
        else:
            model = make_model(config, env, module)
            if config.init_from:
                initialise_from(model, module, config)
        write_run_config(paths.root, config)  # only once everything was built: a failed start leaves no run
        model.set_logger(configure(str(paths.tensorboard), ["tensorboard", "stdout"] if verbose else ["tensorboard"]))

        episode_log = EpisodeLogCallback(
            paths.episodes,
            paths.positions,
            config.position_interval,
            config.stats_window,
            state.elapsed_s if state else 0,
        )
        curiosity = make_curiosity_callback(config, module)
        save = functools.partial(
            _write_checkpoint, curiosity, paths.root, model, module, episode_log, config, config.keep_checkpoints
        )
        checkpointer = RunCheckpointCallback(save, config.checkpoint_freq, on_checkpoint)
        chain = _callback_chain(curiosity, config, episode_log, checkpointer, progress, report, report_interval)
        try:
            model.learn(
                max(0, config.total_timesteps - model.num_timesteps),
                callback=CallbackList([*chain, *callbacks]),
                log_interval=config.log_interval,
                reset_num_timesteps=False,
            )
        except KeyboardInterrupt:
            path = checkpointer.checkpoint()
            print(f"\nInterrupted at step {model.num_timesteps}: checkpoint written to {path}", flush=True)
            raise
        except EngineError as error:  # the policy and module are whole (updates finish before envs step)
            path = checkpointer.checkpoint()
            raise EngineError(
                f"{error}\nStopped at step {model.num_timesteps}: checkpoint written to {path}"
            ) from error
    finally:
        if episode_log is not None:
            episode_log.close()
        _close_quietly(env)
        if episode_log is not None:
            _summarise_quietly(paths.root)
    return paths.root


def _write_checkpoint(curiosity: AR4ECallback | None, *args: Any) -> Path:
    """:func:`write_run_checkpoint` once a background update of the module has finished (never mid-update)
    and the steps since the last rollout end have been paid (the reward statistics a resume needs)."""
    if curiosity is not None:
        curiosity.settle()
    return write_run_checkpoint(*args)


def _summarise_quietly(run_dir: Path) -> None:
    """Write the run's summary.json; a failure warns instead of hiding the run's own outcome."""
    try:
        write_summary(run_dir)
    except Exception as error:
        warnings.warn(f"writing {run_dir}/summary.json failed: {error}", RuntimeWarning, stacklevel=2)


def _close_quietly(env: object) -> None:
    """Close the envs; after Ctrl-C the engine processes may already be gone (they get the SIGINT too)."""
    try:
        env.close()  # type: ignore[attr-defined]
    except Exception as error:  # a failing close must not hide the run's own outcome
        warnings.warn(f"closing the envs failed: {error}", RuntimeWarning, stacklevel=2)
