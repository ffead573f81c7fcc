"""The value bootstrap of a time-limit truncation, for a recurrent policy: a truncated episode did not end, so
its last reward takes ``gamma * V(true last observation)`` (SB3 does the same for feed-forward policies)."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RNNStates


def bootstrap_truncations(
    policy: RecurrentActorCriticPolicy,
    rewards: np.ndarray,
    dones: np.ndarray,
    infos: list[dict[str, Any]],
    lstm_states: RNNStates,
    gamma: float,
) -> None:
    """Add ``gamma * V(true last observation)`` to the reward of every time-limit truncation of a step,
    reading the value with the LSTM state after the step.

    :param policy: the policy whose critic gives the value
    :param rewards: rewards of the step, changed in place
    :param dones: episode ends of the step
    :param infos: infos of the step
    :param lstm_states: LSTM states after the step
    :param gamma: discount factor
    """
    truncated = [
        idx
        for idx, done in enumerate(dones)
        if done and infos[idx].get("terminal_observation") is not None and infos[idx].get("TimeLimit.truncated")
    ]
    if not truncated:
        return
    terminal_obs = np.stack([infos[idx]["terminal_observation"] for idx in truncated])
    terminal_states = tuple(state[:, truncated] for state in lstm_states.vf)
    with th.no_grad():
        terminal_values = policy.predict_values(
            policy.obs_to_tensor(terminal_obs)[0],
            terminal_states,  # type: ignore[arg-type]
            th.zeros(len(truncated), device=policy.device),
        )
    rewards[truncated] += gamma * terminal_values.flatten().cpu().numpy()
