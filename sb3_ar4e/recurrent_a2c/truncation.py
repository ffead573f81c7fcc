"""The value bootstrap of a time-limit truncation, for a recurrent policy: a truncated episode did not end, so
its last reward takes ``gamma * V(true last observation)`` (SB3 does the same for feed-forward policies), V
being the critic's or that of a further value head on the critic's latent."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from torch import nn


def bootstrap_truncations(
    policy: RecurrentActorCriticPolicy,
    rewards: np.ndarray,
    dones: np.ndarray,
    infos: list[dict[str, Any]],
    lstm_states: RNNStates,
    gamma: float,
    value_head: nn.Module | None = None,
) -> np.ndarray:
    """Add ``gamma * V(true last observation)`` to the reward of every time-limit truncation of a step,
    reading the value with the LSTM state after the step.

    :param policy: the policy whose critic gives the value
    :param rewards: rewards of the step, changed in place
    :param dones: episode ends of the step
    :param infos: infos of the step
    :param lstm_states: LSTM states after the step
    :param gamma: discount factor
    :param value_head: a head on the critic's latent whose value to take (the extrinsic value head, for
        ``rewards`` of r_e); None: the critic's
    :return: what was added to each env's reward (0 where its episode did not end by truncation)
    """
    truncated = [
        idx
        for idx, done in enumerate(dones)
        if done and infos[idx].get("terminal_observation") is not None and infos[idx].get("TimeLimit.truncated")
    ]
    added = np.zeros(len(dones), dtype=np.float32)
    if not truncated:
        return added
    terminal_obs = np.stack([infos[idx]["terminal_observation"] for idx in truncated])
    terminal_states = tuple(state[:, truncated] for state in lstm_states.vf)
    terminal_obs_tensor = policy.obs_to_tensor(terminal_obs)[0]
    episode_starts = th.zeros(len(truncated), device=policy.device)
    with th.no_grad():
        if value_head is None:
            terminal_values = policy.predict_values(terminal_obs_tensor, terminal_states, episode_starts)  # type: ignore[arg-type]
        else:
            _, latent_vf, _ = policy._latents(terminal_obs_tensor, terminal_states, episode_starts)  # type: ignore[operator]
            terminal_values = value_head(latent_vf)
    added[truncated] = gamma * terminal_values.flatten().cpu().numpy()
    rewards[truncated] += added[truncated]
    return added
