"""Encodings: the per-state tensors a curiosity module computes once and shares between transitions."""

from __future__ import annotations

import torch as th

#: Per-state tensors a module computes once and shares between transitions (see ``CuriosityModule.encode``).
Encoding = tuple[th.Tensor, ...]


def select(encoded: Encoding, rows: th.Tensor | slice) -> Encoding:
    """Some rows of an encoding.

    :param encoded: per-state tensors
    :param rows: indices or a slice
    :return: the same tensors, those rows only
    """
    return tuple(tensor[rows] for tensor in encoded)
