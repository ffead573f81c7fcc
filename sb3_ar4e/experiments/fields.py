"""What TrainConfig's fields may hold and how they group: the methods, algorithms, tasks and loss rows, the
closed choices of other fields, and the fields that only a curiosity module reads, that a resume may change,
or that a label spells out."""

from __future__ import annotations

from typing import Any

from sb3_ar4e.curiosity import LOSS_ROWS, parse_loss_row

#: ``none`` is the paper's A3C row: the same agent without curiosity.
METHODS: tuple[str, ...] = ("ar4e", "icm", "none")
ALGORITHMS: tuple[str, ...] = ("recurrent_a2c", "a2c", "ppo", "recurrent_ppo")
#: ``mywayhome``: VizDoom MyWayHome in ``setting``; ``maze``: a seeded maze of rooms (:class:`~sb3_ar4e.envs.MazeEnv`,
#: size and maze seed in ``env_kwargs``), the second sparse task every remedy is tried on.
TASKS: tuple[str, ...] = ("mywayhome", "maze")
DEFAULT_LOSSES = "L_F+L_I"

#: Fields a resumed run may change: they alter how long or where it runs, not what it learns.
RESUMABLE_FIELDS: frozenset[str] = frozenset(
    {
        "total_timesteps",
        "device",
        "checkpoint_freq",
        "keep_checkpoints",
        "position_interval",
        "stats_window",
        "log_interval",
        "torch_threads",
        "vec_env",
        "curiosity_in_background",
        "logdir",
    }
)

#: Fields :meth:`TrainConfig.label` spells out itself, or that do not change what a run learns.
LABELLED_FIELDS: tuple[str, ...] = (
    "method",
    "task",
    "setting",
    "algo",
    "total_timesteps",
    "seed",
    "device",
    "losses",
    "intrinsic_only",
    "init_from",
)
#: Fields that only a curiosity module reads.
CURIOSITY_FIELDS: frozenset[str] = frozenset(
    {
        "eta",
        "beta",
        "triplet_gamma",
        "margin",
        "curiosity_learning_rate",
        "curiosity_epochs",
        "curiosity_batch_size",
        "curiosity_kwargs",
        "wrapper_kwargs",
        "normalize_features",
        "feature_reduction",
        "normalize_reward",
        "center_reward",
        "episodic_novelty",
        "novelty_after_normalization",
        "novelty_kwargs",
        "total_reward_clip",
        "success_fade",
        "share_features",
        "curiosity_in_background",
        "lifelong_novelty",
    }
)


#: Fields with a closed set of values (None: the paper's behaviour).
CHOICES: dict[str, tuple[Any, ...]] = {
    "normalize_features": (False, True, "reward"),
    "feature_reduction": (None, "sum", "mean"),
    "normalize_reward": (None, "reward", "return", "action", "balanced"),
    "episodic_novelty": (None, "phi", "frame", "position", "reachability"),
    "lifelong_novelty": (False, True, "rnd"),
    "vec_env": ("dummy", "threaded"),
}


def canonical_choice(value: str, valid: tuple[str, ...], what: str) -> str:
    """``value`` as ``valid`` spells it (case ignored, ``-`` read as ``_``).

    :param value: the value given
    :param valid: the values allowed
    :param what: what the value is, named in the error
    :raises ValueError: listing the valid values
    """
    key = str(value).strip().lower().replace("-", "_")
    if key not in valid:
        raise ValueError(f"unknown {what} {value!r}; valid: {', '.join(valid)}")
    return key


def canonical_loss_row(losses: str) -> str:
    """The Table III row name as ``LOSS_ROWS`` spells it (e.g. ``"l_f1 + l_i"`` -> ``"L_F1+L_I"``).

    :param losses: a row name, case and spaces ignored
    :raises ValueError: listing the valid rows
    """
    parse_loss_row(losses)
    key = losses.replace(" ", "").lower()
    return next(name for name in LOSS_ROWS if name.lower() == key)
