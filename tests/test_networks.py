"""Table I's networks: layer shapes, sizes derived from the image, the ARM gathered per code."""

import pytest
import torch as th
from gymnasium import spaces

from sb3_ar4e.networks import (
    ActionRepresentationModule,
    StateTransitionNetwork,
    UniverseHead,
    UniverseHeadExtractor,
    conv_output_size,
    count_parameters,
    inverse_model,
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
