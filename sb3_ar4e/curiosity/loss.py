"""The loss of a curiosity module on a batch, with its parts."""

from __future__ import annotations

from dataclasses import dataclass

import torch as th


@dataclass
class CuriosityLoss:
    """A module's loss on a batch, with its parts (all scalar tensors).

    :param total: the loss that is minimised (eq. 8 for AR4E)
    :param forward_regression: L_F1, the mean squared feature distance of the prediction (eq. 3)
    :param forward_triplet: L_F2, the triplet ranking loss (eq. 5); zero for ICM
    :param inverse: L_I, the inverse model's cross-entropy
    :param inverse_accuracy: fraction of actions the inverse model classifies right (NaN for a row without L_I)
    """

    total: th.Tensor
    forward_regression: th.Tensor
    forward_triplet: th.Tensor
    inverse: th.Tensor
    inverse_accuracy: th.Tensor

    def as_floats(self) -> dict[str, float]:
        """:return: every part as a python float, keyed by name"""
        return {name: float(value.detach()) for name, value in vars(self).items()}
