"""The frames a reachability network learns from: each env's recent frames, and pairs of them labelled by how
many steps apart they lie in one episode (or, with ``moving_actions``, how many of those steps could move the
agent)."""

from __future__ import annotations

import numpy as np

from sb3_ar4e.curiosity.diagnostics import MeansSincePop


class RecentFrames:
    """A ring of each env's last ``history`` frames, numbered by episode, from which :meth:`sample_pairs` draws
    training pairs that never cross an episode's end.

    :param history: frames kept per env
    :param reachable_steps: pairs at most this many steps apart are the positives
    :param unreachable_steps: pairs at least this many steps apart are the negatives
    :param revisit_share: None, or relabel a negative pair positive where its later frame nearly repeats one
        within ``reachable_steps`` of its earlier (see :class:`~sb3_ar4e.curiosity.reachability.EpisodicReachability`)
    :param moving_actions: None (every step counts), or the actions that can move the agent: pairs are then as far
        apart as the steps between them that took one of these, so the views of a turn in place are one place
    :param moves_for: with ``moving_actions``, ``"both"`` labels: positives are at most ``reachable_steps`` moves
        apart, negatives at least ``unreachable_steps``; ``"negatives"``: positives stay at most ``reachable_steps``
        steps apart, so a pair is labelled only where steps and moves agree
    :param rng: the pair draws' generator (the owner's, so that a checkpoint's RNG state covers them)
    :param statistics: where the share of relabelled negatives goes, as ``revisits``
    """

    def __init__(
        self,
        history: int,
        reachable_steps: int,
        unreachable_steps: int,
        revisit_share: float | None,
        rng: np.random.Generator,
        statistics: MeansSincePop,
        moving_actions: tuple[int, ...] | None = None,
        moves_for: str = "both",
    ) -> None:
        self.history, self.reachable_steps, self.unreachable_steps = history, reachable_steps, unreachable_steps
        self.revisit_share, self._rng, self._statistics = revisit_share, rng, statistics
        self.moving_actions = None if moving_actions is None else np.asarray(moving_actions, dtype=np.int64)
        self.moves_for = moves_for
        self._frames: np.ndarray | None = None  # (n_envs, history, C, H, W) uint8, a ring per env
        self._episode: np.ndarray | None = None  # (n_envs, history) episode number of each slot, -1 empty
        self._moves: np.ndarray | None = None  # (n_envs, history) moving steps from the episode's start
        self._written = np.zeros(0, dtype=np.int64)  # frames written per env so far
        self._episode_number = np.zeros(0, dtype=np.int64)
        self._moves_so_far = np.zeros(0, dtype=np.int64)  # per env, in its current episode

    def record(self, frames: np.ndarray, actions: np.ndarray | None = None) -> None:
        """Append each env's frame to its ring.

        :param frames: one frame per env, (n_envs, C, H, W) uint8
        :param actions: the actions that led to them, (n_envs,) (needed with ``moving_actions``)
        """
        n_envs = len(frames)
        if self._frames is None or len(self._frames) != n_envs:
            self._frames = np.zeros((n_envs, self.history, *frames.shape[1:]), dtype=np.uint8)
            self._episode = np.full((n_envs, self.history), -1, dtype=np.int64)
            self._moves = np.zeros((n_envs, self.history), dtype=np.int64)
            self._written = np.zeros(n_envs, dtype=np.int64)
            self._episode_number = np.zeros(n_envs, dtype=np.int64)
            self._moves_so_far = np.zeros(n_envs, dtype=np.int64)
        if self.moving_actions is not None and actions is None:
            raise ValueError(
                "moving_actions counts the steps that took a moving action: pass each step's actions "
                "(EpisodicReachability.codes(..., actions=...))"
            )
        slots = self._written % self.history
        rows = np.arange(n_envs)
        self._frames[rows, slots] = frames
        self._episode[rows, slots] = self._episode_number
        if self.moving_actions is not None:  # without them a pair's distance is its gap in steps: nothing to count
            self._moves_so_far += np.isin(np.asarray(actions).reshape(n_envs), self.moving_actions)
            self._moves[rows, slots] = self._moves_so_far
        self._written += 1

    def end_episodes(self, rows: np.ndarray) -> None:
        """Frames recorded from now on belong to these envs' next episodes.

        :param rows: indices of the envs whose episode ended
        """
        if len(self._episode_number):
            self._episode_number[rows] += 1
            self._moves_so_far[rows] = 0

    def sample_pairs(self, count: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """Pairs of recent frames from one env and episode: half at most ``reachable_steps`` apart (label 1),
        half at least ``unreachable_steps`` apart (label 0, or 1 where ``revisit_share`` finds a revisit), in a
        random order within each pair. With ``moving_actions`` the distance counts only the steps that took one
        of them (the negatives' only, with ``moves_for="negatives"``), and positives counted in moves are drawn
        from any gap the history holds.

        :param count: pairs wanted
        :return: (first frames, second frames, labels), or None while no env has a long enough episode
        """
        if self._frames is None:
            return None
        n_envs = len(self._frames)
        every_step = self.moving_actions is None
        positives_in_moves = not every_step and self.moves_for == "both"
        # a pair within reach by moves may lie any number of steps apart; most such draws are too far, so draw more
        positive_high = self.history - 1 if positives_in_moves else self.reachable_steps
        candidates = 8 if every_step else 32
        firsts, seconds, labels = [], [], []
        for label, low, high in ((1, 1, positive_high), (0, self.unreachable_steps, self.history - 1)):
            # draw more candidates than needed, keep those inside one episode's recorded frames
            envs = self._rng.integers(n_envs, size=candidates * count)
            newest = self._written[envs] - 1
            # gaps and ends within the frames recorded so far: the same draws once the ring is full, and pairs
            # from a short history (a run's start, a resume) instead of candidates that all fall outside it
            recorded = np.clip(self._written[envs], 1, self.history)
            gaps = self._rng.integers(low, np.maximum(low, np.minimum(high, recorded - 1)) + 1)
            ends = newest - self._rng.integers(0, recorded)
            starts = ends - gaps
            valid = starts > newest - recorded  # the start inside the recorded frames too (the ends are)
            envs, starts, ends = envs[valid], starts[valid], ends[valid]
            keep = self._episode[envs, starts % self.history] == self._episode[envs, ends % self.history]
            if (label == 0 and not every_step) or positives_in_moves:
                moves = self._moves[envs, ends % self.history] - self._moves[envs, starts % self.history]
                keep &= moves <= self.reachable_steps if label else moves >= self.unreachable_steps
            envs, starts, ends = envs[keep][: count // 2], starts[keep][: count // 2], ends[keep][: count // 2]
            if len(envs) == 0:
                return None
            pair_labels = np.full(len(envs), float(label), dtype=np.float32)
            if label == 0 and self.revisit_share is not None:
                revisits = self._revisits(envs, starts, ends)
                pair_labels[revisits] = 1.0
                self._statistics.add("revisits", float(revisits.mean()))
            flip = self._rng.random(len(envs)) < 0.5
            first, second = np.where(flip, ends, starts), np.where(flip, starts, ends)
            firsts.append(self._frames[envs, first % self.history])
            seconds.append(self._frames[envs, second % self.history])
            labels.append(pair_labels)
        return np.concatenate(firsts), np.concatenate(seconds), np.concatenate(labels)

    def _revisits(self, envs: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Which pairs' later frame nearly repeats a frame of the same episode within ``reachable_steps`` of their
        earlier one (see ``revisit_share``)."""
        oldest = self._written[envs] - np.clip(self._written[envs], 1, self.history)
        episode = self._episode[envs, starts % self.history]
        later = self._frames[envs, ends % self.history].astype(np.float32) / 255.0

        def difference(steps: np.ndarray) -> np.ndarray:
            frames = self._frames[envs, steps % self.history].astype(np.float32) / 255.0
            return ((frames - later) ** 2).reshape(len(envs), -1).mean(axis=1)

        closest = np.full(len(envs), np.inf)
        for offset in range(-self.reachable_steps, self.reachable_steps + 1):
            near = starts + offset
            inside = (near >= oldest) & (self._episode[envs, near % self.history] == episode)
            closest = np.where(inside, np.minimum(closest, difference(near)), closest)
        return closest < self.revisit_share * np.median(difference(starts))
