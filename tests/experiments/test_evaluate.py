"""evaluate(): the success ratio of scripted policies is what the script does; evaluate_run on a real run."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_ar4e.envs import make_my_way_home_vec_env
from sb3_ar4e.experiments import evaluate, evaluate_run


class GoalIfFirstActionIsZero(gym.Env):
    """Action 0 reaches the goal (terminated, success) at the second step; any other action times out at
    the third step without success."""

    observation_space = spaces.Box(0, 255, (1, 8, 8), np.uint8)
    action_space = spaces.Discrete(4)

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        self.t, self.first_action = 0, None
        return np.zeros((1, 8, 8), np.uint8), {"success": False}

    def step(self, action):
        self.t += 1
        self.first_action = int(action) if self.first_action is None else self.first_action
        success = self.first_action == 0 and self.t == 2
        truncated = not success and self.t == 3
        return np.zeros((1, 8, 8), np.uint8), float(success), success, truncated, {"success": success}


class ConstantPolicy:
    def __init__(self, action: int) -> None:
        self.action = action

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        return np.full(len(observation), self.action), state


class AlternatingPolicy:
    """Action 0 in each env's even-numbered episodes (0, 2, ...), action 1 in its odd ones."""

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        episodes = np.full(len(observation), -1) if state is None else state
        episodes = episodes + np.asarray(episode_start, dtype=int)
        return np.where(episodes % 2 == 0, 0, 1), episodes


@pytest.fixture
def scripted_venv():
    venv = DummyVecEnv([lambda: Monitor(GoalIfFirstActionIsZero(), info_keywords=("success",))] * 2)
    yield venv
    venv.close()


def test_success_ratio_follows_the_script(scripted_venv):
    assert evaluate(ConstantPolicy(0), scripted_venv, 6).summary["success_ratio"] == 1.0
    never = evaluate(ConstantPolicy(2), scripted_venv, 6)
    assert never.successes == [0] * 6 and never.lengths == [3] * 6
    # 10 episodes over 2 envs: 5 each, episodes 0, 2, 4 of each succeed
    mixed = evaluate(AlternatingPolicy(), scripted_venv, 10)
    assert mixed.success_ratio == pytest.approx(0.6)
    assert mixed.summary["success_std"] == pytest.approx(np.sqrt(0.6 * 0.4))  # the paper's +/- figure
    assert sorted(mixed.lengths) == [2] * 6 + [3] * 4
    assert mixed.action_counts == [12, 12, 0, 0]  # 6 episodes of 2 steps with action 0, 4 of 3 with action 1
    assert mixed.action_shares == [0.5, 0.5, 0.0, 0.0] and "actions        0 50%, 1 50%, 2 0%" in mixed.describe()


def test_a_no_op_policy_never_reaches_the_armour_in_mywayhome():
    venv = make_my_way_home_vec_env("dense", n_envs=2, seed=0, env_kwargs={"episode_timeout": 40})
    try:
        result = evaluate(ConstantPolicy(3), venv, 4)  # action 3 is "no action"
    finally:
        venv.close()
    assert result.successes == [0, 0, 0, 0]
    assert result.lengths == [10] * 4  # 40 tics at action repeat 4
    assert result.action_counts == [0, 0, 0, 40] and result.action_names[3] == "NOOP"
    assert "MOVE_FORWARD 0%, TURN_RIGHT 0%, TURN_LEFT 0%, NOOP 100%" in result.describe()
    assert result.summary["mean_return"] == pytest.approx(-0.004, abs=1e-6)  # the living reward only


def test_evaluate_run_on_another_setting_writes_its_result(trained_run):
    result = evaluate_run(trained_run, n_episodes=2, setting="very-sparse", env_kwargs={"episode_timeout": 40})
    assert result.setting == "very_sparse" and result.summary["episodes"] == 2
    assert result.checkpoint.endswith("step-0000000120")
    written = json.loads((trained_run / "evaluation-very_sparse-stochastic.json").read_text())
    assert written["summary"] == result.summary and written["lengths"] == [10, 10]


def test_evaluate_refuses_zero_episodes(scripted_venv):
    with pytest.raises(ValueError, match="n_episodes"):
        evaluate(ConstantPolicy(0), scripted_venv, 0)
