"""ThreadedVecEnv: a DummyVecEnv whose envs step at the same time, from a pool of threads."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from copy import deepcopy
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn


class ThreadedVecEnv(DummyVecEnv):
    """Steps (and auto-resets) every env in its own thread, so that envs which release the GIL while they
    work run in parallel: each ViZDoom game is an engine process, and ``make_action`` waits for it with the GIL
    released. Everything else is DummyVecEnv's: the same observations, rewards, dones and infos (with
    ``terminal_observation`` and ``TimeLimit.truncated``) for the same seeds and actions, in the same order.

    Gains nothing for envs that compute in Python while holding the GIL (CartPole): use DummyVecEnv there.

    :param env_fns: functions that each make one env
    :param n_threads: threads stepping the envs; None: one per env
    """

    def __init__(self, env_fns: list[Callable[[], gym.Env]], n_threads: int | None = None) -> None:
        if n_threads is not None and (not isinstance(n_threads, int) or n_threads < 1):
            raise ValueError(f"n_threads must be a positive int or None, got {n_threads!r}")
        super().__init__(env_fns)
        self.n_threads = n_threads or self.num_envs
        self._pool = ThreadPoolExecutor(self.n_threads, thread_name_prefix="ThreadedVecEnv")

    def _step_env(self, env_idx: int) -> tuple[Any, float, bool, dict[str, Any]]:
        """One env's step in DummyVecEnv's API, resetting it where its episode ended."""
        observation, reward, terminated, truncated, info = self.envs[env_idx].step(self.actions[env_idx])
        info["TimeLimit.truncated"] = truncated and not terminated
        done = terminated or truncated
        if done:
            info["terminal_observation"] = observation
            observation, self.reset_infos[env_idx] = self.envs[env_idx].reset()
        return observation, reward, done, info

    def step_wait(self) -> VecEnvStepReturn:
        for env_idx, (observation, reward, done, info) in enumerate(
            self._pool.map(self._step_env, range(self.num_envs))
        ):
            self.buf_rews[env_idx], self.buf_dones[env_idx], self.buf_infos[env_idx] = reward, done, info
            self._save_obs(env_idx, observation)
        return self._obs_from_buf(), np.copy(self.buf_rews), np.copy(self.buf_dones), deepcopy(self.buf_infos)

    def close(self) -> None:
        self._pool.shutdown(wait=True)
        super().close()
