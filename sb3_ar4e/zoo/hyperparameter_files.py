"""The hyper-parameter files shipped for the zoo: one per curiosity method and algorithm."""

from __future__ import annotations

from pathlib import Path

from sb3_ar4e.experiments.fields import METHODS

#: ``hyperparams/<method>/<algo>.yml``: AR4E, the ICM baseline, or no curiosity (the paper's A3C row), as in ``train``.
HYPERPARAMS_METHODS: tuple[str, ...] = METHODS
HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"


def hyperparams_path(algo: str, method: str = "ar4e") -> Path:
    """The shipped hyper-parameter file of an algorithm with a curiosity method, for the zoo's ``--conf-file``.

    :param algo: the zoo's algorithm name: ``a2c``, ``ppo`` or ``recurrent_a2c``
    :param method: ``"ar4e"``, ``"icm"`` or ``"none"``
    :return: the file's path
    """
    if method not in HYPERPARAMS_METHODS:
        raise ValueError(f"method must be one of {list(HYPERPARAMS_METHODS)}, got {method!r}")
    path = HYPERPARAMS_DIR / method / f"{algo}.yml"
    if not path.is_file():
        shipped = sorted(p.stem for p in (HYPERPARAMS_DIR / method).glob("*.yml"))
        raise ValueError(f"sb3-ar4e ships no hyper-parameters for algo {algo!r}; it has {shipped}")
    return path
