"""AR4EModule: eq. 6 reward, eq. 8 loss for every Table III row, negatives, layouts, bad input."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_ar4e import LOSS_ROWS, AR4EModule, ICMModule

OBS = spaces.Box(0, 255, (1, 42, 42), np.uint8)
ACTIONS = spaces.Discrete(4)


def batch(n: int = 6, seed: int = 0, shape=(1, 42, 42)):
    rng = np.random.default_rng(seed)
    obs = rng.integers(0, 256, (n, *shape), dtype=np.uint8)
    next_obs = rng.integers(0, 256, (n, *shape), dtype=np.uint8)
    return obs, rng.integers(0, 4, n), next_obs


def test_paper_defaults():
    module = AR4EModule(OBS, ACTIONS, noop_action=3)
    assert (module.beta, module.gamma, module.eta, module.margin, module.learning_rate) == (0.4, 1.0, 10.0, 3e-5, 1e-4)
    assert isinstance(module.optimizer, th.optim.Adam)
    assert module.forward_model.arm.n_codes == 4 and module.noop_code == 3


def test_without_a_noop_the_no_action_code_is_an_extra_slot():
    module = AR4EModule(OBS, ACTIONS)
    assert module.forward_model.arm.n_codes == 5 and module.noop_code == 4


def test_intrinsic_reward_is_eta_times_squared_feature_distance():
    module = AR4EModule(OBS, ACTIONS, noop_action=3, eta=10.0)
    obs, actions, next_obs = batch()
    reward = module.intrinsic_reward(obs, actions, next_obs)
    assert reward.dtype == np.float32 and reward.shape == (6,)
    x, x_next = th.as_tensor(obs).float() / 255, th.as_tensor(next_obs).float() / 255
    with th.no_grad():
        prediction = module.forward_model(x, th.as_tensor(actions))
        target = module.forward_model(x_next, th.full((6,), 3))
    expected = 10.0 * ((prediction - target) ** 2).mean(dim=1).numpy()  # mean over the 256 dims
    np.testing.assert_allclose(reward, expected, rtol=1e-5)
    assert (reward > 0).all()


def test_mean_reduction_and_clipping():
    obs, actions, next_obs = batch()
    summed = AR4EModule(OBS, ACTIONS, noop_action=3, feature_reduction="sum")
    averaged = AR4EModule(OBS, ACTIONS, noop_action=3)  # the default
    averaged.load_state_dict(summed.state_dict())
    np.testing.assert_allclose(
        averaged.intrinsic_reward(obs, actions, next_obs) * 256,
        summed.intrinsic_reward(obs, actions, next_obs),
        rtol=1e-5,
    )
    clipped = AR4EModule(OBS, ACTIONS, noop_action=3, eta=1e6, reward_clip=0.5)
    assert np.all(clipped.intrinsic_reward(obs, actions, next_obs) == 0.5)


def test_negative_actions_always_differ_and_cover_the_others():
    module = AR4EModule(OBS, ACTIONS, noop_action=3)
    actions = th.arange(4).repeat(500)
    negatives = module.negative_actions(actions)
    assert (negatives != actions).all()
    for a in range(4):
        assert set(negatives[actions == a].tolist()) == set(range(4)) - {a}


@pytest.mark.parametrize("row", list(LOSS_ROWS))
def test_every_table_three_row_combines_its_terms(row):
    th.manual_seed(0)
    module = AR4EModule(OBS, ACTIONS, noop_action=3, losses=row, margin=0.5)
    obs, actions, next_obs = batch(16)
    parts = module.loss(obs, actions, next_obs)
    forward_terms, use_inverse = LOSS_ROWS[row]
    forward = 0.0
    if "L_F1" in forward_terms:
        forward += parts["forward_regression"]
    if "L_F2" in forward_terms:
        forward += module.gamma * parts["forward_triplet"]
        assert parts["forward_triplet"] > 0  # the margin makes it positive on an untrained model
    inverse = parts["inverse"] if use_inverse else 0.0
    assert (parts["inverse"] > 0) == use_inverse
    assert np.isnan(parts["inverse_accuracy"]) != use_inverse  # no inverse model, no accuracy to report
    assert parts["total"] == pytest.approx(0.4 * forward + 0.6 * inverse, rel=1e-5)


def test_unknown_loss_row_lists_the_valid_ones():
    with pytest.raises(ValueError, match="L_F1\\+L_I"):
        AR4EModule(OBS, ACTIONS, losses="L_F3")


def test_training_lowers_the_loss_on_a_fixed_batch():
    th.manual_seed(0)
    module = AR4EModule(OBS, ACTIONS, noop_action=3, learning_rate=1e-3)
    obs, actions, next_obs = batch(32)
    before = module.loss(obs, actions, next_obs)["total"]
    for _ in range(30):
        module.train_step(obs, actions, next_obs)
    assert module.loss(obs, actions, next_obs)["total"] < 0.5 * before
    assert module.n_updates == 30


def test_channel_last_and_float_observations_give_the_same_rewards():
    obs, actions, next_obs = batch()
    first = AR4EModule(OBS, ACTIONS, noop_action=3)
    last = AR4EModule(spaces.Box(0.0, 1.0, (42, 42, 1), np.float32), ACTIONS, noop_action=3)
    last.load_state_dict(first.state_dict())
    to_last = lambda x: (x.transpose(0, 2, 3, 1) / 255.0).astype(np.float32)  # noqa: E731
    np.testing.assert_allclose(
        last.intrinsic_reward(to_last(obs), actions, to_last(next_obs)),
        first.intrinsic_reward(obs, actions, next_obs),
        rtol=1e-4,
    )


def test_other_sizes_layouts_and_channel_counts():
    module = AR4EModule(spaces.Box(0, 255, (64, 80, 3), np.uint8), spaces.Discrete(6))
    obs, _, next_obs = batch(3, shape=(64, 80, 3))
    assert module.intrinsic_reward(obs, np.array([5, 0, 2]), next_obs).shape == (3,)
    grey = AR4EModule(spaces.Box(0, 255, (20, 24), np.uint8), spaces.Discrete(3))
    assert grey.intrinsic_reward(obs[:, :20, :24, 0], np.array([0, 1, 2]), next_obs[:, :20, :24, 0]).shape == (3,)


def test_non_finite_loss_raises_with_context_and_keeps_the_weights():
    module = AR4EModule(spaces.Box(0.0, 1.0, (1, 42, 42), np.float32), ACTIONS, noop_action=3)
    obs, actions, next_obs = batch()
    obs = obs.astype(np.float32) / 255
    obs[0, 0, 0, 0] = np.nan
    before = {k: v.clone() for k, v in module.state_dict().items()}
    with pytest.raises(FloatingPointError, match="weights are unchanged"):
        module.train_step(obs, actions, next_obs.astype(np.float32) / 255)
    for key, value in module.state_dict().items():
        assert th.equal(value, before[key]), key
    assert module.n_updates == 0


def test_parameter_counts():
    counts = AR4EModule(OBS, ACTIONS, noop_action=3).parameter_counts()
    assert counts["total"] == counts["forward_model"] + counts["inverse_model"]
    assert counts["inverse_model"] == 512 * 256 + 256 + 256 * 4 + 4


@pytest.mark.parametrize(
    ("observation_space", "action_space", "message"),
    [
        (spaces.Dict({"image": OBS}), ACTIONS, "image Box"),
        (spaces.Box(0, 1, (10,)), ACTIONS, "shape \\(10,\\)"),
        (spaces.Box(0, 255, (1, 8, 8), np.uint8), ACTIONS, "8x8 pixels"),
        (spaces.Box(0, 255, (1, 42, 42), np.int32), ACTIONS, "dtype int32"),
        (OBS, spaces.Box(-1, 1, (2,)), "Discrete"),
    ],
)
def test_bad_spaces_name_what_was_expected(observation_space, action_space, message):
    with pytest.raises(ValueError, match=message):
        AR4EModule(observation_space, action_space)


def test_bad_noop_and_actions():
    with pytest.raises(ValueError, match="noop_action"):
        AR4EModule(OBS, ACTIONS, noop_action=4)
    obs, _, next_obs = batch(2)
    with pytest.raises(ValueError, match="actions must lie in"):
        AR4EModule(OBS, ACTIONS).intrinsic_reward(obs, np.array([0, 7]), next_obs)


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_training_on_distinct_frames_equals_training_on_materialised_transitions(module_class):
    obs, actions, next_obs = batch(8)
    next_obs[:7] = obs[1:]  # a rollout: s_t+1 of one step is s_t of the next
    plain, frames = module_class(OBS, ACTIONS), module_class(OBS, ACTIONS)
    frames.load_state_dict(plain.state_dict())
    store = np.concatenate([obs, next_obs[7:]])  # 9 distinct frames for 8 transitions
    th.manual_seed(1)
    plain_parts = plain.train_step(obs, actions, next_obs)
    th.manual_seed(1)
    frame_parts = frames.train_step_on_frames(store, actions, np.arange(8), np.arange(1, 9))
    for name, value in plain_parts.items():
        assert frame_parts[name] == pytest.approx(value, rel=1e-4, abs=1e-7), name
    for a, b in zip(plain.parameters(), frames.parameters(), strict=True):
        th.testing.assert_close(a, b, rtol=1e-4, atol=1e-6)
