"""How a curiosity module is saved and resumed: everything it learned and counted in one dict, written to and
read from a file."""

from __future__ import annotations

import copy
import os
import pickle
from typing import Any, Self

import torch as th

from sb3_ar4e.atomic import atomic_open


class SavedCuriosityState:
    """The save, restore and load methods of :class:`~sb3_ar4e.curiosity.base.CuriosityModule`: its class,
    config, spaces, weights, optimizer, reward statistics, update count and random generator, in one dict that
    ``torch.save`` can write. It reads the module's weights, optimizer and statistics, so it serves that class
    alone.
    """

    def get_state(self) -> dict[str, Any]:
        """Everything needed to resume: class, config, spaces, weights, optimizer and reward statistics.

        :return: a dict that ``torch.save`` can write
        """
        return {
            "class": type(self).__name__,
            "config": self.config,
            "observation_space": self.observation_space,
            "action_space": self.action_space,
            "weights": copy.deepcopy(self.state_dict()),
            "optimizer": copy.deepcopy(self.optimizer.state_dict()),
            "reward_normalizer": self.reward_normalizer.get_state() if self.reward_normalizer else None,
            "reward_center": self.reward_center.get_state() if self.reward_center else None,
            "action_frequency": self.action_frequency.get_state() if self.action_frequency else None,
            "n_updates": self.n_updates,
            "generator": self.generator.get_state() if self.generator is not None else None,
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`get_state` returned; the state must come from the same class and spaces.

        :param state: a dict from :meth:`get_state`
        """
        if state.get("class") != type(self).__name__:
            raise ValueError(f"State of a {state.get('class')} cannot be loaded into a {type(self).__name__}")
        self.load_state_dict(state["weights"])
        self.optimizer.load_state_dict(state["optimizer"])
        if self.reward_normalizer is not None and state.get("reward_normalizer"):
            self.reward_normalizer.set_state(state["reward_normalizer"])
        if self.reward_center is not None and state.get("reward_center"):
            self.reward_center.set_state(state["reward_center"])
        if self.action_frequency is not None and state.get("action_frequency"):
            self.action_frequency.set_state(state["action_frequency"])
        self.n_updates = state["n_updates"]
        if state.get("generator") is not None:
            self.generator = self.generator or th.Generator(device=self.device)
            self.generator.set_state(state["generator"])

    def save(self, path: str | os.PathLike) -> None:
        """Write :meth:`get_state` to ``path`` atomically (a temporary file, then a rename).

        :param path: destination file
        """
        with atomic_open(path, "wb") as file:
            th.save(self.get_state(), file)

    def restore(self, path: str | os.PathLike) -> None:
        """Load weights, optimizer and reward statistics saved by :meth:`save` into this module.

        :param path: a file written by :meth:`save` from a module of the same class and spaces
        """
        self.set_state(_read_state(path))

    @classmethod
    def load(cls, path: str | os.PathLike, device: th.device | str = "auto") -> Self:
        """Rebuild a saved module (weights, optimizer and reward statistics included).

        :param path: a file written by :meth:`save`
        :param device: where to put the module
        :return: the module, an instance of the class that saved it
        """
        state = _read_state(path)
        module_class = _module_classes().get(state.get("class", ""))
        if module_class is None or not issubclass(module_class, cls):
            raise ValueError(f"{path} holds a {state.get('class')!r}, not a {cls.__name__}")
        module = module_class(state["observation_space"], state["action_space"], device=device, **state["config"])
        module.set_state(state)
        return module


def _read_state(path: str | os.PathLike) -> dict[str, Any]:
    try:
        return th.load(os.fspath(path), map_location="cpu", weights_only=False)
    except (OSError, RuntimeError, EOFError, pickle.UnpicklingError) as error:
        raise ValueError(f"Cannot read a curiosity module from {path}: {error}") from error


def _module_classes() -> dict[str, type[SavedCuriosityState]]:
    classes: dict[str, type[SavedCuriosityState]] = {}
    stack: list[type[SavedCuriosityState]] = [SavedCuriosityState]
    while stack:
        for sub in stack.pop().__subclasses__():
            classes[sub.__name__] = sub
            stack.append(sub)
    return classes
