"""The rewards of a rollout beside the buffer's own, step by step: r_e for the extrinsic value head, and what
the timeout bootstrap added to self-imitation's rewards, which ``sil_timeout_bootstrap=False`` takes off again."""

from __future__ import annotations

from typing import Any

import numpy as np
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RNNStates

from sb3_ar4e.recurrent_a2c.extrinsic_value import extrinsic_value_head
from sb3_ar4e.recurrent_a2c.truncation import bootstrap_truncations


class RolloutRewards:
    """Per step of a rollout: split r_e from the reward (``info["extrinsic_reward"]``, else the reward itself),
    bootstrap both at time-limit truncations, each with its own value, and keep what self-imitation needs.

    :param n_steps: steps per env in a rollout
    :param n_envs: envs of a rollout
    :param extrinsic: keep r_e for a value head of its own (``sil_reward="extrinsic"`` or continuing returns)
    :param continuing: the critic values r_i alone (``intrinsic_returns="continuing"``): its reward loses r_e,
        and the return of r_i runs on across a truncation, so it takes no bootstrap
    :param sil_reward: what self-imitation's returns are of, ``"total"`` or ``"extrinsic"``; None: no
        self-imitation
    :param sil_timeout_bootstrap: whether self-imitation's returns keep the bootstrap at truncations
    """

    def __init__(
        self,
        n_steps: int,
        n_envs: int,
        extrinsic: bool,
        continuing: bool,
        sil_reward: str | None,
        sil_timeout_bootstrap: bool = True,
    ) -> None:
        shape = (n_steps, n_envs)
        self.continuing, self.sil_reward = continuing, sil_reward
        #: r_e of each step, bootstrapped with the extrinsic value head at truncations; None without that head
        self.extrinsic: np.ndarray | None = np.zeros(shape, dtype=np.float32) if extrinsic else None
        #: what the bootstrap added to self-imitation's rewards; None where they keep it
        self.sil_timeout_values: np.ndarray | None = None
        if sil_reward is not None and not sil_timeout_bootstrap:
            self.sil_timeout_values = np.zeros(shape, dtype=np.float32)

    def add(
        self,
        step: int,
        policy: RecurrentActorCriticPolicy,
        rewards: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
        lstm_states: RNNStates,
        gamma: float,
        extrinsic_gamma: float,
    ) -> np.ndarray:
        """Record step ``step`` of the rollout and return the critic's rewards of it.

        :param step: index of the step in the rollout
        :param policy: the policy whose values bootstrap the truncations
        :param rewards: the env's rewards of the step (r_e + r_i under a curiosity wrapper)
        :param dones: episode ends of the step
        :param infos: infos of the step
        :param lstm_states: LSTM states after the step
        :param gamma: discount of the critic's return
        :param extrinsic_gamma: discount of r_e's own return
        :return: the rewards the critic learns from, bootstrapped at truncations unless ``continuing``
        """
        extrinsic_bootstrap: np.ndarray | None = None
        total_bootstrap: np.ndarray | None = None
        if self.extrinsic is not None:  # before the truncation bootstrap adds a value to rewards
            extrinsic = np.array([info.get("extrinsic_reward", r) for info, r in zip(infos, rewards, strict=True)])
            if self.continuing:
                rewards = rewards - extrinsic  # the critic's reward is r_i alone
            head = extrinsic_value_head(policy)
            extrinsic_bootstrap = bootstrap_truncations(
                policy, extrinsic, dones, infos, lstm_states, extrinsic_gamma, head
            )
            self.extrinsic[step] = extrinsic
        if not self.continuing:
            total_bootstrap = bootstrap_truncations(policy, rewards, dones, infos, lstm_states, gamma)
        if self.sil_timeout_values is not None:
            added = extrinsic_bootstrap if self.sil_reward == "extrinsic" else total_bootstrap
            assert added is not None, "'extrinsic' keeps r_e, and continuing returns refuse 'total'"
            self.sil_timeout_values[step] = added
        return rewards

    def self_imitation_rewards(self, rollout_rewards: np.ndarray) -> np.ndarray:
        """The rewards of the rollout whose returns self-imitation stores.

        :param rollout_rewards: the rollout buffer's rewards (any deferred r_i paid in)
        :return: r_e with ``sil_reward="extrinsic"``, else the rollout's; without the bootstrap at truncations
            where ``sil_timeout_bootstrap=False``
        """
        rewards = rollout_rewards
        if self.sil_reward == "extrinsic":
            assert self.extrinsic is not None, "self-imitation of r_e needs r_e kept (extrinsic=True)"
            rewards = self.extrinsic
        return rewards if self.sil_timeout_values is None else rewards - self.sil_timeout_values
