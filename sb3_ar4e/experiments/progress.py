"""Training progress: a rich progress bar with steps/s and recent success on a terminal, log lines otherwise."""

from __future__ import annotations

import contextlib
import datetime
import os
import sys
import warnings
from collections.abc import Callable, Iterator
from typing import TextIO

from stable_baselines3.common.callbacks import BaseCallback, ProgressBarCallback

from sb3_ar4e.experiments.episodes import EpisodeLogCallback

PROGRESS_MODES: tuple[str, ...] = ("auto", "bar", "lines", "none")


def write_or_go_quiet(line: str, stream: TextIO | None = None) -> None:
    """Print a progress line; if the reader went away (``train ... | head``), send stdout to /dev/null and go
    on training: a closed pipe must not kill a run (the CLI's own messages would hit it next).

    :param line: the line
    :param stream: where to write (default stdout)
    """
    try:
        print(line, file=stream or sys.stdout, flush=True)
    except BrokenPipeError:
        if stream is None or stream is sys.stdout:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())  # Python flushes stdout again at exit
            os.close(devnull)


def final_step(model: object, num_timesteps: int, total_timesteps: int) -> int:
    """The step a run will end at: on-policy algorithms collect whole rollouts, so a budget that is not a
    multiple of ``n_steps * n_envs`` is rounded up to the next one (a progress total of 2,000 would end at 2,080).

    :param model: the algorithm (its ``n_steps`` and env's ``num_envs`` give the rollout size)
    :param num_timesteps: the step training starts from
    :param total_timesteps: the run's total step budget
    """
    env = getattr(model, "env", None)
    rollout = int(getattr(model, "n_steps", 1)) * int(getattr(env, "num_envs", 1))
    left = max(0, total_timesteps - num_timesteps)
    return num_timesteps + -(-left // rollout) * rollout


def progress_text(episode_log: EpisodeLogCallback) -> str:
    """``success 12% (last 40 ep) | return 0.11``, or ``no episode yet``.

    :param episode_log: the run's episode log
    """
    if not episode_log.recent:
        return "no episode yet"
    return (
        f"success {episode_log.success_ratio():.0%} (last {len(episode_log.recent)} ep) | "
        f"return {episode_log.mean_return():.3f}"
    )


def short_progress_text(episode_log: EpisodeLogCallback) -> str:
    """``success 12% of 40 ep``: what fits beside a progress bar (its rate column shows the steps/s).

    :param episode_log: the run's episode log
    """
    if not episode_log.recent:
        return "no episode yet"
    return f"success {episode_log.success_ratio():.0%} of {len(episode_log.recent)} ep"


class TrainingProgressBar(ProgressBarCallback):
    """SB3's tqdm/rich progress bar, counting the run's total steps (a resumed run starts where it was), with
    steps/s and the recent success ratio and return.

    :param episode_log: the run's episode log
    :param total_timesteps: the run's total step budget
    :param refresh_steps: env steps between two updates of the description
    """

    def __init__(self, episode_log: EpisodeLogCallback, total_timesteps: int, refresh_steps: int = 500) -> None:
        super().__init__()
        self.episode_log, self.total_timesteps, self.refresh_steps = episode_log, total_timesteps, refresh_steps
        self._last_refresh = 0

    def _on_training_start(self) -> None:
        from tqdm import TqdmExperimentalWarning
        from tqdm.rich import tqdm

        total = final_step(self.model, self.num_timesteps, self.total_timesteps)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TqdmExperimentalWarning)
            self.pbar = tqdm(total=total, initial=self.num_timesteps, unit="step", desc="no episode yet")

    def _on_step(self) -> bool:
        self.pbar.update(self.training_env.num_envs)
        if self.num_timesteps - self._last_refresh >= self.refresh_steps:
            self._last_refresh = self.num_timesteps
            self.pbar.set_description(short_progress_text(self.episode_log))
        return True


class ProgressLogLines(BaseCallback):
    """One plain line every ``interval`` env steps, for logs and pipes where a progress bar would be noise.

    :param episode_log: the run's episode log
    :param total_timesteps: the run's total step budget
    :param interval: env steps between two lines (default: 5% of the budget, at most 10,000)
    :param stream: where to write (default stdout)
    """

    def __init__(
        self,
        episode_log: EpisodeLogCallback,
        total_timesteps: int,
        interval: int | None = None,
        stream: TextIO | None = None,
    ) -> None:
        super().__init__()
        self.episode_log, self.total_timesteps = episode_log, total_timesteps
        self.interval = interval or min(max(1, total_timesteps // 20), 10_000)
        self.stream = stream
        self._next = 0
        self._last_line_step: int | None = None

    def _on_training_start(self) -> None:
        self._next = (self.num_timesteps // self.interval + 1) * self.interval
        self.total_timesteps = final_step(self.model, self.num_timesteps, self.total_timesteps)

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next = (self.num_timesteps // self.interval + 1) * self.interval
            self.write_line()
        return True

    def _on_training_end(self) -> None:
        if self._last_line_step != self.num_timesteps:
            self.write_line()

    def write_line(self) -> None:
        """Write the current progress line."""
        self._last_line_step = self.num_timesteps
        rate = self.episode_log.steps_per_second()
        left = max(0, self.total_timesteps - self.num_timesteps)
        eta = str(datetime.timedelta(seconds=round(left / rate))) if rate > 0 else "?"
        percent = self.num_timesteps / self.total_timesteps if self.total_timesteps else 1.0
        line = (
            f"step {self.num_timesteps}/{self.total_timesteps} ({percent:.0%}) | {rate:.0f} steps/s | "
            f"{self.episode_log.n_episodes} episodes | {progress_text(self.episode_log)} | ETA {eta}"
        )
        write_or_go_quiet(line, self.stream)


def make_progress_callback(mode: str, episode_log: EpisodeLogCallback, total_timesteps: int) -> BaseCallback | None:
    """The progress display of a run.

    :param mode: ``"auto"`` (a bar on a terminal, lines otherwise), ``"bar"``, ``"lines"`` or ``"none"``
    :param episode_log: the run's episode log
    :param total_timesteps: the run's total step budget
    :return: the callback, or None for ``"none"``
    """
    if mode not in PROGRESS_MODES:
        raise ValueError(f"unknown progress mode {mode!r}; valid: {', '.join(PROGRESS_MODES)}")
    if mode == "auto":
        mode = "bar" if sys.stdout.isatty() else "lines"
    if mode == "bar":
        return TrainingProgressBar(episode_log, total_timesteps)
    if mode == "lines":
        return ProgressLogLines(episode_log, total_timesteps)
    return None


@contextlib.contextmanager
def episode_progress(
    mode: str, n_episodes: int, stream: TextIO | None = None
) -> Iterator[Callable[[int, int, int], None] | None]:
    """Progress of an evaluation, episode by episode: yields the ``on_episode`` function of
    :func:`~sb3_ar4e.experiments.evaluate.evaluate` (None for ``"none"``).

    :param mode: ``"auto"`` (a bar on a terminal, lines otherwise), ``"bar"``, ``"lines"`` or ``"none"``
    :param n_episodes: episodes the evaluation runs
    :param stream: where lines go (default stdout)
    """
    if mode not in PROGRESS_MODES:
        raise ValueError(f"unknown progress mode {mode!r}; valid: {', '.join(PROGRESS_MODES)}")
    if mode == "auto":
        mode = "bar" if sys.stdout.isatty() else "lines"
    if mode == "none":
        yield None
    elif mode == "bar":
        from tqdm import TqdmExperimentalWarning
        from tqdm.rich import tqdm

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", TqdmExperimentalWarning)
            bar = tqdm(total=n_episodes, unit="episode", desc="evaluating")

        def update(done: int, successes: int, total: int) -> None:
            bar.update(done - bar.n)
            bar.set_description(f"success {successes}/{done}")

        try:
            yield update
        finally:
            bar.close()
    else:
        every = max(1, n_episodes // 10)

        def write(done: int, successes: int, total: int) -> None:
            if done % every == 0 or done == total:
                write_or_go_quiet(f"episode {done}/{total} | success {successes}/{done}", stream)

        yield write
