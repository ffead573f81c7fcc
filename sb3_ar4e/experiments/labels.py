"""The names of runs in plots and reports: the method, its variants, the preset a run holds and the
hyper-parameters it changes from that preset."""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

from sb3_ar4e.experiments.fields import DEFAULT_LOSSES

if TYPE_CHECKING:  # config imports this module; a label needs only a config's attributes and methods
    from sb3_ar4e.experiments.config import TrainConfig


def _short(value: Any) -> str:
    return f"{value:g}" if isinstance(value, float) else json.dumps(value) if isinstance(value, dict) else str(value)


def _settings(name: str, value: Any, preset_value: Any) -> list[str]:
    """``name=value``; a dict changed from the preset's dict names only its keys that differ, as
    ``name.key=value``, and a key it drops as ``no name.key``."""
    if not (isinstance(value, dict) and isinstance(preset_value, dict)):
        return [f"{name}={_short(value)}"]
    changed = [f"{name}.{key}={_short(item)}" for key, item in value.items() if preset_value.get(key, object()) != item]
    return changed + [f"no {name}.{key}" for key in preset_value if key not in value]


def run_label(config: TrainConfig, hyperparameters: Iterable[str] | None = None, name_preset: bool = True) -> str:
    """The label of :meth:`TrainConfig.label <sb3_ar4e.experiments.config.TrainConfig.label>`.

    :param config: the run's config
    :param hyperparameters: name only these of the hyper-parameters changed from its preset (None: all of them)
    :param name_preset: name the preset the run holds (never ``base``, the field defaults)
    :return: a label shared by the runs that differ only in seed
    """
    algo = {"recurrent_a2c": "A2C", "a2c": "A2C-FF", "ppo": "PPO", "recurrent_ppo": "PPO"}[config.algo]
    label = {"ar4e": "AR4E", "icm": "ICM", "none": f"{algo} without curiosity"}[config.method]
    if config.curiosity and config.algo != "recurrent_a2c":
        label += f" / {algo}"
    if config.losses != DEFAULT_LOSSES:
        label += f" [{config.losses}]"
    if config.intrinsic_only:
        label += ", r_i only"
    if config.init_from:
        label += ", fine-tuned"
    preset = config.nearest_preset()
    changed = config.changed_hyperparameters(preset)
    if hyperparameters is not None:
        changed = {name: value for name, value in changed.items() if name in set(hyperparameters)}
    settings = [preset] if name_preset and preset != "base" else []
    reference = config.preset_reference(preset)
    for name, value in changed.items():
        settings += _settings(name, value, getattr(reference, name))
    return label + f" ({', '.join(settings)})" if settings else label


def distinguishing_labels(configs: Sequence[TrainConfig]) -> list[str]:
    """Labels for runs shown together: each names only the hyper-parameters whose values differ among these
    runs, and the preset only where the runs hold more than one, so a study whose runs all share ``n_envs=2``
    reads ``AR4E``, while two learning rates stay apart.

    :param configs: the runs' configs
    :return: one label per config
    """
    resolved = [config.resolved() for config in configs]
    presets = [config.nearest_preset() for config in configs]
    changes = [config.changed_hyperparameters(preset) for config, preset in zip(configs, presets, strict=True)]
    names = {name for changed in changes for name in changed}
    varying = {name for name in names if len({json.dumps(getattr(c, name), sort_keys=True) for c in resolved}) > 1}
    return [run_label(config, varying, name_preset=len(set(presets)) > 1) for config in configs]
