"""Studies: a methods x settings x seeds grid of :func:`~sb3_ar4e.experiments.train` runs as Ray Tune trials,
resumable trial by trial, with Fig. 6-style curves and success tables over the grid.

Ray is an optional dependency (``pip install "sb3-ar4e[study]"``): only :func:`run_study` needs it, and imports
it when called. ``python -m sb3_ar4e study`` is a thin layer over these functions.
"""

from sb3_ar4e.experiments.study.grid import build_grid, parse_seeds
from sb3_ar4e.experiments.study.report import StudyReport, write_report
from sb3_ar4e.experiments.study.runner import TrialOutcome, read_outcomes, require_ray, run_study
from sb3_ar4e.experiments.study.spec import StudyError, StudyPaths, StudySpec, default_cpus_per_trial, read_spec
from sb3_ar4e.experiments.study.tables import THRESHOLDS, steps_to_success

__all__ = [
    "THRESHOLDS",
    "StudyError",
    "StudyPaths",
    "StudyReport",
    "StudySpec",
    "TrialOutcome",
    "build_grid",
    "default_cpus_per_trial",
    "parse_seeds",
    "read_outcomes",
    "read_spec",
    "require_ray",
    "run_study",
    "steps_to_success",
    "write_report",
]
