"""A lifelong count of places from reachability: the visits, over every episode of every env, of each landmark.

The oracle place code's lifelong counts (``episodic_novelty="position"`` with ``lifelong_novelty=True``) took
very sparse seed 0 to the armour where reachability alone never did, and kept its turns at 31-46% where NGU's
RND modulator let them rise to 72% (docs/results.md, "Seed 0 and the place code"). A landmark memory is their
learned counterpart, which needs no ``info["position"]``. Each state is matched by the reachability network's
comparator to the landmark it is most likely within a few steps of; a state no landmark reaches (similarity
below the threshold) becomes a landmark. The factor is ``1 / sqrt(visits of the state's landmark)``.

Landmarks live as long as the run, while the network keeps learning, so they keep their frames and are
re-embedded every ``refresh_every`` training intervals of the network (an episode's memory only re-projects its
embeddings). That costs one embedding of every landmark's frame, which is why it is not done at every update.

Measured, it does not work as built (docs/results.md, "Lifelong factors on a second seed"): matched by the highest
similarity over hundreds of landmarks, every state of a random walk from the very sparse start found a landmark
with a similarity of 0.86-0.97 (medians) at every distance, so no place was paid as new; the agents covered fewer
cells than a random agent. A run-wide memory needs a stricter match than this one.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th


class ReachabilityLandmarks:
    """Landmark frames with their visit counts, matched through a
    :class:`~sb3_ar4e.curiosity.reachability.ReachabilityNetwork`.

    :param capacity: landmarks at most; once full, a state no landmark reaches is counted on its nearest one
    :param novelty_threshold: a state becomes a landmark when its similarity to each landmark is below this
    :param refresh_every: re-embed the landmarks every this many training intervals of the network
        (:meth:`refresh` calls; 10 intervals of 20 VecEnv steps by default)
    :param refresh_batch: frames re-embedded per forward pass
    """

    def __init__(
        self, capacity: int = 2000, novelty_threshold: float = 0.5, refresh_every: int = 10, refresh_batch: int = 512
    ) -> None:
        if capacity < 1 or refresh_every < 1 or refresh_batch < 1:
            raise ValueError(
                f"capacity, refresh_every and refresh_batch must be at least 1, got {capacity}, {refresh_every} "
                f"and {refresh_batch}"
            )
        if not 0.0 < novelty_threshold <= 1.0:
            raise ValueError(f"novelty_threshold must lie in (0, 1], got {novelty_threshold}")
        self.capacity, self.novelty_threshold = capacity, novelty_threshold
        self.refresh_every, self.refresh_batch = refresh_every, refresh_batch
        self._intervals_since_refresh = 0
        self.frames: np.ndarray | None = None  # (capacity, C, H, W) uint8
        self.counts = np.zeros(capacity, dtype=np.int64)
        self.size = 0
        # the landmarks' halves of the comparator, with the network's latest weights; numpy, so that the
        # reward stream's inference mode and a checkpoint's load may both write them
        self._projection: np.ndarray | None = None  # (capacity, hidden)

    def __len__(self) -> int:
        return self.size

    def visit(
        self, network: Any, state_projections: th.Tensor, memory_projections: th.Tensor, frames: np.ndarray
    ) -> np.ndarray:
        """Count each state as a visit of its nearest landmark, or make it a new landmark (visited once). The
        states are taken one after another, so envs that stand in one new place make one landmark, not several.

        :param network: the reachability network whose comparator projected the states
        :param state_projections: the states' ``state_side`` halves of the comparator, shape (B, hidden)
        :param memory_projections: their ``memory_side`` halves, kept for the states that become landmarks
        :param frames: the same states' frames, uint8 (B, C, H, W)
        :return: each state's landmark's visits, this one included, int64 shape (B,)
        """
        frames = np.asarray(frames)
        if len(frames) != len(state_projections) or frames.ndim != 4:
            raise ValueError(
                f"expected one (C, H, W) frame per state, got frames {frames.shape} for {len(state_projections)}"
            )
        if self.frames is None:
            self._allocate(frames.shape[1:], memory_projections.shape[1])
        elif frames.shape[1:] != self.frames.shape[1:]:
            raise ValueError(f"the landmarks hold frames {self.frames.shape[1:]}, got {frames.shape[1:]}")
        visits = np.empty(len(frames), dtype=np.int64)
        with th.no_grad():
            states, projections = state_projections, memory_projections.numpy()
            known = self.size
            similarity = self.similarity(network, states[:, None, :])
            for i in range(len(frames)):
                row = similarity[i]
                if self.size > known:  # landmarks made by this batch's earlier states
                    row = np.concatenate([row, self.similarity(network, states[i], slice(known, self.size))])
                nearest = int(row.argmax()) if len(row) else -1
                if (nearest < 0 or row[nearest] < self.novelty_threshold) and self.size < self.capacity:
                    nearest = self.size
                    self.frames[nearest], self._projection[nearest] = frames[i], projections[i]
                    self.size += 1
                self.counts[nearest] += 1
                visits[i] = self.counts[nearest]
        return visits

    def similarity(self, network: Any, states: th.Tensor, rows: slice | None = None) -> np.ndarray:
        """The comparator's sigmoid between landmarks and states.

        :param network: the reachability network
        :param states: ``state_side`` halves, broadcast against the landmarks: (hidden,) or (B, 1, hidden)
        :param rows: the landmarks to compare with (default all)
        :return: float64, shape (n,) or (B, n)
        """
        rows = slice(0, self.size) if rows is None else rows
        with th.no_grad():
            logits = network.logits(th.from_numpy(self._projection[rows]), states)
        return th.sigmoid(logits).double().numpy()

    def refresh(self, network: Any, force: bool = False) -> None:
        """Count a training interval of the network, and at every ``refresh_every``-th re-embed the landmarks'
        frames with its current weights.

        :param network: the reachability network, just trained
        :param force: re-embed now, whatever the count
        """
        self._intervals_since_refresh += 1
        if not force and self._intervals_since_refresh < self.refresh_every:
            return
        self._intervals_since_refresh = 0
        with th.no_grad():
            for start in range(0, self.size, self.refresh_batch):
                rows = slice(start, min(start + self.refresh_batch, self.size))
                embeddings = network.embedding(th.as_tensor(self.frames[rows], dtype=th.float32) / 255.0)
                self._projection[rows] = network.memory_side(embeddings).numpy()

    def _allocate(self, frame_shape: tuple[int, ...], projection_dim: int) -> None:
        self.frames = np.zeros((self.capacity, *frame_shape), dtype=np.uint8)
        self._projection = np.zeros((self.capacity, projection_dim), dtype=np.float32)
        self.counts, self.size = np.zeros(self.capacity, dtype=np.int64), 0

    def get_state(self) -> dict[str, Any]:
        """:return: the landmarks' frames and visit counts (their projections are recomputed on load)"""
        if self.frames is None:
            return {}
        return {"frames": self.frames[: self.size].copy(), "counts": self.counts[: self.size].copy()}

    def set_state(self, state: dict[str, Any], network: Any) -> None:
        """:param state: a dict from :meth:`get_state`
        :param network: the reachability network (already loaded) that embeds the frames"""
        if not state:
            return
        frames, counts = np.asarray(state["frames"]), np.asarray(state["counts"], dtype=np.int64)
        if len(frames) > self.capacity:
            raise ValueError(f"the state holds {len(frames)} landmarks, more than capacity {self.capacity}")
        self._allocate(frames.shape[1:], network.memory_side.out_features)
        self.size = len(frames)
        self.frames[: self.size], self.counts[: self.size] = frames, counts
        self.refresh(network, force=True)
