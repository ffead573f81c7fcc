"""The self-imitation update (Oh, Guo, Singh & Lee, 2018, eq. 2-3): the loss on replayed steps whose return
beat their value, and one gradient step of the policy on sequences drawn from the
:class:`~sb3_ar4e.recurrent_a2c.self_imitation.SelfImitationBuffer`.
"""

from __future__ import annotations

import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

from sb3_ar4e.recurrent_a2c.self_imitation import SelfImitationBuffer, SelfImitationSamples

# the SIL paper's code: -log pi clipped at 5, losses averaged over at least 64 samples with (R - V)+ > 0
MAX_NEGATIVE_LOG_PROB = 5.0
MIN_VALID_SAMPLES = 64


def self_imitation_loss(
    values: th.Tensor, log_prob: th.Tensor, samples: SelfImitationSamples
) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """The SIL paper's policy and value losses on replayed steps, averaged over the steps whose return beat
    their value (at least :data:`MIN_VALID_SAMPLES` of them, so a handful of steps cannot take a full step).

    :param values: V(s) of the replayed steps, with gradient
    :param log_prob: log pi(a|s) of the replayed actions, with gradient
    :param samples: the replayed sequences
    :return: policy loss, value loss, and the clipped advantages (R - V)+ (detached)
    """
    advantages = (samples.returns - values).clamp(min=0.0)
    n_valid = max(int((advantages > 0).sum()), MIN_VALID_SAMPLES)
    negative_log_prob = (-log_prob).clamp(max=MAX_NEGATIVE_LOG_PROB)
    policy_loss = (samples.weights * advantages.detach() * negative_log_prob).sum() / n_valid
    value_loss = 0.5 * (samples.weights * advantages.square()).sum() / n_valid
    return policy_loss, value_loss, advantages.detach()


def self_imitation_step(
    policy: RecurrentActorCriticPolicy,
    buffer: SelfImitationBuffer,
    n_sequences: int,
    value_coef: float,
    max_grad_norm: float,
    value_head: th.nn.Module | None = None,
) -> dict[str, float] | None:
    """One gradient step of the policy's optimizer on ``n_sequences`` replayed sequences, then their new
    priorities; nothing while no stored step beat its value.

    :param policy: the recurrent actor-critic policy, with its optimizer
    :param buffer: the self-imitation buffer
    :param n_sequences: sequences per step
    :param value_coef: weight of the value loss (SIL: 0.01)
    :param max_grad_norm: the gradient norm is clipped to this value
    :param value_head: the value the returns are compared with, on the critic's latent (the extrinsic value
        head of :mod:`~sb3_ar4e.recurrent_a2c.extrinsic_value`); None: the policy's own value
    :return: the losses, the share of replayed steps that still beat their value, and the buffer's size
    """
    samples = buffer.sample(n_sequences, policy.device)
    if samples is None:
        return None
    actions = samples.actions
    if isinstance(policy.action_space, spaces.Discrete):
        actions = actions.long().flatten()
    if value_head is None:
        values, log_prob, _ = policy.evaluate_actions(
            samples.observations, actions, samples.lstm_states, samples.episode_starts
        )
    else:
        _, log_prob, _, latent_vf = policy.evaluate_sequences(  # type: ignore[operator]
            samples.observations, actions, samples.lstm_states, samples.episode_starts
        )
        values = value_head(latent_vf)
    policy_loss, value_loss, advantages = self_imitation_loss(values.flatten(), log_prob, samples)
    loss = policy_loss + value_coef * value_loss

    policy.optimizer.zero_grad()
    loss.backward()
    th.nn.utils.clip_grad_norm_(policy.parameters(), max_grad_norm)
    policy.optimizer.step()
    buffer.update_priorities(samples.indices, advantages.cpu().numpy())
    return {
        "sil_policy_loss": policy_loss.item(),
        "sil_value_loss": value_loss.item(),
        "sil_valid_fraction": (advantages > 0).float().mean().item(),
        "sil_buffer_transitions": float(len(buffer) * buffer.n_steps),
    }
