"""AR4ECallback: trains the curiosity module of an AR4ERewardWrapper at the end of every rollout."""

from __future__ import annotations

import copy
import os
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from sb3_ar4e.curiosity import CuriosityModule
from sb3_ar4e.envs import action_names
from sb3_ar4e.transitions import Transitions
from sb3_ar4e.wrapper import AR4ERewardWrapper


def find_reward_wrapper(venv: VecEnv | None) -> AR4ERewardWrapper:
    """The AR4ERewardWrapper in a VecEnv chain (SB3 may have put VecTransposeImage or others over it).

    :param venv: the outermost VecEnv, e.g. ``model.get_env()``
    :return: the wrapper
    """
    env = venv
    while isinstance(env, VecEnvWrapper):
        if isinstance(env, AR4ERewardWrapper):
            return env
        env = env.venv
    raise ValueError(
        "AR4ECallback found no AR4ERewardWrapper in the model's env chain; "
        "build the model on AR4ERewardWrapper(venv) (e.g. A2C('CnnPolicy', AR4ERewardWrapper(venv)))"
    )


class AR4ECallback(BaseCallback):
    """Finds the :class:`~sb3_ar4e.AR4ERewardWrapper` in the model's env chain and trains its module on
    the rollout's recorded transitions at each rollout end. Logs under ``curiosity/``: the module's loss
    and its parts, inverse accuracy, mean ||phi||^2, the forward error relative to the feature change, the
    rollout's mean intrinsic and extrinsic rewards and the mean intrinsic reward of each action.

    With ``train_in_background`` the module trains on each rollout in a second thread while the next rollout
    is collected, so the engines, the policy and the module's update share both cores. The rewards then come
    from a copy of the module's weights taken at each rollout end: they lag the module by one rollout (as A3C's
    workers lag the shared weights), and the losses logged at a rollout end are those of the update on the
    rollout before. The module draws its random numbers (AR4E's a~) from a generator of its own, so a run stays
    reproducible. Call :meth:`wait_for_training` before saving the module outside this callback.

    :param n_epochs: passes over each rollout's transitions
    :param batch_size: transitions per module update; None trains on the whole rollout in one step
    :param save_path: write the module (weights, optimizer, reward statistics) there at the end of training
    :param load_path: restore the module from there at the start of training, when the file exists
    :param seed: seed of the minibatch shuffle
    :param verbose: 1 prints where the module was saved and loaded
    :param train_in_background: train the module in a second thread (see above); not with a forward model the
        policy shares (:func:`~sb3_ar4e.share_forward_model`), whose weights the policy's update writes too
    """

    def __init__(
        self,
        n_epochs: int = 1,
        batch_size: int | None = None,
        save_path: str | os.PathLike | None = None,
        load_path: str | os.PathLike | None = None,
        seed: int | None = None,
        verbose: int = 0,
        train_in_background: bool = False,
    ) -> None:
        super().__init__(verbose)
        if n_epochs < 1:
            raise ValueError(f"n_epochs must be at least 1, got {n_epochs}")
        if batch_size is not None and batch_size < 1:
            raise ValueError(f"batch_size must be None or at least 1, got {batch_size}")
        self.n_epochs, self.batch_size = n_epochs, batch_size
        self.save_path, self.load_path = save_path, load_path
        self.rng = np.random.default_rng(seed)
        self.seed, self.train_in_background = seed, train_in_background
        self.wrapper: AR4ERewardWrapper
        self._executor: ThreadPoolExecutor | None = None
        self._pending: Future[dict[str, list[float]]] | None = None
        self._finished: dict[str, list[float]] | None = None  # the parts of the last background update

    @property
    def module(self) -> CuriosityModule:
        """The curiosity module being trained."""
        return self.wrapper.module

    def _init_callback(self) -> None:
        self.wrapper = find_reward_wrapper(self.model.get_env())
        if self.train_in_background and self._executor is None:
            if {id(p) for p in self.module.parameters()} & {id(p) for p in self.model.policy.parameters()}:
                raise ValueError(
                    "train_in_background needs a module with weights of its own: this one shares its forward model "
                    "with the policy, whose update would write the same tensors at the same time"
                )
            if self.module.generator is None:
                seed = self.seed if self.seed is not None else int(th.randint(2**62, ()).item())
                self.module.generator = th.Generator(device=self.module.device).manual_seed(seed)
            self.wrapper.reward_stream.network = copy.deepcopy(self.module)
            self._executor = ThreadPoolExecutor(1, thread_name_prefix="AR4ECallback")

    def _on_training_start(self) -> None:
        if self.load_path is not None and os.path.exists(self.load_path):
            self.module.restore(self.load_path)
            if self._executor is not None:  # the rewards' copy was taken before the load
                self.wrapper.reward_stream.network.load_state_dict(self.module.state_dict())
            if self.verbose:
                print(f"AR4ECallback: loaded the curiosity module from {self.load_path}")

    def _on_step(self) -> bool:
        return True

    def _train(self, transitions: Transitions) -> dict[str, list[float]]:
        """``n_epochs`` passes of module updates over a rollout's transitions; the loss parts of each update."""
        parts: dict[str, list[float]] = {}
        for _ in range(self.n_epochs):
            for batch in transitions.minibatches(self.batch_size, self.rng):
                for name, value in self.module.train_step_on_frames(*batch).items():
                    parts.setdefault(name, []).append(value)
        return parts

    def wait_for_training(self) -> None:
        """Wait until a background update has finished (the module's weights are then safe to read or save)."""
        if self._pending is not None:
            self._finished, self._pending = self._pending.result(), None

    def _on_rollout_end(self) -> None:
        transitions = self.wrapper.pop_transitions()
        if self._executor is None:
            parts = self._train(transitions)
            n_updates = self.module.n_updates
        else:
            self.wait_for_training()
            parts, self._finished, n_updates = self._finished or {}, None, self.module.n_updates
            self.wrapper.reward_stream.network.load_state_dict(self.module.state_dict())  # next rollout's rewards
            self._pending = self._executor.submit(self._train, transitions)
        for name, values in parts.items():
            self.logger.record(f"curiosity/{name}", float(np.mean(values)))
        extrinsic, intrinsic = self.wrapper.pop_reward_means()
        self.logger.record("curiosity/extrinsic_reward_mean", extrinsic)
        self.logger.record("curiosity/intrinsic_reward_mean", intrinsic)
        self.logger.record("curiosity/n_updates", n_updates)
        names = action_names(self.wrapper)
        for name, value in zip(names, self.wrapper.pop_intrinsic_by_action(), strict=True):
            if np.isfinite(value):
                # too long for SB3's stdout table, whose truncated names would collide (TURN_LEFT, TURN_RIGHT)
                key = f"curiosity/intrinsic_reward_by_action/{name}"
                self.logger.record(key, float(value), exclude="stdout")

    def _on_training_end(self) -> None:
        self.wait_for_training()
        if self.save_path is not None:
            self.module.save(self.save_path)
            if self.verbose:
                print(f"AR4ECallback: saved the curiosity module to {self.save_path}")
