"""AR4ECallback: trains the curiosity module of an AR4ERewardWrapper at the end of every rollout."""

from __future__ import annotations

import os
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize

from sb3_ar4e.curiosity import CuriosityModule
from sb3_ar4e.curiosity.lifelong import EpisodicAndLifelong
from sb3_ar4e.curiosity.reachability import EpisodicReachability
from sb3_ar4e.envs import action_names
from sb3_ar4e.transitions import Transitions
from sb3_ar4e.wrapper import AR4ERewardWrapper


def check_deferrable(model: object, venv: VecEnv | None) -> None:
    """Raise a ValueError where rewards cannot be paid at the rollout's end: an algorithm without a rollout
    buffer (off-policy), or a VecNormalize that rescales the rewards outside the AR4E wrapper.

    :param model: the algorithm
    :param venv: its env, outermost first
    """
    if not hasattr(model, "rollout_buffer"):
        raise ValueError(
            f"train_in_background adds r_i to an on-policy rollout buffer at each rollout end; "
            f"{type(model).__name__} has none (use an on-policy algorithm such as A2C, PPO or RecurrentA2C)"
        )
    env = venv
    while isinstance(env, VecEnvWrapper) and not isinstance(env, AR4ERewardWrapper):
        if isinstance(env, VecNormalize) and env.norm_reward:
            raise ValueError(
                "train_in_background pays r_i after VecNormalize has scaled the step's reward; put VecNormalize "
                "inside the AR4ERewardWrapper or set norm_reward=False"
            )
        env = env.venv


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

    With ``train_in_background`` the module trains on each rollout in a second thread while the policy
    updates and the next rollout is collected, so the engines, the policy and the module's update share both
    cores. The wrapper then defers r_i (``defer_rewards``): at each rollout end, once the update on the rollout
    before has finished, it pays the rollout's r_i, which this callback adds to the algorithm's rollout buffer
    before recomputing its returns and advantages. So the rewards are the plain path's, from the module
    trained on every earlier rollout, not a rollout late; only the losses logged at a rollout end are those of
    the update on the rollout before. It needs an on-policy algorithm (a ``rollout_buffer``) and no reward
    wrapper outside the AR4E one that rescales rewards (VecNormalize's ``norm_reward``). The module draws its
    random numbers (AR4E's a~) from a generator of its own, so a run stays reproducible. Call
    :meth:`settle` before saving the module outside this callback.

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
        if not self.train_in_background:
            return
        if {id(p) for p in self.module.parameters()} & {id(p) for p in self.model.policy.parameters()}:
            raise ValueError(
                "train_in_background needs a module with weights of its own: this one shares its forward model "
                "with the policy, whose update would write the same tensors at the same time"
            )
        check_deferrable(self.model, self.model.get_env())
        if self.module.generator is None:
            seed = self.seed if self.seed is not None else int(th.randint(2**62, ()).item())
            self.module.generator = th.Generator(device=self.module.device).manual_seed(seed)
        self.wrapper.defer_rewards = True  # until training ends: then the wrapper pays in step again
        if self._executor is None:
            self._executor = ThreadPoolExecutor(1, thread_name_prefix="AR4ECallback")

    def _on_training_start(self) -> None:
        self.settle()  # steps of a learn() that stopped mid-rollout
        if self.load_path is not None and os.path.exists(self.load_path):
            self.module.restore(self.load_path)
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

    def settle(self) -> None:
        """Wait for a background update, then pay the r_i of the steps taken since the last rollout end (a
        rollout stopped early: SB3 trains on none of it, but the module's reward statistics and the infos get
        them, as in step). Call it before saving the module or its reward statistics outside this callback."""
        self.wait_for_training()
        if self.wrapper.defer_rewards:
            self.wrapper.pay_deferred_rewards()

    def _on_rollout_end(self) -> None:
        transitions = self.wrapper.pop_transitions()
        if self._executor is None:
            parts = self._train(transitions)
            n_updates = self.module.n_updates
        else:
            self.wait_for_training()
            self._add_deferred_rewards()
            parts, self._finished, n_updates = self._finished or {}, None, self.module.n_updates
            self._pending = self._executor.submit(self._train, transitions)
        for name, values in parts.items():
            self.logger.record(f"curiosity/{name}", float(np.mean(values)))
        extrinsic, intrinsic = self.wrapper.pop_reward_means()
        self.logger.record("curiosity/extrinsic_reward_mean", extrinsic)
        self.logger.record("curiosity/intrinsic_reward_mean", intrinsic)
        self.logger.record("curiosity/n_updates", n_updates)
        if self.wrapper.success_fade is not None:
            self.logger.record("curiosity/success_fade", self.wrapper.success_fade.scale)
        novelty = self.wrapper.episodic_novelty
        if isinstance(novelty, EpisodicAndLifelong):
            for name, value in novelty.lifelong.pop_statistics().items():
                self.logger.record(f"lifelong/{name}", value)
            novelty = novelty.episodic
        if isinstance(novelty, EpisodicReachability):
            for name, value in novelty.pop_statistics().items():
                self.logger.record(f"reachability/{name}", value)
        names = action_names(self.wrapper)
        for name, value in zip(names, self.wrapper.pop_intrinsic_by_action(), strict=True):
            if np.isfinite(value):
                # too long for SB3's stdout table, whose truncated names would collide (TURN_LEFT, TURN_RIGHT)
                key = f"curiosity/intrinsic_reward_by_action/{name}"
                self.logger.record(key, float(value), exclude="stdout")

    def _add_deferred_rewards(self) -> None:
        """Add the rollout's r_i, paid now, to the rollout buffer's rewards, and recompute its returns."""
        buffer = self.model.rollout_buffer  # type: ignore[attr-defined]
        corrections = self.wrapper.pay_deferred_rewards()
        if corrections.shape != buffer.rewards.shape:
            raise RuntimeError(
                f"AR4ECallback(train_in_background=True) paid r_i for {corrections.shape[0]} steps of "
                f"{corrections.shape[1]} envs, but the rollout buffer holds {buffer.rewards.shape}: the wrapper was "
                "stepped outside the algorithm's rollouts"
            )
        buffer.rewards += corrections
        buffer.compute_returns_and_advantage(last_values=self.locals["values"], dones=self.locals["dones"])

    def _on_training_end(self) -> None:
        self.settle()
        self.wrapper.defer_rewards = False  # stepped outside learn() (evaluation, a rollout by hand), it pays in step
        if self.save_path is not None:
            self.module.save(self.save_path)
            if self.verbose:
                print(f"AR4ECallback: saved the curiosity module to {self.save_path}")
