"""The zoo's ``--optimize`` over the curiosity hyper-parameters: a sampler of ours, the zoo's pruner.

The zoo's samplers return the algorithm's keyword arguments, but the curiosity hyper-parameters are keyword
arguments of the ``vec_env_wrapper`` entry. :class:`CuriosityExperimentManager` therefore rebuilds that entry
for each trial with the sampled values; the rest of the trial (evaluation, pruning, report) is the zoo's.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import optuna
from rl_zoo3.exp_manager import ExperimentManager
from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER
from rl_zoo3.utils import get_class_by_name, get_wrapper_class

from sb3_ar4e.wrapper import AR4ERewardWrapper

#: What each trial draws, with the defaults of the shipped files inside each range: ``("log", low, high)`` a
#: log-uniform float, ``("float", low, high)`` a uniform float, a list a categorical choice. ``beta`` weighs
#: the forward loss against the inverse loss; the last two are the reward remedies of docs/results.md.
CURIOSITY_SEARCH_SPACE: dict[str, tuple[str, float, float] | list[Any]] = {
    "eta": ("log", 1e-3, 1e-1),
    "beta": ("float", 0.1, 0.8),
    "learning_rate": ("log", 1e-4, 3e-3),
    "normalize_reward": [None, "return", "action", "balanced"],
    "episodic_novelty": [None, "frame", "phi"],
}
#: Entries of :data:`CURIOSITY_SEARCH_SPACE` that are the wrapper's keyword arguments; the others are the module's.
WRAPPER_PARAMETERS = frozenset({"episodic_novelty"})


def sample_curiosity_params(trial: optuna.Trial) -> tuple[dict[str, Any], dict[str, Any]]:
    """Draw one point of :data:`CURIOSITY_SEARCH_SPACE`; the trial records each value under its name.

    :param trial: the Optuna trial
    :return: (the module's keyword arguments, the wrapper's keyword arguments)
    """
    module_kwargs: dict[str, Any] = {}
    wrapper_kwargs: dict[str, Any] = {}
    for name, space in CURIOSITY_SEARCH_SPACE.items():
        if isinstance(space, list):
            value = trial.suggest_categorical(name, space)
        else:
            kind, low, high = space
            value = trial.suggest_float(name, low, high, log=kind == "log")
        (wrapper_kwargs if name in WRAPPER_PARAMETERS else module_kwargs)[name] = value
    return module_kwargs, wrapper_kwargs


def with_curiosity_params(
    vec_env_wrapper: Any, module_kwargs: dict[str, Any], wrapper_kwargs: dict[str, Any]
) -> list[Any]:
    """A ``vec_env_wrapper`` entry of a hyper-parameter file with new values for its AR4ERewardWrapper.

    :param vec_env_wrapper: the entry: a wrapper name, a ``{name: kwargs}`` dict, or a list of them
    :param module_kwargs: values that replace those of the wrapper's ``module_kwargs``
    :param wrapper_kwargs: values that replace the wrapper's own keyword arguments
    :return: the new entry, as a list; the given one is left as it was
    """
    entries = copy.deepcopy(vec_env_wrapper if isinstance(vec_env_wrapper, list) else [vec_env_wrapper])
    for index, entry in enumerate(entries):
        name, kwargs = next(iter(entry.items())) if isinstance(entry, dict) else (entry, {})
        wrapper_class = get_class_by_name(name) if isinstance(name, str) else name
        if isinstance(wrapper_class, type) and issubclass(wrapper_class, AR4ERewardWrapper):
            module = {**(kwargs.get("module_kwargs") or {}), **module_kwargs}
            entries[index] = {name: {**kwargs, **wrapper_kwargs, "module_kwargs": module}}
            return entries
    raise ValueError(
        "--optimize with sb3_ar4e.zoo tunes the curiosity hyper-parameters, but this hyper-parameter entry's "
        f"vec_env_wrapper has no sb3_ar4e.AR4ERewardWrapper: {vec_env_wrapper!r}"
    )


@contextmanager
def _algorithm_sampler(algo: str, sampler: Callable[..., dict[str, Any]] | None) -> Iterator[None]:
    """Let the zoo's objective draw the algorithm's values with ``sampler`` (None: keep the file's values)."""
    previous = HYPERPARAMS_SAMPLER.get(algo)
    HYPERPARAMS_SAMPLER[algo] = sampler or (lambda *args: {})
    try:
        yield
    finally:
        if previous is None:
            del HYPERPARAMS_SAMPLER[algo]
        else:
            HYPERPARAMS_SAMPLER[algo] = previous


class CuriosityExperimentManager(ExperimentManager):
    """The zoo's ExperimentManager, whose ``--optimize`` draws the curiosity hyper-parameters of each trial
    with :func:`sample_curiosity_params` and keeps the algorithm's values from the hyper-parameter file;
    training without ``--optimize`` is the zoo's own. Trials are pruned by the zoo's ``--pruner`` on the
    evaluation return, which Monitor takes inside the wrapper: the extrinsic return.

    :param args: rl-zoo3's ExperimentManager arguments
    :param tune_algorithm: also draw the algorithm's values, with the zoo's own sampler for it
    :param kwargs: rl-zoo3's ExperimentManager keyword arguments
    """

    def __init__(self, *args: Any, tune_algorithm: bool = False, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.tune_algorithm = tune_algorithm
        self._vec_env_wrapper_entry: Any = None

    def _preprocess_hyperparams(self, hyperparams: dict[str, Any]) -> tuple[dict[str, Any], Any, Any, Any]:
        self._vec_env_wrapper_entry = copy.deepcopy(hyperparams.get("vec_env_wrapper"))
        return super()._preprocess_hyperparams(hyperparams)

    def hyperparameters_optimization(self) -> None:
        with_curiosity_params(self._vec_env_wrapper_entry, {}, {})  # fails before the first trial
        if self.tune_algorithm and self.algo not in HYPERPARAMS_SAMPLER:
            raise ValueError(f"rl-zoo3 has no sampler for {self.algo}: tune its curiosity only (--tune curiosity)")
        super().hyperparameters_optimization()

    def objective(self, trial: optuna.Trial) -> float:
        entry = with_curiosity_params(self._vec_env_wrapper_entry, *sample_curiosity_params(trial))
        self.vec_env_wrapper = get_wrapper_class({"vec_env_wrapper": entry}, "vec_env_wrapper")
        sampler = HYPERPARAMS_SAMPLER.get(self.algo) if self.tune_algorithm else None
        with _algorithm_sampler(self.algo, sampler):
            return super().objective(trial)
