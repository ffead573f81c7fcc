"""Hidden states: reset exactly at episode starts, carried across rollouts, replayed by train() as they
were during the rollout."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy
from sb3_contrib.common.recurrent.type_aliases import RNNStates

from sb3_ar4e import RecurrentA2C

from .recurrent_a2c_helpers import EpisodeClockEnv, collect_rollout

EPISODE_LENGTHS = (3, 5)


def clock_model(make_vec_env, n_steps: int, policy: str | type = "MlpLstmPolicy") -> RecurrentA2C:
    venv = make_vec_env([lambda length=length: EpisodeClockEnv(length) for length in EPISODE_LENGTHS])
    return RecurrentA2C(policy, venv, n_steps=n_steps, policy_kwargs=dict(lstm_hidden_size=8), seed=0)


def replayed_values(model: RecurrentA2C, lstm_states: RNNStates | None = None) -> np.ndarray:
    """Values of the buffered rollout as train() evaluates them, time-major (n_steps, n_envs)."""
    (samples,) = model.rollout_buffer.get()
    with th.no_grad():
        values, _, _ = model.policy.evaluate_actions(
            samples.observations,
            samples.actions.long().flatten(),
            lstm_states or samples.lstm_states,
            samples.episode_starts,
        )
    return values.reshape(model.n_envs, model.n_steps).T.numpy()


def test_hidden_states_reset_exactly_at_episode_starts(make_vec_env) -> None:
    model = clock_model(make_vec_env, n_steps=12)
    collect_rollout(model)
    buffer = model.rollout_buffer
    for env, length in enumerate(EPISODE_LENGTHS):
        np.testing.assert_array_equal(np.flatnonzero(buffer.episode_starts[:, env]), np.arange(0, 12, length))

    # the observation never changes, so a value equals the fresh-state value exactly where the state was reset
    zeros = th.zeros(1, 1, 8)
    with th.no_grad():
        fresh_value = model.policy.predict_values(th.ones(1, 2), (zeros, zeros), th.ones(1)).item()
    starts = buffer.episode_starts.astype(bool)
    np.testing.assert_allclose(buffer.values[starts], fresh_value, rtol=1e-6)
    assert np.all(np.abs(buffer.values[~starts] - fresh_value) > 1e-5)
    # within an episode the state keeps evolving: step k of every episode has the same value
    for env, length in enumerate(EPISODE_LENGTHS):
        steps_in_episode = np.arange(12) % length
        for k in range(length):
            np.testing.assert_allclose(buffer.values[steps_in_episode == k, env], buffer.values[k, env], rtol=1e-5)
        assert len(np.unique(buffer.values[:length, env].round(6))) == length


# sb3-contrib's own policy, with its separate critic LSTM and states, works too
@pytest.mark.parametrize("policy", ["MlpLstmPolicy", RecurrentActorCriticPolicy])
def test_train_replays_the_rollouts_hidden_states(make_vec_env, policy: str | type) -> None:
    model = clock_model(make_vec_env, n_steps=12, policy=policy)
    collect_rollout(model)
    np.testing.assert_allclose(replayed_values(model), model.rollout_buffer.values, rtol=1e-5, atol=1e-6)
    model.train()
    assert model._n_updates == 1


def test_hidden_states_are_carried_across_rollouts(make_vec_env) -> None:
    model = clock_model(make_vec_env, n_steps=4)
    collect_rollout(model)
    after_first = model._last_lstm_states
    assert after_first is not None and after_first.pi[0].abs().sum() > 0
    collect_rollout(model)
    buffer = model.rollout_buffer
    assert buffer.initial_lstm_states is after_first
    # both envs are mid-episode at the start of the second rollout (steps 4..7)
    assert not buffer.episode_starts[0].any()
    np.testing.assert_allclose(replayed_values(model), buffer.values, rtol=1e-5, atol=1e-6)
    zeros = (th.zeros_like(after_first.pi[0]), th.zeros_like(after_first.pi[1]))
    from_zeros = replayed_values(model, RNNStates(zeros, zeros))
    assert np.all(np.abs(from_zeros[0] - buffer.values[0]) > 1e-5), "the carried state should matter"
