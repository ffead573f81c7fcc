"""The grid of a study: methods x settings x seeds (x AR4E loss rows), one :class:`TrainConfig` per cell."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path

from sb3_ar4e.envs import normalize_setting
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.experiments.fields import DEFAULT_LOSSES, canonical_loss_row


def _unique(values: Sequence[str]) -> list[str]:
    return list(dict.fromkeys(values))


def build_grid(
    methods: Sequence[str],
    settings: Sequence[str],
    seeds: Sequence[int],
    base: TrainConfig | Mapping[str, TrainConfig] | None = None,
    losses: Sequence[str] = (DEFAULT_LOSSES,),
) -> list[TrainConfig]:
    """One config per cell, every other field from ``base``. Cells are ordered seed first, so that with
    fewer slots than cells the first complete method x setting comparison (seed 0) finishes first.

    :param methods: ``ar4e``, ``icm``, ``none``
    :param settings: ``dense``, ``sparse``, ``very_sparse``
    :param seeds: the seeds of every method x setting
    :param base: the config the cells vary (default: ``TrainConfig()``), or one per method
    :param losses: AR4E's Table III rows; each gives its own AR4E cells, other methods get one cell
    :raises ValueError: on an empty axis or a value ``TrainConfig`` rejects
    :return: the cells' configs
    """
    methods, seeds = _unique([m.strip().lower() for m in methods]), list(dict.fromkeys(int(s) for s in seeds))
    bases = {method: _base_of(base, method) for method in methods}
    settings = _unique([normalize_setting(s) for s in settings])
    rows = _unique([canonical_loss_row(row) for row in losses])
    for axis, values in (("methods", methods), ("settings", settings), ("seeds", seeds), ("losses", rows)):
        if not values:
            raise ValueError(f"a study needs at least one of {axis}")
    configs: list[TrainConfig] = []
    for seed in seeds:
        for setting in settings:
            for method in methods:
                for row in rows if method == "ar4e" else [DEFAULT_LOSSES]:
                    try:
                        cell = dataclasses.replace(bases[method], method=method, setting=setting, seed=seed, losses=row)
                    except ValueError as error:
                        raise ValueError(f"cell {method}/{setting}/seed {seed}: {error}") from error
                    configs.append(cell)
    return configs


def _base_of(base: TrainConfig | Mapping[str, TrainConfig] | None, method: str) -> TrainConfig:
    """The config a method's cells vary, its ``init_from`` made absolute (trials run elsewhere)."""
    if isinstance(base, Mapping):
        if method not in base:
            raise ValueError(f"no base config for method {method!r}; given for: {', '.join(base)}")
        base = base[method]
    base = base if base is not None else TrainConfig()
    if base.init_from:
        base = dataclasses.replace(base, init_from=str(Path(base.init_from).resolve()))
    return base


def parse_list(text: str) -> list[str]:
    """``"ar4e, icm"`` -> ``["ar4e", "icm"]``.

    :param text: comma-separated values
    """
    return [item.strip() for item in text.split(",") if item.strip()]


def parse_seeds(text: str) -> list[int]:
    """``"0,1,2"`` or a range ``"0-4"`` (both ends included) -> a list of seeds.

    :param text: comma-separated seeds or ``first-last`` ranges
    :raises ValueError: on anything else
    """
    seeds: list[int] = []
    for item in parse_list(text):
        first, dash, last = item.partition("-")
        if dash and first:
            seeds.extend(range(int(first), int(last) + 1))
        else:
            seeds.append(int(item))
    return seeds
