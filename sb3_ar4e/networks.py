"""Networks of Table I: the universe head, the Action Representation Module (ARM), the AR4E state
transition network and the inverse model.

Every size is derived from the image shape: the four 3x3 convs of the universe head use stride 2 and
padding 1, so a 42x42 frame goes 42 -> 21 -> 11 -> 6 -> 3 and flattens to 32 x 3 x 3 = 288 features
(Table I prints stride "(1)", but only stride 2 gives FC1's 288 inputs).
"""

from __future__ import annotations

from typing import TypeVar

import gymnasium as gym
import torch as th
import torch.nn.functional as F
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

#: Filters of every universe-head conv (paper: 32, as in ICM's reference "universe head").
UNIVERSE_FILTERS = 32
#: Output channels of the ARM, concatenated to Conv2's 32 channels (Conv3 takes 40).
ARM_CHANNELS = 8


def conv_output_size(size: int, n_layers: int, stride: int = 2) -> int:
    """Spatial size after ``n_layers`` 3x3 convs with padding 1.

    :param size: input height or width
    :param n_layers: number of convs
    :param stride: stride of every conv
    :return: the output height or width
    """
    for _ in range(n_layers):
        size = (size + 2 - 3) // stride + 1
    return size


ModuleT = TypeVar("ModuleT", bound=nn.Module)


def to_channels_last(module: ModuleT) -> ModuleT:
    """Store a module's conv weights channels-last (NHWC), in place, so that oneDNN runs its convs channels-last:
    on CPU a forward and backward pass of the universe head then takes 0.67-0.82x the time; training AR4E under
    ``train``'s default ran 1.07x the steps/s on an idle 2-core machine (``benchmarks/conv_layout.py``).
    Outputs, their flattened (C, H, W) order and saved states are as before. Call it after any initialisation
    that views the weights as matrices (SB3's orthogonal init cannot).

    :param module: the module; its parameters stay the same objects, so an optimiser built on them is kept
    :return: the module
    """
    return module.to(memory_format=th.channels_last)


def _conv(in_channels: int, out_channels: int, stride: int = 2) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(in_channels, out_channels, 3, stride=stride, padding=1), nn.ELU())


class UniverseHead(nn.Module):
    """Four 3x3 convs with 32 filters, stride 2 and ELU, flattened (288 features at 42x42).

    The encoder of ICM and of the A3C policy. Input: float images, channel-first, in [0, 1].

    :param in_channels: channels of the input image
    :param height: image height in pixels
    :param width: image width in pixels
    :param n_layers: number of convs (4 in the paper)
    """

    def __init__(self, in_channels: int, height: int, width: int, n_layers: int = 4) -> None:
        super().__init__()
        channels = [in_channels] + [UNIVERSE_FILTERS] * n_layers
        self.convs = nn.Sequential(
            *(_conv(c_in, c_out) for c_in, c_out in zip(channels[:-1], channels[1:], strict=True))
        )
        self.output_dim = UNIVERSE_FILTERS * conv_output_size(height, n_layers) * conv_output_size(width, n_layers)

    def forward(self, images: th.Tensor) -> th.Tensor:
        return self.convs(images).flatten(start_dim=1)


class UniverseHeadExtractor(BaseFeaturesExtractor):
    """The universe head as an SB3 features extractor (the paper's policy CNN), for any SB3 policy.

    SB3 scales uint8 images to [0, 1] and transposes them to channel-first before the extractor.

    :param observation_space: a channel-first image ``Box``
    """

    def __init__(self, observation_space: gym.spaces.Box) -> None:
        if not isinstance(observation_space, gym.spaces.Box) or len(observation_space.shape) != 3:
            raise ValueError(
                f"UniverseHeadExtractor expects a channel-first image Box (C, H, W), got {observation_space}"
            )
        channels, height, width = observation_space.shape
        head = UniverseHead(channels, height, width)
        super().__init__(observation_space, features_dim=head.output_dim)
        self.head = head

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.head(observations)


class ActionRepresentationModule(nn.Module):
    """ARM (Table I): the one-hot action code broadcast to a plane of the image's size, decoded by
    Conv*1 (stride 2), Conv*2 (stride 2) and Conv*3 (stride 1), 3x3 with ELU, to 8 channels of Conv2's
    spatial size.

    The output depends on the action code only, so :meth:`forward` convolves one plane per code and
    gathers the responses by index instead of convolving a plane per sample.

    :param n_codes: number of action codes (one-hot slots, "no action" included)
    :param height: image height in pixels
    :param width: image width in pixels
    """

    def __init__(self, n_codes: int, height: int, width: int) -> None:
        super().__init__()
        self.n_codes = n_codes
        self.height, self.width = height, width
        self.convs = nn.Sequential(
            _conv(n_codes, n_codes), _conv(n_codes, ARM_CHANNELS), _conv(ARM_CHANNELS, ARM_CHANNELS, 1)
        )

    def responses(self) -> th.Tensor:
        """The ARM's response to every action code, shape (n_codes, 8, h, w) (the paper's Fig. 3).

        :return: one response map per code
        """
        weight = self.convs[0][0].weight
        one_hot_planes = th.eye(self.n_codes, device=weight.device, dtype=weight.dtype)[:, :, None, None]
        return self.convs(one_hot_planes.expand(-1, -1, self.height, self.width))

    def forward(self, codes: th.Tensor) -> th.Tensor:
        """:param codes: int64 action codes, shape (batch,)
        :return: the responses gathered per sample, shape (batch, 8, h, w)
        """
        return self.responses()[codes]


class StateTransitionNetwork(nn.Module):
    """AR4E's forward model f(s, a) (Table I, eq. 2): Conv1, Conv2 on the state, concat the ARM response,
    Conv3 (40 -> 40), Conv4 (40 -> 32), FC1 (-> 256, ELU), FC2 (-> 256).

    It is split where the state and the action meet, so each is computed once and shared by every pairing
    (f(s_t, a_t), f(s_t, a~), f(s_t, no action)). Conv3 is linear in its concatenated input, so its output is
    the sum of its response to the 32 state channels (:meth:`state_projection`, once per state) and to the 8
    ARM channels (:meth:`action_projections`, once per action code); only the ELU and the layers after it run
    per pairing. The weights are Table I's, one Conv3 over the 40 channels, so a saved state loads as before.

    :param in_channels: channels of the input image
    :param height: image height in pixels
    :param width: image width in pixels
    :param n_codes: number of action codes, "no action" included
    :param feature_dim: size of FC1 and FC2 (256 in the paper)
    """

    def __init__(self, in_channels: int, height: int, width: int, n_codes: int, feature_dim: int = 256) -> None:
        super().__init__()
        self.trunk = nn.Sequential(_conv(in_channels, UNIVERSE_FILTERS), _conv(UNIVERSE_FILTERS, UNIVERSE_FILTERS))
        self.arm = ActionRepresentationModule(n_codes, height, width)
        fused = UNIVERSE_FILTERS + ARM_CHANNELS
        flat = UNIVERSE_FILTERS * conv_output_size(height, 4) * conv_output_size(width, 4)
        self.head = nn.Sequential(
            _conv(fused, fused),
            _conv(fused, UNIVERSE_FILTERS),
            nn.Flatten(),
            nn.Linear(flat, feature_dim),
            nn.ELU(),
            nn.Linear(feature_dim, feature_dim),
        )
        self.feature_dim = feature_dim

    def _conv3(self, inputs: th.Tensor, channels: slice, bias: th.Tensor | None) -> th.Tensor:
        conv3 = self.head[0][0]
        return F.conv2d(inputs, conv3.weight[:, channels], bias, conv3.stride, conv3.padding)

    def state_projection(self, trunk_features: th.Tensor) -> th.Tensor:
        """Conv3's response to the state's channels, bias included, before its ELU.

        :param trunk_features: Conv2 output, shape (batch, 32, h, w)
        :return: shape (batch, 40, h3, w3)
        """
        return self._conv3(trunk_features, slice(None, UNIVERSE_FILTERS), self.head[0][0].bias)

    def encode_state(self, images: th.Tensor) -> th.Tensor:
        """:meth:`state_projection` of images: Conv1, Conv2, then Conv3's state half.

        :param images: float images, channel-first, in [0, 1]
        :return: shape (batch, 40, h3, w3)
        """
        return self.state_projection(self.trunk(images))

    def action_projection(self, arm_responses: th.Tensor) -> th.Tensor:
        """Conv3's response to the ARM's channels, before its ELU.

        :param arm_responses: ARM output, shape (batch, 8, h, w)
        :return: shape (batch, 40, h3, w3)
        """
        return self._conv3(arm_responses, slice(UNIVERSE_FILTERS, None), None)

    def action_projections(self) -> th.Tensor:
        """:meth:`action_projection` of every action code's ARM response.

        :return: shape (n_codes, 40, h3, w3)
        """
        return self.action_projection(self.arm.responses())

    def predict_projected(self, state_projection: th.Tensor, action_projection: th.Tensor) -> th.Tensor:
        """f from the two halves of Conv3: the rest of the head on their sum.

        :param state_projection: :meth:`state_projection` of the states, shape (batch, 40, h3, w3)
        :param action_projection: :meth:`action_projection` of the actions, the same shape or one action's
            (40, h3, w3) for every state
        :return: predicted features, shape (batch, feature_dim)
        """
        return self.head[1:](F.elu(state_projection + action_projection))

    def predict(self, trunk_features: th.Tensor, arm_responses: th.Tensor) -> th.Tensor:
        """f from trunk features and ARM responses computed beforehand.

        :param trunk_features: Conv2 output, shape (batch, 32, h, w)
        :param arm_responses: ARM output, shape (batch, 8, h, w)
        :return: predicted features, shape (batch, feature_dim)
        """
        return self.predict_projected(self.state_projection(trunk_features), self.action_projection(arm_responses))

    def forward(self, images: th.Tensor, codes: th.Tensor) -> th.Tensor:
        """:param images: float images, channel-first, in [0, 1]
        :param codes: int64 action codes, shape (batch,)
        :return: f(s, a), shape (batch, feature_dim)
        """
        return self.predict_projected(self.encode_state(images), self.action_projections()[codes])


def inverse_model(
    feature_dim: int, n_actions: int, hidden_dim: int = 256, activation: type[nn.Module] = nn.ELU
) -> nn.Module:
    """Inverse model g(phi(s_t), phi(s_t+1)): concat -> FC hidden -> FC n_actions logits.

    :param feature_dim: size of one feature vector (the input is twice that)
    :param n_actions: number of actions to classify
    :param hidden_dim: hidden units (256 in both papers)
    :param activation: ELU for AR4E (Table I), ReLU for ICM
    :return: the network, taking the concatenated features
    """
    return nn.Sequential(nn.Linear(2 * feature_dim, hidden_dim), activation(), nn.Linear(hidden_dim, n_actions))


def count_parameters(module: nn.Module) -> int:
    """Number of trainable parameters.

    :param module: any torch module
    :return: the count
    """
    return sum(p.numel() for p in module.parameters() if p.requires_grad)
