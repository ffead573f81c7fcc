"""ICMModule: the reference implementation's values, reward and loss formulas, one interface with AR4E."""

import numpy as np
import pytest
import torch as th
import torch.nn.functional as F
from gymnasium import spaces

from sb3_ar4e import ICMModule

OBS = spaces.Box(0, 255, (1, 42, 42), np.uint8)


def test_reference_values_and_networks():
    module = ICMModule(OBS, spaces.Discrete(4))
    assert (module.beta, module.eta, module.loss_scale, module.learning_rate) == (0.2, 0.01, 10.0, 1e-4)
    assert module.encoder.output_dim == 288
    counts = module.parameter_counts()
    assert counts["forward_model"] == (288 + 4) * 256 + 256 + 256 * 288 + 288
    assert counts["inverse_model"] == 576 * 256 + 256 + 256 * 4 + 4


def test_reward_and_loss_follow_the_reference_formulas():
    th.manual_seed(0)
    module = ICMModule(OBS, spaces.Discrete(4), reward_clip=None)
    rng = np.random.default_rng(0)
    obs, next_obs = (rng.integers(0, 256, (8, 1, 42, 42), dtype=np.uint8) for _ in range(2))
    actions = rng.integers(0, 4, 8)
    with th.no_grad():
        phi = module.encoder(th.as_tensor(obs).float() / 255)
        phi_next = module.encoder(th.as_tensor(next_obs).float() / 255)
        prediction = module.forward_model(th.cat([phi, F.one_hot(th.as_tensor(actions), 4).float()], 1))
        forward = 0.5 * ((prediction - phi_next) ** 2).mean(1) * 288  # the reference's formula
        logits = module.inverse_model(th.cat([phi, phi_next], 1))
        inverse = F.cross_entropy(logits, th.as_tensor(actions))
    np.testing.assert_allclose(module.intrinsic_reward(obs, actions, next_obs), 0.01 * forward.numpy(), rtol=1e-5)
    parts = module.loss(obs, actions, next_obs)
    assert parts["forward_regression"] == pytest.approx(float(forward.mean()), rel=1e-5)
    assert parts["total"] == pytest.approx(10 * (0.8 * float(inverse) + 0.2 * float(forward.mean())), rel=1e-5)
    assert parts["forward_triplet"] == 0.0
