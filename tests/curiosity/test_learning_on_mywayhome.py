"""On real VizDoom MyWayHome transitions of a random policy, AR4E's module learns: the inverse model
classifies the actions well above chance and the forward model predicts better than at the start."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_ar4e import AR4EModule, AR4ERewardWrapper, ICMModule
from sb3_ar4e.envs import make_my_way_home_vec_env


@pytest.fixture(scope="module")
def random_transitions():
    venv = make_my_way_home_vec_env("dense", n_envs=4, seed=0)
    env = AR4ERewardWrapper(venv)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(64):
        env.step(rng.integers(0, 4, 4))
    venv.close()
    return env.pop_transitions()


def relative_forward_error(module, transitions) -> float:
    """L_F1 over the spread of the target features (a collapsed phi cannot make it small)."""
    obs, actions, next_obs = transitions.batch()
    with th.no_grad():
        encoded, actions, next_encoded = module._encode_transitions(obs, actions, next_obs)
        error = module.prediction_error(encoded, actions, next_encoded).mean()
        target = next_encoded[-1]
        spread = module.reduce_features((target - target.mean(dim=0)) ** 2).mean()
    return float(error / spread)


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_module_learns_on_random_mywayhome_transitions(module_class, random_transitions):
    th.manual_seed(0)
    kwargs = {"noop_action": 3} if module_class is AR4EModule else {}
    assert random_transitions.frames.shape[1:] == (1, 42, 42) and len(random_transitions) == 256
    module = module_class(spaces.Box(0, 255, (1, 42, 42), np.uint8), spaces.Discrete(4), learning_rate=1e-3, **kwargs)
    before = module.loss(*random_transitions.batch())
    relative_before = relative_forward_error(module, random_transitions)
    rng = np.random.default_rng(0)
    for _ in range(40):
        for batch in random_transitions.minibatches(64, rng):
            module.train_step_on_frames(*batch)
    after = module.loss(*random_transitions.batch())
    assert before["inverse_accuracy"] < 0.4
    assert after["inverse_accuracy"] > 0.6, after  # chance is 0.25
    assert after["inverse"] < 0.8 * before["inverse"]
    assert relative_forward_error(module, random_transitions) < relative_before
