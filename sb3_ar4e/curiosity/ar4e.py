"""AR4E (Oh & Cavallaro): a forward model fed by an Action Representation Module, trained with regression
(L_F1) and triplet ranking (L_F2) losses, plus an inverse model (L_I)."""

from __future__ import annotations

from typing import Any

import torch as th
import torch.nn.functional as F
from gymnasium import spaces

from sb3_ar4e.curiosity.base import CuriosityModule
from sb3_ar4e.curiosity.encoding import Encoding
from sb3_ar4e.curiosity.loss import CuriosityLoss, feature_diagnostics
from sb3_ar4e.networks import StateTransitionNetwork, inverse_model

#: Table III's rows: name -> (forward terms, inverse model on). "L_F" is L_F1 + gamma * L_F2.
LOSS_ROWS: dict[str, tuple[tuple[str, ...], bool]] = {
    "L_I": ((), True),
    "L_F": (("L_F1", "L_F2"), False),
    "L_F1+L_I": (("L_F1",), True),
    "L_F2+L_I": (("L_F2",), True),
    "L_F+L_I": (("L_F1", "L_F2"), True),
}


def parse_loss_row(losses: str) -> tuple[tuple[str, ...], bool]:
    """The forward terms and inverse switch of a Table III row name (case and spaces ignored).

    :param losses: one of ``LOSS_ROWS``, e.g. "L_F+L_I" (full AR4E) or "L_F1+L_I"
    :return: (forward terms, whether the inverse model is trained)
    """
    key = {name.lower(): name for name in LOSS_ROWS}.get(losses.replace(" ", "").lower())
    if key is None:
        raise ValueError(f"Unknown loss row {losses!r}; valid rows (Table III): {', '.join(LOSS_ROWS)}")
    return LOSS_ROWS[key]


class AR4EModule(CuriosityModule):
    """The AR4E curiosity module: phi_bar(s_t+1) = f(s_t, a_t) (eq. 2), phi(s) = f(s, no action) (eq. 4).

    Module loss: beta * L_F + (1 - beta) * L_I (eq. 8), L_F = L_F1 + gamma * L_F2; reward eq. 6.

    :param observation_space: image observations as the VecEnv gives them
    :param action_space: ``Discrete(n)``
    :param noop_action: index of the env's "no action" (MyWayHome: 3); None adds an extra one-hot code
    :param beta: weight of the forward loss against the inverse loss (paper: 0.4)
    :param gamma: weight of the triplet loss L_F2 in L_F (paper: 1.0)
    :param eta: intrinsic reward scale (paper: 10; 1 when fine-tuning a pre-trained model)
    :param margin: triplet margin m (paper: 3e-5)
    :param learning_rate: Adam's learning rate (paper: 1e-4)
    :param losses: the Table III row to train with (default "L_F+L_I", the full AR4E)
    :param feature_dim: size of FC1/FC2 and of the feature phi (paper: 256)
    :param feature_reduction: "mean" (default) or "sum" (the paper's notation) of squared errors over the 256
        dims; with "sum" the forward losses outweigh L_I 256-fold, phi collapses before the inverse model learns
        (measured on MyWayHome: inverse accuracy at chance after 1,200 updates) and eta=10 rewards are huge
    :param reward_clip: clip rewards to [0, reward_clip]; None (default) leaves them as eq. 6 gives them
    :param normalize_reward: None (default, the paper's eq. 6); "reward" (or True) divides the error by its
        running std; "return" by the running std of its discounted return (RND, Burda et al.); "action" by the running
        mean error of the action taken (a turn's error is about twice a forward move's); "balanced" evens the actions
        out but keeps a fixed scale, so familiar states pay less; eta then scales the normalised reward
    :param max_grad_norm: gradient-norm clip of the module's update (40, A3C's value); None does not clip
    :param detach_target: stop gradients through phi(s_t+1) in L_F1/L_F2 (default False: eq. 8 trains
        prediction and target jointly, as ICM's reference does)
    :param device: torch device
    :param normalize_features: L2-normalise phi and phi_bar: True in the losses and the reward (the paper's V.E
        remedy for rewards that measure the features' size), ``"reward"`` in the reward only, False (default,
        the paper's eq. 6) nowhere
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
        noop_action: int | None = None,
        beta: float = 0.4,
        gamma: float = 1.0,
        eta: float = 10.0,
        margin: float = 3e-5,
        learning_rate: float = 1e-4,
        losses: str = "L_F+L_I",
        feature_dim: int = 256,
        feature_reduction: str = "mean",
        reward_clip: float | None = None,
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
        if noop_action is not None and not 0 <= noop_action < self.n_actions:
            raise ValueError(f"noop_action must be an action index in [0, {self.n_actions}) or None, got {noop_action}")
        self.forward_terms, self.use_inverse = parse_loss_row(losses)
        if "L_F2" in self.forward_terms and self.n_actions < 2:
            raise ValueError("The triplet loss L_F2 needs at least two actions to draw a different one from")
        self.noop_action, self.beta, self.gamma, self.margin = noop_action, beta, gamma, margin
        self.losses, self.feature_dim = losses, feature_dim
        # The "no action" code: the env's own no-op, or one extra one-hot slot after the env's actions.
        self.noop_code = noop_action if noop_action is not None else self.n_actions
        n_codes = self.n_actions if noop_action is not None else self.n_actions + 1
        layout = self.layout
        self.forward_model = StateTransitionNetwork(layout.channels, layout.height, layout.width, n_codes, feature_dim)
        self.inverse_model = inverse_model(feature_dim, self.n_actions)
        self._action_projection_cache: tuple[int, th.Tensor] | None = None
        self._setup_optimizer()

    @property
    def config(self) -> dict[str, Any]:
        names = ("noop_action", "beta", "gamma", "eta", "margin", "learning_rate", "losses", "feature_dim")
        names += ("feature_reduction", "reward_clip", "normalize_reward", "max_grad_norm", "detach_target")
        names += ("normalize_features", "reward_gamma", "center_reward", "balance_inverse")
        names += ("feature_norm_coef", "feature_norm_level")
        return {name: getattr(self, name) for name in names}

    def encode(self, images: th.Tensor) -> Encoding:
        """Each state's share of the forward model (Conv1-2, then Conv3's state half) and its feature
        phi(s) = f(s, no action) (eq. 4).

        :param images: network input, float (B, C, H, W)
        :return: (state projection (B, 40, h3, w3), phi (B, feature_dim))
        """
        state = self.forward_model.encode_state(images)
        no_action = self.action_projections()[self.noop_code]
        return state, self.unit_features(self.forward_model.predict_projected(state, no_action))

    def replace_forward_model(self, forward_model: StateTransitionNetwork) -> None:
        """Use another network as f from now on (e.g. a policy's, to share its weights; see
        :func:`~sb3_ar4e.shared_features.share_forward_model`). Its weights are used as they are: copy this
        module's into it first to keep them. Adam is rebuilt over the new parameters with its moments and
        hyperparameters carried over; cached encodings expire.

        :param forward_model: a network of the same shapes as :attr:`forward_model`, on this module's device
        """
        current = {name: tuple(t.shape) for name, t in self.forward_model.state_dict().items()}
        offered = {name: tuple(t.shape) for name, t in forward_model.state_dict().items()}
        if offered != current:
            raise ValueError(f"The new forward model's parameter shapes {offered} differ from this module's {current}")
        devices = {p.device for p in forward_model.parameters()} | {p.device for p in self.inverse_model.parameters()}
        if len(devices) > 1:
            raise ValueError(f"The new forward model must be on the module's device; the parameters are on {devices}")
        state = self.optimizer.state_dict()
        # The same attribute name keeps the parameter order that Adam's saved state is indexed by.
        self.forward_model = forward_model
        self.optimizer = th.optim.Adam(self.parameters(), lr=self.learning_rate)
        self.optimizer.load_state_dict(state)
        self.bump_weights_version()

    def action_projections(self) -> th.Tensor:
        """Every action code's share of the forward model (the ARM, then Conv3's action half); without
        gradients it is kept until the weights change, since per-step rewards would otherwise convolve the same
        planes twice a step.

        :return: shape (n_codes, 40, h3, w3)
        """
        if th.is_grad_enabled():
            return self.forward_model.action_projections()
        if self._action_projection_cache is None or self._action_projection_cache[0] != self.weights_version:
            with th.inference_mode():
                self._action_projection_cache = (self.weights_version, self.forward_model.action_projections())
        return self._action_projection_cache[1]

    def negative_actions(self, actions: th.Tensor) -> th.Tensor:
        """The triplet's a~: for each a_t a different action, uniform over the other n - 1.

        :param actions: int64 a_t, shape (B,)
        :return: int64 a~ with a~ != a_t everywhere
        """
        shift = th.randint(1, self.n_actions, actions.shape, device=actions.device, generator=self.generator)
        return (actions + shift) % self.n_actions

    def predict(self, state: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """phi_bar = f(s, a) (eq. 2) from the state projection of s; the ARM runs once per action code.

        :param state: :meth:`encode`'s state projection of s, shape (B, 40, h3, w3)
        :param actions: int64 codes, shape (B,)
        :return: shape (B, feature_dim)
        """
        return self.unit_features(self.forward_model.predict_projected(state, self.action_projections()[actions]))

    def prediction_error(self, encoded: Encoding, actions: th.Tensor, next_encoded: Encoding) -> th.Tensor:
        prediction = self.reward_features(self.predict(encoded[0], actions))
        return self.reduce_features((prediction - self.reward_features(next_encoded[1])) ** 2)

    def error_and_next_encoding(
        self, encoded: Encoding, actions: th.Tensor, next_images: th.Tensor
    ) -> tuple[th.Tensor, Encoding]:
        # f(s_t, a_t) and phi(s_t+1) = f(s_t+1, no action) in one batched pass of the head.
        batch = len(actions)
        next_state = self.forward_model.encode_state(next_images)
        codes = th.cat([actions, th.full_like(actions, self.noop_code)])
        prediction, next_features = self.predict(th.cat([encoded[0], next_state]), codes).split(batch)
        error = self.reduce_features((self.reward_features(prediction) - self.reward_features(next_features)) ** 2)
        return error, (next_state, next_features)

    def compute_loss(self, encoded: Encoding, actions: th.Tensor, next_encoded: Encoding) -> CuriosityLoss:
        (state, features), next_features = encoded, next_encoded[1]
        batch = len(actions)
        if "L_F2" in self.forward_terms:
            # f(s_t, a_t) and f(s_t, a~) in one batched pass of the head.
            codes = th.cat([actions, self.negative_actions(actions)])
            prediction, negative_prediction = self.predict(state.repeat(2, 1, 1, 1), codes).split(batch)
        else:
            prediction, negative_prediction = self.predict(state, actions), None
        target = next_features.detach() if self.detach_target else next_features
        positive = self.reduce_features((prediction - target) ** 2)
        regression = positive.mean()
        zero = regression.new_zeros(())
        triplet = zero
        if negative_prediction is not None:
            negative = self.reduce_features((prediction - negative_prediction) ** 2)
            triplet = F.relu(self.margin + positive - negative).mean()
        forward = zero
        if "L_F1" in self.forward_terms:
            forward = forward + regression
        if "L_F2" in self.forward_terms:
            forward = forward + self.gamma * triplet
        inverse, accuracy = zero, regression.new_full((), float("nan"))  # a row without L_I has no accuracy
        if self.use_inverse:
            logits = self.inverse_model(th.cat([features, next_features], dim=1))
            inverse = self.inverse_loss(logits, actions)
            accuracy = (logits.argmax(dim=1) == actions).float().mean()
        total = self.beta * forward + (1.0 - self.beta) * inverse
        norm, relative = feature_diagnostics(features, next_features, prediction)
        return CuriosityLoss(total, regression.detach(), triplet.detach(), inverse.detach(), accuracy, norm, relative)
