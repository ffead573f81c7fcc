"""ActionMeanReward: a control that pays each action its usual intrinsic reward, whatever the state."""

from __future__ import annotations

from typing import Any

import numpy as np

from sb3_ar4e.curiosity.normalization import RunningMean


class ActionMeanReward:
    """Replaces each transition's r_i by the running mean r_i of the action taken: every action earns what it
    earns on average, the trend over training included, but no state earns more than another. A run with it
    beside one without tells a lead that comes from novelty from one that comes from which actions are paid
    (e.g. a bonus on every forward move).

    :param n_actions: the env's number of discrete actions
    :param window: rewards of one action that its mean mostly reflects (an exponential average once there are
        that many)
    """

    def __init__(self, n_actions: int, window: int | None = 10_000) -> None:
        if n_actions < 1:
            raise ValueError(f"n_actions must be a positive number of discrete actions, got {n_actions}")
        self.means = [RunningMean(window) for _ in range(n_actions)]

    def __call__(self, intrinsic: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Fold a step's rewards into their actions' means, then pay each transition its action's mean.

        :param intrinsic: r_i of the transitions, shape (B,)
        :param actions: a_t, int, shape (B,)
        :return: float32, shape (B,)
        """
        for action in np.unique(actions):
            self.means[action].update(intrinsic[actions == action])
        return np.array([mean.mean for mean in self.means], dtype=np.float32)[actions]

    def get_state(self) -> dict[str, Any]:
        """Each action's mean and count, to save with a checkpoint."""
        return {"means": [mean.get_state() for mean in self.means]}

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        if len(state["means"]) != len(self.means):
            raise ValueError(f"the state holds {len(state['means'])} actions' means, this env has {len(self.means)}")
        for mean, saved in zip(self.means, state["means"], strict=True):
            mean.set_state(saved)
