"""A lean rollout buffer for recurrent A2C: the rollout as (n_steps, n_envs) sequences, unpadded.

sb3-contrib's ``RecurrentRolloutBuffer`` stores the LSTM state of every step and cuts the rollout into
padded per-episode sequences for minibatches. A2C trains on the whole rollout at once, so the sequences
are simply the ``n_envs`` columns of the buffer: the LSTM state at the start of the rollout plus the
episode-start flags (already kept by SB3's buffer) are enough to replay every hidden state. A batch is
the whole rollout (A2C) or a group of whole env sequences (A3C's update, one worker's rollout at a time).
"""

from __future__ import annotations

from collections.abc import Generator
from typing import NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3.common.buffers import RolloutBuffer

from sb3_ar4e.recurrent_a2c.intrinsic_returns import continuing_advantages


class RecurrentRolloutSamples(NamedTuple):
    """The whole rollout, flattened env-major: index ``env * n_steps + step``.

    :param observations: observations
    :param actions: actions taken
    :param old_values: values predicted during the rollout
    :param old_log_prob: log-probabilities of the actions during the rollout
    :param advantages: GAE advantages
    :param returns: TD(lambda) returns
    :param lstm_states: LSTM states before the first step of the rollout, (n_layers, n_envs, hidden)
    :param episode_starts: 1.0 where an observation is the first of an episode
    """

    observations: th.Tensor
    actions: th.Tensor
    old_values: th.Tensor
    old_log_prob: th.Tensor
    advantages: th.Tensor
    returns: th.Tensor
    lstm_states: RNNStates
    episode_starts: th.Tensor


def whole_sequence_batch_sizes(n_steps: int, n_envs: int) -> list[int]:
    """The batch sizes that cut a rollout into equal groups of whole env sequences, smallest first.

    :param n_steps: steps per env in a rollout (the length of a sequence)
    :param n_envs: envs, i.e. sequences in a rollout
    """
    return [n_steps * k for k in range(1, n_envs + 1) if n_envs % k == 0]


class RecurrentSequenceRolloutBuffer(RolloutBuffer):
    """SB3's :class:`RolloutBuffer` plus the LSTM states at the start of the rollout; :meth:`get` yields
    the rollout in order, as one batch of ``n_envs`` sequences of ``buffer_size`` steps or in groups of
    whole sequences. With ``continuing_returns`` its returns and advantages run through episode ends (each
    env's steps are one stream, :func:`~sb3_ar4e.recurrent_a2c.intrinsic_returns.continuing_advantages`), for
    whoever computes them: the algorithm, or a callback that changed the rewards.

    :param buffer_size: steps per env in a rollout (``n_steps``)
    :param observation_space: observation space (not a ``Dict``)
    :param action_space: action space
    :param device: PyTorch device
    :param gae_lambda: GAE lambda (1.0: n-step returns, as A3C)
    :param gamma: discount factor
    :param n_envs: number of parallel envs (the number of sequences)
    :param continuing_returns: do not cut returns at episode ends (``RecurrentA2C(intrinsic_returns="continuing")``)
    """

    initial_lstm_states: RNNStates | None

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        gae_lambda: float = 1.0,
        gamma: float = 0.99,
        n_envs: int = 1,
        continuing_returns: bool = False,
    ) -> None:
        self.continuing_returns = continuing_returns
        if isinstance(observation_space, spaces.Dict):
            raise ValueError(f"{type(self).__name__} does not support Dict observation spaces")
        super().__init__(
            buffer_size, observation_space, action_space, device, gae_lambda=gae_lambda, gamma=gamma, n_envs=n_envs
        )

    def reset(self) -> None:
        self.initial_lstm_states = None
        super().reset()

    def compute_returns_and_advantage(self, last_values: th.Tensor, dones: np.ndarray) -> None:
        """GAE advantages and TD(lambda) returns of the rollout, cut at episode ends unless ``continuing_returns``.

        :param last_values: values of the observations after the rollout
        :param dones: whether each env's last step ended its episode
        """
        if not self.continuing_returns:
            super().compute_returns_and_advantage(last_values, dones)
            return
        self.advantages, self.returns = continuing_advantages(
            self.rewards, self.values, last_values.clone().cpu().numpy().flatten(), self.gamma, self.gae_lambda
        )

    def add(  # type: ignore[override]
        self,
        obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        episode_start: np.ndarray,
        value: th.Tensor,
        log_prob: th.Tensor,
        lstm_states: RNNStates,
    ) -> None:
        """Add one step of every env.

        :param obs: observations
        :param action: actions
        :param reward: rewards
        :param episode_start: whether each observation is the first of an episode
        :param value: values predicted for ``obs``
        :param log_prob: log-probabilities of ``action``
        :param lstm_states: LSTM states before this step; kept only for the first step of the rollout
            (the policy never modifies state tensors in place, so no copy is needed)
        """
        if self.pos == 0:
            self.initial_lstm_states = lstm_states
        super().add(obs, action, reward, episode_start, value, log_prob)

    def get(  # type: ignore[override]
        self, batch_size: int | None = None
    ) -> Generator[RecurrentRolloutSamples, None, None]:
        """Yield the rollout in order, whole or as groups of whole env sequences (no shuffling: order
        carries the recurrence).

        The buffer's arrays keep their (n_steps, n_envs, ...) layout, for callbacks that read them.

        :param batch_size: samples per batch: None or the whole rollout for one batch, else a multiple of
            ``buffer_size`` (whole sequences) that divides the rollout; envs come in index order
        :return: a generator of :class:`RecurrentRolloutSamples`, each with its envs' starting LSTM states
        """
        total = self.buffer_size * self.n_envs
        batch_size = total if batch_size is None else batch_size
        if batch_size not in whole_sequence_batch_sizes(self.buffer_size, self.n_envs):
            raise ValueError(
                f"{type(self).__name__} yields whole env sequences of {self.buffer_size} steps: batch_size must "
                f"be a multiple of {self.buffer_size} that divides the rollout's {total} samples; got {batch_size}"
            )
        assert self.full and self.initial_lstm_states is not None, "get() needs a full rollout"
        rollout = self._whole_rollout()
        envs_per_batch = batch_size // self.buffer_size
        for first_env in range(0, self.n_envs, envs_per_batch):
            yield _select_envs(rollout, first_env, envs_per_batch, self.buffer_size)

    def _whole_rollout(self) -> RecurrentRolloutSamples:
        assert self.initial_lstm_states is not None

        def flat(array: np.ndarray) -> th.Tensor:
            # swap_and_flatten copies (n_steps, n_envs, ...) to env-major (n_envs * n_steps, ...)
            return self.to_torch(self.swap_and_flatten(array))

        return RecurrentRolloutSamples(
            observations=flat(self.observations),
            # float32 like SB3's buffer; the algorithm casts discrete actions back to long
            actions=flat(self.actions.astype(np.float32, copy=False)),
            old_values=flat(self.values).flatten(),
            old_log_prob=flat(self.log_probs).flatten(),
            advantages=flat(self.advantages).flatten(),
            returns=flat(self.returns).flatten(),
            lstm_states=self.initial_lstm_states,
            episode_starts=flat(self.episode_starts).flatten(),
        )


def _select_envs(
    rollout: RecurrentRolloutSamples, first_env: int, n_envs: int, n_steps: int
) -> RecurrentRolloutSamples:
    """The samples of envs ``first_env`` to ``first_env + n_envs - 1`` (contiguous, the layout is env-major)."""
    if n_envs * n_steps == len(rollout.returns):
        return rollout
    rows = slice(first_env * n_steps, (first_env + n_envs) * n_steps)
    envs = slice(first_env, first_env + n_envs)
    pi_states, vf_states = rollout.lstm_states
    return RecurrentRolloutSamples(
        *(field[rows] for field in rollout[:6]),
        lstm_states=RNNStates(
            (pi_states[0][:, envs], pi_states[1][:, envs]), (vf_states[0][:, envs], vf_states[1][:, envs])
        ),
        episode_starts=rollout.episode_starts[rows],
    )
