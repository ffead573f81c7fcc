"""The transitions a rollout produced, each frame stored once.

A rollout's next observations are its observations shifted by one step, except where an episode ended:
there the next observation is the episode's terminal frame, not the first frame of the next episode.
So the recorder keeps the frames of every step (plus the last one) and the terminal frames, in the
observation dtype (uint8 for images), and builds index arrays instead of copies.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np


class FrameBatch(NamedTuple):
    """Transitions as rows of their distinct frames.

    :param frames: distinct frames, shape (n_frames, *observation_shape)
    :param actions: a_t, shape (B,)
    :param observation_rows: row of ``frames`` holding s_t
    :param next_observation_rows: row of ``frames`` holding s_t+1
    """

    frames: np.ndarray
    actions: np.ndarray
    observation_rows: np.ndarray
    next_observation_rows: np.ndarray


@dataclass
class Transitions:
    """(s_t, a_t, s_t+1) of a rollout, time-major, as indices into one frame store.

    :param frames: every distinct frame, shape (n_frames, *observation_shape)
    :param actions: a_t, shape (n,)
    :param observation_index: row of ``frames`` holding s_t, shape (n,)
    :param next_observation_index: row of ``frames`` holding s_t+1 (a terminal frame at episode ends)
    """

    frames: np.ndarray
    actions: np.ndarray
    observation_index: np.ndarray
    next_observation_index: np.ndarray

    def __len__(self) -> int:
        return len(self.actions)

    def batch(self, indices: np.ndarray | slice = slice(None)) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Materialise some transitions.

        :param indices: which transitions (default all)
        :return: observations, actions, next observations
        """
        obs_rows, next_rows = self.observation_index[indices], self.next_observation_index[indices]
        return self.frames[obs_rows], self.actions[indices], self.frames[next_rows]

    def frame_batch(self, indices: np.ndarray | slice = slice(None)) -> FrameBatch:
        """Some transitions with each distinct frame once (for ``CuriosityModule.train_step_on_frames``).

        :param indices: which transitions (default all)
        :return: the frames they use and, per transition, a_t and the rows of s_t and s_t+1
        """
        obs_rows, next_rows = self.observation_index[indices], self.next_observation_index[indices]
        used, rows = np.unique(np.concatenate([obs_rows, next_rows]), return_inverse=True)
        return FrameBatch(self.frames[used], self.actions[indices], rows[: len(obs_rows)], rows[len(obs_rows) :])

    def minibatches(self, batch_size: int | None, rng: np.random.Generator) -> Iterator[FrameBatch]:
        """Shuffled minibatches covering every transition once.

        :param batch_size: transitions per minibatch; None gives one batch of all of them
        :param rng: source of the shuffle
        :return: an iterator of frame batches
        """
        order = rng.permutation(len(self))
        size = batch_size or len(self)
        for start in range(0, len(self), size):
            yield self.frame_batch(order[start : start + size])


class TransitionRecorder:
    """Records the transitions of a VecEnv's steps until they are popped.

    :param max_steps: keep at most this many recent steps (bounds memory when nothing pops them)
    """

    def __init__(self, max_steps: int = 100_000) -> None:
        if max_steps < 1:
            raise ValueError(f"max_steps must be at least 1, got {max_steps}")
        self.max_steps = max_steps
        self._frames: list[np.ndarray] = []  # _frames[k] is the (n_envs, ...) batch of s_t at step k
        self._actions: list[np.ndarray] = []
        self._terminals: list[dict[int, np.ndarray]] = []  # per step: env index -> terminal frame

    def __len__(self) -> int:
        return len(self._actions)

    def start(self, observations: np.ndarray) -> None:
        """Begin after a reset: ``observations`` are the s_t of the next step; earlier steps are dropped.

        :param observations: the VecEnv's reset observations
        """
        self._frames = [np.array(observations, copy=True)]
        self._actions, self._terminals = [], []

    def add(self, actions: np.ndarray, observations: np.ndarray, terminal_observations: dict[int, np.ndarray]) -> None:
        """Record one step.

        :param actions: a_t of every env, shape (n_envs,)
        :param observations: what the VecEnv returned (first frames of new episodes where they ended)
        :param terminal_observations: env index -> true last frame, for the envs whose episode ended
        """
        if not self._frames:
            raise RuntimeError("TransitionRecorder.add() before start(): reset the VecEnv first")
        self._actions.append(np.asarray(actions).reshape(len(observations)).copy())
        self._frames.append(np.array(observations, copy=True))
        self._terminals.append({i: np.array(frame, copy=True) for i, frame in terminal_observations.items()})
        if len(self._actions) > self.max_steps:
            del self._actions[0], self._frames[0], self._terminals[0]

    def pop(self) -> Transitions:
        """The recorded transitions; the recorder then keeps only the latest frame (the next s_t).

        :return: the transitions, time-major (index t * n_envs + env)
        """
        if not self._actions:
            raise RuntimeError("No transitions recorded since the last pop(); step the VecEnv first")
        n_steps, n_envs = len(self._actions), len(self._actions[0])
        terminal_keys = [(t, i) for t, terminals in enumerate(self._terminals) for i in terminals]
        terminal_frames = [self._terminals[t][i][None] for t, i in terminal_keys]
        frames = np.concatenate([*self._frames, *terminal_frames])
        observation_index = np.arange(n_steps * n_envs)
        next_observation_index = observation_index + n_envs
        first_terminal_row = (n_steps + 1) * n_envs
        for row, (t, i) in enumerate(terminal_keys, start=first_terminal_row):
            next_observation_index[t * n_envs + i] = row
        transitions = Transitions(frames, np.concatenate(self._actions), observation_index, next_observation_index)
        self._frames, self._actions, self._terminals = self._frames[-1:], [], []
        return transitions
