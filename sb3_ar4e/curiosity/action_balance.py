"""Class weights for the inverse model's loss L_I, so that a policy which takes one action most of the time
cannot pay the inverse model for predicting that action regardless of the states."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th

from sb3_ar4e.curiosity.normalization import window_weight


class ActionFrequency:
    """The running share of each action in the transitions a module trains on, and L_I's class weights: the
    inverse of each share, so every action weighs alike in the loss whatever the policy's mix.

    Why: under a policy that turns 98% of the time, plain cross-entropy falls by predicting the turn whatever
    the states, and these weights make that prior worth nothing. Measured (docs/results.md, "The dead module"),
    they do not stop what kills the module under such a policy: ||phi||^2 still ran away (to 700 and 2,400 in
    a probe on very sparse MyWayHome, against 330 and 240 without), though it then fell where plain stayed.

    :param n_actions: number of discrete actions
    :param window: transitions the shares mostly reflect (default 3,200: 20 rollouts of 8 x 20 steps)
    :param min_share: floor of a share, which bounds a rare action's weight at ``1 / (n_actions * min_share)``
    """

    def __init__(self, n_actions: int, window: int = 3_200, min_share: float = 1e-3) -> None:
        if n_actions < 1:
            raise ValueError(f"n_actions must be positive, got {n_actions}")
        if window < 1:
            raise ValueError(f"window must be a positive number of transitions, got {window}")
        if not 0.0 < min_share <= 1.0 / n_actions:
            raise ValueError(f"min_share must lie in (0, 1 / n_actions = {1.0 / n_actions:.3g}], got {min_share}")
        self.n_actions, self.window, self.min_share = n_actions, window, min_share
        self.shares = np.full(n_actions, 1.0 / n_actions)
        self.count = 0

    def update(self, actions: np.ndarray | th.Tensor) -> None:
        """Fold a training batch's actions into the shares.

        :param actions: int action indices, any shape
        """
        actions = np.asarray(actions.cpu() if isinstance(actions, th.Tensor) else actions, dtype=np.int64).ravel()
        if not len(actions):
            return
        batch_shares = np.bincount(actions, minlength=self.n_actions)[: self.n_actions] / len(actions)
        self.shares += window_weight(len(actions), self.count, self.window) * (batch_shares - self.shares)
        self.count += len(actions)

    def weights(self, device: th.device | str = "cpu") -> th.Tensor:
        """The class weights of L_I: ``1 / (n_actions * share)``, all 1 under a uniform policy.

        :param device: where the weights go (the module's device)
        :return: float32, shape (n_actions,)
        """
        weights = 1.0 / (self.n_actions * np.maximum(self.shares, self.min_share))
        return th.as_tensor(weights, dtype=th.float32, device=device)

    def get_state(self) -> dict[str, Any]:
        """:return: the shares and the number of transitions folded in"""
        return {"shares": self.shares.tolist(), "count": self.count}

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        shares = np.asarray(state["shares"], dtype=np.float64)
        if shares.shape != (self.n_actions,):
            raise ValueError(f"saved action shares have shape {shares.shape}, expected ({self.n_actions},)")
        self.shares, self.count = shares, int(state["count"])
