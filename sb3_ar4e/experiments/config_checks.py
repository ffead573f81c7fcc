"""The checks a :class:`~sb3_ar4e.experiments.config.TrainConfig` passes before any run directory exists: each
refuses bad input with an error that names the field and what it expects."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

from sb3_ar4e.curiosity.novelty import make_episodic_novelty
from sb3_ar4e.experiments.fields import CHOICES, CURIOSITY_FIELDS, DEFAULT_LOSSES
from sb3_ar4e.experiments.presets import ADDED_FIELDS, PRESETS
from sb3_ar4e.recurrent_a2c.validation import (
    SELF_IMITATION_REWARDS,
    check_extrinsic_gamma,
    check_intrinsic_returns,
    check_self_imitation_replay,
    has_extrinsic_value_head,
)
from sb3_ar4e.success_fade import SuccessFade

if TYPE_CHECKING:
    from sb3_ar4e.experiments.config import TrainConfig

#: Fields that count something, so must be at least 1.
POSITIVE_FIELDS = (
    "n_envs",
    "n_steps",
    "frame_stack",
    "checkpoint_freq",
    "keep_checkpoints",
    "position_interval",
    "stats_window",
    "log_interval",
    "torch_threads",
    "curiosity_epochs",
)


def check_field_types(config: Any) -> None:
    """Refuse a non-number in a numeric field (e.g. ``--set learning_rate=abc``) and a non-boolean in a boolean
    one (``--set center_reward=yes``) before SB3 gets it.

    :param config: a dataclass whose field annotations are strings such as ``"float | None"``
    :raises ValueError: naming the field, the kind it expects and the value given
    """
    for item in dataclasses.fields(config):
        value, kinds = getattr(config, item.name), str(item.type).replace(" ", "").split("|")
        if value is None and "None" in kinds:
            continue
        if kinds == ["bool"] and not isinstance(value, bool):
            raise ValueError(f"{item.name} must be True or False, got {value!r}")
        numeric = (int,) if kinds[0] == "int" else (int, float) if kinds[0] == "float" else None
        if numeric and (isinstance(value, bool) or not isinstance(value, numeric)):
            raise ValueError(f"{item.name} must be {'an int' if kinds[0] == 'int' else 'a number'}, got {value!r}")


def check_config(config: TrainConfig) -> None:
    """Refuse values out of range and options that contradict each other.

    :param config: a config whose method, algorithm, task, setting and loss row are already canonical
    :raises ValueError: naming the fields at fault and what they need
    """
    check_self_imitation(config)
    check_curiosity(config)
    for name, valid in CHOICES.items():
        if getattr(config, name) not in valid:
            raise ValueError(f"{name} must be one of {', '.join(map(repr, valid))}, got {getattr(config, name)!r}")
    for name in POSITIVE_FIELDS:
        if int(getattr(config, name)) < 1:
            raise ValueError(f"{name} must be at least 1, got {getattr(config, name)!r}")
    if config.total_timesteps < 0:
        raise ValueError(f"total_timesteps must be >= 0, got {config.total_timesteps}")
    if "setting" in config.env_kwargs:
        raise ValueError("give the setting as TrainConfig.setting, not in env_kwargs")


def check_self_imitation(config: TrainConfig) -> None:
    """Refuse self-imitation and value-head options that the algorithm or the other options leave without effect.

    :param config: the config to check
    :raises ValueError: naming the option and what it needs
    """
    if config.sil_updates and config.algo != "recurrent_a2c":
        raise ValueError(f"sil_updates (self-imitation) is a RecurrentA2C option; got algo={config.algo!r}")
    if config.sil_reward not in SELF_IMITATION_REWARDS:
        raise ValueError(f"sil_reward must be one of {SELF_IMITATION_REWARDS}, got {config.sil_reward!r}")
    check_intrinsic_returns(config.intrinsic_returns, config.sil_updates, config.sil_reward)
    if config.intrinsic_returns != "episodic" and (config.method == "none" or config.algo != "recurrent_a2c"):
        raise ValueError(
            f"intrinsic_returns={config.intrinsic_returns!r} splits r_i from r_e in RecurrentA2C's value: it needs "
            f"a curiosity method and algo='recurrent_a2c'; got method={config.method!r}, algo={config.algo!r}"
        )
    if config.sil_reward != "total" and not config.sil_updates:
        raise ValueError(f"sil_reward={config.sil_reward!r} picks what self-imitation replays: set sil_updates > 0")
    check_self_imitation_replay(config.sil_timeout_bootstrap, config.sil_replay)
    if (not config.sil_timeout_bootstrap or config.sil_replay != "beating") and not config.sil_updates:
        raise ValueError("sil_timeout_bootstrap and sil_replay pick what self-imitation replays: set sil_updates > 0")
    if config.extrinsic_gamma is not None and config.algo != "recurrent_a2c":
        raise ValueError(f"extrinsic_gamma is a RecurrentA2C option; got algo={config.algo!r}")
    value_head = has_extrinsic_value_head(config.sil_updates, config.sil_reward, config.intrinsic_returns)
    check_extrinsic_gamma(config.extrinsic_gamma, value_head)


def check_curiosity(config: TrainConfig) -> None:
    """Refuse curiosity options that the method or the other options leave without effect, and a run without
    curiosity that sets one.

    :param config: the config to check
    :raises ValueError: naming the option and what it needs
    """
    if config.share_features and config.method != "ar4e":
        raise ValueError("share_features feeds AR4E's phi to the policy; it needs method='ar4e'")
    if config.lifelong_novelty and config.episodic_novelty is None:
        raise ValueError("lifelong_novelty acts on the factor of episodic_novelty: set episodic_novelty too")
    if config.novelty_kwargs and config.episodic_novelty is None:
        raise ValueError("novelty_kwargs sets the episodic factor's class: set episodic_novelty too")
    if config.novelty_kwargs:
        try:  # cheap (the reachability network is built at the first frame): refused before a run dir exists
            make_episodic_novelty(config.episodic_novelty, config.lifelong_novelty, **config.novelty_kwargs)
        except (TypeError, ValueError) as error:
            raise ValueError(f"novelty_kwargs: {error}") from None
    if config.curiosity_in_background is not None and not isinstance(config.curiosity_in_background, bool):
        raise ValueError(f"curiosity_in_background must be true, false or null, got {config.curiosity_in_background!r}")
    if config.share_features and config.curiosity_in_background:
        raise ValueError(
            "curiosity_in_background trains the module while the policy updates; with share_features both "
            "would write the same forward model at once: set one of them to false"
        )
    if config.method != "ar4e" and config.losses != DEFAULT_LOSSES:
        raise ValueError(f"losses={config.losses!r} picks a Table III row of AR4E; it needs method='ar4e'")
    if config.success_fade is not None:
        try:  # the fade's own check, named by this field
            SuccessFade(config.success_fade)
        except ValueError as error:
            raise ValueError(f"success_fade is the fade's full_at: {error}") from None
    if config.method != "none":
        return
    if config.intrinsic_only:
        raise ValueError("intrinsic_only needs a curiosity method ('ar4e' or 'icm'): method 'none' has no r_i")
    if config.eta is not None or config.beta is not None:
        raise ValueError("eta and beta set the curiosity module; method 'none' has none")
    curious = [name for name in sorted(CURIOSITY_FIELDS) if getattr(config, name) not in _neutral_values(config, name)]
    if curious:
        raise ValueError(f"{', '.join(curious)} set the curiosity module; method 'none' has none")


def _neutral_values(config: TrainConfig, name: str) -> list[Any]:
    """Values of a curiosity field that a run without curiosity may hold: today's default, the paper's, and
    the value of runs saved before the field existed."""
    item = next(f for f in dataclasses.fields(config) if f.name == name)
    values = [item.default_factory() if item.default_factory is not dataclasses.MISSING else item.default]
    for source in (ADDED_FIELDS, PRESETS["paper"]):
        if name in source:
            values.append(source[name])
    return values
