"""PaidTransitions: which transitions earn their intrinsic reward, and which are paid 0."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from sb3_ar4e.curiosity.spaces import action_indices


class PaidTransitions:
    """Pays r_i after some actions only, and/or only where the frame changed; every other transition is paid 0.
    The module still trains on every transition: this decides what the agent is paid, not what the module learns.

    :param n_actions: the env's number of discrete actions
    :param paid_actions: None (every action), or the indices of the actions whose transitions earn r_i: with
        ``[0]`` (MOVE_FORWARD in MyWayHome) a turn in place, which shows a new view but reaches no new place, pays 0
    :param min_frame_change: None (no test), or the least mean absolute change per pixel between s_t and s_t+1, in
        the observation's units (grey levels for uint8 frames), for a transition to earn r_i. A forward move into a
        wall leaves the frame nearly as it was: a random agent's changed 0.9-1.5 grey levels at the median on the
        maze and MyWayHome, a move that covered ground 5.7-21.6 and a turn 7.4-17.5, the least on very sparse,
        whose start is dim. ``docs/results/frame_change.py`` measures a task's frame changes; a threshold
        relative to them lost as many real moves there (``docs/results/frame_measures.py``)
    """

    def __init__(
        self, n_actions: int, paid_actions: Sequence[int] | None = None, min_frame_change: float | None = None
    ) -> None:
        if min_frame_change is not None and not min_frame_change > 0:
            raise ValueError(
                f"min_frame_change must be None or a mean change per pixel above 0, got {min_frame_change}"
            )
        indices = action_indices("paid_actions", paid_actions, n_actions)
        self.paid_actions = None if indices is None else np.asarray(indices, dtype=np.int64)
        self.min_frame_change = min_frame_change

    @property
    def pays_all(self) -> bool:
        """Whether every transition earns its r_i (nothing to test)."""
        return self.paid_actions is None and self.min_frame_change is None

    def __call__(
        self, intrinsic: np.ndarray, actions: np.ndarray, observations: np.ndarray, next_observations: np.ndarray
    ) -> np.ndarray:
        """Zero the r_i of the transitions that are not paid.

        :param intrinsic: r_i of the transitions, shape (B,)
        :param actions: a_t, int, shape (B,)
        :param observations: s_t, shape (B, *observation_shape)
        :param next_observations: s_t+1 (the terminal frame at an episode's end), same shape
        :return: float32, shape (B,)
        """
        paid = np.ones(len(intrinsic), dtype=bool)
        if self.paid_actions is not None:
            paid &= np.isin(actions, self.paid_actions)
        if self.min_frame_change is not None:
            paid &= frame_change(observations, next_observations) >= self.min_frame_change
        return np.where(paid, intrinsic, np.float32(0.0)).astype(np.float32, copy=False)


def frame_change(observations: np.ndarray, next_observations: np.ndarray) -> np.ndarray:
    """Mean absolute change per pixel from each s_t to its s_t+1.

    :param observations: s_t, shape (B, *observation_shape)
    :param next_observations: s_t+1, same shape
    :return: float64, shape (B,)
    """
    change = np.abs(next_observations.astype(np.float32) - observations.astype(np.float32))
    return change.reshape(len(change), -1).mean(axis=1, dtype=np.float64)
