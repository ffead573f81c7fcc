"""Helpers of the RecurrentA2C tests: a memory task, a scripted episode clock, a random image env, and
collecting one rollout without training."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_ar4e import RecurrentA2C


class CueMemoryEnv(gym.Env):
    """A cue (+1 or -1) is shown at the first step only; ``delay`` blank steps later the agent must take
    the action the cue named (action 1 for +1, 0 for -1) to get reward 1. No other step is rewarded.

    Observation: (cue at the first step else 0, 1 at the first step, 1 at the decision step). A
    memoryless policy sees the same decision-step observation for both cues, so it scores 0.5 at best.

    :param delay: steps between the cue and the decision
    """

    def __init__(self, delay: int = 4) -> None:
        self.observation_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.action_space = spaces.Discrete(2)
        self.delay = delay
        self.cue, self.t = 0, 0

    def _observation(self) -> np.ndarray:
        first, last = self.t == 0, self.t == self.delay
        return np.array([self.cue if first else 0.0, float(first), float(last)], dtype=np.float32)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.cue, self.t = int(self.np_random.choice([-1, 1])), 0
        return self._observation(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        decision = self.t == self.delay
        reward = float(decision and int(action) == (self.cue + 1) // 2)
        self.t += 1
        return self._observation(), reward, decision, False, {}


class EpisodeClockEnv(gym.Env):
    """Scripted episodes of fixed length; the observation is a constant vector, so the only thing that
    tells one step of an episode from another is the LSTM state. Reward 0 except 1 at the last step.

    :param episode_length: steps per episode (terminated)
    :param truncate: end episodes by truncation (time limit) instead of termination
    """

    def __init__(self, episode_length: int = 3, truncate: bool = False) -> None:
        self.observation_space = spaces.Box(0.0, 1.0, (2,), np.float32)
        self.action_space = spaces.Discrete(2)
        self.episode_length, self.truncate = episode_length, truncate
        self.t = 0

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.t = 0
        return np.ones(2, dtype=np.float32), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.t += 1
        end = self.t >= self.episode_length
        return np.ones(2, dtype=np.float32), float(end), end and not self.truncate, end and self.truncate, {}


class RandomImageEnv(gym.Env):
    """Random uint8 frames, four actions, zero reward; episodes truncated after ``episode_length`` steps.

    :param shape: frame shape, channel-first
    :param episode_length: steps per episode
    """

    def __init__(self, shape: tuple[int, int, int] = (1, 42, 42), episode_length: int = 7) -> None:
        self.observation_space = spaces.Box(0, 255, shape, np.uint8)
        self.action_space = spaces.Discrete(4)
        self.episode_length = episode_length
        self.t = 0

    def _frame(self) -> np.ndarray:
        return self.np_random.integers(0, 256, self.observation_space.shape, dtype=np.uint8)

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        self.t = 0
        return self._frame(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        self.t += 1
        return self._frame(), 0.0, False, self.t >= self.episode_length, {}


def collect_rollout(model: RecurrentA2C) -> None:
    """Fill ``model.rollout_buffer`` with one rollout, continuing from the last one (the first call resets
    the env); no training.

    :param model: the model
    """
    first = model._last_obs is None
    _, callback = model._setup_learn(10 * model.n_steps * model.n_envs, reset_num_timesteps=first)
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
