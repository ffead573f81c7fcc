"""The module-side remedies of the reward dynamics: unit-length features, return normalisation, diagnostics."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_ar4e import AR4EModule, CuriosityModule, ICMModule

OBS = spaces.Box(0, 255, (1, 42, 42), np.uint8)
ACTIONS = spaces.Discrete(4)


def transitions(n: int = 8, seed: int = 0):
    rng = np.random.default_rng(seed)
    obs = rng.integers(0, 256, (n, *OBS.shape), dtype=np.uint8)
    return obs, rng.integers(0, 4, n), rng.integers(0, 256, (n, *OBS.shape), dtype=np.uint8)


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_normalized_features_have_unit_length_and_bound_the_reward(module_class):
    module = module_class(OBS, ACTIONS, normalize_features=True, feature_reduction="sum", eta=1.0, reward_clip=None)
    obs, actions, next_obs = transitions()
    phi = module.features(module.encode_observations(obs))
    th.testing.assert_close(phi.norm(dim=1), th.ones(len(obs)))
    # Two unit vectors are at most 2 apart, so the squared distance (ICM halves it) is at most 4.
    assert (module.intrinsic_reward(obs, actions, next_obs) <= 4.0 + 1e-5).all()
    assert module.loss(obs, actions, next_obs)["feature_norm"] == pytest.approx(1.0, rel=1e-5)


def test_without_normalization_the_feature_norm_follows_the_weights():
    module = AR4EModule(OBS, ACTIONS, noop_action=3)
    obs, actions, next_obs = transitions()
    norm = module.loss(obs, actions, next_obs)["feature_norm"]
    with th.no_grad():
        module.forward_model.head[-1].weight.mul_(3.0)
        module.forward_model.head[-1].bias.mul_(3.0)
    assert module.loss(obs, actions, next_obs)["feature_norm"] == pytest.approx(9.0 * norm, rel=1e-4)


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_relative_forward_error_is_the_error_over_the_feature_change(module_class):
    module = module_class(OBS, ACTIONS)
    obs, actions, next_obs = transitions()
    parts = module.loss(obs, actions, next_obs)
    with th.no_grad():
        phi = module.features(module.encode_observations(obs))
        next_phi = module.features(module.encode_observations(next_obs))
        change = (next_phi - phi).pow(2).sum(dim=1).mean()
    # the error summed over dims: ICM's forward loss is half the sum, AR4E's by default the mean over 256 dims
    error = parts["forward_regression"] * (2.0 if module_class is ICMModule else 256.0)
    assert parts["relative_forward_error"] == pytest.approx(float(error / change), rel=1e-4)


def test_return_normalization_makes_eta_the_scale_of_the_normalised_reward_and_survives_save(tmp_path):
    obs, actions, next_obs = transitions()
    rewards = {}
    for eta in (1.0, 10.0):
        th.manual_seed(0)
        module = AR4EModule(OBS, ACTIONS, noop_action=3, eta=eta, normalize_reward="return")
        for _ in range(5):  # five VecEnv steps of 8 envs, none ending
            step = module.reward_from_error(th.rand(8), dones=np.zeros(8, dtype=bool))
        rewards[eta] = step
        assert module.reward_normalizer.count == 40
    np.testing.assert_allclose(rewards[10.0], 10.0 * rewards[1.0], rtol=1e-5)
    module.save(tmp_path / "module.pt")
    loaded = CuriosityModule.load(tmp_path / "module.pt")
    assert (
        loaded.normalize_reward == "return"
        and loaded.reward_normalizer.get_state() == module.reward_normalizer.get_state()
    )
    np.testing.assert_allclose(
        loaded.intrinsic_reward(obs, actions, next_obs), module.intrinsic_reward(obs, actions, next_obs), rtol=1e-6
    )


def test_bad_normalization_names_the_valid_values():
    with pytest.raises(ValueError, match="'action' or 'balanced'"):
        AR4EModule(OBS, ACTIONS, normalize_reward="std")


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_reward_only_normalization_keeps_the_papers_losses_and_pays_the_distance_of_directions(module_class):
    obs, actions, next_obs = transitions()
    th.manual_seed(0)
    plain = module_class(OBS, ACTIONS, eta=1.0, reward_clip=None)
    th.manual_seed(0)
    reward_only = module_class(OBS, ACTIONS, eta=1.0, reward_clip=None, normalize_features="reward")
    th.manual_seed(1)
    plain_parts = plain.loss(obs, actions, next_obs)
    th.manual_seed(1)
    assert reward_only.loss(obs, actions, next_obs) == pytest.approx(plain_parts, nan_ok=True)
    with th.no_grad():
        encoded, next_encoded = reward_only.encode_observations(obs), reward_only.encode_observations(next_obs)
        action_tensor = reward_only.action_tensor(actions)
        prediction = reward_only.predict(encoded[0], action_tensor)  # both modules predict from phi's encoding
        unit = th.nn.functional.normalize
        distance = (unit(prediction, dim=1) - unit(reward_only.features(next_encoded), dim=1)).pow(2)
        expected = reward_only.reduce_features(distance) * (0.5 if module_class is ICMModule else 1.0)
    np.testing.assert_allclose(reward_only.intrinsic_reward(obs, actions, next_obs), expected.numpy(), rtol=1e-4)
    with pytest.raises(ValueError, match="normalize_features"):
        module_class(OBS, ACTIONS, normalize_features="loss")


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_centred_rewards_average_zero_and_rank_the_transitions_as_before(module_class, tmp_path):
    th.manual_seed(0)
    centred = module_class(OBS, ACTIONS, eta=0.01, normalize_reward="action", center_reward=True)
    plain = module_class(OBS, ACTIONS, eta=0.01, normalize_reward="action")
    rng = np.random.default_rng(0)
    paid, paid_plain = [], []
    for _ in range(400):  # VecEnv steps of 8 envs: errors of 4 actions at different usual sizes
        actions = rng.integers(0, 4, 8)
        error = th.as_tensor(rng.exponential(1.0 + actions, 8), dtype=th.float32)
        paid.append(centred.reward_from_error(error, dones=np.zeros(8, dtype=bool), actions=actions))
        paid_plain.append(plain.reward_from_error(error, dones=np.zeros(8, dtype=bool), actions=actions))
    paid, paid_plain = np.concatenate(paid[100:]), np.concatenate(paid_plain[100:])
    # uncentred, the normalised reward is eta per step on average; centred it is 0, with the same differences
    assert paid_plain.mean() == pytest.approx(0.01, rel=0.1)
    assert abs(paid.mean()) < 5e-4 and (paid < 0).any()
    assert centred.reward_center.mean == pytest.approx(0.01, rel=0.1)
    np.testing.assert_allclose(paid_plain - paid, centred.reward_center.mean, atol=2e-3)

    # a batch that is not a VecEnv step (no dones) is centred without moving the mean; the mean survives a save
    mean = centred.reward_center.mean
    centred.reward_from_error(th.full((8,), 100.0), actions=np.zeros(8, dtype=int))
    assert centred.reward_center.mean == mean
    centred.save(tmp_path / "module.pt")
    loaded = CuriosityModule.load(tmp_path / "module.pt")
    assert loaded.center_reward and loaded.reward_center.get_state() == centred.reward_center.get_state()


def test_a_factor_after_action_normalization_keeps_its_contrast_between_actions():
    """An agent that turns where it has been (factor 0.1) and moves forward into new places (factor 1): applied to
    the error, ``"action"`` normalisation divides each action's factor back out and both are paid eta on average;
    applied to the normalised reward, a turn in place is paid a tenth of a forward move."""
    before = AR4EModule(OBS, ACTIONS, eta=0.01, normalize_reward="action")
    after = AR4EModule(OBS, ACTIONS, eta=0.01, normalize_reward="action")
    rng = np.random.default_rng(0)
    paid = {False: [], True: []}
    actions = np.array([0, 1, 2, 3] * 2)  # 0 moves forward; 1-3 turn or wait in place
    factor = np.where(actions == 0, 1.0, 0.1)
    for _ in range(300):
        error = th.as_tensor(rng.exponential(1.0 + actions), dtype=th.float32)  # a turn's error is larger
        for module, last in ((before, False), (after, True)):
            reward = module.reward_from_error(error, factor, np.zeros(8, dtype=bool), actions, last)
            paid[last].append(reward)
    for last, rewards in paid.items():
        rewards = np.stack(rewards[100:])
        forward, in_place = rewards[:, actions == 0].mean(), rewards[:, actions != 0].mean()
        if last:
            assert forward == pytest.approx(0.01, rel=0.15) and in_place == pytest.approx(0.001, rel=0.15)
        else:
            assert forward == pytest.approx(0.01, rel=0.15) and in_place == pytest.approx(0.01, rel=0.15)
