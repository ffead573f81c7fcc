"""Which observation and action spaces a curiosity module accepts, and how a batch of VecEnv
observations becomes the float, channel-first tensor its networks take."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch as th
from gymnasium import spaces

#: Smallest image side: four stride-2 convs still leave one pixel.
MIN_IMAGE_SIZE = 16


@dataclass(frozen=True)
class ImageLayout:
    """Shape facts of an image observation space, derived once.

    :param channels: number of channels (1 for a 2-D grey image)
    :param height: image height in pixels
    :param width: image width in pixels
    :param channels_first: whether a frame is (C, H, W) rather than (H, W, C); 2-D frames count as first
    :param has_channel_axis: False for 2-D (H, W) frames
    :param scale: 1/255 for uint8 frames, 1 for float frames
    """

    channels: int
    height: int
    width: int
    channels_first: bool
    has_channel_axis: bool
    scale: float

    @classmethod
    def from_space(cls, observation_space: spaces.Space) -> ImageLayout:
        """Read the layout of an image ``Box``; raise a ``ValueError`` naming what was expected otherwise.

        :param observation_space: the VecEnv's observation space
        :return: the layout
        """
        expected = "an image Box of shape (C, H, W), (H, W, C) or (H, W), uint8 or float, at least 16x16"
        if not isinstance(observation_space, spaces.Box):
            raise ValueError(f"Curiosity needs {expected}; got {observation_space!r}")
        shape = observation_space.shape
        if len(shape) == 2:
            height, width, channels, first, axis = *shape, 1, True, False
        elif len(shape) == 3:
            first = int(np.argmin(shape)) == 0
            channels, height, width = shape if first else (shape[2], shape[0], shape[1])
            axis = True
        else:
            raise ValueError(f"Curiosity needs {expected}; got a Box of shape {shape}")
        if min(height, width) < MIN_IMAGE_SIZE:
            raise ValueError(f"Curiosity needs {expected}; got {height}x{width} pixels")
        if observation_space.dtype == np.uint8:
            scale = 1.0 / 255.0
        elif np.issubdtype(observation_space.dtype, np.floating):
            scale = 1.0
        else:
            raise ValueError(f"Curiosity needs {expected}; got dtype {observation_space.dtype}")
        return cls(int(channels), int(height), int(width), first, axis, scale)

    def to_tensor(self, observations: np.ndarray | th.Tensor, device: th.device) -> th.Tensor:
        """A batch of frames as float (B, C, H, W) in [0, 1] on ``device``; uint8 stays uint8 until there.

        :param observations: frames as the VecEnv gives them, shape (B, *observation_shape)
        :param device: where the networks live
        :return: the network input
        """
        images = th.as_tensor(observations, device=device)
        if not self.has_channel_axis:
            images = images.unsqueeze(1)
        elif not self.channels_first:
            images = images.permute(0, 3, 1, 2)
        return images.float().mul_(self.scale) if self.scale != 1.0 else images.float()


def discrete_actions(action_space: spaces.Space) -> int:
    """Number of actions of a ``Discrete`` space; a ``ValueError`` naming what was expected otherwise.

    :param action_space: the VecEnv's action space
    :return: n
    """
    if not isinstance(action_space, spaces.Discrete) or action_space.start != 0:
        raise ValueError(f"Curiosity needs a Discrete(n) action space starting at 0; got {action_space!r}")
    return int(action_space.n)


def action_indices(name: str, actions: Sequence[int] | None, n_actions: int | None = None) -> tuple[int, ...] | None:
    """A parameter that names some of the env's actions, as a tuple; a ``ValueError`` naming it otherwise.

    :param name: the parameter's name, for the error
    :param actions: None, or a non-empty sequence of action indices
    :param n_actions: the env's number of actions, when known (indices must then be below it)
    :return: None, or the indices as a tuple of ints
    """
    if actions is None:
        return None
    indices = tuple(actions)
    if not indices or not all(
        isinstance(a, int | np.integer) and a >= 0 and (n_actions is None or a < n_actions) for a in indices
    ):
        expected = "action indices (ints >= 0)"
        if n_actions is not None:
            expected = f"indices of the env's {n_actions} actions (ints 0 to {n_actions - 1})"
        raise ValueError(f"{name} must be None or {expected}, got {indices!r}")
    return tuple(int(a) for a in indices)


def spaces_match(a: spaces.Space, b: spaces.Space) -> bool:
    """Whether two spaces have the same type, shape and dtype (bounds may differ, e.g. after VecNormalize).

    :param a: one space
    :param b: the other
    :return: True when a module built for ``a`` can take ``b``
    """
    if isinstance(a, spaces.Discrete) and isinstance(b, spaces.Discrete):
        return a.n == b.n and a.start == b.start
    return type(a) is type(b) and a.shape == b.shape and a.dtype == b.dtype
