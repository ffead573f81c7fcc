"""Diagnostics a factor collects at every step and the callback logs once per rollout."""

from __future__ import annotations

import numpy as np


class MeansSincePop:
    """Named values collected step after step; :meth:`pop` returns each name's mean and starts afresh."""

    def __init__(self) -> None:
        self._values: dict[str, list[float]] = {}

    def add(self, name: str, value: float) -> None:
        """:param name: the diagnostic's name
        :param value: one value of it"""
        self._values.setdefault(name, []).append(value)

    def pop(self) -> dict[str, float]:
        """:return: the mean of each name's values since the last call (names without a value are missing)"""
        means = {name: float(np.mean(values)) for name, values in self._values.items()}
        self._values = {}
        return means
