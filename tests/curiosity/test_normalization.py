"""IntrinsicRewardNormalizer and RunningMean: the scale of rewards and of discounted returns, episode ends, adaptation,
state, the mean that centring subtracts."""

import numpy as np
import pytest

from sb3_ar4e.curiosity.normalization import IntrinsicRewardNormalizer, RunningMean, normalization_mode


def test_modes_are_canonical_and_bad_ones_name_the_valid_values():
    assert normalization_mode(True) == "reward" and normalization_mode(False) is None
    assert normalization_mode("Return") == "return" and normalization_mode(None) is None
    with pytest.raises(ValueError, match="'return', 'action' or 'balanced'"):
        normalization_mode("returns")


def test_return_mode_scales_the_discounted_return_to_unit_spread_whatever_the_rewards_scale():
    rng = np.random.default_rng(0)
    for scale in (1e-4, 1.0, 300.0):
        normalizer = IntrinsicRewardNormalizer("return", gamma=0.9, window=None)
        returns, scaled_returns = np.zeros(4), []
        for _ in range(3000):
            scaled = normalizer(scale * rng.exponential(size=4), np.zeros(4, dtype=bool))
            returns = 0.9 * returns + scaled
            scaled_returns.append(returns.copy())
        assert np.std(scaled_returns[500:]) == pytest.approx(1.0, rel=0.2)
        assert (np.asarray(scaled_returns) >= 0).all()  # not centred: rewards stay non-negative


def test_return_restarts_at_an_episode_end():
    normalizer = IntrinsicRewardNormalizer("return", gamma=0.5)
    normalizer(np.array([1.0, 1.0]), np.array([True, False]))
    np.testing.assert_allclose(normalizer.returns, [0.0, 1.0])
    normalizer(np.array([1.0, 1.0]), np.array([False, False]))
    np.testing.assert_allclose(normalizer.returns, [1.0, 1.5])


def test_a_batch_that_is_no_step_leaves_the_return_statistics_alone():
    normalizer = IntrinsicRewardNormalizer("return")
    normalizer(np.ones(3), np.zeros(3, dtype=bool))
    before = normalizer.get_state()
    np.testing.assert_allclose(normalizer(np.full(3, 2.0)), 2.0 / normalizer.scale)
    assert normalizer.get_state() == before


def test_the_window_follows_rewards_that_shrink_while_a_cumulative_average_does_not():
    windowed = IntrinsicRewardNormalizer("reward", window=1000)
    cumulative = IntrinsicRewardNormalizer("reward", window=None)
    rng = np.random.default_rng(1)
    for scale in (1.0, 0.01):
        for _ in range(2000):
            rewards = scale * rng.exponential(size=8)
            last_windowed, last_cumulative = windowed(rewards), cumulative(rewards)
    assert np.mean(last_windowed) == pytest.approx(1.0, rel=0.5)  # exponential(1) has std 1
    assert np.mean(last_cumulative) < 0.1


def test_state_round_trip():
    normalizer = IntrinsicRewardNormalizer("reward")
    normalizer(np.arange(5.0))
    copy = IntrinsicRewardNormalizer("reward")
    copy.set_state(normalizer.get_state())
    np.testing.assert_allclose(copy(np.ones(2)), normalizer(np.ones(2)))


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="mode"):
        IntrinsicRewardNormalizer("std")
    with pytest.raises(ValueError, match="gamma"):
        IntrinsicRewardNormalizer("return", gamma=1.5)
    with pytest.raises(ValueError, match="window"):
        IntrinsicRewardNormalizer("return", window=0)


def test_action_mode_pays_every_action_one_on_average_whatever_its_usual_error():
    normalizer = IntrinsicRewardNormalizer("action", window=None)
    rng = np.random.default_rng(0)
    scaled = {0: [], 1: []}
    for _ in range(500):
        actions = rng.integers(0, 2, 8)
        errors = rng.exponential(size=8) * np.where(actions == 1, 2.0, 1.0)  # action 1's error is twice 0's
        for action, value in zip(actions, normalizer(errors, actions=actions), strict=True):
            scaled[int(action)].append(value)
    assert np.mean(scaled[0][100:]) == pytest.approx(1.0, rel=0.1)
    assert np.mean(scaled[1][100:]) == pytest.approx(1.0, rel=0.1)
    copy = IntrinsicRewardNormalizer("action")
    copy.set_state(normalizer.get_state())
    np.testing.assert_allclose(
        copy(np.ones(2), actions=np.array([0, 1])), normalizer(np.ones(2), actions=np.array([0, 1]))
    )
    with pytest.raises(ValueError, match="needs the actions"):
        normalizer(np.ones(2))


def test_balanced_mode_evens_the_actions_out_and_pays_less_once_every_error_falls():
    normalizer = IntrinsicRewardNormalizer("balanced", window=2000)
    rng = np.random.default_rng(0)

    def paid(error_scale: float, steps: int) -> dict[int, float]:
        scaled: dict[int, list[float]] = {0: [], 1: []}
        for _ in range(steps):
            actions = rng.integers(0, 2, 8)
            errors = rng.exponential(size=8) * error_scale * np.where(actions == 1, 2.0, 1.0)
            for action, value in zip(actions, normalizer(errors, actions=actions), strict=True):
                scaled[int(action)].append(value)
        return {action: float(np.mean(values[-1000:])) for action, values in scaled.items()}

    early = paid(1.0, 1000)
    assert early[0] == pytest.approx(early[1], rel=0.1) and early[0] == pytest.approx(1.0, rel=0.15)
    late = paid(0.1, 1000)  # the module has learned: every error is a tenth of what it was
    assert late[0] == pytest.approx(late[1], rel=0.1) and late[0] / early[0] == pytest.approx(0.1, rel=0.2)
    # the "action" mode pays the same familiar errors 1 again: that is what "balanced" changes
    action_mode = IntrinsicRewardNormalizer("action", window=400)
    for _ in range(400):
        actions = rng.integers(0, 2, 8)
        last = action_mode(rng.exponential(size=8) * 0.1, actions=actions)
    assert np.mean(last) > 0.3
    copy = IntrinsicRewardNormalizer("balanced", window=2000)
    copy.set_state(normalizer.get_state())
    probe = np.ones(2), np.array([0, 1])
    np.testing.assert_allclose(copy(probe[0], actions=probe[1]), normalizer(probe[0], actions=probe[1]))


def test_running_mean_follows_a_shift_within_its_window_and_names_a_bad_window():
    mean = RunningMean(window=100)
    for _ in range(50):
        mean.update(np.ones(10))
    assert mean.mean == pytest.approx(1.0)
    for _ in range(50):  # 500 samples of 3.0: five windows, so the old 1.0 is all but forgotten
        mean.update(np.full(10, 3.0))
    assert mean.mean == pytest.approx(3.0, abs=0.02) and mean.count == 1000
    with pytest.raises(ValueError, match="window must be a positive number"):
        RunningMean(window=0)
