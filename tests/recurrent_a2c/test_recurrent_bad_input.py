"""Bad input gives clear errors that name what was expected."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.policies import ActorCriticCnnPolicy

from sb3_ar4e import RecurrentA2C
from sb3_ar4e.recurrent_a2c import RecurrentSequenceRolloutBuffer

from .recurrent_a2c_helpers import CueMemoryEnv, collect_rollout


class SpacesEnv(gym.Env):
    """An env with the given spaces that is never stepped.

    :param observation_space: its observation space
    :param action_space: its action space
    """

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        self.observation_space, self.action_space = observation_space, action_space

    def reset(self, seed: int | None = None, options: dict | None = None) -> tuple[object, dict]:
        return self.observation_space.sample(), {}


VECTOR = spaces.Box(-1.0, 1.0, (3,), np.float32)


def test_dict_observations_are_rejected(make_vec_env) -> None:
    venv = make_vec_env(lambda: SpacesEnv(spaces.Dict({"x": VECTOR}), spaces.Discrete(2)))
    with pytest.raises(ValueError, match=r"supports Box, Discrete, MultiDiscrete, MultiBinary observation.*Dict"):
        RecurrentA2C("MlpLstmPolicy", venv)


def test_unsupported_action_spaces_are_rejected(make_vec_env) -> None:
    venv = make_vec_env(lambda: SpacesEnv(VECTOR, spaces.Tuple((spaces.Discrete(2), spaces.Discrete(3)))))
    with pytest.raises(ValueError, match=r"supports Box, Discrete, MultiDiscrete, MultiBinary action.*Tuple"):
        RecurrentA2C("MlpLstmPolicy", venv)


@pytest.mark.parametrize("n_steps", [0, -3])
def test_n_steps_below_one_is_rejected(make_vec_env, n_steps: int) -> None:
    with pytest.raises(ValueError, match=rf"n_steps >= 1.*got {n_steps}"):
        RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv), n_steps=n_steps)


@pytest.mark.parametrize("policy", ["CnnPolicy", "MlpPolicy", ActorCriticCnnPolicy])
def test_non_recurrent_policies_are_rejected(make_vec_env, policy) -> None:
    with pytest.raises(ValueError, match=r"recurrent policy: one of \['CnnLstmPolicy', 'MlpLstmPolicy'\]"):
        RecurrentA2C(policy, make_vec_env(CueMemoryEnv))


def test_cnn_policy_on_vector_observations_says_it_needs_images(make_vec_env) -> None:
    with pytest.raises(ValueError, match="channel-first image Box"):
        RecurrentA2C("CnnLstmPolicy", make_vec_env(CueMemoryEnv))


def test_a_foreign_rollout_buffer_class_is_rejected(make_vec_env) -> None:
    with pytest.raises(ValueError, match="RecurrentSequenceRolloutBuffer subclass"):
        RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv), rollout_buffer_class=RolloutBuffer)


def test_the_buffer_refuses_batches_that_cut_a_sequence(make_vec_env) -> None:
    model = RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv, n_envs=2), n_steps=4)
    collect_rollout(model)
    assert isinstance(model.rollout_buffer, RecurrentSequenceRolloutBuffer)
    with pytest.raises(ValueError, match=r"multiple of 4 that divides the rollout's 8 samples; got 3"):
        next(model.rollout_buffer.get(batch_size=3))


@pytest.mark.parametrize("batch_size", [3, 8, 24, 0, 4.0])
def test_a_batch_size_that_is_not_whole_sequences_is_rejected(make_vec_env, batch_size) -> None:
    # 3 envs x 4 steps: only 4 (one env) and 12 (all three) are whole sequences that divide the rollout
    with pytest.raises(ValueError, match=r"batch_size must be None .*one of \[4, 12\]; got " + str(batch_size)):
        RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv, n_envs=3), n_steps=4, batch_size=batch_size)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(sil_updates=-1), r"sil_updates must be an int >= 0 \(0: no self-imitation\), got -1"),
        (dict(sil_updates=True), r"sil_updates must be an int >= 0 .*got True"),
        (dict(sil_learning_starts=-5), r"sil_learning_starts must be an int >= 0 .*got -5"),
        (dict(sil_updates=1, sil_batch_size=6), r"sil_batch_size replays whole sequences of n_steps=4.*got 6"),
        (dict(sil_updates=1, sil_batch_size=8, sil_buffer_size=4), r"sil_buffer_size must hold .*8\); got 4"),
    ],
)
def test_bad_self_imitation_settings_are_rejected(make_vec_env, kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv), n_steps=4, **kwargs)
