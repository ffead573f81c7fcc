import numpy as np
import pytest

from sb3_ar4e.novelty_ablation import ActionMeanReward


def test_each_transition_is_paid_its_actions_running_mean_of_every_reward_so_far():
    ablation = ActionMeanReward(3, window=None)
    first = ablation(np.array([1.0, 3.0, 10.0, 0.5], dtype=np.float32), np.array([0, 0, 1, 2]))
    np.testing.assert_allclose(first, [2.0, 2.0, 10.0, 0.5])  # within a step too, a state earns its action's mean
    second = ablation(np.array([5.0, 20.0], dtype=np.float32), np.array([0, 1]))
    np.testing.assert_allclose(second, [3.0, 15.0])  # (1 + 3 + 5) / 3 and (10 + 20) / 2
    assert second.dtype == np.float32
    assert ablation.means[2].mean == pytest.approx(0.5)  # an action not taken keeps its mean


def test_the_window_makes_the_mean_follow_the_rewards_trend():
    ablation = ActionMeanReward(1, window=2)
    ablation(np.ones(4, dtype=np.float32), np.zeros(4, dtype=np.int64))
    later = ablation(np.zeros(2, dtype=np.float32), np.zeros(2, dtype=np.int64))
    np.testing.assert_allclose(later, [0.0, 0.0])  # two new rewards outweigh all four old ones


def test_the_means_survive_a_state_round_trip_and_a_wrong_state_is_named():
    ablation = ActionMeanReward(2)
    ablation(np.array([2.0, 4.0], dtype=np.float32), np.array([0, 1]))
    restored = ActionMeanReward(2)
    restored.set_state(ablation.get_state())
    np.testing.assert_allclose(restored(np.array([4.0], dtype=np.float32), np.array([0])), [3.0])
    with pytest.raises(ValueError, match="the state holds 2 actions' means, this env has 3"):
        ActionMeanReward(3).set_state(ablation.get_state())
    with pytest.raises(ValueError, match="n_actions must be a positive number of discrete actions, got 0"):
        ActionMeanReward(0)
