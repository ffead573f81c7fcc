"""Build what a :class:`TrainConfig` describes: the MyWayHome VecEnv, the curiosity module and the agent."""

from __future__ import annotations

from typing import Any

import torch as th
from sb3_contrib import RecurrentPPO
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecFrameStack

from sb3_ar4e.callback import AR4ECallback
from sb3_ar4e.curiosity import CuriosityModule, build_curiosity_module
from sb3_ar4e.curiosity.novelty import make_episodic_novelty
from sb3_ar4e.envs import make_maze_vec_env, make_my_way_home_vec_env
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.networks import UniverseHeadExtractor
from sb3_ar4e.recurrent_a2c import RecurrentA2C
from sb3_ar4e.shared_features import ar4e_policy_kwargs, share_forward_model
from sb3_ar4e.threaded_vec_env import ThreadedVecEnv
from sb3_ar4e.timeouts import VecTimeoutAsTerminal
from sb3_ar4e.wrapper import AR4ERewardWrapper

#: algorithm name -> (class, policy name)
ALGORITHM_CLASSES: dict[str, tuple[type[BaseAlgorithm], str]] = {
    "recurrent_a2c": (RecurrentA2C, "CnnLstmPolicy"),
    "a2c": (A2C, "CnnPolicy"),
    "ppo": (PPO, "CnnPolicy"),
    "recurrent_ppo": (RecurrentPPO, "CnnLstmPolicy"),
}


def algorithm_class(algo: str) -> type[BaseAlgorithm]:
    """:param algo: a name of :data:`ALGORITHM_CLASSES`
    :return: the SB3 algorithm class"""
    return ALGORITHM_CLASSES[algo][0]


def make_env(
    config: TrainConfig,
    setting: str | None = None,
    n_envs: int | None = None,
    seed: int | None = None,
    env_kwargs: dict[str, Any] | None = None,
) -> VecEnv:
    """The Monitor-wrapped VecEnv of a run's task, MyWayHome or the maze (no curiosity wrapper), with its
    frames stacked when ``config.frame_stack`` is over 1.

    :param config: the run's config
    :param setting: another MyWayHome setting than the run's (evaluation)
    :param n_envs: another number of envs than the run's
    :param seed: reset seed of env 0 (env i gets seed + i); default the run's seed
    :param env_kwargs: entries that replace the run's ``env_kwargs``
    """
    venv = _task_env(config, setting, n_envs, seed, env_kwargs)
    return VecFrameStack(venv, config.frame_stack, channels_order="first") if config.frame_stack > 1 else venv


def _task_env(
    config: TrainConfig,
    setting: str | None,
    n_envs: int | None,
    seed: int | None,
    env_kwargs: dict[str, Any] | None,
) -> VecEnv:
    vec_env_class = ThreadedVecEnv if config.vec_env == "threaded" else DummyVecEnv
    if config.task == "maze":
        if setting is not None:
            raise ValueError(f"setting={setting!r} picks a MyWayHome setting; this run's task is the maze")
        kwargs = {**config.env_kwargs, **(env_kwargs or {})}
        maze = {name: kwargs.pop(name) for name in ("size", "maze_seed") if name in kwargs}
        return make_maze_vec_env(
            n_envs or config.n_envs,
            config.seed if seed is None else seed,
            vec_env_cls=vec_env_class,
            env_kwargs=kwargs,
            **maze,
        )
    return make_my_way_home_vec_env(
        setting or config.setting,
        n_envs=n_envs or config.n_envs,
        seed=config.seed if seed is None else seed,
        vec_env_cls=vec_env_class,
        env_kwargs={**config.env_kwargs, **(env_kwargs or {})},
    )


def make_curiosity_module(config: TrainConfig, venv: VecEnv) -> CuriosityModule | None:
    """The curiosity module of a run, built for the env's spaces; None for method ``none``.

    :param config: the run's config (resolved or not)
    :param venv: the training VecEnv
    """
    config = config.resolved()
    if not config.curiosity:
        return None
    common = {
        "eta": config.eta,
        "beta": config.beta,
        "learning_rate": config.curiosity_learning_rate,
        "device": config.device,
        "normalize_features": config.normalize_features,
        "normalize_reward": config.normalize_reward,
        "center_reward": config.center_reward,
        "reward_gamma": config.gamma,
        **({"feature_reduction": config.feature_reduction} if config.feature_reduction else {}),
        **config.curiosity_kwargs,
    }
    # the run's seed sets the module's initial weights (SB3 seeds torch only later, when the model is built),
    # without moving the global generator the rest of the run draws from
    with th.random.fork_rng(devices=[]):
        th.manual_seed(config.seed)
        if config.method == "icm":
            return build_curiosity_module("icm", venv.observation_space, venv.action_space, **common)
        return build_curiosity_module(
            "ar4e",
            venv.observation_space,
            venv.action_space,
            noop_action=venv.get_attr("noop_action", indices=[0])[0],
            gamma=config.triplet_gamma,
            margin=config.margin,
            losses=config.losses,
            **common,
        )


def make_curiosity_callback(config: TrainConfig, module: CuriosityModule | None) -> AR4ECallback | None:
    """The callback that trains a run's curiosity module at each rollout end; None without a module.

    :param config: the run's config (resolved)
    :param module: the run's module, from :func:`make_curiosity_module`
    """
    if module is None:
        return None
    return AR4ECallback(
        config.curiosity_epochs,
        config.curiosity_batch_size,
        seed=config.seed,
        train_in_background=config.trains_curiosity_in_background,
    )


def make_training_env(config: TrainConfig, venv: VecEnv, module: CuriosityModule | None) -> VecEnv:
    """The env the agent trains on: the curiosity wrapper around the Monitor-wrapped envs (when there is a
    module), then the timeout handling.

    :param config: the run's config
    :param venv: the run's MyWayHome VecEnv
    :param module: the run's curiosity module, or None
    """
    env = venv
    if module is not None:
        env = AR4ERewardWrapper(
            venv,
            module,
            intrinsic_only=config.intrinsic_only,
            episodic_novelty=(
                # the run's seed seeds the factor's own draws unless novelty_kwargs names one
                make_episodic_novelty(
                    config.episodic_novelty, config.lifelong_novelty, **{"seed": config.seed, **config.novelty_kwargs}
                )
                if config.episodic_novelty is not None
                else None
            ),
            total_reward_clip=config.total_reward_clip,
            success_fade=config.success_fade,
            # runs from before the field passed it in wrapper_kwargs, which then decide
            **{"novelty_after_normalization": config.novelty_after_normalization, **config.wrapper_kwargs},
        )
    return VecTimeoutAsTerminal(env) if config.timeout_as_terminal else env


def algorithm_kwargs(config: TrainConfig) -> dict[str, Any]:
    """Keyword arguments of the run's algorithm class: the A3C values of the config, the universe head as
    the policy's CNN, Adam for A2C, one minibatch per rollout for PPO, then ``config.algo_kwargs``.

    :param config: the run's config
    """
    kwargs: dict[str, Any] = {
        "learning_rate": config.learning_rate,
        "n_steps": config.n_steps,
        "gamma": config.gamma,
        "gae_lambda": config.gae_lambda,
        "ent_coef": config.ent_coef,
        "vf_coef": config.vf_coef,
        "max_grad_norm": config.max_grad_norm,
        "seed": config.seed,
        "device": config.device,
    }
    policy_kwargs: dict[str, Any] = {"features_extractor_class": UniverseHeadExtractor}
    if config.algo in ("recurrent_a2c", "recurrent_ppo"):
        policy_kwargs["lstm_hidden_size"] = config.lstm_hidden_size
    if config.algo in ("a2c", "ppo", "recurrent_ppo"):
        policy_kwargs["optimizer_class"] = th.optim.Adam
    if config.adam_eps is not None:
        policy_kwargs["optimizer_kwargs"] = {"eps": config.adam_eps}
    if config.algo == "a2c":
        kwargs["use_rms_prop"] = False  # the paper's Adam, not SB3's RMSprop default
    if config.algo in ("ppo", "recurrent_ppo"):
        kwargs["batch_size"] = config.n_steps * config.n_envs
    if config.algo == "recurrent_a2c":
        kwargs["sil_updates"] = config.sil_updates
        if config.sil_updates:
            kwargs["sil_reward"] = config.sil_reward
            kwargs["sil_timeout_bootstrap"] = config.sil_timeout_bootstrap
            kwargs["sil_replay"] = config.sil_replay
        if config.intrinsic_returns != "episodic":
            kwargs["intrinsic_returns"] = config.intrinsic_returns
        if config.extrinsic_gamma is not None:
            kwargs["extrinsic_gamma"] = config.extrinsic_gamma
    kwargs.update(config.algo_kwargs)
    kwargs["policy_kwargs"] = {**policy_kwargs, **kwargs.get("policy_kwargs", {})}
    return kwargs


def make_model(config: TrainConfig, env: VecEnv, module: CuriosityModule | None = None) -> BaseAlgorithm:
    """A new agent of the run's algorithm on ``env``; with ``config.share_features`` its features are the
    module's phi, and the module trains the policy's forward model from then on.

    :param config: the run's config
    :param env: the training env, curiosity wrapper included
    :param module: the run's curiosity module (needed with ``share_features``)
    """
    algo_class, policy = ALGORITHM_CLASSES[config.algo]
    kwargs = algorithm_kwargs(config)
    if not config.share_features:
        return algo_class(policy, env, **kwargs)
    if module is None:
        raise ValueError("share_features needs the run's AR4E module")
    kwargs["policy_kwargs"] = {**kwargs["policy_kwargs"], **ar4e_policy_kwargs(module)}
    return share_forward_model(algo_class(policy, env, **kwargs), module)
