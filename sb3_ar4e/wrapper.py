"""AR4ERewardWrapper: adds a curiosity module's intrinsic reward to every transition of a VecEnv."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn

from sb3_ar4e.curiosity import CuriosityModule, build_curiosity_module
from sb3_ar4e.curiosity.lifelong import EpisodicAndLifelong
from sb3_ar4e.curiosity.novelty import EpisodicNovelty, make_episodic_novelty
from sb3_ar4e.curiosity.reachability import EpisodicReachability
from sb3_ar4e.curiosity.spaces import spaces_match
from sb3_ar4e.curiosity.stream import IntrinsicRewardStream
from sb3_ar4e.novelty_ablation import ActionMeanReward
from sb3_ar4e.paid_transitions import PaidTransitions
from sb3_ar4e.success_fade import SuccessFade
from sb3_ar4e.transitions import TransitionRecorder, Transitions


class _Step(NamedTuple):
    """One VecEnv step, as the reward of its transitions needs it."""

    observations: np.ndarray  # s_t
    actions: np.ndarray
    next_observations: np.ndarray  # s_t+1, terminal frames where an episode ended
    new_observations: np.ndarray  # what the VecEnv returned: the next step's s_t
    done_rows: np.ndarray
    extrinsic: np.ndarray
    infos: list[dict[str, Any]]
    intrinsic_scale: float  # the success fade's factor when the step was taken


class AR4ERewardWrapper(VecEnvWrapper):
    """Computes r_i for the whole batch at each step, in one forward pass, and adds it to the reward before
    SB3 stores it, so it enters GAE. It records the transitions for :class:`~sb3_ar4e.AR4ECallback`.
    Each frame is encoded once: s_t+1's encoding for this step's reward is reused as next step's s_t.

    Across an episode end the transition's next observation is ``infos[i]["terminal_observation"]``, the
    true last frame, never the first frame of the next episode. Each info gets ``extrinsic_reward`` and
    ``intrinsic_reward``; at an episode end also ``intrinsic_return``, the episode's sum of r_i.

    Wrap a VecMonitor (or Monitor-wrapped envs) *inside* this wrapper to log episode returns of extrinsic
    reward only; a VecMonitor outside logs the total. To stop SB3 bootstrapping timeouts (which, with a positive
    r_i at every step, makes not ending worth more than the goal), wrap it in
    :class:`~sb3_ar4e.VecTimeoutAsTerminal`.

    With ``defer_rewards`` (which :class:`~sb3_ar4e.AR4ECallback` sets when it trains the module in the
    background) a step returns the reward without r_i, and :meth:`pay_deferred_rewards` computes the r_i of
    the steps taken since, in order, at the rollout's end: the rewards a step-by-step wrapper would have paid
    with the same weights, the infos' ``intrinsic_reward`` and ``intrinsic_return`` written then.

    :param venv: a VecEnv with image observations and ``Discrete`` actions
    :param module: the curiosity module, or the name of one to build from the env's spaces, ``"ar4e"`` or
        ``"icm"`` (how a hyper-parameter file picks it); default an :class:`~sb3_ar4e.AR4EModule`. A built AR4E
        module gets the env's ``noop_action`` attribute when it has one
    :param module_kwargs: keyword arguments of the module to build (eta, beta, learning_rate, ...); only with a
        name or no module
    :param intrinsic_only: give the agent r_i only, no extrinsic reward (self-supervised pre-training)
    :param extrinsic_only: give the extrinsic reward only; r_i is still computed and in ``info`` (watching or
        evaluating an agent, whose score is the game's)
    :param record_transitions: keep the transitions for the callback to train the module on
    :param max_recorded_steps: keep at most this many recent steps when nothing pops them
    :param episodic_novelty: multiply r_i by 1 / sqrt(visits of s_t+1's code in the episode): ``"phi"``
        (SimHash of the module's features), ``"frame"`` (a coarse frame), ``"position"`` (the map cell of
        ``info["position"]``, an oracle place code), an :class:`EpisodicNovelty`; or by 1 - similarity to the
        episode's memory of places, ``"reachability"`` or an :class:`EpisodicReachability`; either of them times a
        lifelong factor, an :class:`~sb3_ar4e.curiosity.lifelong.EpisodicAndLifelong`; or None (default, the
        paper's reward)
    :param novelty_after_normalization: multiply the module's *normalised* reward by the episodic factor, so
        that its ``"action"`` normalisation, whose running means would otherwise take in the factor, cannot
        divide a repeated action's low factor back out; False (default) multiplies the error, before it
    :param total_reward_clip: clip r_e + r_i to [-c, c], as the ICM reference clips its total reward to
        [-1, 1]; None (default) does not clip
    :param success_fade: multiply r_i by ``max(0, 1 - s / success_fade)``, ``s`` the success share of the
        last 100 finished episodes (``info["is_success"]``): 1.0 fades curiosity linearly as the goal is
        found; a :class:`SuccessFade`; or None (default, no fade)
    :param paid_actions: None (default: every transition earns r_i), or the indices of the actions whose
        transitions earn it, r_i being 0 after any other: with ``[0]`` (MOVE_FORWARD in MyWayHome) a turn in
        place, which shows a new view but reaches no new place, pays nothing. The module still trains on every
        transition, and under ``normalize_reward="action"`` a paid action keeps its own running mean
    :param min_frame_change: None (default), or the least mean absolute change per pixel from s_t to s_t+1 (grey
        levels for uint8 frames) for a transition to earn r_i, so that a move into a wall, which leaves the frame
        nearly as it was, pays nothing (:class:`~sb3_ar4e.paid_transitions.PaidTransitions`)
    :param ablate_novelty: a control, not a remedy: pay each transition its action's running mean r_i instead of
        its own (:class:`~sb3_ar4e.novelty_ablation.ActionMeanReward`), before the fade and the two tests above, so
        the actions are paid as much as with curiosity but a new place no more than a known one
    """

    def __init__(
        self,
        venv: VecEnv,
        module: CuriosityModule | str | None = None,
        module_kwargs: dict[str, Any] | None = None,
        intrinsic_only: bool = False,
        extrinsic_only: bool = False,
        record_transitions: bool = True,
        max_recorded_steps: int = 10_000,
        episodic_novelty: str | EpisodicNovelty | EpisodicReachability | EpisodicAndLifelong | None = None,
        novelty_after_normalization: bool = False,
        total_reward_clip: float | None = None,
        success_fade: float | SuccessFade | None = None,
        paid_actions: Sequence[int] | None = None,
        min_frame_change: float | None = None,
        ablate_novelty: bool = False,
    ) -> None:
        if not isinstance(venv, VecEnv):
            raise TypeError(
                f"AR4ERewardWrapper wraps a VecEnv (e.g. DummyVecEnv([lambda: env]) or make_vec_env), got "
                f"{type(venv).__name__}"
            )
        if total_reward_clip is not None and not total_reward_clip > 0:
            raise ValueError(f"total_reward_clip must be positive or None, got {total_reward_clip}")
        n_actions = int(getattr(venv.action_space, "n", 0))
        paid_transitions = PaidTransitions(n_actions, paid_actions, min_frame_change)
        if intrinsic_only and extrinsic_only:
            raise ValueError("intrinsic_only and extrinsic_only exclude each other: pick one reward or neither")
        if module_kwargs is not None and isinstance(module, CuriosityModule):
            raise ValueError("module_kwargs builds a module by name; pass them to the module you built instead")
        super().__init__(venv)
        if not isinstance(module, CuriosityModule):
            if module is not None and not isinstance(module, str):
                raise TypeError(f"module must be a CuriosityModule, 'ar4e', 'icm' or None, got {type(module).__name__}")
            module = build_curiosity_module(
                module or "ar4e",
                venv.observation_space,
                venv.action_space,
                noop_action=_noop_action(venv),
                **(module_kwargs or {}),
            )
        elif not (
            spaces_match(module.observation_space, venv.observation_space)
            and spaces_match(module.action_space, venv.action_space)
        ):
            raise ValueError(
                f"The {type(module).__name__} was built for observations {module.observation_space} and actions "
                f"{module.action_space}, but the VecEnv has {venv.observation_space} and {venv.action_space}"
            )
        self.module = module
        if isinstance(episodic_novelty, str):
            episodic_novelty = make_episodic_novelty(episodic_novelty)
        self.episodic_novelty = episodic_novelty
        self.reward_stream = IntrinsicRewardStream(module, episodic_novelty, novelty_after_normalization)
        self.total_reward_clip = total_reward_clip
        if success_fade is not None and not isinstance(success_fade, SuccessFade):
            success_fade = SuccessFade(success_fade)
        self.success_fade = success_fade
        self.intrinsic_only, self.extrinsic_only = intrinsic_only, extrinsic_only
        self.paid_transitions = paid_transitions
        self.novelty_ablation = ActionMeanReward(n_actions) if ablate_novelty else None
        self.record_transitions = record_transitions
        self.recorder = TransitionRecorder(max_recorded_steps)
        self._observations: np.ndarray | None = None
        self._actions: np.ndarray | None = None
        self._episode_intrinsic = np.zeros(self.num_envs, dtype=np.float64)
        self._reward_sums = np.zeros(2, dtype=np.float64)  # extrinsic, intrinsic since the last pop
        self._reward_count = 0
        self._intrinsic_by_action = np.zeros((2, n_actions), dtype=np.float64)  # sums, counts since the pop
        self.defer_rewards = False
        self._deferred: list[_Step] = []

    def reset(self) -> VecEnvObs:
        observations = self.venv.reset()
        self._observations = observations
        self.reward_stream.reset()
        self._episode_intrinsic[:] = 0.0
        self._deferred = []
        if self.record_transitions:
            self.recorder.start(observations)
        return observations

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if self._observations is None:
            raise RuntimeError("AR4ERewardWrapper.step() before reset(): reset the VecEnv first")
        observations, extrinsic, dones, infos = self.venv.step_wait()
        done_rows = np.flatnonzero(dones)
        terminal_observations = {int(i): _terminal_observation(infos[i], i) for i in done_rows}
        next_observations = observations
        if terminal_observations:  # s_t+1 is the true last frame, not the next episode's first
            next_observations = observations.copy()
            for i, frame in terminal_observations.items():
                next_observations[i] = frame
        if self.record_transitions:
            self.recorder.add(self._actions, observations, terminal_observations)
        extrinsic = np.asarray(extrinsic, dtype=np.float32)
        for i, info in enumerate(infos):
            info["extrinsic_reward"] = float(extrinsic[i])
        scale = 1.0 if self.success_fade is None else self.success_fade.scale
        step = _Step(
            self._observations, self._actions, next_observations, observations, done_rows, extrinsic, infos, scale
        )
        if self.success_fade is not None:  # after the step's scale: an episode's end counts from the next step
            self.success_fade.update(infos, done_rows)
        self._observations = observations
        if self.defer_rewards:
            for i in done_rows:  # until the rollout's end pays it (NaN if training stops before)
                infos[i]["intrinsic_return"] = float("nan")
            self._deferred.append(step)
            return observations, self._unpaid_reward(extrinsic), dones, infos
        return observations, self._pay(step), dones, infos

    def pay_deferred_rewards(self) -> np.ndarray:
        """With ``defer_rewards``: compute r_i of the steps taken since the last call, step after step as
        :meth:`step_wait` would have, with the module's weights now; write their infos' ``intrinsic_reward``
        and ``intrinsic_return``, and return what each step's reward lacks.

        :return: float32, shape (steps, n_envs): the total reward minus the one the step returned
        """
        steps, self._deferred = self._deferred, []
        corrections = [self._pay(step) - self._unpaid_reward(step.extrinsic) for step in steps]
        return np.array(corrections, dtype=np.float32).reshape(len(steps), self.num_envs)

    def _pay(self, step: _Step) -> np.ndarray:
        """r_i of one step: its infos and statistics get it; return the step's total reward."""
        positions = None
        if self.episodic_novelty is not None and self.episodic_novelty.code == "position":
            positions = _positions(step.infos)
        intrinsic = self.reward_stream.step(
            step.observations, step.actions, step.next_observations, step.new_observations, step.done_rows, positions
        )
        actions = step.actions.reshape(-1).astype(np.int64)
        if self.novelty_ablation is not None:
            intrinsic = self.novelty_ablation(intrinsic, actions)
        if step.intrinsic_scale != 1.0:
            intrinsic = intrinsic * np.float32(step.intrinsic_scale)
        if not self.paid_transitions.pays_all:
            intrinsic = self.paid_transitions(intrinsic, actions, step.observations, step.next_observations)
        self._reward_sums += (step.extrinsic.sum(), intrinsic.sum())
        self._reward_count += len(intrinsic)
        np.add.at(self._intrinsic_by_action, (0, actions), intrinsic)
        np.add.at(self._intrinsic_by_action, (1, actions), 1.0)
        self._episode_intrinsic += intrinsic
        for i, info in enumerate(step.infos):
            info["intrinsic_reward"] = float(intrinsic[i])
        for i in step.done_rows:
            step.infos[i]["intrinsic_return"] = float(self._episode_intrinsic[i])
            self._episode_intrinsic[i] = 0.0
        return self._total_reward(step.extrinsic, intrinsic)

    def _unpaid_reward(self, extrinsic: np.ndarray) -> np.ndarray:
        """What a deferred step returns: the total reward with r_i = 0."""
        return self._total_reward(extrinsic, np.zeros_like(extrinsic))

    def _total_reward(self, extrinsic: np.ndarray, intrinsic: np.ndarray) -> np.ndarray:
        rewards = intrinsic if self.intrinsic_only else extrinsic if self.extrinsic_only else extrinsic + intrinsic
        if self.total_reward_clip is not None:
            rewards = np.clip(rewards, -self.total_reward_clip, self.total_reward_clip)
        return rewards.astype(np.float32)

    def pop_transitions(self) -> Transitions:
        """The transitions recorded since the last call (the callback trains the module on them).

        :return: the transitions, time-major
        """
        if not self.record_transitions:
            raise RuntimeError("This AR4ERewardWrapper was made with record_transitions=False")
        return self.recorder.pop()

    def pop_reward_means(self) -> tuple[float, float]:
        """Mean extrinsic and intrinsic reward per transition since the last call.

        :return: (extrinsic mean, intrinsic mean); NaN when no step was taken
        """
        extrinsic, intrinsic = self._reward_sums / self._reward_count if self._reward_count else (np.nan, np.nan)
        self._reward_sums[:] = 0.0
        self._reward_count = 0
        return float(extrinsic), float(intrinsic)

    def pop_intrinsic_by_action(self) -> np.ndarray:
        """Mean intrinsic reward of each action's transitions since the last call (a reward that pays turns
        more than forward moves shows here before the agent learns to spin).

        :return: shape (n_actions,); NaN for an action not taken
        """
        sums, counts = self._intrinsic_by_action
        with np.errstate(invalid="ignore", divide="ignore"):
            means = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
        self._intrinsic_by_action[:] = 0.0
        return means


def _noop_action(venv: VecEnv) -> int | None:
    """The env's ``noop_action`` attribute when it has one (MyWayHome: 3), else None."""
    try:
        return venv.get_attr("noop_action", indices=[0])[0]
    except AttributeError:
        return None


def _positions(infos: list[dict[str, Any]]) -> np.ndarray | None:
    """Each env's ``info["position"]`` after the step, shape (n_envs, 2); None when an info lacks it."""
    if not all("position" in info for info in infos):
        return None
    return np.array([info["position"] for info in infos], dtype=np.float64)


def _terminal_observation(info: dict, env_index: int) -> np.ndarray:
    if "terminal_observation" not in info:
        raise KeyError(
            f"Env {env_index} ended an episode without info['terminal_observation']; AR4ERewardWrapper needs the "
            "true last frame of every episode, which SB3's DummyVecEnv and SubprocVecEnv provide"
        )
    return info["terminal_observation"]
