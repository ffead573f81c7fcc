"""VecTimeoutAsTerminal: a VecEnv whose time-limit truncations SB3 treats as terminal (no bootstrap)."""

from __future__ import annotations

from stable_baselines3.common.vec_env import VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn


class VecTimeoutAsTerminal(VecEnvWrapper):
    """Drops ``infos[i]["TimeLimit.truncated"]``, so SB3's algorithms do not add ``gamma * V(last frame)`` to
    the reward of a timeout: the episode's value ends with it, as in the ICM reference's A3C.

    Why it matters for curiosity: with a positive intrinsic reward at every step, a bootstrapped timeout is
    worth about ``r_i / (1 - gamma)`` while reaching the goal is worth its reward once, so an agent paid for
    novelty learns that not ending is worth more than the goal. ``terminal_observation`` stays in the infos.

    :param venv: the VecEnv to wrap
    """

    def reset(self) -> VecEnvObs:
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        observations, rewards, dones, infos = self.venv.step_wait()
        for info in infos:
            info.pop("TimeLimit.truncated", None)
        return observations, rewards, dones, infos
