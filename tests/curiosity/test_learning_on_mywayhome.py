"""On real VizDoom MyWayHome transitions of a random policy, AR4E's module learns: the inverse model
classifies the actions well above chance and the forward model predicts better than at the start."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_ar4e import AR4EModule, AR4ERewardWrapper, ICMModule
from sb3_ar4e.envs import make_my_way_home_vec_env


@pytest.fixture(scope="module")
def recorded_rollout():
    """256 transitions of a random policy (episode ends included) and the rewards the wrapper gave them."""
    venv = make_my_way_home_vec_env("dense", n_envs=4, seed=0, env_kwargs={"episode_timeout": 200})
    env = AR4ERewardWrapper(venv)
    env.reset()
    rng = np.random.default_rng(0)
    rewards = [[info["intrinsic_reward"] for info in env.step(rng.integers(0, 4, 4))[3]] for _ in range(64)]
    venv.close()
    return env, env.pop_transitions(), np.concatenate(rewards)


@pytest.fixture(scope="module")
def random_transitions(recorded_rollout):
    return recorded_rollout[1]


def test_streamed_rewards_equal_the_plain_computation_on_real_frames(recorded_rollout):
    env, transitions, streamed = recorded_rollout
    assert len(transitions.frames) > 65 * 4  # episodes ended: terminal frames were kept
    plain = env.module.intrinsic_reward(*transitions.batch())
    np.testing.assert_allclose(streamed, plain, rtol=1e-4, atol=1e-9)


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_training_on_distinct_real_frames_equals_the_plain_step(module_class, random_transitions):
    space = spaces.Box(0, 255, (1, 42, 42), np.uint8)
    plain, frames = module_class(space, spaces.Discrete(4)), module_class(space, spaces.Discrete(4))
    frames.load_state_dict(plain.state_dict())
    th.manual_seed(0)
    plain_parts = plain.train_step(*random_transitions.batch())
    th.manual_seed(0)
    frame_parts = frames.train_step_on_frames(*random_transitions.frame_batch())
    for name, value in plain_parts.items():
        assert frame_parts[name] == pytest.approx(value, rel=1e-3, abs=1e-6), name
    for a, b in zip(plain.parameters(), frames.parameters(), strict=True):
        th.testing.assert_close(a, b, rtol=1e-3, atol=1e-5)


def relative_forward_error(module, transitions) -> float:
    """L_F1 over the spread of the target features (a collapsed phi cannot make it small)."""
    obs, actions, next_obs = transitions.batch()
    with th.no_grad():
        encoded, next_encoded = module.encode_observations(obs), module.encode_observations(next_obs)
        error = module.prediction_error(encoded, module.action_tensor(actions), next_encoded).mean()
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
