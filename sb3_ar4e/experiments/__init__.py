"""Experiments: train, evaluate and plot the paper's AR4E / ICM / A2C comparison on VizDoom MyWayHome.

``python -m sb3_ar4e train|evaluate|plot`` is a thin layer over these functions.
"""

from sb3_ar4e.experiments.builders import make_curiosity_module, make_env, make_model
from sb3_ar4e.experiments.checkpoints import (
    CheckpointState,
    latest_checkpoint,
    load_checkpoint,
    resolve_checkpoint,
    save_checkpoint,
    write_run_checkpoint,
)
from sb3_ar4e.experiments.config import ConfigMismatchError, TrainConfig
from sb3_ar4e.experiments.coverage import visited_cells
from sb3_ar4e.experiments.episodes import read_episodes, read_positions, summarize_episodes
from sb3_ar4e.experiments.evaluate import EvaluationResult, evaluate, evaluate_run
from sb3_ar4e.experiments.fields import ALGORITHMS, METHODS, RESUMABLE_FIELDS
from sb3_ar4e.experiments.plotting import plot_arm_responses, plot_exploration_map, plot_learning_curves, plot_runs
from sb3_ar4e.experiments.reporting import TrainingReport
from sb3_ar4e.experiments.run_dir import RunDirError, RunPaths, read_run_config
from sb3_ar4e.experiments.train import default_run_dir, train

__all__ = [
    "ALGORITHMS",
    "METHODS",
    "RESUMABLE_FIELDS",
    "CheckpointState",
    "ConfigMismatchError",
    "EvaluationResult",
    "RunDirError",
    "RunPaths",
    "TrainConfig",
    "TrainingReport",
    "default_run_dir",
    "evaluate",
    "evaluate_run",
    "latest_checkpoint",
    "load_checkpoint",
    "make_curiosity_module",
    "make_env",
    "make_model",
    "plot_arm_responses",
    "plot_exploration_map",
    "plot_learning_curves",
    "plot_runs",
    "read_episodes",
    "read_positions",
    "read_run_config",
    "resolve_checkpoint",
    "save_checkpoint",
    "summarize_episodes",
    "train",
    "visited_cells",
    "write_run_checkpoint",
]
