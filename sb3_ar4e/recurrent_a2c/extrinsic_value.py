"""A value head of the extrinsic reward alone, for self-imitation of the env's own returns and for continuing
intrinsic returns (:mod:`~sb3_ar4e.recurrent_a2c.intrinsic_returns`), where it is the policy's value of r_e.

With curiosity the policy's critic estimates the return of r_e + r_i. Self-imitation of the extrinsic return
(``RecurrentA2C(sil_reward="extrinsic")``) must compare that return with a value of r_e alone: against the
critic's, the intrinsic part of the value decides which failing steps look better than expected. This head
sits on the critic's latent (the LSTM output), is trained with the policy on n-step returns of r_e, and is
saved with it. At a time-limit truncation r_e takes the head's own bootstrap value, as the critic's reward takes
the critic's (:mod:`~sb3_ar4e.recurrent_a2c.truncation`), so self-imitation's returns of r_e carry it too.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3.common.utils import obs_as_tensor
from torch import nn
from torch.nn import functional as F

#: Name of the head inside the policy, so that its weights are saved and trained with it.
HEAD_NAME = "extrinsic_value_net"


def add_extrinsic_value_head(policy: RecurrentActorCriticPolicy, learning_rate: float) -> nn.Linear:
    """Give ``policy`` a linear value head of the extrinsic return on its critic latent, and rebuild its
    optimizer (same class and arguments) over all its parameters, the head's included.

    :param policy: a policy with ``evaluate_sequences``, as
        :class:`~sb3_ar4e.recurrent_a2c.policies.SharedLstmActorCriticPolicy`
    :param learning_rate: the optimizer's learning rate (the schedule's value at the start)
    :return: the head
    """
    if not hasattr(policy, "evaluate_sequences"):
        raise ValueError(
            "sil_reward='extrinsic' and intrinsic_returns='continuing' need a value head of r_e on the critic's "
            "latent: use RecurrentA2C's own "
            f"'CnnLstmPolicy' or 'MlpLstmPolicy' (or a subclass), not {type(policy).__name__}"
        )
    head = nn.Linear(policy.mlp_extractor.latent_dim_vf, 1).to(policy.device)
    nn.init.orthogonal_(head.weight, gain=1.0)  # as SB3 initialises the critic's head
    nn.init.zeros_(head.bias)
    policy.add_module(HEAD_NAME, head)
    policy.optimizer = policy.optimizer_class(policy.parameters(), lr=learning_rate, **policy.optimizer_kwargs)
    return head


def extrinsic_value_head(policy: RecurrentActorCriticPolicy) -> nn.Module | None:
    """:return: the policy's extrinsic value head, or None if it has none

    :param policy: the policy
    """
    return getattr(policy, HEAD_NAME, None)


def n_step_returns(
    rewards: np.ndarray,
    episode_starts: np.ndarray,
    last_episode_starts: np.ndarray,
    last_values: np.ndarray,
    gamma: float,
) -> np.ndarray:
    """n-step returns of a rollout, bootstrapped with the value of the state after it and cut at episode ends
    (gae_lambda = 1, as A3C).

    :param rewards: shape (n_steps, n_envs)
    :param episode_starts: 1.0 where a step's observation is the first of an episode, shape (n_steps, n_envs)
    :param last_episode_starts: the same for the observation after the rollout, shape (n_envs,)
    :param last_values: values of the observation after the rollout, shape (n_envs,)
    :param gamma: discount factor
    :return: shape (n_steps, n_envs)
    """
    returns = np.empty_like(rewards, dtype=np.float32)
    running = np.asarray(last_values, dtype=np.float32)
    for step in reversed(range(len(rewards))):
        next_starts = last_episode_starts if step == len(rewards) - 1 else episode_starts[step + 1]
        running = rewards[step] + gamma * (1.0 - np.asarray(next_starts, dtype=np.float32)) * running
        returns[step] = running
    return returns


def env_major(array: np.ndarray) -> th.Tensor:
    """(n_steps, n_envs) to the rollout batches' order, env-major (index ``env * n_steps + step``).

    :param array: shape (n_steps, n_envs)
    """
    return th.as_tensor(np.ascontiguousarray(array.T).reshape(-1))


def extrinsic_targets(
    policy: RecurrentActorCriticPolicy,
    head: nn.Module,
    rewards: np.ndarray,
    episode_starts: np.ndarray,
    last_obs: np.ndarray,
    last_lstm_states: RNNStates,
    last_episode_starts: np.ndarray,
    gamma: float,
) -> th.Tensor:
    """n-step returns of a rollout's extrinsic rewards, bootstrapped with the extrinsic value head at the
    observation after it, in the order of the rollout's batches (:func:`env_major`).

    :param policy: the policy, with ``_latents`` (as
        :class:`~sb3_ar4e.recurrent_a2c.policies.SharedLstmActorCriticPolicy`)
    :param head: the policy's extrinsic value head
    :param rewards: the rollout's extrinsic rewards, shape (n_steps, n_envs)
    :param episode_starts: the rollout's episode-start flags, shape (n_steps, n_envs)
    :param last_obs: the observation after the rollout
    :param last_lstm_states: the LSTM states after the rollout
    :param last_episode_starts: the episode-start flags of ``last_obs``, shape (n_envs,)
    :param gamma: discount factor
    :return: shape (n_steps * n_envs,), on the policy's device
    """
    with th.no_grad():
        _, latent_vf, _ = policy._latents(  # type: ignore[operator]
            obs_as_tensor(last_obs, policy.device),
            last_lstm_states.pi,
            th.tensor(last_episode_starts, dtype=th.float32, device=policy.device),
        )
        last_values = head(latent_vf).flatten().cpu().numpy()
    returns = n_step_returns(rewards, episode_starts, last_episode_starts, last_values, gamma)
    return env_major(returns).to(policy.device)


class ExtrinsicValueFit:
    """The extrinsic value head's loss on the batches of one rollout, with the values it gave them.

    :param head: the policy's extrinsic value head
    :param targets: the rollout's targets from :func:`extrinsic_targets`, in the batches' order
    """

    def __init__(self, head: nn.Module, targets: th.Tensor) -> None:
        self.head, self.targets = head, targets
        self.values: list[th.Tensor] = []
        self._last_advantages: th.Tensor | None = None

    def batch_loss(self, latent_vf: th.Tensor) -> th.Tensor:
        """The mean squared error of the head on the rollout's next batch.

        :param latent_vf: the critic's latent of the batch, with gradient
        """
        # batches are whole env sequences in env order, as the targets
        batch_values = self.head(latent_vf).flatten()
        done = sum(len(v) for v in self.values)
        target = self.targets[done : done + len(batch_values)]
        loss = F.mse_loss(target, batch_values)
        self.values.append(batch_values.detach())
        self._last_advantages = target - batch_values.detach()
        return loss

    def last_batch_advantages(self) -> th.Tensor:
        """:return: the n-step advantages of r_e of the batch :meth:`batch_loss` last saw, without gradient"""
        assert self._last_advantages is not None, "batch_loss has not seen a batch yet"
        return self._last_advantages

    def rollout_values(self, n_envs: int) -> np.ndarray:
        """:return: the values the head gave the rollout's steps, shape (n_steps, n_envs)

        :param n_envs: envs of the rollout
        """
        return th.cat(self.values).reshape(n_envs, -1).T.cpu().numpy()


def with_new_extrinsic_value_head(params: dict[str, Any], policy: th.nn.Module) -> dict[str, Any]:
    """Saved parameters of a policy without the extrinsic value head, made loadable into ``policy``, which has
    one: the head keeps its new weights and starts with an empty optimizer state, every other weight and its
    optimizer state are the saved ones (fine-tuning a run trained without it).

    :param params: ``{"policy": state dict, "policy.optimizer": state dict}`` as SB3 saves them
    :param policy: the policy to load them into (unchanged parameters if it has no extrinsic value head)
    :return: the parameters for ``model.set_parameters(..., exact_match=True)``
    """
    head = extrinsic_value_head(policy)
    if head is None or any(key.startswith(f"{HEAD_NAME}.") for key in params["policy"]):
        return params
    head_state = {key: value for key, value in policy.state_dict().items() if key.startswith(f"{HEAD_NAME}.")}
    optimizer = copy.deepcopy(params["policy.optimizer"])
    n_saved = sum(len(group["params"]) for group in optimizer["param_groups"])
    n_head = len(list(head.parameters()))
    # the head was added last, so its parameters come last in the optimizer's order
    optimizer["param_groups"][-1]["params"] = [
        *optimizer["param_groups"][-1]["params"],
        *range(n_saved, n_saved + n_head),
    ]
    return {**params, "policy": {**params["policy"], **head_state}, "policy.optimizer": optimizer}
