"""The per-episode CSV and the positions file of a run, written by a callback and read back for plots."""

from __future__ import annotations

import os
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from sb3_ar4e.envs import action_names

EPISODE_COLUMNS: tuple[str, ...] = (
    "step",
    "extrinsic_return",
    "length",
    "success",
    "intrinsic_return",
    "env",
    "time_s",
)
POSITION_COLUMNS: tuple[str, ...] = ("step", "env", "x", "y")


@dataclass(frozen=True)
class EpisodeRecord:
    """One finished training episode.

    :param step: the agent's total env steps when it ended
    :param extrinsic_return: the env's return (Monitor inside the curiosity wrapper: no r_i in it)
    :param length: agent steps
    :param success: reached the armour
    :param intrinsic_return: the episode's sum of r_i (0 without curiosity)
    """

    step: int
    extrinsic_return: float
    length: int
    success: bool
    intrinsic_return: float


class EpisodeLogCallback(BaseCallback):
    """Appends a CSV row per finished episode and the envs' positions every ``position_interval`` steps, and
    keeps the recent episodes and the step rate for progress displays and reports.

    An episode's row is written at the end of the rollout it ended in (when a wrapper that defers r_i has
    written its intrinsic return). Files are opened for appending and flushed at each rollout end; a resumed
    run first cuts them back to the sizes its checkpoint recorded (:meth:`truncate`), so no episode is counted twice.

    :param episodes_path: the per-episode CSV
    :param positions_path: the positions CSV
    :param position_interval: vec-env steps between two position samples
    :param window: episodes kept for :meth:`success_ratio` and :meth:`mean_return`
    :param elapsed_offset: wall seconds the run had already trained before this process (resume)
    """

    def __init__(
        self,
        episodes_path: str | os.PathLike,
        positions_path: str | os.PathLike,
        position_interval: int = 4,
        window: int = 100,
        elapsed_offset: float = 0.0,
    ) -> None:
        super().__init__()
        self.episodes_path, self.positions_path = Path(episodes_path), Path(positions_path)
        self.position_interval = position_interval
        self.recent: deque[EpisodeRecord] = deque(maxlen=window)
        self.n_episodes = 0
        self.elapsed_offset = elapsed_offset
        self.start_time = time.monotonic()
        self.start_step = 0
        self._episodes_file: IO[str] | None = None
        self._positions_file: IO[str] | None = None
        #: (step, env, info, elapsed) of the episodes that ended in this rollout: written at its end
        self._ended: list[tuple[int, int, dict[str, Any], float]] = []

    @staticmethod
    def truncate(path: str | os.PathLike, size: int) -> None:
        """Cut a log file back to ``size`` bytes (the rows after a checkpoint belong to lost steps).

        :param path: the file; a missing file is left missing
        :param size: the size a checkpoint recorded
        """
        if os.path.exists(path) and os.path.getsize(path) > size:
            os.truncate(path, size)

    def _open(self, path: Path, columns: tuple[str, ...]) -> IO[str]:
        file = path.open("a", newline="")
        if file.tell() == 0:
            file.write(",".join(columns) + "\n")
        return file

    def _on_training_start(self) -> None:
        for record in read_episodes_records(self.episodes_path, last=self.recent.maxlen):
            self.recent.append(record)
        self.n_episodes = count_rows(self.episodes_path)
        self._episodes_file = self._open(self.episodes_path, EPISODE_COLUMNS)
        self._positions_file = self._open(self.positions_path, POSITION_COLUMNS)
        self.start_time, self.start_step = time.monotonic(), self.num_timesteps

    @property
    def elapsed(self) -> float:
        """Wall seconds of training over the run's life (earlier processes included)."""
        return self.elapsed_offset + time.monotonic() - self.start_time

    def steps_per_second(self) -> float:
        """Env steps per wall second since this process started training."""
        seconds = time.monotonic() - self.start_time
        return (self.num_timesteps - self.start_step) / seconds if seconds > 0 else 0.0

    def success_ratio(self) -> float:
        """Fraction of the recent episodes that reached the armour (NaN before the first episode)."""
        return float(np.mean([r.success for r in self.recent])) if self.recent else float("nan")

    def mean_return(self) -> float:
        """Mean extrinsic return of the recent episodes (NaN before the first episode)."""
        return float(np.mean([r.extrinsic_return for r in self.recent])) if self.recent else float("nan")

    def mean_intrinsic_return(self) -> float:
        """Mean intrinsic return of the recent episodes (NaN before the first episode)."""
        return float(np.mean([r.intrinsic_return for r in self.recent])) if self.recent else float("nan")

    def _on_step(self) -> bool:
        assert self._episodes_file is not None and self._positions_file is not None
        infos, dones = self.locals["infos"], self.locals["dones"]
        for env_index in np.flatnonzero(dones):
            if "episode" in infos[env_index]:  # a done without Monitor's episode summary is no true episode end
                self._ended.append((self.num_timesteps, int(env_index), infos[env_index], self.elapsed))
        if self.n_calls % self.position_interval == 0:
            for env_index, info in enumerate(infos):
                if "position" in info:
                    x, y = info["position"]
                    self._positions_file.write(f"{self.num_timesteps},{env_index},{x:.0f},{y:.0f}\n")
        return True

    def _write_ended(self) -> None:
        """Write the episodes that ended since the last call: at the rollout's end, when a wrapper that defers
        r_i (AR4ECallback's ``train_in_background``) has written their intrinsic returns."""
        assert self._episodes_file is not None
        for step, env_index, info, elapsed in self._ended:
            episode = info["episode"]
            record = EpisodeRecord(
                step=step,
                extrinsic_return=float(episode["r"]),
                length=int(episode["l"]),
                success=bool(episode.get("success", info.get("success", False))),
                intrinsic_return=float(info.get("intrinsic_return", 0.0)),
            )
            self.recent.append(record)
            self.n_episodes += 1
            self._episodes_file.write(
                f"{record.step},{record.extrinsic_return:.6g},{record.length},{int(record.success)},"
                f"{record.intrinsic_return:.6g},{env_index},{elapsed:.1f}\n"
            )
        self._ended = []

    def flush(self) -> tuple[int, int]:
        """Write the episodes that ended, and flush both files.

        :return: their sizes in bytes (what a checkpoint records)
        """
        if self._episodes_file is not None and not self._episodes_file.closed:
            self._write_ended()
        sizes = []
        for file, path in ((self._episodes_file, self.episodes_path), (self._positions_file, self.positions_path)):
            if file is not None and not file.closed:
                file.flush()
            sizes.append(path.stat().st_size if path.exists() else 0)
        return sizes[0], sizes[1]

    def _on_rollout_end(self) -> None:
        self.flush()
        if self.recent:
            self.logger.record("rollout/success_rate", self.success_ratio())
            self.logger.record("rollout/intrinsic_return_mean", self.mean_intrinsic_return())
        for name, share in self.action_shares().items():
            self.logger.record(f"rollout/action_share/{name}", share)

    def action_shares(self) -> dict[str, float]:
        """Fraction of the last rollout's steps that took each discrete action, by action name where the env
        has names (an agent that only turns shows here long before its success ratio says anything).

        :return: name -> share; empty for a non-discrete action space
        """
        actions = getattr(getattr(self.model, "rollout_buffer", None), "actions", None)
        if actions is None or not hasattr(self.training_env.action_space, "n"):
            return {}
        names = action_names(self.training_env)
        counts = np.bincount(np.asarray(actions, dtype=np.int64).ravel(), minlength=len(names))
        return {name: float(count / max(1, counts.sum())) for name, count in zip(names, counts, strict=True)}

    def _on_training_end(self) -> None:
        self.close()

    def close(self) -> None:
        """Flush and close both files (safe to call twice)."""
        self.flush()
        for file in (self._episodes_file, self._positions_file):
            if file is not None:
                file.close()


def count_rows(path: str | os.PathLike) -> int:
    """Complete data rows of a CSV with a header.

    :param path: the CSV
    :return: the count (0 for a missing file)
    """
    if not os.path.exists(path):
        return 0
    with open(path, "rb") as file:
        return max(0, file.read().count(b"\n") - 1)


def read_csv_columns(path: str | os.PathLike, columns: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Numeric columns of a log CSV, leaving out a torn last row (a run killed mid-write).

    :param path: the CSV
    :param columns: the columns to read
    :return: column -> float64 array (empty arrays for a missing or empty file)
    """
    empty = {name: np.zeros(0) for name in columns}
    if not os.path.exists(path):
        return empty
    text = Path(path).read_bytes().decode()
    lines = text[: text.rfind("\n") + 1].splitlines()  # a row without its newline was never finished
    if len(lines) < 2:
        return empty
    header = lines[0].split(",")
    missing = [name for name in columns if name not in header]
    if missing:
        raise ValueError(f"{path} has no column(s) {', '.join(missing)}; its header is {lines[0]!r}")
    data = np.loadtxt(lines[1:], delimiter=",", ndmin=2, usecols=[header.index(name) for name in columns])
    return {name: data[:, i] for i, name in enumerate(columns)}


def read_episodes(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """A run's per-episode CSV as arrays (``step``, ``extrinsic_return``, ``length``, ``success``, ...).

    :param path: the CSV (``RunPaths.episodes``)
    """
    return read_csv_columns(path, EPISODE_COLUMNS[:5])


def read_episodes_records(path: str | os.PathLike, last: int | None = None) -> list[EpisodeRecord]:
    """The last ``last`` episodes of a run's CSV as records.

    :param path: the CSV
    :param last: how many (None: all)
    """
    data = read_episodes(path)
    n = len(data["step"])
    start = 0 if last is None else max(0, n - last)
    return [
        EpisodeRecord(int(s), float(r), int(length), bool(ok), float(ri))
        for s, r, length, ok, ri in zip(*(data[c][start:] for c in EPISODE_COLUMNS[:5]), strict=True)
    ]


def read_positions(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """A run's sampled positions (``step``, ``env``, ``x``, ``y``) as arrays.

    :param path: the CSV (``RunPaths.positions``)
    """
    return read_csv_columns(path, POSITION_COLUMNS)


def summarize_episodes(path: str | os.PathLike, last: int | None = None) -> dict[str, float]:
    """The paper's training success ratio (mean and std of the per-episode success indicator over a run's
    training episodes, Tables II and III) with the mean return and length.

    :param path: a per-episode CSV (``RunPaths.episodes``)
    :param last: only the last ``last`` episodes (None: all)
    :return: ``episodes``, ``success_ratio``, ``success_std``, ``mean_return``, ``mean_length`` (NaN when
        there is no episode)
    """
    data = read_episodes(path)
    start = 0 if last is None else max(0, len(data["step"]) - last)
    success, returns, lengths = (data[name][start:] for name in ("success", "extrinsic_return", "length"))
    if not len(success):
        nan = float("nan")
        return {"episodes": 0, "success_ratio": nan, "success_std": nan, "mean_return": nan, "mean_length": nan}
    return {
        "episodes": len(success),
        "success_ratio": float(success.mean()),
        "success_std": float(success.std()),
        "mean_return": float(returns.mean()),
        "mean_length": float(lengths.mean()),
    }
