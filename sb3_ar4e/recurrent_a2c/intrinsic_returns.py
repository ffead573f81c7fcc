"""Intrinsic returns that run across episode ends, the "non-episodic" returns of Burda et al.'s RND (2019).

With curiosity, an episode that ends at the goal also ends the stream of r_i that its value counted on: at
r_i per step, reaching the goal forfeits about r_i / (1 - gamma) of value for +1, so the policy gradient of
r_e + r_i can pull away from the goal while self-imitation of r_e pulls towards it. With
``RecurrentA2C(intrinsic_returns="continuing")`` the critic learns the return of r_i alone, never cut at an
episode end (the next episode's first state goes on where the last one stopped, as curiosity does), and the
extrinsic value head (:mod:`~sb3_ar4e.recurrent_a2c.extrinsic_value`) learns the return of r_e, cut at
episode ends; the policy's advantage is the sum of the two. r_e is ``info["extrinsic_reward"]``, which
:class:`~sb3_ar4e.AR4ERewardWrapper` writes, and r_i what the env's reward adds to it.
"""

from __future__ import annotations

import numpy as np

#: Whether the return of r_i stops at an episode end (the default, A3C's) or runs on into the next episode.
INTRINSIC_RETURNS: tuple[str, ...] = ("episodic", "continuing")


def continuing_advantages(
    rewards: np.ndarray, values: np.ndarray, last_values: np.ndarray, gamma: float, gae_lambda: float
) -> tuple[np.ndarray, np.ndarray]:
    """GAE advantages and returns of a rollout that no episode end cuts: each env's steps are one stream,
    bootstrapped with the value of the observation after the rollout.

    :param rewards: shape (n_steps, n_envs)
    :param values: the critic's values of the rollout's observations, shape (n_steps, n_envs)
    :param last_values: values of the observation after the rollout, shape (n_envs,)
    :param gamma: discount factor
    :param gae_lambda: GAE lambda (1.0: n-step returns)
    :return: advantages and returns (advantages + values), each shape (n_steps, n_envs)
    """
    advantages = np.zeros_like(rewards, dtype=np.float32)
    running = np.zeros(rewards.shape[1], dtype=np.float32)
    next_values = np.asarray(last_values, dtype=np.float32)
    for step in reversed(range(len(rewards))):
        delta = rewards[step] + gamma * next_values - values[step]
        running = delta + gamma * gae_lambda * running
        advantages[step] = running
        next_values = values[step]
    return advantages, advantages + values
