"""rl-zoo3 integration: RecurrentA2C in the zoo's commands, hyper-parameter files for the MyWayHome ids and the
maze, and ``--optimize`` over the curiosity hyper-parameters. Needs the ``zoo`` extra: ``pip install sb3-ar4e[zoo]``.
"""

try:
    import rl_zoo3  # noqa: F401
except ImportError as error:  # the zoo is an optional extra
    raise ImportError("sb3_ar4e.zoo needs rl-zoo3: pip install 'sb3-ar4e[zoo]'") from error

from sb3_ar4e.zoo.hyperparameter_files import HYPERPARAMS_METHODS, hyperparams_path
from sb3_ar4e.zoo.registration import register_algorithms
from sb3_ar4e.zoo.tuning import CURIOSITY_SEARCH_SPACE, CuriosityExperimentManager, sample_curiosity_params

__all__ = [
    "CURIOSITY_SEARCH_SPACE",
    "HYPERPARAMS_METHODS",
    "CuriosityExperimentManager",
    "hyperparams_path",
    "register_algorithms",
    "sample_curiosity_params",
]
