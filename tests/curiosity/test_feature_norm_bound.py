"""What every module's training loss adds about phi's size: the penalty on ||phi||^2 above a level
(``feature_norm_coef``, ``feature_norm_level``) and the diagnostic of phi's spread between states."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_ar4e import AR4EModule, ICMModule

OBS = spaces.Box(0, 255, (1, 42, 42), np.uint8)
ACTIONS = spaces.Discrete(4)


def transitions(n: int = 32, seed: int = 0):
    rng = np.random.default_rng(seed)
    frames = rng.integers(0, 256, (2, n, *OBS.shape), dtype=np.uint8)
    return frames[0], rng.integers(0, 4, n), frames[1]


def squared_norms(module, observations: np.ndarray) -> th.Tensor:
    with th.no_grad():
        return module.features(module.encode_observations(observations)).pow(2).sum(dim=1)


def inflate_features(module: AR4EModule, factor: float) -> None:
    """Scale the forward model's last layer, so phi = f(s, no action) is ``factor`` times longer."""
    with th.no_grad():
        module.forward_model.head[-1].weight.mul_(factor)
        module.forward_model.head[-1].bias.mul_(factor)


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_the_penalty_is_the_weighted_mean_excess_over_the_level(module_class):
    obs, actions, next_obs = transitions()
    th.manual_seed(0)
    probe = module_class(OBS, ACTIONS)
    level = float(th.cat([squared_norms(probe, obs), squared_norms(probe, next_obs)]).median())  # half above it
    th.manual_seed(0)
    plain = module_class(OBS, ACTIONS, feature_norm_level=level)
    th.manual_seed(0)
    bounded = module_class(OBS, ACTIONS, feature_norm_coef=2.5, feature_norm_level=level)
    expected_excess = float(
        th.cat([squared_norms(plain, obs), squared_norms(plain, next_obs)]).sub(level).clamp_min(0).mean()
    )
    assert expected_excess > 0
    off, on = plain.loss(obs, actions, next_obs), bounded.loss(obs, actions, next_obs)
    # the excess is reported whether or not it is weighed in; only the total changes
    assert off["feature_norm_excess"] == pytest.approx(expected_excess, rel=1e-5)
    assert on["feature_norm_excess"] == pytest.approx(expected_excess, rel=1e-5)
    assert off["inverse"] == pytest.approx(on["inverse"], rel=1e-6)
    assert on["total"] == pytest.approx(off["total"] + 2.5 * expected_excess, rel=1e-5)


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_spread_is_the_share_of_phi_that_differs_between_states(module_class):
    obs, actions, next_obs = transitions()
    module = module_class(OBS, ACTIONS)
    with th.no_grad():
        phi = module.features(module.encode_observations(np.concatenate([obs, next_obs])))
    expected = float((phi - phi.mean(dim=0)).pow(2).sum(dim=1).mean() / phi.pow(2).sum(dim=1).mean())
    assert 0 < expected < 1
    assert module.loss(obs, actions, next_obs)["feature_spread"] == pytest.approx(expected, rel=1e-4)
    # one frame everywhere: phi is one vector for every state, the dead module's signature
    same = np.repeat(obs[:1], len(obs), axis=0)
    assert module.loss(same, actions, same)["feature_spread"] == pytest.approx(0.0, abs=1e-5)


def test_training_with_the_penalty_brings_a_long_phi_back_towards_the_level():
    obs, actions, next_obs = transitions()
    finals = {}
    for coef in (0.0, 1.0):
        th.manual_seed(0)
        module = AR4EModule(OBS, ACTIONS, noop_action=3, learning_rate=1e-3, feature_norm_coef=coef)
        inflate_features(module, 30.0)
        start = float(squared_norms(module, obs).mean())
        assert start > 10 * module.feature_norm_level
        for _ in range(30):
            module.train_step(obs, actions, next_obs)
        finals[coef] = float(squared_norms(module, obs).mean()) / start
    assert finals[1.0] < 0.5  # the penalty shrinks phi where the paper's losses alone do not
    assert finals[0.0] > 2 * finals[1.0]


def test_the_bound_survives_save_and_load(tmp_path):
    module = ICMModule(OBS, ACTIONS, feature_norm_coef=0.5, feature_norm_level=4.0)
    module.save(tmp_path / "icm.pt")
    loaded = ICMModule.load(tmp_path / "icm.pt")
    assert (loaded.feature_norm_coef, loaded.feature_norm_level) == (0.5, 4.0)


@pytest.mark.parametrize(
    "bad",
    [
        {"feature_norm_coef": -1.0},
        {"feature_norm_coef": float("nan")},
        {"feature_norm_coef": True},
        {"feature_norm_level": 0.0},
        {"feature_norm_level": "1"},
    ],
)
def test_bad_bounds_name_what_was_expected(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        AR4EModule(OBS, ACTIONS, **bad)
