"""The interface every curiosity module shares: intrinsic rewards from batched numpy transitions, a loss
with its parts, one Adam training pass and parameter counts (saving: :mod:`~sb3_ar4e.curiosity.persistence`)."""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.utils import get_device
from torch import nn
from torch.nn import functional as F

from sb3_ar4e.curiosity.action_balance import ActionFrequency
from sb3_ar4e.curiosity.encoding import Encoding, select
from sb3_ar4e.curiosity.loss import CuriosityLoss, feature_spread
from sb3_ar4e.curiosity.normalization import IntrinsicRewardNormalizer, RunningMean, normalization_mode
from sb3_ar4e.curiosity.persistence import SavedCuriosityState
from sb3_ar4e.curiosity.spaces import ImageLayout, discrete_actions
from sb3_ar4e.networks import count_parameters, to_channels_last

FEATURE_REDUCTIONS = ("sum", "mean")
#: Where features are L2-normalised: nowhere, in the losses and the reward, or in the reward only.
FEATURE_NORMALIZATIONS: tuple[bool | str, ...] = (False, True, "reward")


class CuriosityModule(SavedCuriosityState, nn.Module, ABC):
    """Base class of :class:`~sb3_ar4e.AR4EModule` and :class:`~sb3_ar4e.ICMModule`.

    Subclasses build their networks, then call :meth:`_setup_optimizer`, and implement
    :meth:`prediction_error` and :meth:`compute_loss`.

    :param observation_space: image observations as the VecEnv gives them
    :param action_space: a ``Discrete(n)`` action space
    :param eta: reward scale (eq. 6)
    :param learning_rate: Adam's learning rate
    :param feature_reduction: "sum" (the paper's squared L2 norm) or "mean" over feature dimensions
    :param reward_clip: clip intrinsic rewards to [0, reward_clip]; None leaves them unclipped
    :param normalize_reward: None; "reward" (or True) divides the error by its running std; "return" by the
        running std of its discounted return; "action" by the running mean error of the action taken; "balanced"
        balances the actions on a fixed scale (see :class:`IntrinsicRewardNormalizer`); eta then scales the result
    :param max_grad_norm: clip the module's gradient norm at this value; None does not clip
    :param detach_target: stop the gradient through phi(s_t+1) in the forward losses
    :param device: torch device, "auto" picks CUDA when available
    :param normalize_features: True: L2-normalise phi and the prediction in the losses and the reward (the
        paper's V.E remedy for rewards that grow with the features' magnitude); ``"reward"``: in the reward only,
        so the losses train the features as the paper does and the reward measures direction, not size
    :param reward_gamma: discount of the intrinsic return that ``normalize_reward="return"`` scales by
    :param center_reward: subtract the running mean of the rewards paid (after eta, the episodic factor and the
        clip), so that they average 0 and an episode's end forgoes nothing on average (see :class:`RunningMean`).
        Rewards can then be negative: on a task whose episodes end early by failing, an agent in familiar
        places could seek that end
    :param balance_inverse: weigh each action's term of L_I by the inverse of its running share of the
        training transitions (see :class:`ActionFrequency`), so predicting a policy's usual action pays nothing;
        False (default) is the paper's plain cross-entropy
    :param feature_norm_coef: weight, in the loss, of the mean excess of ||phi||^2 over ``feature_norm_level``
        (phi(s_t) and phi(s_t+1) of each transition): a bound on the features' size that leaves their directions
        free, against phi's runaway under a policy stuck on one action; 0 (default, the paper) adds nothing.
        Measured, it stops the dead module in a probe, but no fixed level suits both tasks yet (docs/results.md,
        "A bound on phi's size")
    :param feature_norm_level: the squared norm of phi above which the penalty acts
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        eta: float,
        learning_rate: float,
        feature_reduction: str,
        reward_clip: float | None,
        normalize_reward: bool | str | None,
        max_grad_norm: float | None,
        detach_target: bool,
        device: th.device | str,
        normalize_features: bool | str = False,
        reward_gamma: float = 0.99,
        center_reward: bool = False,
        balance_inverse: bool = False,
        feature_norm_coef: float = 0.0,
        feature_norm_level: float = 1.0,
    ) -> None:
        super().__init__()
        check_feature_norm_bound(feature_norm_coef, feature_norm_level)
        if normalize_features not in FEATURE_NORMALIZATIONS:
            raise ValueError(f"normalize_features must be False, True or 'reward', got {normalize_features!r}")
        if feature_reduction not in FEATURE_REDUCTIONS:
            raise ValueError(f"feature_reduction must be one of {FEATURE_REDUCTIONS}, got {feature_reduction!r}")
        self.layout = ImageLayout.from_space(observation_space)
        self.n_actions = discrete_actions(action_space)
        self.observation_space = observation_space
        self.action_space = action_space
        self.eta = eta
        self.learning_rate = learning_rate
        self.feature_reduction = feature_reduction
        self.reward_clip = reward_clip
        self.normalize_reward = normalization_mode(normalize_reward)
        self.max_grad_norm = max_grad_norm
        self.detach_target = detach_target
        self.normalize_features = normalize_features
        self.reward_gamma = reward_gamma
        self.center_reward = center_reward
        self.reward_center = RunningMean() if center_reward else None
        self.device = get_device(device)
        self.reward_normalizer = (
            IntrinsicRewardNormalizer(self.normalize_reward, reward_gamma) if self.normalize_reward else None
        )
        self.action_frequency = ActionFrequency(self.n_actions) if balance_inverse else None
        self.feature_norm_coef, self.feature_norm_level = float(feature_norm_coef), float(feature_norm_level)
        self.n_updates = 0
        self._weights_version = 0
        # the module's own random draws (AR4E's a~); None: torch's global generator, which the policy also draws from
        self.generator: th.Generator | None = None
        # Loading weights by hand must expire cached encodings too.
        self.register_load_state_dict_post_hook(lambda module, keys: module.bump_weights_version())
        self.optimizer: th.optim.Optimizer

    def bump_weights_version(self) -> None:
        """Expire cached encodings. Training steps and state loads call it; call it too after changing the
        weights any other way (e.g. a policy optimizer stepping weights shared with this module)."""
        self._weights_version += 1

    def _setup_optimizer(self) -> None:
        to_channels_last(self.to(self.device))
        self.optimizer = th.optim.Adam(self.parameters(), lr=self.learning_rate)

    @property
    @abstractmethod
    def config(self) -> dict[str, Any]:
        """The constructor arguments besides the spaces, enough to rebuild the module."""

    @abstractmethod
    def encode(self, images: th.Tensor) -> Encoding:
        """What the module computes once per state, shared by every transition the state is part of.

        :param images: network input, float (B, C, H, W) in [0, 1]
        :return: a tuple of tensors with B rows each (AR4E: the state projection and phi; ICM: phi)
        """

    @abstractmethod
    def prediction_error(self, encoded: Encoding, actions: th.Tensor, next_encoded: Encoding) -> th.Tensor:
        """Per-transition squared distance between predicted and actual next features.

        :param encoded: :meth:`encode` of s_t
        :param actions: int64 a_t, shape (B,)
        :param next_encoded: :meth:`encode` of s_t+1
        :return: shape (B,)
        """

    @abstractmethod
    def compute_loss(self, encoded: Encoding, actions: th.Tensor, next_encoded: Encoding) -> CuriosityLoss:
        """The module's loss on a batch, with gradients.

        :param encoded: :meth:`encode` of s_t
        :param actions: int64 a_t, shape (B,)
        :param next_encoded: :meth:`encode` of s_t+1
        :return: the loss and its parts
        """

    def training_loss(self, encoded: Encoding, actions: th.Tensor, next_encoded: Encoding) -> CuriosityLoss:
        """:meth:`compute_loss` with the penalty on ||phi||^2 above ``feature_norm_level`` (weighted by
        ``feature_norm_coef``) added to its total: the loss every training step minimises.

        :param encoded: :meth:`encode` of s_t
        :param actions: int64 a_t, shape (B,)
        :param next_encoded: :meth:`encode` of s_t+1
        :return: the loss and its parts, ``feature_norm_excess`` and ``feature_spread`` among them
        """
        loss = self.compute_loss(encoded, actions, next_encoded)
        phi = th.cat([self.features(encoded), self.features(next_encoded)])
        excess = F.relu(phi.pow(2).sum(dim=1) - self.feature_norm_level).mean()
        total = loss.total + self.feature_norm_coef * excess if self.feature_norm_coef else loss.total
        return dataclasses.replace(
            loss, total=total, feature_norm_excess=excess.detach(), feature_spread=feature_spread(phi)
        )

    def error_and_next_encoding(
        self, encoded: Encoding, actions: th.Tensor, next_images: th.Tensor
    ) -> tuple[th.Tensor, Encoding]:
        """The prediction error of (s_t, a_t, s_t+1) and the encoding of s_t+1, from s_t's encoding: the
        per-step reward path, where s_t+1's encoding serves as s_t's at the next step.

        :param encoded: :meth:`encode` of s_t
        :param actions: int64 a_t, shape (B,)
        :param next_images: network input of s_t+1
        :return: the error, shape (B,), and :meth:`encode` of s_t+1
        """
        next_encoded = self.encode(next_images)
        return self.prediction_error(encoded, actions, next_encoded), next_encoded

    @property
    def weights_version(self) -> int:
        """Changes whenever the weights do (a training step or a state load): cached encodings expire."""
        return self._weights_version

    def unit_features(self, features: th.Tensor) -> th.Tensor:
        """Features as the losses see them: L2-normalised with ``normalize_features=True``.

        :param features: shape (B, feature_dim)
        :return: the same shape
        """
        return F.normalize(features, dim=1) if self.normalize_features is True else features

    def reward_features(self, features: th.Tensor) -> th.Tensor:
        """Features as the reward sees them: L2-normalised with ``normalize_features`` True or ``"reward"``.

        :param features: shape (B, feature_dim)
        :return: the same shape
        """
        return F.normalize(features, dim=1) if self.normalize_features else features

    def features(self, encoded: Encoding) -> th.Tensor:
        """phi(s) of an encoding (its last tensor), for diagnostics and episodic state codes.

        :param encoded: :meth:`encode` of some states
        :return: shape (B, feature_dim)
        """
        return encoded[-1]

    def reduce_features(self, squared: th.Tensor) -> th.Tensor:
        """Sum or mean of squared differences over the feature dimension.

        :param squared: shape (B, feature_dim)
        :return: shape (B,)
        """
        return squared.sum(dim=1) if self.feature_reduction == "sum" else squared.mean(dim=1)

    @property
    def balance_inverse(self) -> bool:
        """Whether L_I is weighted by the actions' running shares (the module keeps an :class:`ActionFrequency`)."""
        return self.action_frequency is not None

    def inverse_loss(self, logits: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """L_I, the inverse model's cross-entropy; with ``balance_inverse``, class-weighted by the actions'
        running shares, so the loss is a mean over actions rather than over transitions.

        :param logits: the inverse model's output, shape (B, n_actions)
        :param actions: int64 a_t, shape (B,)
        :return: a scalar
        """
        weight = self.action_frequency.weights(logits.device) if self.action_frequency is not None else None
        return F.cross_entropy(logits, actions, weight=weight)

    def action_tensor(self, actions: np.ndarray) -> th.Tensor:
        """VecEnv actions as int64 on the module's device, checked against the action space.

        :param actions: shape (B,) or (B, 1)
        :return: shape (B,)
        """
        tensor = th.as_tensor(np.asarray(actions), device=self.device).long().reshape(-1)
        if tensor.numel() and (tensor.min() < 0 or tensor.max() >= self.n_actions):
            raise ValueError(f"actions must lie in [0, {self.n_actions}), got {np.asarray(actions).ravel()[:8]}")
        return tensor

    def encode_observations(self, observations: np.ndarray) -> Encoding:
        """:meth:`encode` of frames as the VecEnv gives them (uint8 stays uint8 until it is on the device).

        :param observations: shape (B, *observation_shape)
        :return: the encoding
        """
        return self.encode(self.layout.to_tensor(observations, self.device))

    def _encode_transitions(
        self, observations: np.ndarray, actions: np.ndarray, next_observations: np.ndarray
    ) -> tuple[Encoding, th.Tensor, Encoding]:
        batch = len(observations)
        encoded = self.encode_observations(np.concatenate([observations, next_observations]))
        return select(encoded, slice(None, batch)), self.action_tensor(actions), select(encoded, slice(batch, None))

    def intrinsic_reward(
        self, observations: np.ndarray, actions: np.ndarray, next_observations: np.ndarray
    ) -> np.ndarray:
        """r_i = eta * ||phi_bar(s_t+1) - phi(s_t+1)||^2 (eq. 6) for a batch of transitions.

        :param observations: s_t, shape (B, *observation_shape), as the VecEnv gives them
        :param actions: a_t, shape (B,)
        :param next_observations: s_t+1 (the terminal observation where an episode ended)
        :return: float32 array of shape (B,)
        """
        with th.inference_mode():
            encoded, action_tensor, next_encoded = self._encode_transitions(observations, actions, next_observations)
            error = self.prediction_error(encoded, action_tensor, next_encoded)
        return self.reward_from_error(error, actions=action_tensor)

    def reward_from_error(
        self,
        error: th.Tensor,
        factor: np.ndarray | None = None,
        dones: np.ndarray | None = None,
        actions: np.ndarray | th.Tensor | None = None,
        factor_after_normalization: bool = False,
    ) -> np.ndarray:
        """Rewards from prediction errors: ``eta * error`` (eq. 6), times an episodic factor if given; with
        ``normalize_reward`` the error is first divided by its running std (or its action's running mean), so
        eta is then the scale of the normalised reward; then the optional clip; then, with ``center_reward``, the
        running mean of the rewards is subtracted (updated by VecEnv steps only, those with ``dones``).

        :param error: :meth:`prediction_error`, shape (B,)
        :param factor: a per-transition factor on the error (e.g. :class:`EpisodicNovelty`'s), or None
        :param dones: for one VecEnv step, which envs' episodes ended (``"return"`` normalisation tracks each
            env's return); None for any other batch, which ``"return"`` scales without updating its statistics
        :param actions: a_t of the transitions (``"action"`` normalisation divides by each action's mean)
        :param factor_after_normalization: apply ``factor`` to the normalised reward, so the normalisation's
            statistics see the errors alone; False (default) applies it to the error, and an ``"action"``
            normalisation then divides out the factor's running mean per action, so the factor ranks the steps of
            one action but pays no action more than another on average
        :return: float32 rewards, shape (B,)
        """
        reward = error.double().cpu().numpy()
        if isinstance(actions, th.Tensor):
            actions = actions.cpu().numpy()
        if factor is not None and not factor_after_normalization:
            reward = reward * factor
        if self.reward_normalizer is not None:
            reward = self.reward_normalizer(reward, dones, actions)
        if factor is not None and factor_after_normalization:
            reward = reward * factor
        reward = self.eta * reward
        if self.reward_clip is not None:
            reward = np.clip(reward, 0.0, self.reward_clip)
        if self.reward_center is not None:
            mean = self.reward_center.update(reward) if dones is not None else self.reward_center.mean
            reward = reward - mean
        return np.asarray(reward, dtype=np.float32)

    def loss(self, observations: np.ndarray, actions: np.ndarray, next_observations: np.ndarray) -> dict[str, float]:
        """The loss and its parts on a batch, without training.

        :param observations: s_t, shape (B, *observation_shape)
        :param actions: a_t, shape (B,)
        :param next_observations: s_t+1
        :return: ``total``, ``forward_regression`` (L_F1), ``forward_triplet`` (L_F2), ``inverse`` (L_I),
            ``inverse_accuracy``
        """
        with th.no_grad():
            return self.training_loss(*self._encode_transitions(observations, actions, next_observations)).as_floats()

    def train_step(
        self, observations: np.ndarray, actions: np.ndarray, next_observations: np.ndarray
    ) -> dict[str, float]:
        """One Adam step on a batch of transitions (see :meth:`train_step_on_frames`).

        :param observations: s_t, shape (B, *observation_shape)
        :param actions: a_t, shape (B,)
        :param next_observations: s_t+1
        :return: the loss parts before the step, as in :meth:`loss`
        """
        batch = np.arange(len(observations))
        frames = np.concatenate([observations, next_observations])
        return self.train_step_on_frames(frames, actions, batch, batch + len(observations))

    def train_step_on_frames(
        self, frames: np.ndarray, actions: np.ndarray, observation_rows: np.ndarray, next_observation_rows: np.ndarray
    ) -> dict[str, float]:
        """One Adam step on transitions given as rows of a frame store: each distinct frame is encoded once,
        however many transitions it is part of (in a rollout, s_t+1 of one step is s_t of the next).

        A non-finite loss or gradient raises ``FloatingPointError`` before the step, so the weights stay as
        they were before the bad batch.

        :param frames: distinct frames, shape (n_frames, *observation_shape)
        :param actions: a_t, shape (B,)
        :param observation_rows: row of ``frames`` holding s_t, shape (B,)
        :param next_observation_rows: row of ``frames`` holding s_t+1, shape (B,)
        :return: the loss parts before the step, as in :meth:`loss`
        """
        self.train()
        action_tensor = self.action_tensor(actions)  # checked before the shares take the batch in
        if self.action_frequency is not None:
            self.action_frequency.update(action_tensor)
        encoded = self.encode_observations(frames)
        rows, next_rows = (th.as_tensor(r, device=self.device) for r in (observation_rows, next_observation_rows))
        loss = self.training_loss(select(encoded, rows), action_tensor, select(encoded, next_rows))
        self.optimizer.zero_grad(set_to_none=True)
        finite = bool(th.isfinite(loss.total))
        if finite:
            loss.total.backward()
            grad_norm = nn.utils.clip_grad_norm_(self.parameters(), self.max_grad_norm or float("inf"))
            finite = bool(th.isfinite(grad_norm))
        if not finite:
            self.optimizer.zero_grad(set_to_none=True)
            parts = ", ".join(f"{k}={v:.4g}" for k, v in loss.as_floats().items())
            raise FloatingPointError(
                f"{type(self).__name__}: non-finite loss or gradient at update {self.n_updates} on a batch of "
                f"{len(actions)} transitions ({parts}); the step was skipped and the weights are unchanged"
            )
        self.optimizer.step()
        self.n_updates += 1
        self._weights_version += 1
        return loss.as_floats()

    def parameter_counts(self) -> dict[str, int]:
        """Trainable parameters of each child network and in total.

        :return: ``{child name: count, ..., "total": count}``
        """
        counts = {name: count_parameters(child) for name, child in self.named_children()}
        counts["total"] = count_parameters(self)
        return counts


def check_feature_norm_bound(coef: float, level: float) -> None:
    """Raise a ValueError naming what was expected for a bad ``feature_norm_coef`` or ``feature_norm_level``.

    :param coef: the penalty's weight, a finite number >= 0
    :param level: the squared norm above which it acts, a finite number > 0
    """

    def finite(value: Any) -> bool:
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)

    if not (finite(coef) and coef >= 0):
        raise ValueError(f"feature_norm_coef must be a finite number 0 or more, got {coef!r}")
    if not (finite(level) and level > 0):
        raise ValueError(f"feature_norm_level must be a finite number above 0, got {level!r}")
