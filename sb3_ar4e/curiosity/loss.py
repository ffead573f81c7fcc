"""The loss of a curiosity module on a batch, with its parts."""

from __future__ import annotations

from dataclasses import dataclass, field

import torch as th


@dataclass
class CuriosityLoss:
    """A module's loss on a batch, with its parts (all scalar tensors).

    :param total: the loss that is minimised (eq. 8 for AR4E)
    :param forward_regression: L_F1, the mean squared feature distance of the prediction (eq. 3)
    :param forward_triplet: L_F2, the triplet ranking loss (eq. 5); zero for ICM
    :param inverse: L_I, the inverse model's cross-entropy
    :param inverse_accuracy: fraction of actions the inverse model classifies right (NaN for a row without L_I)
    :param feature_norm: mean ||phi(s_t+1)||^2 (summed over dims): features that grow without bound make
        rewards that measure their size, not novelty
    :param relative_forward_error: mean ||phi_bar(s_t+1) - phi(s_t+1)||^2 over mean ||phi(s_t+1) - phi(s_t)||^2:
        below 1 the forward model predicts better than "nothing changes"
    :param feature_norm_excess: mean excess of ||phi||^2 over the module's ``feature_norm_level`` (over phi(s_t)
        and phi(s_t+1)), which ``feature_norm_coef`` weighs into ``total``; the base class fills it in
    :param feature_spread: the share of the batch's mean ||phi||^2 that differs between its states (the summed
        variance of phi over the batch, over the mean ||phi||^2): near 0, phi is one vector for every state and
        the module is dead, whatever its loss; the base class fills it in
    """

    total: th.Tensor
    forward_regression: th.Tensor
    forward_triplet: th.Tensor
    inverse: th.Tensor
    inverse_accuracy: th.Tensor
    feature_norm: th.Tensor
    relative_forward_error: th.Tensor
    feature_norm_excess: th.Tensor = field(default_factory=lambda: th.zeros(()))
    feature_spread: th.Tensor = field(default_factory=lambda: th.zeros(()))

    def as_floats(self) -> dict[str, float]:
        """:return: every part as a python float, keyed by name"""
        return {name: float(value.detach()) for name, value in vars(self).items()}


def feature_diagnostics(
    features: th.Tensor, next_features: th.Tensor, prediction: th.Tensor
) -> tuple[th.Tensor, th.Tensor]:
    """The ``feature_norm`` and ``relative_forward_error`` of :class:`CuriosityLoss`, without gradients.

    :param features: phi(s_t), shape (B, d)
    :param next_features: phi(s_t+1)
    :param prediction: phi_bar(s_t+1)
    :return: (mean ||phi(s_t+1)||^2, forward error relative to the feature change)
    """
    with th.no_grad():
        norm = next_features.pow(2).sum(dim=1).mean()
        change = (next_features - features).pow(2).sum(dim=1).mean()
        error = (prediction - next_features).pow(2).sum(dim=1).mean()
        return norm, error / change.clamp_min(1e-12)


def feature_spread(features: th.Tensor) -> th.Tensor:
    """The share of the mean ||phi||^2 that differs between states: phi's variance over the batch, summed over
    its dims, over the mean ||phi||^2 (0 when phi is one vector for every state, the dead module's signature).

    :param features: phi of a batch of states, shape (B, d)
    :return: a scalar in [0, 1], without gradients
    """
    with th.no_grad():
        return features.var(dim=0, unbiased=False).sum() / features.pow(2).sum(dim=1).mean().clamp_min(1e-12)
