"""A3C's recurrent actor-critic: one LSTM shared by a linear actor head and a linear critic head.

sb3-contrib's :class:`RecurrentActorCriticPolicy` either gives the critic its own LSTM
(``enable_critic_lstm=True``, its default) or shares the actor's LSTM but detaches the critic's gradient
(``shared_lstm=True``). A3C has one LSTM trained by both heads, so the policies here build the parent
with ``shared_lstm=True`` (one LSTM, no critic layer) and override the methods that would detach.

They also replace the per-time-step loop of the sequence evaluation by full-sequence LSTM calls on the
segments between episode starts (:mod:`sb3_ar4e.recurrent_a2c.sequences`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.policies import (
    RecurrentActorCriticCnnPolicy,
    RecurrentActorCriticPolicy,
)
from sb3_contrib.common.recurrent.type_aliases import RNNStates
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from sb3_ar4e.networks import UniverseHeadExtractor, to_channels_last
from sb3_ar4e.recurrent_a2c.sequences import lstm_sequences

NetArch = Sequence[int] | dict[str, list[int]] | None


class SharedLstmActorCriticPolicy(RecurrentActorCriticPolicy):
    """Recurrent actor-critic with one LSTM whose output feeds both the actor and the critic head,
    and whose weights get the gradients of both losses (A3C, Mnih et al. 2016).

    Drop-in for sb3-contrib's recurrent policies: same ``forward``, ``evaluate_actions``,
    ``predict_values`` and ``predict`` signatures; ``RNNStates.pi`` and ``RNNStates.vf`` hold the same
    tensors.

    :param observation_space: observation space
    :param action_space: action space
    :param lr_schedule: learning rate schedule (could be constant)
    :param net_arch: hidden layers between the LSTM and the heads; empty (default) or None gives linear
        actor and critic heads on the LSTM output, as in A3C
    :param activation_fn: activation of the ``net_arch`` layers
    :param ortho_init: orthogonal initialisation (gain 0.01 for the actor head, 1 for the critic head,
        as A3C's normalised-column initialiser)
    :param use_sde: use generalised State Dependent Exploration (Box actions only)
    :param log_std_init: initial log standard deviation (Box actions)
    :param full_std: gSDE: (n_features x n_actions) std parameters instead of (n_features,)
    :param use_expln: gSDE: use ``expln()`` instead of ``exp()`` for a positive std
    :param squash_output: gSDE: squash the output with tanh
    :param features_extractor_class: features extractor before the LSTM
    :param features_extractor_kwargs: keyword arguments of the features extractor
    :param normalize_images: divide image observations by 255
    :param optimizer_class: optimiser (Adam in A3C's reference)
    :param optimizer_kwargs: optimiser keyword arguments other than the learning rate (None: SB3's
        default, eps=1e-5 for Adam)
    :param lstm_hidden_size: units of each LSTM layer (256 in the paper)
    :param n_lstm_layers: number of stacked LSTM layers
    :param lstm_kwargs: further keyword arguments of ``nn.LSTM``
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        net_arch: NetArch = (),
        activation_fn: type[nn.Module] = nn.Tanh,
        ortho_init: bool = True,
        use_sde: bool = False,
        log_std_init: float = 0.0,
        full_std: bool = True,
        use_expln: bool = False,
        squash_output: bool = False,
        features_extractor_class: type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        lstm_hidden_size: int = 256,
        n_lstm_layers: int = 1,
        lstm_kwargs: dict[str, Any] | None = None,
    ) -> None:
        # SB3 turns net_arch=None into two 64-unit layers; A3C's heads are linear
        net_arch = dict(net_arch) if isinstance(net_arch, dict) else list(net_arch or [])
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            ortho_init=ortho_init,
            use_sde=use_sde,
            log_std_init=log_std_init,
            full_std=full_std,
            use_expln=use_expln,
            squash_output=squash_output,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            share_features_extractor=True,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            lstm_hidden_size=lstm_hidden_size,
            n_lstm_layers=n_lstm_layers,
            shared_lstm=True,
            enable_critic_lstm=False,
            lstm_kwargs=lstm_kwargs,
        )
        to_channels_last(self)  # after SB3's orthogonal init, which cannot take channels-last weights

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            lstm_hidden_size=self.lstm_actor.hidden_size,
            n_lstm_layers=self.lstm_actor.num_layers,
            lstm_kwargs=self.lstm_kwargs,
        )
        return data

    @staticmethod
    def _process_sequence(
        features: th.Tensor,
        lstm_states: tuple[th.Tensor, th.Tensor],
        episode_starts: th.Tensor,
        lstm: nn.LSTM,
    ) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        """sb3-contrib's hook for the LSTM pass (``get_distribution`` calls it too), here without its
        per-time-step loop: see :func:`~sb3_ar4e.recurrent_a2c.sequences.lstm_sequences`.

        :param features: features in sequence-major order, shape (n_seq * seq_len, features_dim)
        :param lstm_states: hidden and cell states before the first step, each (n_layers, n_seq, hidden)
        :param episode_starts: 1.0 where an observation is the first of an episode, shape (n_seq * seq_len,)
        :param lstm: the LSTM
        :return: LSTM outputs in the order of ``features``, and the states after the last step
        """
        return lstm_sequences(features, lstm_states, episode_starts, lstm)

    def _latents(
        self, obs: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor], episode_starts: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, tuple[th.Tensor, th.Tensor]]:
        """Actor and critic latents from the one LSTM, with gradients to the LSTM from both.

        :param obs: observations in sequence-major order
        :param lstm_states: LSTM states before the first step
        :param episode_starts: 1.0 where an episode starts
        :return: actor latent, critic latent and the LSTM states after the last step
        """
        features = self.extract_features(obs)
        lstm_output, lstm_states = self._process_sequence(features, lstm_states, episode_starts, self.lstm_actor)
        latent_pi = self.mlp_extractor.forward_actor(lstm_output)
        latent_vf = self.mlp_extractor.forward_critic(lstm_output)
        return latent_pi, latent_vf, lstm_states

    def forward(
        self,
        obs: th.Tensor,
        lstm_states: RNNStates,
        episode_starts: th.Tensor,
        deterministic: bool = False,
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor, RNNStates]:
        """Sample actions and evaluate values (the rollout step).

        :param obs: observations, one per env
        :param lstm_states: LSTM states before this step (``pi`` is used)
        :param episode_starts: 1.0 where the observation is the first of an episode
        :param deterministic: take the most likely action instead of sampling
        :return: actions, values, log-probabilities of the actions and the new LSTM states
        """
        latent_pi, latent_vf, new_states = self._latents(obs, lstm_states.pi, episode_starts)
        values = self.value_net(latent_vf)
        distribution = self._get_action_dist_from_latent(latent_pi)
        actions = distribution.get_actions(deterministic=deterministic)
        log_prob = distribution.log_prob(actions)
        actions = actions.reshape((-1, *self.action_space.shape))
        return actions, values, log_prob, RNNStates(new_states, new_states)

    def evaluate_actions(
        self, obs: th.Tensor, actions: th.Tensor, lstm_states: RNNStates, episode_starts: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor | None]:
        """Values, log-probabilities and entropies of the taken actions over whole sequences.

        :param obs: observations in sequence-major order, shape (n_seq * seq_len, ...)
        :param actions: the actions taken, same order
        :param lstm_states: LSTM states at the start of the sequences (``pi`` is used)
        :param episode_starts: 1.0 where an episode starts, same order
        :return: values, log-probabilities and entropies (None where there is no closed form)
        """
        values, log_prob, entropy, _ = self.evaluate_sequences(obs, actions, lstm_states, episode_starts)
        return values, log_prob, entropy

    def evaluate_sequences(
        self, obs: th.Tensor, actions: th.Tensor, lstm_states: RNNStates, episode_starts: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor | None, th.Tensor]:
        """:meth:`evaluate_actions` plus the critic's latent, for further value heads on it (one LSTM pass).

        :param obs: observations in sequence-major order, shape (n_seq * seq_len, ...)
        :param actions: the actions taken, same order
        :param lstm_states: LSTM states at the start of the sequences (``pi`` is used)
        :param episode_starts: 1.0 where an episode starts, same order
        :return: values, log-probabilities, entropies (None where there is no closed form), critic latent
        """
        latent_pi, latent_vf, _ = self._latents(obs, lstm_states.pi, episode_starts)
        distribution = self._get_action_dist_from_latent(latent_pi)
        return self.value_net(latent_vf), distribution.log_prob(actions), distribution.entropy(), latent_vf

    def predict_values(
        self, obs: th.Tensor, lstm_states: tuple[th.Tensor, th.Tensor], episode_starts: th.Tensor
    ) -> th.Tensor:
        """State values.

        :param obs: observations in sequence-major order
        :param lstm_states: LSTM states before the first step
        :param episode_starts: 1.0 where an episode starts
        :return: values, shape (batch, 1)
        """
        _, latent_vf, _ = self._latents(obs, lstm_states, episode_starts)
        return self.value_net(latent_vf)


class SharedLstmActorCriticCnnPolicy(SharedLstmActorCriticPolicy, RecurrentActorCriticCnnPolicy):
    """The paper's policy network: the universe-head CNN (4 convs, 32 filters, 3x3, stride 2, ELU; 288
    features at 42x42), an LSTM of 256 units, and linear actor and critic heads on its output.

    :param observation_space: observation space (a channel-first image ``Box``)
    :param action_space: action space
    :param lr_schedule: learning rate schedule (could be constant)
    :param net_arch: hidden layers between the LSTM and the heads (empty: linear heads)
    :param activation_fn: activation of the ``net_arch`` layers
    :param ortho_init: orthogonal initialisation
    :param use_sde: use generalised State Dependent Exploration (Box actions only)
    :param log_std_init: initial log standard deviation (Box actions)
    :param full_std: gSDE: (n_features x n_actions) std parameters instead of (n_features,)
    :param use_expln: gSDE: use ``expln()`` instead of ``exp()`` for a positive std
    :param squash_output: gSDE: squash the output with tanh
    :param features_extractor_class: CNN before the LSTM (the universe head)
    :param features_extractor_kwargs: keyword arguments of the features extractor
    :param normalize_images: divide image observations by 255
    :param optimizer_class: optimiser (Adam)
    :param optimizer_kwargs: optimiser keyword arguments other than the learning rate
    :param lstm_hidden_size: units of each LSTM layer (256)
    :param n_lstm_layers: number of stacked LSTM layers
    :param lstm_kwargs: further keyword arguments of ``nn.LSTM``
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        lr_schedule: Schedule,
        net_arch: NetArch = (),
        activation_fn: type[nn.Module] = nn.Tanh,
        ortho_init: bool = True,
        use_sde: bool = False,
        log_std_init: float = 0.0,
        full_std: bool = True,
        use_expln: bool = False,
        squash_output: bool = False,
        features_extractor_class: type[BaseFeaturesExtractor] = UniverseHeadExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        lstm_hidden_size: int = 256,
        n_lstm_layers: int = 1,
        lstm_kwargs: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            ortho_init=ortho_init,
            use_sde=use_sde,
            log_std_init=log_std_init,
            full_std=full_std,
            use_expln=use_expln,
            squash_output=squash_output,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            lstm_hidden_size=lstm_hidden_size,
            n_lstm_layers=n_lstm_layers,
            lstm_kwargs=lstm_kwargs,
        )


MlpLstmPolicy = SharedLstmActorCriticPolicy
CnnLstmPolicy = SharedLstmActorCriticCnnPolicy
