"""Curiosity modules by name, so that a config file (an rl-zoo3 hyper-parameter file, a CLI flag) can pick one."""

from __future__ import annotations

from typing import Any

from gymnasium import spaces

from sb3_ar4e.curiosity.ar4e import AR4EModule
from sb3_ar4e.curiosity.base import CuriosityModule
from sb3_ar4e.curiosity.icm import ICMModule

CURIOSITY_METHODS: dict[str, type[CuriosityModule]] = {"ar4e": AR4EModule, "icm": ICMModule}


def build_curiosity_module(
    method: str,
    observation_space: spaces.Space,
    action_space: spaces.Space,
    noop_action: int | None = None,
    **module_kwargs: Any,
) -> CuriosityModule:
    """A curiosity module of the named method, built for the given spaces.

    :param method: ``"ar4e"`` or ``"icm"``
    :param observation_space: the env's image observation space
    :param action_space: the env's ``Discrete`` action space
    :param noop_action: AR4E's no-op action (MyWayHome: 3); ICM has none and ignores it
    :param module_kwargs: keyword arguments of the module's class (eta, beta, learning_rate, ...)
    :return: the module
    """
    if method not in CURIOSITY_METHODS:
        raise ValueError(f"Unknown curiosity method {method!r}: expected one of {sorted(CURIOSITY_METHODS)}")
    module_class = CURIOSITY_METHODS[method]
    if module_class is AR4EModule:
        module_kwargs = {"noop_action": noop_action, **module_kwargs}
    try:
        return module_class(observation_space, action_space, **module_kwargs)
    except TypeError as error:  # an unknown keyword: name the class and the ones it takes
        raise TypeError(f"{module_class.__name__}: {error}; see help(sb3_ar4e.{module_class.__name__})") from error
