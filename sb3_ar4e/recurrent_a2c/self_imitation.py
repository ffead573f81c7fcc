"""Self-imitation learning (Oh, Guo, Singh & Lee, "Self-Imitation Learning", ICML 2018) for RecurrentA2C.

Curiosity can lead an agent to a sparse goal by chance long before the policy gradient learns the way there:
A2C uses each success once, in one rollout. Self-imitation keeps the agent's own past steps with their
Monte-Carlo returns R and replays those whose return beat the current value, (R - V(s))+, so a rare success
is learned from again and again, with the paper's eq. 2-3
(:mod:`~sb3_ar4e.recurrent_a2c.self_imitation_update`):

    L_policy = -log pi(a|s) * (R - V(s))+        L_value = 1/2 * ((R - V(s))+)^2

Here the replayed unit is one env's sequence of a rollout (``n_steps`` steps) with the LSTM states the
rollout started it from, kept once every episode it touches has ended. The stored LSTM state is that of the
policy that collected the sequence; it goes stale as the policy changes, as in any recurrent replay.
The buffer saves to and loads from a ``.npz`` file, so that a resumed run replays what it had found.

Which sequences are replayed (``replay``): ``"beating"`` keeps every sequence, drawn by how far its return beat
the value; one the value has caught up with has priority 0 and is not drawn again. ``"rewarded"`` is the SIL
paper's code: only sequences with a positive reward ahead in their episode are kept, and their priority never
falls below :data:`MIN_PRIORITY`, so a rare success stays in the replay after the value has caught up with it
and is imitated again whenever the value falls back below its return.
"""

from __future__ import annotations

import json
import os
from typing import NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from sb3_contrib.common.recurrent.type_aliases import RNNStates

from sb3_ar4e.recurrent_a2c.buffers import RecurrentSequenceRolloutBuffer
from sb3_ar4e.recurrent_a2c.validation import SELF_IMITATION_REPLAYS

#: the priority floor of ``replay="rewarded"`` (the SIL paper's code: 1e-6)
MIN_PRIORITY = 1e-6


class SelfImitationSamples(NamedTuple):
    """Replayed sequences, flattened sequence-major: index ``sequence * n_steps + step``.

    :param observations: observations
    :param actions: actions taken
    :param returns: discounted Monte-Carlo returns R of each step, to the end of its episode
    :param episode_starts: 1.0 where an observation is the first of an episode
    :param lstm_states: LSTM states before each sequence's first step, (n_layers, n_sequences, hidden)
    :param weights: importance weights of the prioritised sampling, one per step
    :param indices: buffer slots of the sequences, for :meth:`SelfImitationBuffer.update_priorities`
    """

    observations: th.Tensor
    actions: th.Tensor
    returns: th.Tensor
    episode_starts: th.Tensor
    lstm_states: RNNStates
    weights: th.Tensor
    indices: np.ndarray


def discounted_returns(rewards: np.ndarray, episode_ends: np.ndarray, gamma: float) -> np.ndarray:
    """Each step's discounted return to the end of its episode; NaN for steps of an episode still running.

    :param rewards: rewards of consecutive steps of one env, shape (T,)
    :param episode_ends: True where the episode ended with that step, shape (T,)
    :param gamma: discount factor
    """
    returns = np.empty(len(rewards), dtype=np.float64)
    running = np.nan  # the last episode has not ended unless episode_ends[-1] says so
    for step in reversed(range(len(rewards))):
        running = rewards[step] + (0.0 if episode_ends[step] else gamma * running)
        returns[step] = running
    return returns


def rewarded_ahead(rewards: np.ndarray, episode_ends: np.ndarray) -> np.ndarray:
    """Whether a positive reward comes at or after each step within its episode (False while it runs on).

    :param rewards: rewards of consecutive steps of one env, shape (T,)
    :param episode_ends: True where the episode ended with that step, shape (T,)
    """
    ahead = np.zeros(len(rewards), dtype=bool)
    later = False  # a running last episode has no known future
    for step in reversed(range(len(rewards))):
        later = bool(rewards[step] > 0) or (later and not episode_ends[step])
        ahead[step] = later
    return ahead


class SelfImitationBuffer:
    """A FIFO store of env sequences with their returns, sampled in proportion to a priority
    ``max over the sequence of (R - V)+`` raised to ``alpha``, with importance weights ``(N * P)^-beta``
    (prioritised replay as the SIL paper uses it). A sequence waits, per env, until the last episode it
    touches ends, since its returns are not known before: an env whose episodes never end adds nothing.

    :param capacity: transitions kept (the SIL paper: 1e5); the oldest sequences go first
    :param n_steps: steps per sequence (the rollout length)
    :param n_envs: envs of a rollout
    :param observation_space: observation space; frames are kept in its dtype (uint8 for images)
    :param action_dim: action dimensions as the rollout buffer stores them
    :param lstm_shape: (n_layers, hidden) of the policy's LSTM
    :param gamma: discount factor of the returns
    :param alpha: priority exponent (SIL: 0.6)
    :param beta: importance-weight exponent (SIL: 0.1)
    :param seed: seed of the sampling
    :param replay: ``"beating"`` (every sequence, by how far it beat the value) or ``"rewarded"`` (the SIL
        code's: only sequences with a positive reward ahead, never below :data:`MIN_PRIORITY`)
    """

    #: arrays of the stored sequences, as :meth:`save` writes them
    STORED = ("observations", "actions", "returns", "episode_starts", "lstm_states", "priorities")

    def __init__(
        self,
        capacity: int,
        n_steps: int,
        n_envs: int,
        observation_space: spaces.Space,
        action_dim: int,
        lstm_shape: tuple[int, int],
        gamma: float = 0.99,
        alpha: float = 0.6,
        beta: float = 0.1,
        seed: int | None = None,
        replay: str = "beating",
    ) -> None:
        if capacity < n_steps:
            raise ValueError(f"the self-imitation buffer must hold at least one sequence of {n_steps} steps")
        if replay not in SELF_IMITATION_REPLAYS:
            raise ValueError(
                f"the self-imitation buffer's replay must be one of {SELF_IMITATION_REPLAYS}, got {replay!r}"
            )
        self.n_sequences = capacity // n_steps
        self.n_steps, self.n_envs, self.gamma, self.alpha, self.beta = n_steps, n_envs, gamma, alpha, beta
        self.replay = replay
        shape = (self.n_sequences, n_steps)
        self.observations = np.zeros(shape + observation_space.shape, dtype=observation_space.dtype)
        self.actions = np.zeros((*shape, action_dim), dtype=np.float32)
        self.returns = np.zeros(shape, dtype=np.float32)
        self.episode_starts = np.zeros(shape, dtype=np.float32)
        # hidden and cell states of the actor's and the critic's LSTMs, in that order
        self.lstm_states = np.zeros((self.n_sequences, 4, *lstm_shape), dtype=np.float32)
        self.priorities = np.zeros(self.n_sequences, dtype=np.float64)
        self.pos, self.size = 0, 0
        # per env: the sequences whose last episode is still running, as dicts of arrays
        self.pending: list[list[dict[str, np.ndarray]]] = [[] for _ in range(n_envs)]
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return self.size

    def add_rollout(
        self,
        rollout_buffer: RecurrentSequenceRolloutBuffer,
        last_episode_starts: np.ndarray,
        rewards: np.ndarray | None = None,
        values: np.ndarray | None = None,
    ) -> None:
        """Take a full rollout's sequences; store those whose episodes have all ended, with their returns.

        :param rollout_buffer: the rollout just collected
        :param last_episode_starts: the envs' episode-start flags after the rollout's last step
        :param rewards: the rewards the returns are of, shape (n_steps, n_envs); None: the rollout's own
            (what the policy trains on)
        :param values: the values the returns are compared with for the priorities, shape (n_steps, n_envs);
            None: the rollout's own
        """
        assert rollout_buffer.initial_lstm_states is not None
        (pi_h, pi_c), (vf_h, vf_c) = rollout_buffer.initial_lstm_states
        states = th.stack([pi_h, pi_c, vf_h, vf_c]).cpu().numpy()  # (4, n_layers, n_envs, hidden)
        rewards = rollout_buffer.rewards if rewards is None else rewards
        values = rollout_buffer.values if values is None else values
        for name, array in (("rewards", rewards), ("values", values)):
            if array.shape != (self.n_steps, self.n_envs):
                raise ValueError(f"{name} must have shape {(self.n_steps, self.n_envs)}, got {array.shape}")
        for env in range(self.n_envs):
            self.pending[env].append(
                {
                    "observations": rollout_buffer.observations[:, env].astype(self.observations.dtype),
                    "actions": rollout_buffer.actions[:, env].reshape(self.n_steps, -1),
                    "rewards": np.asarray(rewards[:, env], dtype=np.float32).copy(),
                    "episode_starts": rollout_buffer.episode_starts[:, env].copy(),
                    "values": np.asarray(values[:, env], dtype=np.float32).copy(),
                    "lstm_states": states[:, :, env].copy(),
                }
            )
            self._store_finished(env, bool(last_episode_starts[env]))

    def _store_finished(self, env: int, ends_last_step: bool) -> None:
        pending = self.pending[env]
        episode_starts = np.concatenate([sequence["episode_starts"] for sequence in pending])
        # a step ends its episode where the next step starts one
        episode_ends = np.append(episode_starts[1:] > 0, ends_last_step)
        if not episode_ends.any():  # every pending sequence still waits for the same episode
            return
        rewards = np.concatenate([sequence["rewards"] for sequence in pending])
        returns = discounted_returns(rewards, episode_ends, self.gamma).reshape(len(pending), self.n_steps)
        finished = int(np.isfinite(returns).all(axis=1).sum())  # running episodes are at the end
        keep = np.ones(len(pending), dtype=bool)
        if self.replay == "rewarded":
            keep = rewarded_ahead(rewards, episode_ends).reshape(len(pending), self.n_steps).any(axis=1)
        for index in range(finished):
            if keep[index]:
                self._add(pending[index], returns[index])
        del pending[:finished]

    def _add(self, sequence: dict[str, np.ndarray], returns: np.ndarray) -> None:
        slot = self.pos
        self.observations[slot] = sequence["observations"]
        self.actions[slot] = sequence["actions"]
        self.returns[slot] = returns
        self.episode_starts[slot] = sequence["episode_starts"]
        self.lstm_states[slot] = sequence["lstm_states"]
        self.priorities[slot] = self._priority(np.clip(returns - sequence["values"], 0.0, None).max())
        self.pos = (self.pos + 1) % self.n_sequences
        self.size = min(self.size + 1, self.n_sequences)

    def sample(self, n_sequences: int, device: th.device | str) -> SelfImitationSamples | None:
        """Draw sequences by priority (with replacement); None while no stored step beat its value.

        :param n_sequences: sequences to draw
        :param device: device of the returned tensors
        """
        priorities = self.priorities[: self.size]
        if not (priorities > 0).any():
            return None
        scaled = priorities**self.alpha
        probabilities = scaled / scaled.sum()
        indices = self.rng.choice(self.size, size=n_sequences, p=probabilities)
        weights = (self.size * probabilities[indices]) ** -self.beta
        weights = np.repeat(weights / weights.max(), self.n_steps)
        # (n_sequences, 4, n_layers, hidden) -> (4, n_layers, n_sequences, hidden), the LSTM's layout
        states = th.as_tensor(np.ascontiguousarray(self.lstm_states[indices].transpose(1, 2, 0, 3)), device=device)

        def flat(array: np.ndarray) -> th.Tensor:
            return th.as_tensor(array[indices].reshape(n_sequences * self.n_steps, *array.shape[2:]), device=device)

        return SelfImitationSamples(
            observations=flat(self.observations).float(),
            actions=flat(self.actions),
            returns=flat(self.returns),
            episode_starts=flat(self.episode_starts),
            lstm_states=RNNStates((states[0], states[1]), (states[2], states[3])),
            weights=th.as_tensor(weights, dtype=th.float32, device=device),
            indices=indices,
        )

    def update_priorities(self, indices: np.ndarray, advantages: np.ndarray) -> None:
        """Set the replayed sequences' priorities to their new ``max (R - V)+``.

        :param indices: buffer slots, as sampled
        :param advantages: (R - V)+ of their steps, shape (len(indices) * n_steps,)
        """
        self.priorities[indices] = self._priority(advantages.reshape(len(indices), self.n_steps).max(axis=1))

    def _priority(self, max_advantage: np.ndarray) -> np.ndarray:
        """A sequence's priority from its largest (R - V)+, floored at MIN_PRIORITY for ``replay="rewarded"``."""
        return np.maximum(max_advantage, MIN_PRIORITY) if self.replay == "rewarded" else max_advantage

    def save(self, path: str | os.PathLike) -> None:
        """Write the stored sequences, their priorities, the write position and the sampling RNG to an ``.npz``
        file. Sequences still waiting for their episode's end are left out: a loaded buffer's envs start anew.

        :param path: the file to write (numpy adds ``.npz`` to a name without it)
        """
        stored = {name: getattr(self, name)[: self.size] for name in self.STORED}
        rng_state = json.dumps(self.rng.bit_generator.state)
        np.savez(path, **stored, pos=self.pos, size=self.size, rng_state=np.array(rng_state))

    def load(self, path: str | os.PathLike) -> None:
        """Replace the buffer's contents with what :meth:`save` wrote; the pending sequences are dropped.

        :param path: an ``.npz`` file from :meth:`save`
        :raises ValueError: naming the expected shapes when the file is of a buffer of another size, rollout
            length, observation space or LSTM, or not a saved buffer at all; nothing is changed then
        """
        with np.load(path, allow_pickle=False) as saved:
            missing = [name for name in (*self.STORED, "pos", "size", "rng_state") if name not in saved.files]
            if missing:
                raise ValueError(f"{path} is not a saved self-imitation buffer: it lacks {', '.join(missing)}")
            size, pos = int(saved["size"]), int(saved["pos"])
            arrays = {name: saved[name] for name in self.STORED}
            rng_state = json.loads(str(saved["rng_state"]))
        if not 0 <= pos < self.n_sequences or not 0 <= size <= self.n_sequences:
            raise ValueError(
                f"{path} holds {size} sequences (write position {pos}); this buffer holds at most "
                f"{self.n_sequences} sequences of {self.n_steps} steps"
            )
        for name, array in arrays.items():
            own = getattr(self, name)
            expected = (size, *own.shape[1:])
            if array.shape != expected or array.dtype != own.dtype:
                raise ValueError(
                    f"{path}: {name} is {array.dtype} of shape {array.shape}; this buffer expects {own.dtype} of "
                    f"shape {expected}"
                )
        for name, array in arrays.items():
            getattr(self, name)[:size] = array
            getattr(self, name)[size:] = 0
        self.pos, self.size = pos, size
        self.pending = [[] for _ in range(self.n_envs)]
        self.rng.bit_generator.state = rng_state
