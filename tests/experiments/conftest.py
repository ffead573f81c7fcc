"""Fixtures of the experiments tests: tiny configs on the real MyWayHome env, one trained AR4E run shared
by the read-only tests, and synthetic run directories for the plots."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from sb3_ar4e.experiments import METHODS, TrainConfig, train
from sb3_ar4e.experiments.cli import main
from sb3_ar4e.experiments.run_dir import write_run_config

#: 120 tics at action repeat 4: 30-step episodes, so a few hundred steps finish several of them.
SHORT_EPISODES = {"episode_timeout": 120}


def run_cli(capture, *argv: str) -> tuple[int, str, str]:
    """Run ``python -m sb3_ar4e`` in-process.

    :param capture: pytest's ``capsys`` or ``capfd``
    :param argv: the command line
    :return: exit status, stdout, stderr
    """
    try:
        status = main(list(argv))
    except SystemExit as exit_:
        status = exit_.code
    captured = capture.readouterr()
    return status, captured.out, captured.err


def tiny_config(logdir: Path, **changes) -> TrainConfig:
    """Two envs, 30-step episodes, 120 steps, a checkpoint every 40 steps, TensorBoard every rollout, on the CPU.

    :param logdir: parent of the run directory
    :param changes: fields to change
    """
    config = TrainConfig(
        n_envs=2,
        total_timesteps=120,
        checkpoint_freq=40,
        keep_checkpoints=10,
        position_interval=1,
        log_interval=1,
        device="cpu",
        env_kwargs=SHORT_EPISODES,
        logdir=str(logdir),
    )
    return dataclasses.replace(config, **changes)


@pytest.fixture(scope="session")
def trained_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An AR4E run of 120 dense steps with checkpoints at 40, 80 and 120 (shared: tests only add files to it)."""
    return train(tiny_config(tmp_path_factory.mktemp("runs")), progress="none")


def make_synthetic_run(root: Path, method: str, seed: int, setting: str = "dense", n_episodes: int = 60) -> Path:
    """A run directory with a config and episode and position logs but no checkpoint (no env needed).

    Success rises from 0 to 1 over the episodes, differently per method and seed.

    :param root: parent folder
    :param method: the run's method
    :param seed: the run's seed
    :param setting: the run's setting
    :param n_episodes: rows of episodes.csv
    """
    config = TrainConfig(method=method, setting=setting, seed=seed, logdir=str(root))
    run_dir = root / config.run_name()
    write_run_config(run_dir, config)
    rng = np.random.default_rng([seed, METHODS.index(method)])
    steps = np.cumsum(rng.integers(100, 500, n_episodes))
    success = rng.random(n_episodes) < np.linspace(0.0, 1.0, n_episodes)
    with open(run_dir / "episodes.csv", "w") as file:
        file.write("step,extrinsic_return,length,success,intrinsic_return,env,time_s\n")
        for step, ok in zip(steps, success, strict=True):
            file.write(f"{step},{1.0 if ok else -0.05},{300},{int(ok)},{0.5},0,1.0\n")
    with open(run_dir / "positions.csv", "w") as file:
        file.write("step,env,x,y\n")
        for step, (x, y) in enumerate(rng.uniform([400, -700], [1100, 100], size=(500, 2))):
            file.write(f"{step},0,{x:.0f},{y:.0f}\n")
    return run_dir
