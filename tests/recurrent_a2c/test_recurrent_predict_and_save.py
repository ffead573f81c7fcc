"""predict() with state and episode_start behaves like RecurrentPPO's; save/load round-trips give the same
actions and states."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from sb3_contrib import RecurrentPPO

from sb3_ar4e import RecurrentA2C

from .recurrent_a2c_helpers import CueMemoryEnv, RandomImageEnv


def predict_sequence(
    model: RecurrentA2C | RecurrentPPO, observations: np.ndarray, episode_starts: np.ndarray, deterministic: bool
) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray]]]:
    """Actions and states of ``model.predict`` stepped through (time, n_envs, ...) observations."""
    state, actions, states = None, [], []
    for obs, starts in zip(observations, episode_starts, strict=True):
        action, state = model.predict(obs, state=state, episode_start=starts, deterministic=deterministic)
        actions.append(action)
        states.append(state)
    return np.stack(actions), states


@pytest.fixture
def memory_model(make_vec_env) -> RecurrentA2C:
    venv = make_vec_env(CueMemoryEnv, n_envs=2)
    return RecurrentA2C("MlpLstmPolicy", venv, n_steps=5, policy_kwargs=dict(lstm_hidden_size=16), seed=0)


def random_observations(n_steps: int, n_envs: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    observations = rng.uniform(-1, 1, (n_steps, n_envs, 3)).astype(np.float32)
    episode_starts = np.zeros((n_steps, n_envs), dtype=bool)
    episode_starts[[0, 4], 0] = episode_starts[[0, 6], 1] = True
    return observations, episode_starts


def test_predict_matches_recurrent_ppo_with_the_same_weights(memory_model: RecurrentA2C) -> None:
    # RecurrentPPO with one shared LSTM and linear heads has exactly our parameters
    ppo = RecurrentPPO(
        "MlpLstmPolicy",
        memory_model.env,
        policy_kwargs=dict(lstm_hidden_size=16, shared_lstm=True, enable_critic_lstm=False, net_arch=[]),
    )
    ppo.policy.load_state_dict(memory_model.policy.state_dict())
    observations, episode_starts = random_observations(10, 2)
    ours_actions, ours_states = predict_sequence(memory_model, observations, episode_starts, deterministic=True)
    ppo_actions, ppo_states = predict_sequence(ppo, observations, episode_starts, deterministic=True)
    np.testing.assert_array_equal(ours_actions, ppo_actions)
    for ours, theirs in zip(ours_states, ppo_states, strict=True):
        assert ours[0].shape == theirs[0].shape == (1, 2, 16)
        np.testing.assert_allclose(ours[0], theirs[0], rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(ours[1], theirs[1], rtol=1e-5, atol=1e-6)


def test_predict_resets_the_state_at_episode_start(memory_model: RecurrentA2C) -> None:
    obs = np.array([[0.3, -0.2, 1.0], [0.9, 0.1, 0.0]], dtype=np.float32)
    _, fresh_state = memory_model.predict(obs)
    _, state = memory_model.predict(obs, state=fresh_state, episode_start=np.array([False, False]))
    _, reset_state = memory_model.predict(obs, state=state, episode_start=np.array([True, False]))
    np.testing.assert_allclose(reset_state[0][:, 0], fresh_state[0][:, 0], rtol=1e-6)
    assert not np.allclose(reset_state[0][:, 1], fresh_state[0][:, 1])
    # a single, non-vectorised observation gives a single action
    action, single_state = memory_model.predict(obs[0])
    assert np.shape(action) == () and single_state[0].shape == (1, 1, 16)


def test_save_load_round_trip_gives_identical_actions_and_states(memory_model: RecurrentA2C, tmp_path) -> None:
    memory_model.learn(200)
    memory_model.save(tmp_path / "model.zip")
    loaded = RecurrentA2C.load(tmp_path / "model.zip")
    assert (loaded.n_steps, loaded.ent_coef, loaded.max_grad_norm) == (5, 0.01, 40.0)
    observations, episode_starts = random_observations(10, 2)
    for deterministic in (True, False):
        th.manual_seed(1)
        expected_actions, expected_states = predict_sequence(memory_model, observations, episode_starts, deterministic)
        th.manual_seed(1)
        actions, states = predict_sequence(loaded, observations, episode_starts, deterministic)
        np.testing.assert_array_equal(actions, expected_actions)
        for (hidden, cell), (expected_hidden, expected_cell) in zip(states, expected_states, strict=True):
            np.testing.assert_array_equal(hidden, expected_hidden)
            np.testing.assert_array_equal(cell, expected_cell)


def test_loaded_cnn_model_predicts_the_same_and_keeps_training(make_vec_env, tmp_path) -> None:
    venv = make_vec_env(lambda: RandomImageEnv((1, 42, 42)), n_envs=2)
    model = RecurrentA2C("CnnLstmPolicy", venv, n_steps=4, seed=0)
    model.learn(16)
    model.save(tmp_path / "cnn.zip")
    loaded = RecurrentA2C.load(tmp_path / "cnn.zip", env=venv)
    frames = np.random.default_rng(0).integers(0, 256, (6, 2, 1, 42, 42), dtype=np.uint8)
    starts = np.zeros((6, 2), dtype=bool)
    starts[0] = True
    expected_actions, expected_states = predict_sequence(model, frames, starts, deterministic=True)
    actions, states = predict_sequence(loaded, frames, starts, deterministic=True)
    np.testing.assert_array_equal(actions, expected_actions)
    np.testing.assert_array_equal(states[-1][0], expected_states[-1][0])
    loaded.learn(16, reset_num_timesteps=False)
    assert loaded.num_timesteps == 32 and loaded._n_updates == 4
