"""Table I's networks: layer shapes, sizes derived from the image, the ARM gathered per code, channels-last weights."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_ar4e import AR4EModule, ICMModule, RecurrentA2C
from sb3_ar4e.curiosity.lifelong import RandomNetworkDistillation
from sb3_ar4e.curiosity.reachability import EpisodicReachability
from sb3_ar4e.networks import (
    ActionRepresentationModule,
    StateTransitionNetwork,
    UniverseHead,
    UniverseHeadExtractor,
    conv_output_size,
    count_parameters,
    inverse_model,
    to_channels_last,
)


def test_table_one_layer_shapes_at_42():
    net = StateTransitionNetwork(1, 42, 42, n_codes=4)
    conv_shapes = [tuple(m.weight.shape) for m in net.modules() if isinstance(m, th.nn.Conv2d)]
    assert conv_shapes == [
        (32, 1, 3, 3),  # Conv1
        (32, 32, 3, 3),  # Conv2
        (4, 4, 3, 3),  # Conv*1
        (8, 4, 3, 3),  # Conv*2
        (8, 8, 3, 3),  # Conv*3
        (40, 40, 3, 3),  # Conv3
        (32, 40, 3, 3),  # Conv4
    ]
    linear_shapes = [tuple(m.weight.shape) for m in net.modules() if isinstance(m, th.nn.Linear)]
    assert linear_shapes == [(256, 288), (256, 256)]  # FC1, FC2
    inverse_shapes = [tuple(m.weight.shape) for m in inverse_model(256, 4) if isinstance(m, th.nn.Linear)]
    assert inverse_shapes == [(256, 512), (4, 256)]  # FC*1, FC*2


def test_arm_output_matches_conv2_spatial_size_at_42():
    net = StateTransitionNetwork(1, 42, 42, n_codes=4)
    images = th.rand(5, 1, 42, 42)
    trunk = net.trunk(images)
    arm = net.arm(th.tensor([0, 1, 2, 3, 0]))
    assert trunk.shape == (5, 32, 11, 11)
    assert arm.shape == (5, 8, 11, 11)
    assert net(images, th.zeros(5, dtype=th.long)).shape == (5, 256)


@pytest.mark.parametrize(("channels", "height", "width"), [(3, 64, 80), (4, 16, 16), (2, 17, 23)])
def test_sizes_derive_from_the_image(channels, height, width):
    net = StateTransitionNetwork(channels, height, width, n_codes=5)
    images = th.rand(2, channels, height, width)
    codes = th.tensor([4, 1])
    assert net.trunk(images).shape[2:] == net.arm(codes).shape[2:]
    assert net(images, codes).shape == (2, 256)
    head = UniverseHead(channels, height, width)
    assert head(images).shape == (2, head.output_dim)
    assert head.output_dim == 32 * conv_output_size(height, 4) * conv_output_size(width, 4)


def test_universe_head_gives_288_features_at_42():
    extractor = UniverseHeadExtractor(spaces.Box(0, 255, (1, 42, 42)))
    assert extractor.features_dim == 288
    assert extractor(th.rand(3, 1, 42, 42)).shape == (3, 288)
    with pytest.raises(ValueError, match="channel-first image Box"):
        UniverseHeadExtractor(spaces.Box(0, 1, (10,)))


def test_arm_gathers_per_code_the_same_as_convolving_a_plane_per_sample():
    arm = ActionRepresentationModule(4, 42, 42)
    codes = th.tensor([2, 0, 3, 3, 1])
    planes = th.nn.functional.one_hot(codes, 4).float()[:, :, None, None].expand(-1, -1, 42, 42)
    th.testing.assert_close(arm(codes), arm.convs(planes))
    assert arm.responses().shape == (4, 8, 11, 11)


def test_arm_is_a_small_share_of_the_parameters():
    net = StateTransitionNetwork(1, 42, 42, n_codes=4)
    arm = count_parameters(net.arm)
    assert arm == (4 * 4 * 9 + 4) + (8 * 4 * 9 + 8) + (8 * 8 * 9 + 8)
    module_total = count_parameters(net) + count_parameters(inverse_model(256, 4))
    assert arm / module_total < 0.005  # the paper's "+0.5%"


@pytest.mark.parametrize(("channels", "height", "width"), [(1, 42, 42), (2, 17, 23)])
def test_split_conv3_computes_table_one_head_on_the_concatenation(channels, height, width):
    th.manual_seed(0)
    net = StateTransitionNetwork(channels, height, width, n_codes=4)
    images = th.rand(6, channels, height, width)
    codes = th.tensor([0, 1, 2, 3, 3, 1])

    def table_one(network: StateTransitionNetwork) -> th.Tensor:
        # Conv3 over the concatenated 40 channels, as Table I draws it.
        return network.head(th.cat([network.trunk(images), network.arm(codes)], dim=1))

    reference = StateTransitionNetwork(channels, height, width, n_codes=4)
    reference.load_state_dict(net.state_dict())
    split, expected = net(images, codes), table_one(reference)
    th.testing.assert_close(split, expected)
    th.testing.assert_close(net.predict(net.trunk(images), net.arm(codes)), expected)
    # The same gradients reach every weight, Conv3's two halves included.
    split.square().sum().backward()
    expected.square().sum().backward()
    for (name, param), reference_param in zip(net.named_parameters(), reference.parameters(), strict=True):
        th.testing.assert_close(param.grad, reference_param.grad, msg=name)
    assert net.action_projections().shape == (4, 40, *net.state_projection(net.trunk(images)).shape[2:])


def _conv_weights(module: th.nn.Module) -> list[th.Tensor]:
    return [p for p in module.parameters() if p.dim() == 4]


def test_channels_last_keeps_outputs_gradients_and_parameters():
    th.manual_seed(0)
    plain = StateTransitionNetwork(1, 42, 42, n_codes=4)
    converted = StateTransitionNetwork(1, 42, 42, n_codes=4)
    converted.load_state_dict(plain.state_dict())
    parameters = list(converted.parameters())
    optimizer = th.optim.Adam(converted.parameters())
    assert to_channels_last(converted) is converted
    assert all(a is b for a, b in zip(parameters, converted.parameters(), strict=True))  # the optimiser's own
    wide = [w for w in _conv_weights(converted) if w.shape[1] > 1]  # one input channel has a single layout
    assert wide and all(w.is_contiguous(memory_format=th.channels_last) and not w.is_contiguous() for w in wide)
    images, codes = th.rand(5, 1, 42, 42), th.tensor([0, 1, 2, 3, 1])
    outputs = [net.predict(net.trunk(images), net.arm(codes)) for net in (plain, converted)]
    th.testing.assert_close(outputs[1], outputs[0], rtol=1e-5, atol=1e-6)
    for output in outputs:
        output.square().sum().backward()
    for a, b in zip(_conv_weights(plain), _conv_weights(converted), strict=True):
        th.testing.assert_close(b.grad, a.grad, rtol=1e-4, atol=1e-5)
    optimizer.step()  # the optimiser steps the converted weights
    assert not th.equal(_conv_weights(converted)[1], _conv_weights(plain)[1])


def _built_networks() -> dict[str, th.nn.Module]:
    observations, actions = spaces.Box(0, 255, (1, 42, 42), np.uint8), spaces.Discrete(4)
    frames = np.random.default_rng(0).integers(0, 256, (2, 1, 42, 42), dtype=np.uint8)
    reachability, rnd = EpisodicReachability(), RandomNetworkDistillation()
    reachability.codes(None, frames)
    rnd.modulator(frames)
    policy = RecurrentA2C.policy_aliases["CnnLstmPolicy"](observations, actions, lambda _: 1e-4)
    return {
        "AR4E": AR4EModule(observations, actions),
        "ICM": ICMModule(observations, actions),
        "reachability": reachability.network,
        "RND predictor": rnd.predictor,
        "CnnLstmPolicy": policy,
    }


def test_every_network_the_library_trains_keeps_channels_last_conv_weights():
    for name, network in _built_networks().items():
        wide = [w for w in _conv_weights(network) if w.shape[1] > 1]
        assert wide, name
        assert all(w.is_contiguous(memory_format=th.channels_last) for w in wide), name
