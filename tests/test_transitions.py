"""TransitionRecorder: frames stored once, next observations shifted by one except at episode ends."""

import numpy as np
import pytest

from sb3_ar4e.transitions import TransitionRecorder


def frames(value: int, n_envs: int = 2) -> np.ndarray:
    return np.full((n_envs, 1, 4, 4), value, dtype=np.uint8)


def test_next_observations_are_shifted_frames_or_terminal_frames():
    recorder = TransitionRecorder()
    recorder.start(frames(0))
    recorder.add(np.array([1, 2]), frames(1), {})
    terminal = np.full((1, 4, 4), 99, dtype=np.uint8)
    recorder.add(np.array([3, 0]), frames(2), {1: terminal})  # env 1's episode ended: 2 is a reset frame
    transitions = recorder.pop()
    obs, actions, next_obs = transitions.batch()
    assert len(transitions) == 4
    np.testing.assert_array_equal(obs[:, 0, 0, 0], [0, 0, 1, 1])
    np.testing.assert_array_equal(actions, [1, 2, 3, 0])
    np.testing.assert_array_equal(next_obs[:, 0, 0, 0], [1, 1, 2, 99])
    assert transitions.frames.dtype == np.uint8
    assert len(transitions.frames) == 3 * 2 + 1  # each frame once, plus the terminal frame


def test_pop_keeps_the_latest_frame_as_the_next_observation():
    recorder = TransitionRecorder()
    recorder.start(frames(0))
    recorder.add(np.array([0, 0]), frames(1), {})
    recorder.pop()
    recorder.add(np.array([1, 1]), frames(2), {})
    obs, _, next_obs = recorder.pop().batch()
    np.testing.assert_array_equal(obs[:, 0, 0, 0], [1, 1])
    np.testing.assert_array_equal(next_obs[:, 0, 0, 0], [2, 2])


def test_max_steps_keeps_the_most_recent_steps():
    recorder = TransitionRecorder(max_steps=2)
    recorder.start(frames(0))
    for value in range(1, 6):
        recorder.add(np.array([value, value]), frames(value), {0: frames(100 + value)[0]})
    obs, actions, next_obs = recorder.pop().batch()
    np.testing.assert_array_equal(obs[:, 0, 0, 0], [3, 3, 4, 4])
    np.testing.assert_array_equal(actions, [4, 4, 5, 5])
    np.testing.assert_array_equal(next_obs[:, 0, 0, 0], [104, 4, 105, 5])


def test_minibatches_cover_every_transition_once():
    recorder = TransitionRecorder()
    recorder.start(frames(0, 3))
    for value in range(1, 5):
        recorder.add(np.arange(3) + 3 * value, frames(value, 3), {})
    transitions = recorder.pop()
    batches = list(transitions.minibatches(5, np.random.default_rng(0)))
    seen = np.concatenate([batch.actions for batch in batches])
    assert sorted(seen.tolist()) == sorted(transitions.actions.tolist()) and len(seen) == 12
    for batch in batches:  # rows index the batch's own distinct frames: step k has frames k and k + 1
        np.testing.assert_array_equal(batch.frames[batch.observation_rows, 0, 0, 0], batch.actions // 3 - 1)
        np.testing.assert_array_equal(batch.frames[batch.next_observation_rows, 0, 0, 0], batch.actions // 3)


def test_frame_batch_holds_each_frame_once_and_gives_the_same_transitions():
    recorder = TransitionRecorder()
    recorder.start(frames(0))
    recorder.add(np.array([1, 2]), frames(1), {})
    recorder.add(np.array([3, 0]), frames(2), {0: np.full((1, 4, 4), 77, dtype=np.uint8)})
    transitions = recorder.pop()
    obs, actions, next_obs = transitions.batch()
    batch = transitions.frame_batch()
    # Each used frame once; env 0's reset frame is s_t of the next rollout only.
    assert len(batch.frames) == len(transitions.frames) - 1 == 6
    np.testing.assert_array_equal(batch.frames[batch.observation_rows], obs)
    np.testing.assert_array_equal(batch.frames[batch.next_observation_rows], next_obs)
    np.testing.assert_array_equal(batch.actions, actions)


def test_misuse_is_named():
    recorder = TransitionRecorder()
    with pytest.raises(RuntimeError, match="before start"):
        recorder.add(np.array([0]), frames(1, 1), {})
    recorder.start(frames(0))
    with pytest.raises(RuntimeError, match="No transitions"):
        recorder.pop()
    with pytest.raises(ValueError, match="max_steps"):
        TransitionRecorder(0)
