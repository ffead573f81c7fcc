"""ICM (Pathak et al. 2017), the paper's baseline, with the reference implementation's values."""

from __future__ import annotations

from typing import Any

import torch as th
import torch.nn.functional as F
from gymnasium import spaces
from torch import nn

from sb3_ar4e.curiosity.base import CuriosityModule
from sb3_ar4e.curiosity.encoding import Encoding
from sb3_ar4e.curiosity.loss import CuriosityLoss, feature_diagnostics
from sb3_ar4e.networks import UniverseHead, inverse_model


class ICMModule(CuriosityModule):
    """Intrinsic Curiosity Module: a universe-head encoder phi, a forward model
    concat(phi(s_t), one-hot a_t) -> FC 256 ReLU -> FC phi_dim, and an inverse model.

    Forward loss per transition: 0.5 * sum of squared errors over phi's dims (the reference's
    0.5 * mean * 288). Reward: eta * forward loss. Module loss: loss_scale * ((1 - beta) * L_I + beta * L_F).

    :param observation_space: image observations as the VecEnv gives them
    :param action_space: ``Discrete(n)``
    :param beta: forward-loss weight (reference: 0.2)
    :param eta: reward scale (reference: 0.01)
    :param loss_scale: factor on the whole loss (reference: 10)
    :param learning_rate: Adam's learning rate (reference: 1e-4)
    :param feature_reduction: "sum" (reference, with its 0.5 factor) or "mean" over phi's dims
    :param reward_clip: clip rewards to [0, reward_clip] (default 1.0: the reference clips the total reward
        to [-1, 1], which on MyWayHome's tiny living reward amounts to clipping the bonus at 1)
    :param normalize_reward: None (default); "reward" (or True) divides the error by its running std; "return"
        by the running std of its discounted return; "action" by the action's running mean error; "balanced"
        evens the actions out on a fixed scale; eta then scales the normalised reward
    :param max_grad_norm: gradient-norm clip (reference: 40); None does not clip
    :param detach_target: stop gradients through phi(s_t+1) in the forward loss (reference: False)
    :param device: torch device
    :param normalize_features: L2-normalise phi and the forward model's prediction: True in the losses and the
        reward, ``"reward"`` in the reward only, False (default) nowhere
    :param reward_gamma: discount of the intrinsic return that ``normalize_reward="return"`` scales by
    :param center_reward: subtract the running mean of the rewards, so they average 0 (default False)
    :param balance_inverse: weigh L_I's actions by the inverse of their running shares (default False, the
        paper's plain cross-entropy), so predicting a policy's usual action pays nothing; measured, it does not
        stop phi's runaway under a policy stuck on one action (docs/results.md, "The dead module")
    :param feature_norm_coef: weight of the penalty on ||phi||^2 above ``feature_norm_level`` (default 0, the
        paper: none; see :class:`~sb3_ar4e.curiosity.base.CuriosityModule`)
    :param feature_norm_level: the squared norm of phi above which it acts (default 1.0)
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        beta: float = 0.2,
        eta: float = 0.01,
        loss_scale: float = 10.0,
        learning_rate: float = 1e-4,
        feature_reduction: str = "sum",
        reward_clip: float | None = 1.0,
        normalize_reward: bool | str | None = None,
        max_grad_norm: float | None = 40.0,
        detach_target: bool = False,
        device: th.device | str = "auto",
        normalize_features: bool | str = False,
        reward_gamma: float = 0.99,
        center_reward: bool = False,
        balance_inverse: bool = False,
        feature_norm_coef: float = 0.0,
        feature_norm_level: float = 1.0,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            eta=eta,
            learning_rate=learning_rate,
            feature_reduction=feature_reduction,
            reward_clip=reward_clip,
            normalize_reward=normalize_reward,
            max_grad_norm=max_grad_norm,
            detach_target=detach_target,
            device=device,
            normalize_features=normalize_features,
            reward_gamma=reward_gamma,
            center_reward=center_reward,
            balance_inverse=balance_inverse,
            feature_norm_coef=feature_norm_coef,
            feature_norm_level=feature_norm_level,
        )
        self.beta, self.loss_scale = beta, loss_scale
        layout = self.layout
        self.encoder = UniverseHead(layout.channels, layout.height, layout.width)
        phi_dim = self.encoder.output_dim
        self.forward_model = nn.Sequential(nn.Linear(phi_dim + self.n_actions, 256), nn.ReLU(), nn.Linear(256, phi_dim))
        self.inverse_model = inverse_model(phi_dim, self.n_actions, activation=nn.ReLU)
        self._setup_optimizer()

    @property
    def config(self) -> dict[str, Any]:
        names = ("beta", "eta", "loss_scale", "learning_rate", "feature_reduction", "reward_clip")
        names += (
            "normalize_reward",
            "max_grad_norm",
            "detach_target",
            "normalize_features",
            "reward_gamma",
            "center_reward",
            "balance_inverse",
            "feature_norm_coef",
            "feature_norm_level",
        )
        return {name: getattr(self, name) for name in names}

    def encode(self, images: th.Tensor) -> Encoding:
        """phi(s), the universe-head features.

        :param images: network input, float (B, C, H, W)
        :return: (phi (B, phi_dim),)
        """
        return (self.unit_features(self.encoder(images)),)

    def predict(self, features: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The forward model's phi_hat(s_t+1) from phi(s_t) and a_t.

        :param features: phi(s_t), shape (B, phi_dim)
        :param actions: int64 a_t, shape (B,)
        :return: shape (B, phi_dim)
        """
        one_hot = F.one_hot(actions, self.n_actions).to(features.dtype)
        return self.unit_features(self.forward_model(th.cat([features, one_hot], dim=1)))

    def prediction_error(self, encoded: Encoding, actions: th.Tensor, next_encoded: Encoding) -> th.Tensor:
        return self._error(
            self.reward_features(self.predict(encoded[0], actions)), self.reward_features(next_encoded[0])
        )

    def _error(self, prediction: th.Tensor, next_features: th.Tensor) -> th.Tensor:
        target = next_features.detach() if self.detach_target else next_features
        return 0.5 * self.reduce_features((prediction - target) ** 2)

    def compute_loss(self, encoded: Encoding, actions: th.Tensor, next_encoded: Encoding) -> CuriosityLoss:
        prediction = self.predict(encoded[0], actions)
        forward = self._error(prediction, next_encoded[0]).mean()
        logits = self.inverse_model(th.cat([encoded[0], next_encoded[0]], dim=1))
        inverse = self.inverse_loss(logits, actions)
        accuracy = (logits.argmax(dim=1) == actions).float().mean()
        total = self.loss_scale * ((1.0 - self.beta) * inverse + self.beta * forward)
        norm, relative = feature_diagnostics(encoded[0], next_encoded[0], prediction)
        return CuriosityLoss(total, forward.detach(), forward.new_zeros(()), inverse.detach(), accuracy, norm, relative)
