"""Random-policy MyWayHome transitions recorded by the reward wrapper, shared by the probes."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from sb3_ar4e import AR4EModule, AR4ERewardWrapper, CuriosityModule
from sb3_ar4e.envs import action_names, make_my_way_home_vec_env


def run_settings_module(frames: int = 1, module_class: type[AR4EModule] = AR4EModule, **options: Any) -> AR4EModule:
    """A fresh AR4E module with the training runs' settings (eta 0.01, the module's learning rate 1e-3, phi
    normalised for the reward, r_i divided by each action's mean) for 42x42 frames and the 4 default actions.

    :param frames: frames per state (``frame_stack``)
    :param module_class: AR4EModule or a probe's subclass of it
    :param options: further module arguments
    """
    return module_class(
        spaces.Box(0, 255, (frames, 42, 42), np.uint8),
        spaces.Discrete(4),
        noop_action=3,  # NOOP, last of the default actions
        eta=0.01,
        learning_rate=1e-3,
        normalize_features="reward",
        normalize_reward="action",
        device="cpu",
        **options,
    )


def random_transitions(
    setting: str, n_envs: int, steps: int, seed: int, rng: np.random.Generator, module: CuriosityModule | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Step ``n_envs`` envs ``steps`` times with uniformly random actions.

    :param setting: dense, sparse or very_sparse
    :param n_envs: envs stepped together
    :param steps: vec-env steps
    :param seed: the envs' seed
    :param rng: draws the actions (the caller may go on using it)
    :param module: the wrapper's curiosity module (None: a fresh AR4E module, unused here)
    :return: s_t, a_t, s_t+1 (terminal frames where episodes ended) and the action names
    """
    venv = make_my_way_home_vec_env(setting, n_envs=n_envs, seed=seed)
    try:
        recorder = AR4ERewardWrapper(venv, module)
        recorder.reset()
        for _ in range(steps):
            recorder.step(rng.integers(0, venv.action_space.n, n_envs))
        return (*recorder.pop_transitions().batch(), action_names(venv))
    finally:
        venv.close()
