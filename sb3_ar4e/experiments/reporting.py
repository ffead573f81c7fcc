"""Reports of a run's progress to outside code (a Ray Tune trial, a notebook), once per rollout or less often."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from sb3_ar4e.experiments.episodes import EpisodeLogCallback


@dataclass(frozen=True)
class TrainingReport:
    """A run's state at a rollout end. Ratios and returns are over the recent episodes (``stats_window``).

    :param steps: env steps so far
    :param episodes: episodes finished so far
    :param extrinsic_return: mean extrinsic return (NaN before the first episode)
    :param success_ratio: fraction of episodes that reached the armour (NaN before the first episode)
    :param intrinsic_return: mean intrinsic return (0 without curiosity)
    :param steps_per_second: env steps per wall second in this process
    :param elapsed_s: wall seconds of training, earlier processes of a resumed run included
    """

    steps: int
    episodes: int
    extrinsic_return: float
    success_ratio: float
    intrinsic_return: float
    steps_per_second: float
    elapsed_s: float

    @classmethod
    def from_log(cls, episode_log: EpisodeLogCallback) -> TrainingReport:
        """:param episode_log: the run's episode log
        :return: the report of its current state"""
        return cls(
            steps=episode_log.num_timesteps,
            episodes=episode_log.n_episodes,
            extrinsic_return=episode_log.mean_return(),
            success_ratio=episode_log.success_ratio(),
            intrinsic_return=episode_log.mean_intrinsic_return(),
            steps_per_second=episode_log.steps_per_second(),
            elapsed_s=episode_log.elapsed,
        )

    def to_dict(self) -> dict[str, Any]:
        """:return: the fields as a dict (what ``ray.tune.report`` takes)"""
        return asdict(self)


#: A report function; returning False stops training (after a final checkpoint).
ReportFn = Callable[[TrainingReport], "bool | None"]


class ReportCallback(BaseCallback):
    """Calls ``report`` with a :class:`TrainingReport` at rollout ends, at most once per ``interval`` steps,
    and at the end of training; stops training when ``report`` returns False.

    :param report: the function to call
    :param episode_log: the run's episode log, the source of the figures
    :param interval: minimum env steps between two reports (0: every rollout)
    """

    def __init__(self, report: ReportFn, episode_log: EpisodeLogCallback, interval: int = 0) -> None:
        super().__init__()
        self.report, self.episode_log, self.interval = report, episode_log, interval
        self._last_step: int | None = None
        self._stop = False

    def _on_step(self) -> bool:
        return not self._stop

    def _send(self) -> None:
        self._last_step = self.num_timesteps
        if self.report(TrainingReport.from_log(self.episode_log)) is False:
            self._stop = True

    def _on_rollout_end(self) -> None:
        if self._last_step is None or self.num_timesteps - self._last_step >= self.interval:
            self._send()

    def _on_training_end(self) -> None:
        if self._last_step != self.num_timesteps:
            self._send()
