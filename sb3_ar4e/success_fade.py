"""SuccessFade: curiosity that fades as the task's own reward is found."""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np


class SuccessFade:
    """The factor on r_i: ``max(0, 1 - s / full_at)``, where ``s`` is the success share of the last ``window``
    finished episodes (``info["is_success"]`` at an episode's end, the key SB3's ``EvalCallback`` reads). It
    is 1 until an episode succeeds, so curiosity drives the search while the goal is unknown; once the goal is
    found, r_i pays less, so its noise no longer drowns the extrinsic advantage the policy must follow.

    :param full_at: the success share at which r_i reaches 0; 1.0 fades it linearly with success
    :param window: finished episodes the success share is taken over
    """

    def __init__(self, full_at: float = 1.0, window: int = 100) -> None:
        if not 0.0 < full_at <= 1.0:
            raise ValueError(f"full_at is the success share at which r_i reaches 0, in (0, 1], got {full_at}")
        if window < 1:
            raise ValueError(f"window must be a positive number of episodes, got {window}")
        self.full_at, self.window = float(full_at), int(window)
        self.successes: deque[bool] = deque(maxlen=self.window)

    @property
    def scale(self) -> float:
        """The factor on r_i now."""
        if not self.successes:
            return 1.0
        return max(0.0, 1.0 - float(np.mean(self.successes)) / self.full_at)

    def update(self, infos: list[dict[str, Any]], done_rows: np.ndarray) -> None:
        """Count the episodes that ended at this step.

        :param infos: the step's infos
        :param done_rows: the envs whose episode ended
        :raises KeyError: if an ended episode's info has no ``is_success``
        """
        for i in done_rows:
            if "is_success" not in infos[i]:
                raise KeyError(
                    f"SuccessFade needs info['is_success'] at each episode's end, but env {int(i)}'s last info has "
                    f"only {sorted(infos[i])}: add it in the env (SB3's convention) or leave success_fade off"
                )
            self.successes.append(bool(infos[i]["is_success"]))

    def get_state(self) -> dict[str, Any]:
        """The recent outcomes, to save with a checkpoint."""
        return {"full_at": self.full_at, "window": self.window, "successes": list(self.successes)}

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        self.successes = deque((bool(s) for s in state["successes"]), maxlen=self.window)
