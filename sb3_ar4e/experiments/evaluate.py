"""Evaluate a policy: the paper's success ratio (mean and std of the per-episode success indicator), mean
return and length, over N episodes on any MyWayHome setting."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.type_aliases import PolicyPredictor
from stable_baselines3.common.vec_env import VecEnv

from sb3_ar4e.atomic import write_atomic
from sb3_ar4e.envs import action_names, normalize_setting
from sb3_ar4e.experiments.builders import make_env
from sb3_ar4e.experiments.checkpoints import load_checkpoint, resolve_checkpoint
from sb3_ar4e.experiments.progress import episode_progress
from sb3_ar4e.experiments.run_dir import RunPaths, read_run_config


@dataclass
class EvaluationResult:
    """Per-episode outcomes of an evaluation and their summary.

    :param successes: 1 where the episode reached the armour
    :param returns: extrinsic returns
    :param lengths: agent steps per episode
    :param deterministic: greedy (True) or sampled (False) actions
    :param setting: the setting evaluated on (None for a custom env)
    :param checkpoint: the checkpoint evaluated (None for a policy passed directly)
    :param action_counts: how often each discrete action was taken in the counted episodes (an agent that only
        turns shows here long before its success ratio says anything)
    :param action_names: the actions' names, where the env has them
    """

    successes: list[int]
    returns: list[float]
    lengths: list[int]
    deterministic: bool
    setting: str | None = None
    checkpoint: str | None = None
    action_counts: list[int] = field(default_factory=list)
    action_names: list[str] | None = None
    summary: dict[str, float] = field(init=False)

    def __post_init__(self) -> None:
        success = np.asarray(self.successes, dtype=np.float64)
        self.summary = {
            "episodes": len(self.successes),
            # the paper's "94.45 +/- 22.87" is the mean and std of this indicator, in percent
            "success_ratio": float(success.mean()),
            "success_std": float(success.std()),
            "mean_return": float(np.mean(self.returns)),
            "std_return": float(np.std(self.returns)),
            "mean_length": float(np.mean(self.lengths)),
        }

    @property
    def action_shares(self) -> list[float]:
        """Fraction of the counted steps that took each action (empty when none were counted)."""
        total = sum(self.action_counts)
        return [count / total for count in self.action_counts] if total else []

    @property
    def success_ratio(self) -> float:
        """Fraction of episodes that reached the armour."""
        return self.summary["success_ratio"]

    def to_dict(self) -> dict[str, Any]:
        """:return: summary and per-episode lists, JSON-ready"""
        return asdict(self)

    def describe(self) -> str:
        """:return: a few lines for a terminal"""
        s = self.summary
        mode = "deterministic" if self.deterministic else "stochastic"
        where = f" on {self.setting}" if self.setting else ""
        return (
            f"{s['episodes']} episodes{where} ({mode} actions)\n"
            f"  success ratio  {100 * s['success_ratio']:.2f} +/- {100 * s['success_std']:.2f} %\n"
            f"  return         {s['mean_return']:.4f} +/- {s['std_return']:.4f}\n"
            f"  length         {s['mean_length']:.1f} steps"
        ) + self._describe_actions()

    def _describe_actions(self) -> str:
        if not self.action_shares:
            return ""
        names = self.action_names or [str(i) for i in range(len(self.action_shares))]
        return "\n  actions        " + ", ".join(
            f"{name} {100 * share:.0f}%" for name, share in zip(names, self.action_shares, strict=True)
        )


def evaluate(
    policy: PolicyPredictor,
    venv: VecEnv,
    n_episodes: int = 100,
    deterministic: bool = False,
    on_episode: Callable[[int, int, int], None] | None = None,
) -> EvaluationResult:
    """Run ``n_episodes`` episodes (split evenly over the envs, as SB3's ``evaluate_policy``) and record
    each one's success (``info["success"]`` at its end), return and length.

    :param policy: anything with SB3's ``predict(obs, state, episode_start, deterministic)`` (recurrent
        policies get their LSTM state carried and reset)
    :param venv: the envs; Monitor-wrapped ones report true episode returns
    :param n_episodes: episodes to run
    :param deterministic: greedy instead of sampled actions
    :param on_episode: called after each counted episode with (episodes done, successes so far, n_episodes)
    """
    if n_episodes < 1:
        raise ValueError(f"n_episodes must be at least 1, got {n_episodes}")
    successes: list[int] = []
    action_counts = np.zeros(venv.action_space.n if hasattr(venv.action_space, "n") else 0, dtype=np.int64)

    def record_success(local: dict[str, Any], _: dict[str, Any]) -> None:
        i = local["i"]
        if len(action_counts) and local["episode_counts"][i] < local["episode_count_targets"][i]:
            action_counts[int(np.asarray(local["actions"])[i])] += 1  # only steps of episodes that count
        # evaluate_policy counts an episode of a Monitor-wrapped env where info has "episode"
        info = local["info"]
        if local["done"] and (not local["is_monitor_wrapped"] or "episode" in info):
            episode = info.get("episode", {})
            successes.append(int(bool(episode.get("success", info.get("success", False)))))
            if on_episode is not None:
                on_episode(len(successes), sum(successes), n_episodes)

    returns, lengths = evaluate_policy(
        policy,  # type: ignore[arg-type]
        venv,
        n_eval_episodes=n_episodes,
        deterministic=deterministic,
        return_episode_rewards=True,
        callback=record_success,
        warn=False,
    )
    return EvaluationResult(
        successes,
        [float(r) for r in returns],
        [int(n) for n in lengths],
        deterministic,
        action_counts=[int(n) for n in action_counts],
        action_names=action_names(venv) if len(action_counts) else None,
    )


def evaluate_run(
    run_dir: str | os.PathLike,
    n_episodes: int = 100,
    setting: str | None = None,
    deterministic: bool = False,
    n_envs: int = 4,
    seed: int | None = None,
    checkpoint: str | os.PathLike | None = None,
    env_kwargs: dict[str, Any] | None = None,
    device: str | None = None,
    write: bool = True,
    progress: str = "none",
) -> EvaluationResult:
    """Evaluate a run's latest (or a given) checkpoint on its own or another setting, without curiosity.

    :param run_dir: the run directory
    :param n_episodes: episodes to run
    :param setting: the setting to evaluate on (default the run's: a dense-trained agent can be tried sparse)
    :param deterministic: greedy instead of sampled actions
    :param n_envs: envs stepped together
    :param seed: reset seed of the evaluation envs (default the run's seed + 1000, unlike its training envs)
    :param checkpoint: a checkpoint folder of the run (default its latest)
    :param env_kwargs: entries that replace the run's ``MyWayHomeEnv`` arguments (e.g. ``episode_timeout``)
    :param device: torch device (default the run's)
    :param write: also write the result to ``<run>/evaluation-<setting>-<mode>.json``
    :param progress: ``"auto"`` (a bar on a terminal, lines otherwise), ``"bar"``, ``"lines"`` (one about every
        10% of the episodes) or ``"none"``
    """
    config = read_run_config(run_dir)
    if setting is None:
        setting = config.setting if config.task == "mywayhome" else None
    else:
        setting = normalize_setting(setting)
    if device is not None:
        config.device = device
    source = resolve_checkpoint(checkpoint if checkpoint is not None else run_dir)
    th.set_num_threads(config.torch_threads)
    venv = make_env(config, setting, n_envs, config.seed + 1000 if seed is None else seed, env_kwargs)
    try:
        model, _ = load_checkpoint(source, config, None, None, restore_rng=False)
        model.set_random_seed(config.seed + 1000 if seed is None else seed)
        with episode_progress(progress, n_episodes) as on_episode:
            result = evaluate(model, venv, n_episodes, deterministic, on_episode)
    finally:
        venv.close()
    result.setting, result.checkpoint = setting, str(source)
    if write:
        write_atomic(
            RunPaths.of(run_dir).evaluation(result.setting or config.task, deterministic),
            json.dumps(result.to_dict(), indent=2),
        )
    return result
