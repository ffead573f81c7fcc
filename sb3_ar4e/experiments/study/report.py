"""The report of a study, at its end or on demand (while it runs, too): Fig. 6-style curves with one column
per setting and a band over seeds (``plot``'s pictures), the success tables, and the state of every trial."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from sb3_ar4e.atomic import write_atomic
from sb3_ar4e.experiments.labels import distinguishing_labels
from sb3_ar4e.experiments.plotting import plot_runs
from sb3_ar4e.experiments.run_dir import RunDirError, RunPaths, read_run_config
from sb3_ar4e.experiments.study.runner import TrialOutcome, read_outcomes
from sb3_ar4e.experiments.study.spec import StudyPaths, read_spec
from sb3_ar4e.experiments.study.tables import RunRow, cell_rows, read_run_row, runs_csv, success_csv, success_markdown


@dataclass
class StudyReport:
    """What :func:`write_report` wrote and found.

    :param files: the files written
    :param runs: the rows of the runs with a run directory
    :param trials: run name -> ``finished``, ``error: <message>``, ``running or stopped`` or ``not started``
    """

    files: list[Path]
    runs: list[RunRow]
    trials: dict[str, str]


def trial_state(row: RunRow | None, outcome: TrialOutcome | None) -> str:
    """A trial's state from its run directory, and from Tune's outcome when the last ``study`` call saved one.

    :param row: the run's row (None: no run directory yet)
    :param outcome: Tune's outcome of the trial, or None
    """
    if outcome is not None and outcome.status == "error":
        return f"error: {(outcome.error or '').splitlines()[-1] if outcome.error else 'unknown'}"
    if row is None:
        return "not started"
    return "finished" if row.steps >= row.total_timesteps else f"running or stopped ({row.steps:,} steps)"


def trials_markdown(names: Sequence[str], rows: dict[str, RunRow], states: dict[str, str]) -> str:
    """:param names: the cells' run names
    :param rows: run name -> row, for the runs with a directory
    :param states: run name -> state
    :return: a markdown table of the trials"""
    lines = ["| trial | state | steps | episodes |", "|---|---|---|---|"]
    for name in names:
        row = rows.get(name)
        steps = f"{row.steps:,} / {row.total_timesteps:,}" if row else "-"
        lines.append(f"| {name} | {states[name]} | {steps} | {row.episodes if row else '-'} |")
    return "\n".join(lines) + "\n"


def write_report(
    study_dir: str | os.PathLike, window: int | None = None, plots: Sequence[str] = ("curves",)
) -> StudyReport:
    """Write ``<study>/report/``: ``curves.png`` (plus ``arm-*``/``map-*`` pictures when asked),
    ``success.md`` (tables and trial states), ``success.csv`` (per method x setting) and ``runs.csv``
    (per run). Reads the run directories only, so it works while the study runs and without Ray.

    :param study_dir: the study folder
    :param window: episodes in the rolling success ratio (default: the study's)
    :param plots: ``plot``'s picture kinds (``curves``, ``arm``, ``map``)
    :raises StudyError: when ``study_dir`` is not a study
    """
    spec = read_spec(study_dir)
    paths = StudyPaths(Path(study_dir))
    window = window or spec.window
    names = spec.names()
    rows: dict[str, RunRow] = {}
    for name in names:
        run_dir = paths.run(name)
        if RunPaths.of(run_dir).config.is_file():
            try:
                rows[name] = read_run_row(run_dir, window)
            except (RunDirError, OSError, ValueError):
                continue  # a run directory being created right now
    outcomes = read_outcomes(study_dir)
    states = {name: trial_state(rows.get(name), outcomes.get(name)) for name in names}
    files: list[Path] = []
    if rows and plots:
        files += plot_runs([paths.run(name) for name in rows], paths.report, kinds=list(plots), window=window)
    labels = distinguishing_labels([read_run_config(paths.run(name)) for name in rows])
    for row, label in zip(rows.values(), labels, strict=True):
        row.label = label
    cells = cell_rows(list(rows.values()))
    text = f"# Study {paths.root.resolve().name}\n\n"
    text += success_markdown(cells, window) if cells else "No run has started yet.\n"
    text += "\n## Trials\n\n" + trials_markdown(names, rows, states)
    for name, content in (
        ("success.md", text),
        ("success.csv", success_csv(cells)),
        ("runs.csv", runs_csv(list(rows.values()))),
    ):
        write_atomic(paths.report / name, content)
        files.append(paths.report / name)
    return StudyReport(files, list(rows.values()), states)
