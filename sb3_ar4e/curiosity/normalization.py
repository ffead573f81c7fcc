"""Scaling of intrinsic rewards by a running estimate of their spread: of each reward, or of the discounted
intrinsic return (the practice of RND and of Burda et al.'s large-scale curiosity study), or by each action's
running mean (a turn's prediction error is about twice a forward move's whatever the novelty), or balanced
across actions on a fixed scale."""

from __future__ import annotations

from typing import Any

import numpy as np

#: ``None``: rewards as eq. 6 gives them; ``"reward"``: divided by the running std of r_i;
#: ``"return"``: divided by the running std of the discounted intrinsic return; ``"action"``: divided by the
#: running mean of the rewards of the same action, so every action is paid 1 on average and only novelty
#: above that action's usual error pays more; ``"balanced"``: each action's rewards scaled to the recent mean of
#: all actions, then divided by the mean of the first ``window`` rewards, a reference that stays fixed, so the
#: actions are paid alike and rewards still fall as the module learns (``"action"`` pays a familiar region as
#: much as a new one).
REWARD_NORMALIZATIONS: tuple[str | None, ...] = (None, "reward", "return", "action", "balanced")


def window_weight(n_new: int, n_seen: int, window: int | None) -> float:
    """The weight of ``n_new`` samples against ``n_seen`` in a running average: their share, or at least
    ``n_new / window`` (an exponential average over about ``window`` samples once there are that many).

    :param n_new: samples being folded in
    :param n_seen: samples folded in before
    :param window: samples the average mostly reflects; None: all of them, equally
    """
    weight = n_new / (n_seen + n_new)
    return max(weight, min(1.0, n_new / window)) if window is not None else weight


class RunningMean:
    """The running mean of the intrinsic rewards paid, for ``center_reward``: subtracting it leaves rewards
    whose mean is 0, so a step pays only for being more novel than usual, and ending an episode (at the goal)
    forgoes nothing on average. Without it, a normalised r_i of eta per step is worth about eta / (1 - gamma)
    to an agent going on: 1 for eta 0.01 and gamma 0.99, as much as MyWayHome's armour.

    :param window: rewards the mean mostly reflects (an exponential average once there are that many)
    """

    def __init__(self, window: int | None = 10_000) -> None:
        if window is not None and window < 1:
            raise ValueError(f"window must be a positive number of samples or None, got {window}")
        self.window, self.mean, self.count = window, 0.0, 0

    def update(self, samples: np.ndarray) -> float:
        """Fold a batch into the mean.

        :param samples: rewards, any shape
        :return: the mean after the batch
        """
        samples = np.asarray(samples, dtype=np.float64).ravel()
        if len(samples):
            self.mean += window_weight(len(samples), self.count, self.window) * (samples.mean() - self.mean)
            self.count += len(samples)
        return self.mean

    def get_state(self) -> dict[str, Any]:
        """:return: the mean and the number of rewards it has seen"""
        return {"mean": self.mean, "count": self.count}

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        self.mean, self.count = float(state["mean"]), int(state["count"])


def normalization_mode(value: bool | str | None) -> str | None:
    """The canonical normalisation mode (``True`` is ``"reward"``, ``False`` is ``None``).

    :param value: ``None``/``False``, ``True``, ``"reward"``, ``"return"``, ``"action"`` or ``"balanced"``
    :raises ValueError: naming the valid values
    """
    if value is True:
        return "reward"
    if value is False or value is None or (isinstance(value, str) and value.lower() == "none"):
        return None
    if isinstance(value, str) and value.lower() in REWARD_NORMALIZATIONS:
        return value.lower()
    raise ValueError(
        f"normalize_reward must be one of None, True, 'reward', 'return', 'action' or 'balanced', got {value!r}"
    )


class IntrinsicRewardNormalizer:
    """Divides intrinsic rewards by a running standard deviation (``"reward"``, ``"return"``) or by the running
    mean of each action's rewards (``"action"``), or balances the actions on a fixed scale (``"balanced"``).

    In ``"return"`` mode it keeps, per env, the discounted sum of the rewards it was given
    (``R <- gamma * R + r``, reset where an episode ends), and divides by the running std of those
    sums, so the intrinsic return has a scale of about 1 whatever eta and the features' magnitude are:
    a reward that grows with the features (the runaway of an unnormalised phi) is scaled back down.
    Rewards are not centred, so they stay non-negative.

    The mean and variance average all samples until there are ``window`` of them, then weigh the last
    ``window`` or so most (an exponential average): a module's errors shrink by orders of magnitude while it
    learns, and a plain running average would keep dividing by the spread of its first, largest errors.

    :param mode: ``"reward"``, ``"return"``, ``"action"`` or ``"balanced"`` (see :data:`REWARD_NORMALIZATIONS`)
    :param gamma: discount of the return (the agent's, 0.99)
    :param window: samples the statistics mostly reflect (None: all of them, equally)
    :param epsilon: added to the variance before the square root
    """

    def __init__(self, mode: str, gamma: float = 0.99, window: int | None = 10_000, epsilon: float = 1e-8) -> None:
        if mode not in REWARD_NORMALIZATIONS[1:]:
            raise ValueError(f"mode must be 'reward', 'return', 'action' or 'balanced', got {mode!r}")
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must lie in [0, 1], got {gamma}")
        if window is not None and window < 1:
            raise ValueError(f"window must be a positive number of samples or None, got {window}")
        self.mode, self.gamma, self.window, self.epsilon = mode, gamma, window, epsilon
        self.mean, self.var, self.count = 0.0, 1.0, 0
        self.returns: np.ndarray | None = None
        self.action_means = np.zeros(0)  # "action" mode: running mean reward of each action
        self.action_counts = np.zeros(0, dtype=np.int64)
        self.reference, self.reference_count = 0.0, 0  # "balanced" mode: mean of the first `window` rewards

    @property
    def scale(self) -> float:
        """The divisor the next rewards get: the running std (1 before any sample)."""
        return float(np.sqrt(self.var + self.epsilon))

    def _weight(self, n_new: int, n_seen: int) -> float:
        return window_weight(n_new, n_seen, self.window)

    def update(self, samples: np.ndarray) -> None:
        """Fold a batch into the mean and variance.

        :param samples: the batch, any shape
        """
        samples = np.asarray(samples, dtype=np.float64).ravel()
        if not len(samples):
            return
        weight = self._weight(len(samples), self.count)
        delta = samples.mean() - self.mean
        # the batch's variance plus the shift of the mean, weighted as in Chan et al.'s parallel update
        self.var = (1 - weight) * self.var + weight * samples.var() + weight * (1 - weight) * delta**2
        self.mean += weight * delta
        self.count += len(samples)

    def __call__(
        self, rewards: np.ndarray, dones: np.ndarray | None = None, actions: np.ndarray | None = None
    ) -> np.ndarray:
        """Update the statistics with one step's rewards and return them scaled.

        :param rewards: one reward per env, shape (n_envs,)
        :param dones: which envs' episodes ended with this step (their returns restart at the next step);
            None for a batch that is not one step of a VecEnv: then nothing is updated in ``"return"`` mode
        :param actions: the actions taken (needed in ``"action"`` mode)
        :return: float64 rewards divided by the running std (or the action's running mean)
        """
        rewards = np.asarray(rewards, dtype=np.float64)
        if self.mode == "action":
            return rewards / (self._per_action(rewards, actions) + self.epsilon)
        if self.mode == "balanced":
            action_means = self._per_action(rewards, actions)
            # the actions' means against their pooled mean: the same lag on both sides, so only the ratio counts
            pooled = float(self.action_means @ self.action_counts) / max(1, int(self.action_counts.sum()))
            if self.window is None or self.reference_count < self.window:
                self.reference_count += len(rewards)
                self.reference += (rewards.mean() - self.reference) * len(rewards) / self.reference_count
            return rewards * pooled / ((action_means + self.epsilon) * (self.reference + self.epsilon))
        if self.mode == "reward":
            self.update(rewards)
        elif dones is not None:
            if self.returns is None or self.returns.shape != rewards.shape:
                self.returns = np.zeros_like(rewards)
            self.returns = self.gamma * self.returns + rewards
            self.update(self.returns)
            self.returns[np.asarray(dones, dtype=bool)] = 0.0
        return rewards / self.scale

    def _per_action(self, rewards: np.ndarray, actions: np.ndarray | None) -> np.ndarray:
        """Fold the rewards into their actions' running means; return the mean of each reward's action."""
        if actions is None:
            raise ValueError(f"{self.mode!r} normalisation needs the actions of the rewards")
        actions = np.asarray(actions, dtype=np.int64).reshape(-1)
        if len(self.action_means) <= actions.max(initial=-1):
            grow = actions.max() + 1 - len(self.action_means)
            self.action_means = np.concatenate([self.action_means, np.zeros(grow)])
            self.action_counts = np.concatenate([self.action_counts, np.zeros(grow, dtype=np.int64)])
        for action in np.unique(actions):
            taken = rewards[actions == action]
            weight = self._weight(len(taken), self.action_counts[action])
            self.action_means[action] += weight * (taken.mean() - self.action_means[action])
            self.action_counts[action] += len(taken)
        return self.action_means[actions]

    def reset(self) -> None:
        """Forget the per-env returns (the VecEnv was reset); the statistics stay."""
        self.returns = None

    def get_state(self) -> dict[str, Any]:
        """:return: the running statistics (the per-env returns belong to episodes that a resume does not
        continue)"""
        return {
            "mean": self.mean,
            "var": self.var,
            "count": self.count,
            "action_means": self.action_means.tolist(),
            "action_counts": self.action_counts.tolist(),
            "reference": self.reference,
            "reference_count": self.reference_count,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        self.mean, self.var, self.count = float(state["mean"]), float(state["var"]), int(state["count"])
        self.action_means = np.asarray(state.get("action_means", []), dtype=np.float64)
        self.action_counts = np.asarray(state.get("action_counts", []), dtype=np.int64)
        self.reference, self.reference_count = float(state.get("reference", 0.0)), int(state.get("reference_count", 0))
