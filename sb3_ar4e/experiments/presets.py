"""Sets of TrainConfig values besides its defaults: the presets one flag away (``train --preset NAME``), the one
``train`` starts from when none is named, and the values that reproduce a run saved before a field existed."""

from __future__ import annotations

from typing import Any

from sb3_ar4e.experiments.fields import ALGORITHMS, CURIOSITY_FIELDS, METHODS, canonical_choice

#: Fields added after runs were published, with the value that reproduces a run saved without them.
ADDED_FIELDS: dict[str, Any] = {
    "task": "mywayhome",
    "normalize_features": False,
    "feature_reduction": None,
    "normalize_reward": None,
    "episodic_novelty": None,
    "total_reward_clip": None,
    "share_features": False,
    "timeout_as_terminal": False,
    "adam_eps": None,
    "wrapper_kwargs": {},
    "vec_env": "dummy",
    "curiosity_in_background": False,
    "lifelong_novelty": False,
    "frame_stack": 1,
    "center_reward": False,
    "sil_updates": 0,
    "sil_reward": "total",
    "intrinsic_returns": "episodic",
    "success_fade": None,
    "extrinsic_gamma": None,
    "sil_timeout_bootstrap": True,
    "sil_replay": "beating",
    "novelty_after_normalization": False,
    "novelty_kwargs": {},
}

#: Named sets of values one flag away (``train --preset NAME``). ``paper``: the paper's exact setup (its
#: module learning rate, eq. 6 as printed, SB3's bootstrapped timeouts), where TrainConfig's field defaults
#: (``base``) are the reward remedies measured on this project's machine (docs/results.md). ``sil``: the learner
#: that reached the goal on dense MyWayHome (docs/results.md, Self-imitation): A3C's rate per env step,
#: bootstrapped timeouts and self-imitation, of r_e alone with curiosity; it costs 2.4x the time per env step.
#: ``search`` (``train``'s default, :data:`DEFAULT_PRESET`): ``sil`` with the settings that found a goal far from
#: the start most often (very sparse MyWayHome and the 2x3 maze, docs/results.md "Reachability that learns at
#: once"): the SIL paper's replay of every success, r_e discounted at 0.999 with no living reward, A3C's module
#: update rate, and the reachability factor whose network trains 4 times per interval at 1e-3.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "curiosity_learning_rate": 1e-4,
        "normalize_features": False,
        "feature_reduction": None,
        "normalize_reward": None,
        "center_reward": False,
        "episodic_novelty": None,
        "total_reward_clip": None,
        "success_fade": None,
        "timeout_as_terminal": False,
        "adam_eps": None,
        "learning_rate": 1e-4,
        "share_features": True,
        "sil_updates": 0,
    },
    "sil": {
        "learning_rate": 7e-4,
        "timeout_as_terminal": False,
        "sil_updates": 2,
        "sil_reward": "extrinsic",
    },
}
PRESETS["search"] = {
    **PRESETS["sil"],
    "sil_replay": "rewarded",
    "sil_timeout_bootstrap": False,
    "extrinsic_gamma": 0.999,
    "env_kwargs": {"living_reward": 0},
    "curiosity_epochs": 2,
    "curiosity_batch_size": 40,
    "episodic_novelty": "reachability",
    "novelty_kwargs": {"updates": 4, "learning_rate": 1e-3},
}

#: ``base``: TrainConfig's own field defaults, the paper's agent with the reward remedies and no self-imitation
#: (no goal beyond a random agent's reach by 2M steps here, docs/results.md), which every other preset changes.
PRESETS["base"] = {}

#: The preset ``train`` starts a new RecurrentA2C run from when none is named: the learner that reached a goal
#: far from the start most often here (very sparse MyWayHome, the 2x3 maze). A run of another ``--algo`` starts
#: from ``base``, since self-imitation and the extrinsic value head are RecurrentA2C's.
DEFAULT_PRESET = "search"

#: A preset's field that holds only beside its value of another: ``search``'s ``novelty_kwargs`` are its
#: reachability factor's settings, so a run that names another ``episodic_novelty`` does not take them.
TIED_FIELDS: dict[str, str] = {"novelty_kwargs": "episodic_novelty"}

# a run without curiosity takes none of these: it has no module, and no r_i to tell r_e from
_CURIOSITY_ONLY = CURIOSITY_FIELDS | {"sil_reward", "extrinsic_gamma", "intrinsic_returns"}


def default_preset(algo: str = "recurrent_a2c") -> str:
    """The preset a new run starts from when it names none: :data:`DEFAULT_PRESET` for RecurrentA2C, ``base``
    for another algorithm.

    :param algo: the run's algorithm
    """
    return DEFAULT_PRESET if canonical_choice(algo, ALGORITHMS, "algorithm") == "recurrent_a2c" else "base"


def preset_values(name: str, method: str = "ar4e") -> dict[str, Any]:
    """The fields a preset sets, for a run of ``method`` (a run without curiosity takes no module field,
    self-imitates its one reward and discounts it at the preset's ``extrinsic_gamma``; only AR4E shares phi).

    :param name: one of :data:`PRESETS`
    :param method: the run's method
    :raises ValueError: naming the presets
    """
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; valid: {', '.join(PRESETS)}")
    values = dict(PRESETS[name])
    method = canonical_choice(method, METHODS, "method")
    if method != "ar4e":  # phi is AR4E's forward model's: ICM's baseline (Pathak et al.) has its own policy CNN
        values.pop("share_features", None)
    if method == "none":
        if "extrinsic_gamma" in values:  # its one reward is r_e, discounted as the curious run discounts r_e
            values["gamma"] = values["extrinsic_gamma"]
        values = {key: value for key, value in values.items() if key not in _CURIOSITY_ONLY}
    return values


def with_preset(name: str, given: dict[str, Any]) -> dict[str, Any]:
    """The ``given`` fields over preset ``name``'s values for their method, as ``train --preset`` takes them: a
    dict field adds its keys to the preset's dict, and a field given drops the preset's settings tied to it
    (:data:`TIED_FIELDS`).

    :param name: one of :data:`PRESETS`
    :param given: TrainConfig fields (``method`` among them, or the default method)
    :raises ValueError: naming the presets
    """
    values = preset_values(name, given.get("method", "ar4e"))
    for tied, field in TIED_FIELDS.items():
        if field in given and given[field] != values.get(field):
            values.pop(tied, None)  # the preset's reachability settings do not fit another factor
    for field, value in given.items():
        if isinstance(value, dict) and isinstance(values.get(field), dict):
            value = {**values[field], **value}  # adds to the preset's keys: the maze keeps living_reward 0
        values[field] = value
    return values
