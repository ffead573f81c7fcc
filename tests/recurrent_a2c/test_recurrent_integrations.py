"""RecurrentA2C with the AR4E reward wrapper and callback, and with the other action and observation
spaces it accepts."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sb3_ar4e import AR4ECallback, AR4ERewardWrapper, RecurrentA2C

from .recurrent_a2c_helpers import RandomImageEnv


def test_recurrent_a2c_learns_with_the_ar4e_wrapper_and_callback(make_vec_env) -> None:
    # zero extrinsic reward and no episode end in the run: every buffered reward is the intrinsic one
    venv = AR4ERewardWrapper(make_vec_env(lambda: RandomImageEnv((1, 42, 42), episode_length=1000), n_envs=2))
    model = RecurrentA2C("CnnLstmPolicy", venv, n_steps=5, seed=0)
    initial = {name: value.clone() for name, value in model.policy.state_dict().items()}
    callback = AR4ECallback()
    model.learn(3 * 5 * 2, callback=callback)

    assert callback.module.n_updates == 3, "the module trains once per rollout"
    assert np.all(model.rollout_buffer.rewards > 0)
    assert model.logger.name_to_value["curiosity/intrinsic_reward_mean"] > 0
    assert model._n_updates == 3
    changed = [name for name, value in model.policy.state_dict().items() if not th.equal(value, initial[name])]
    assert "lstm_actor.weight_ih_l0" in changed and "action_net.weight" in changed


@pytest.mark.parametrize("env_id", ["Pendulum-v1", "FrozenLake-v1"])
def test_box_actions_and_discrete_observations(make_vec_env, env_id: str) -> None:
    venv = make_vec_env(lambda: gym.make(env_id), n_envs=2)
    model = RecurrentA2C("MlpLstmPolicy", venv, n_steps=8, policy_kwargs=dict(lstm_hidden_size=8), seed=0)
    model.learn(4 * 8 * 2)
    assert model._n_updates == 4
    actions, _ = model.predict(venv.reset())
    assert all(venv.action_space.contains(action) for action in actions)
