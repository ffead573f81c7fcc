"""An episodic factor from reachability: is a state within a few steps of the states of this episode?

After Episodic Curiosity (Savinov et al., ICLR 2019, tested on these MyWayHome settings). A reachability
network learns from the agent's own episodes whether two frames lie within ``reachable_steps`` of each other.
Each env keeps an episodic memory of frame embeddings. A state's similarity to the memory is a high percentile
of the network's output over it, and the state enters the memory when that similarity is below a threshold.
The factor ``1 - similarity`` pays a place the episode has not been near, in steps; with ``pay="visits"`` it is
``1 / sqrt(visits)`` of the memory entry the state matches instead, the oracle ``"position"`` code's episodic count
on learned places. It is a place code learned from the env's own dynamics, so it needs no ``info["position"]``
(the oracle ``"position"`` code does).

The network trains itself every ``train_interval`` VecEnv steps, on pairs drawn from each env's recent frames.
Memory embeddings are re-projected after each update, but not re-embedded: a memory lives one episode.
With ``lifelong=True`` the factor is also divided by the square root of the visits of the state's landmark over
the whole run (:class:`~sb3_ar4e.curiosity.landmarks.ReachabilityLandmarks`), the learned counterpart of the
oracle position code's lifelong counts.
The default values follow our reading of the EC paper; they were not checked against its code.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import numpy as np
import torch as th
import torch.nn.functional as F
from torch import nn

from sb3_ar4e.curiosity.diagnostics import MeansSincePop
from sb3_ar4e.curiosity.landmarks import ReachabilityLandmarks
from sb3_ar4e.curiosity.recent_frames import RecentFrames
from sb3_ar4e.curiosity.spaces import action_indices
from sb3_ar4e.networks import UniverseHead, to_channels_last


class ReachabilityNetwork(nn.Module):
    """The universe head as the embedding, and an MLP comparator on a (memory, state) pair of embeddings
    that returns the logit of "reachable within k steps".

    The comparator's first layer is split into a memory side and a state side: a memory entry's half is
    computed once, so comparing a state with a whole memory costs one small matrix product.

    :param in_channels: channels of the frames
    :param height: frame height
    :param width: frame width
    :param hidden: width of the comparator's two hidden layers
    """

    def __init__(self, in_channels: int, height: int, width: int, hidden: int = 128) -> None:
        super().__init__()
        self.embedding = UniverseHead(in_channels, height, width)
        self.memory_side = nn.Linear(self.embedding.output_dim, hidden)
        self.state_side = nn.Linear(self.embedding.output_dim, hidden, bias=False)
        self.head = nn.Sequential(nn.ReLU(), nn.Linear(hidden, hidden // 2), nn.ReLU(), nn.Linear(hidden // 2, 1))

    def logits(self, memory_projection: th.Tensor, state_projection: th.Tensor) -> th.Tensor:
        """:return: logits of the pairs, the broadcast shape of the two projections without their last axis"""
        return self.head(memory_projection + state_projection).squeeze(-1)

    def forward(self, first: th.Tensor, second: th.Tensor) -> th.Tensor:
        """:return: the logit that ``second`` lies within k steps of ``first``, shape (B,)"""
        return self.logits(self.memory_side(self.embedding(first)), self.state_side(self.embedding(second)))


class EpisodicReachability:
    """Gives each transition the factor ``1 - similarity(s_t+1, memory)``, the memory being embeddings of the
    episode's states that were novel when met. Same use as :class:`~sb3_ar4e.curiosity.EpisodicNovelty`:
    :meth:`codes` then :meth:`factor` for each VecEnv step.

    :param memory_capacity: embeddings per env's memory; when full a random entry is replaced (200, after EC)
    :param percentile: the similarity of a state to the memory is this percentile of its pairs' outputs (90, after EC)
    :param novelty_threshold: a state enters the memory when its similarity is below this (0.5, after EC's beta)
    :param reachable_steps: pairs at most this many steps apart are the positives (5, after EC's k)
    :param unreachable_steps: pairs at least this many steps apart in the same episode are the negatives
    :param history: frames kept per env to draw training pairs from
    :param train_interval: VecEnv steps between network updates (20: one A3C rollout)
    :param batch_size: pairs per update, half positive
    :param updates: network updates per interval
    :param learning_rate: Adam's learning rate
    :param seed: seed of the network's weights and of the pair sampling
    :param lifelong: also divide the factor by sqrt(visits of the state's landmark over the whole run)
    :param landmark_capacity: landmarks the lifelong count keeps at most
    :param landmark_start_updates: network updates before the lifelong count starts: an untrained comparator's
        similarity is noise, and the landmarks it makes would stay for the whole run (measured on very sparse,
        counting from the first step: 1,280 landmarks in the first 10k steps, then 40 in the next 40k)
    :param pay: ``"similarity"``: the factor is 1 - similarity (EC's bonus); ``"visits"``: a state that enters the
        memory is paid 1, any other counts as a visit of the entry most similar to it and is paid 1 / sqrt of
        that entry's visits in the episode, so staying near one place pays less and less
    :param revisit_share: None, or label a negative pair positive when its later frame nearly repeats a frame within
        ``reachable_steps`` of its earlier one: their mean squared pixel difference is below this share of the
        batch's median over its negative pairs. The agent came back to where it was, however many steps later
        (a full turn in place takes about 26 MyWayHome steps, past ``unreachable_steps``)
    :param moving_actions: None, or the indices of the actions that can move the agent (MyWayHome and the maze:
        ``[0]``, MOVE_FORWARD): pairs are then as many steps apart as they hold steps that took one of these, so
        that every view of a spot the agent turns on is within reach of the others (needs the actions in
        :meth:`codes`)
    :param moves_for: with ``moving_actions``, which labels count moves: ``"both"``, or ``"negatives"``, where
        positives stay at most ``reachable_steps`` steps apart and negatives need ``unreachable_steps`` moves, so
        that a turn in place gives no pair at all between its far views rather than calling them near
    """

    #: what the factor can pay
    PAYS = ("similarity", "visits")
    #: which pair labels ``moving_actions`` counts in moves
    MOVES_FOR = ("both", "negatives")

    code = "reachability"
    #: the network and its optimiser are part of a run's state (a checkpoint saves them)
    keeps_run_state = True

    def __init__(
        self,
        memory_capacity: int = 200,
        percentile: float = 90.0,
        novelty_threshold: float = 0.5,
        reachable_steps: int = 5,
        unreachable_steps: int = 25,
        history: int = 300,
        train_interval: int = 20,
        batch_size: int = 64,
        updates: int = 1,
        learning_rate: float = 3e-4,
        seed: int = 0,
        lifelong: bool = False,
        landmark_capacity: int = 2000,
        landmark_start_updates: int = 500,
        pay: str = "similarity",
        revisit_share: float | None = None,
        moving_actions: Sequence[int] | None = None,
        moves_for: str = "both",
    ) -> None:
        if memory_capacity < 1:
            raise ValueError(f"memory_capacity must be at least 1, got {memory_capacity}")
        if not 0.0 <= percentile <= 100.0:
            raise ValueError(f"percentile must lie in [0, 100], got {percentile}")
        if not 0.0 < novelty_threshold <= 1.0:
            raise ValueError(f"novelty_threshold must lie in (0, 1], got {novelty_threshold}")
        if not 1 <= reachable_steps < unreachable_steps < history:
            raise ValueError(
                "expected 1 <= reachable_steps < unreachable_steps < history, got "
                f"{reachable_steps}, {unreachable_steps}, {history}"
            )
        if revisit_share is not None and not revisit_share > 0:
            raise ValueError(f"revisit_share must be None or above 0, got {revisit_share}")
        moving_actions = action_indices("moving_actions", moving_actions)
        if moves_for not in self.MOVES_FOR:
            raise ValueError(f"moves_for must be one of {self.MOVES_FOR}, got {moves_for!r}")
        if pay not in self.PAYS:
            raise ValueError(f"pay must be one of {self.PAYS}, got {pay!r}")
        if train_interval < 1 or batch_size < 2 or updates < 0:
            raise ValueError(
                f"train_interval >= 1, batch_size >= 2 and updates >= 0 expected, got {train_interval}, "
                f"{batch_size}, {updates}"
            )
        self.memory_capacity, self.percentile, self.novelty_threshold = memory_capacity, percentile, novelty_threshold
        self.reachable_steps, self.unreachable_steps, self.history = reachable_steps, unreachable_steps, history
        self.train_interval, self.batch_size, self.updates = train_interval, batch_size, updates
        self.learning_rate, self.seed, self.pay, self.revisit_share = learning_rate, seed, pay, revisit_share
        self.moving_actions, self.moves_for = moving_actions, moves_for
        self.network: ReachabilityNetwork | None = None
        self.optimizer: th.optim.Adam | None = None
        self.n_updates = 0
        self._rng = np.random.default_rng(seed)
        self._steps = 0
        self._statistics = MeansSincePop()
        if landmark_start_updates < 0:
            raise ValueError(f"landmark_start_updates must be 0 or more, got {landmark_start_updates}")
        self.landmarks = ReachabilityLandmarks(landmark_capacity, novelty_threshold) if lifelong else None
        self.landmark_start_updates = landmark_start_updates
        self._frames_of_codes: np.ndarray | None = None  # the frames :meth:`codes` embedded, for the landmarks
        self.reset()

    @property
    def lifelong(self) -> bool:
        """Whether the factor also divides by the lifelong visits of the state's landmark."""
        return self.landmarks is not None

    def reset(self) -> None:
        """Forget every env's memory and recent frames (the VecEnv was reset); the network stays."""
        self._recent = RecentFrames(
            self.history,
            self.reachable_steps,
            self.unreachable_steps,
            self.revisit_share,
            self._rng,
            self._statistics,
            self.moving_actions,
            self.moves_for,
        )
        self._memory: th.Tensor | None = None  # (n_envs, capacity, d) embeddings
        self._projection: th.Tensor | None = None  # their memory-side projections
        self._memory_size = np.zeros(0, dtype=np.int64)
        self._visits = np.zeros((0, self.memory_capacity), dtype=np.int64)  # per memory entry, with pay="visits"

    def _build(self, frame_shape: tuple[int, ...]) -> None:
        channels, height, width = frame_shape
        # built outside the reward stream's inference mode, whose tensors autograd cannot train
        with th.inference_mode(False), th.random.fork_rng():
            th.manual_seed(self.seed)
            self.network = to_channels_last(ReachabilityNetwork(channels, height, width))
        self.optimizer = th.optim.Adam(self.network.parameters(), lr=self.learning_rate)
        self.frame_shape = tuple(frame_shape)

    def codes(
        self,
        features: np.ndarray | None,
        frames: np.ndarray,
        channels_first: bool = True,
        positions: np.ndarray | None = None,
        actions: np.ndarray | None = None,
    ) -> th.Tensor:
        """Record the frames for training and embed them.

        :param features: unused (the network embeds the frames itself)
        :param frames: s_t+1 of every env, (B, C, H, W) or (B, H, W, C), uint8 0-255
        :param channels_first: the frames' layout
        :param positions: unused
        :param actions: a_t of every env, shape (B,) (needed with ``moving_actions``)
        :return: the embeddings, shape (B, d)
        """
        frames = np.asarray(frames)
        if frames.ndim != 4:
            raise ValueError(
                f"reachability embeds image batches (B, C, H, W) or (B, H, W, C), got shape {frames.shape}"
            )
        if not channels_first:
            frames = frames.transpose(0, 3, 1, 2)
        if self.network is None:
            self._build(frames.shape[1:])
        elif frames.shape[1:] != self.frame_shape:
            raise ValueError(f"reachability was built for frames {self.frame_shape}, got {frames.shape[1:]}")
        # :meth:`factor` numbers the episodes, so that no training pair crosses an end
        self._recent.record(frames, actions)
        self._frames_of_codes = frames
        with th.no_grad():
            return self.network.embedding(_to_float(frames))

    def factor(self, codes: th.Tensor, done_rows: np.ndarray) -> np.ndarray:
        """Compare each env's s_t+1 with its memory, store it if novel, and return ``1 - similarity`` (with
        ``pay="visits"``, 1 for a novel state and 1 / sqrt(visits) of its nearest entry for any other; with
        ``lifelong``, once the network has trained ``landmark_start_updates`` times, over the square root of its
        landmark's visits); envs in ``done_rows`` then start a new episode with an empty memory. Every
        ``train_interval`` calls the network trains on pairs from the recent frames.

        :param codes: :meth:`codes` of each env's s_t+1
        :param done_rows: indices of the envs whose episode ended with this step
        :return: float64 factors in [0, 1], shape (n_envs,)
        """
        assert self.network is not None, "call codes() first"
        n_envs = len(codes)
        with th.no_grad():
            if self._memory is None or len(self._memory) != n_envs:
                self._memory = th.zeros(n_envs, self.memory_capacity, codes.shape[1])
                self._projection = th.zeros(n_envs, self.memory_capacity, self.network.memory_side.out_features)
                self._memory_size = np.zeros(n_envs, dtype=np.int64)
                self._visits = np.zeros((n_envs, self.memory_capacity), dtype=np.int64)
            state_projections = self.network.state_side(codes)
            logits = self.network.logits(self._projection, state_projections[:, None, :])
            similarity = th.sigmoid(logits).double().numpy()
            memory_projections = self.network.memory_side(codes)  # one batch, for the envs whose state is stored
        factors = np.empty(n_envs, dtype=np.float64)
        for i in range(n_envs):
            size = self._memory_size[i]
            level = float(np.percentile(similarity[i, :size], self.percentile)) if size else 0.0
            novel = level < self.novelty_threshold
            factors[i] = 1.0 - level
            if self.pay == "visits":
                factors[i] = 1.0
                if not novel:  # a visit of the place it is most likely within reach of
                    nearest = int(np.argmax(similarity[i, :size]))
                    self._visits[i, nearest] += 1
                    factors[i] = 1.0 / np.sqrt(self._visits[i, nearest])
            if novel:
                slot = size if size < self.memory_capacity else int(self._rng.integers(self.memory_capacity))
                self._memory[i, slot], self._projection[i, slot] = codes[i], memory_projections[i]
                self._memory_size[i] = max(size, slot + 1)
                self._visits[i, slot] = 1
        if self.landmarks is not None and self.n_updates >= self.landmark_start_updates:
            visits = self.landmarks.visit(self.network, state_projections, memory_projections, self._frames_of_codes)
            factors /= np.sqrt(visits)
            self._statistics.add("landmarks", float(len(self.landmarks)))
            self._statistics.add("landmark_visits", float(visits.mean()))
        done_rows = np.asarray(done_rows, dtype=np.int64)
        self._memory_size[done_rows] = 0
        self._recent.end_episodes(done_rows)
        self._statistics.add("factor_mean", float(factors.mean()))
        self._statistics.add("memory_size", float(self._memory_size.mean()))
        self._steps += 1
        if self._steps % self.train_interval == 0 and self.updates:
            self._train()
        return factors

    def sample_pairs(self, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Pairs of recent frames from one env and episode: half at most ``reachable_steps`` apart (label 1),
        half at least ``unreachable_steps`` apart (label 0, or 1 for a revisit with ``revisit_share``), in a random
        order within each pair (:meth:`RecentFrames.sample_pairs`).

        :param count: pairs wanted
        :return: (first frames, second frames, labels), or None while no env has a long enough episode
        """
        return self._recent.sample_pairs(count)

    def _train(self) -> None:
        with th.inference_mode(False), th.enable_grad():  # the reward stream runs in inference mode
            for _ in range(self.updates):
                pairs = self.sample_pairs(self.batch_size)
                if pairs is None:
                    break
                first, second, labels = pairs
                logits = self.network(_to_float(first), _to_float(second))
                target = th.as_tensor(labels)
                loss = F.binary_cross_entropy_with_logits(logits, target)
                self.optimizer.zero_grad()
                loss.backward()
                self.optimizer.step()
                self.n_updates += 1
                accuracy = ((logits.detach() > 0).float() == target).float().mean()
                self._statistics.add("loss", float(loss.detach()))
                self._statistics.add("accuracy", float(accuracy))
        with th.no_grad():  # the memory's halves of the comparator, with the new weights
            self._projection = self.network.memory_side(self._memory)
        if self.landmarks is not None:
            self.landmarks.refresh(self.network)

    def pop_statistics(self) -> dict[str, float]:
        """Means since the last call: the network's ``loss`` and pair ``accuracy``, the ``factor_mean`` and the
        envs' mean ``memory_size``; with ``lifelong``, the number of ``landmarks`` and the mean
        ``landmark_visits`` of the states met; with ``revisit_share``, the share of negative pairs relabelled
        positive as ``revisits`` (keys missing until they have a value)."""
        return self._statistics.pop()

    def get_state(self) -> dict[str, Any]:
        """:return: the network's weights, Adam's state, the update count, the pair sampler's RNG and, with
        ``lifelong``, the landmarks and their visits (memories belong to episodes)"""
        if self.network is None:
            return {}
        state = {
            "frame_shape": self.frame_shape,
            "network": self.network.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "n_updates": self.n_updates,
            "rng": self._rng.bit_generator.state,
        }
        if self.landmarks is not None:
            state["landmarks"] = self.landmarks.get_state()
        return copy.deepcopy(state)  # a copy: Adam's live moments would otherwise be shared with whoever loads it

    def set_state(self, state: dict[str, Any]) -> None:
        """:param state: a dict from :meth:`get_state`"""
        if not state:
            return
        self._build(tuple(state["frame_shape"]))
        self.network.load_state_dict(state["network"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.n_updates = int(state["n_updates"])
        if "rng" in state:  # checkpoints from before it was kept restart the sampler from the seed
            self._rng.bit_generator.state = state["rng"]
        if self.landmarks is not None:
            self.landmarks.set_state(state.get("landmarks", {}), self.network)


def _to_float(frames: np.ndarray) -> th.Tensor:
    return th.as_tensor(frames, dtype=th.float32) / 255.0
