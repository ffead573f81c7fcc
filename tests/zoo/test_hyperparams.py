"""The shipped hyper-parameter files hold the CLI's field defaults (`train --preset base`), so a zoo run trains what
that trains."""

from __future__ import annotations

import gymnasium as gym
import pytest
import torch as th  # noqa: F401  (the zoo evaluates policy_kwargs with th in scope)
import yaml

import sb3_ar4e
from sb3_ar4e.experiments.builders import algorithm_kwargs
from sb3_ar4e.experiments.config import TrainConfig
from sb3_ar4e.zoo import HYPERPARAMS_METHODS, hyperparams_path

ALGOS = ("a2c", "ppo", "recurrent_a2c")
ENV_IDS = {
    "sb3_ar4e/MyWayHome-Dense-v0",
    "sb3_ar4e/MyWayHome-Sparse-v0",
    "sb3_ar4e/MyWayHome-VerySparse-v0",
    "sb3_ar4e/Maze-v0",
}


def _entries(method: str, algo: str) -> dict:
    with open(hyperparams_path(algo, method)) as file:
        return yaml.safe_load(file)


@pytest.mark.parametrize("method", HYPERPARAMS_METHODS)
@pytest.mark.parametrize("algo", ALGOS)
def test_each_file_holds_the_cli_values_for_every_registered_id(method: str, algo: str) -> None:
    entries = _entries(method, algo)
    assert set(entries) == ENV_IDS
    config = TrainConfig(method=method, algo=algo).resolved()
    expected = algorithm_kwargs(config)
    expected_policy_kwargs = expected.pop("policy_kwargs")
    for env_id, entry in entries.items():
        gym.spec(env_id)  # registered by importing sb3_ar4e
        entry = dict(entry)
        policy_kwargs = eval(entry.pop("policy_kwargs"))
        assert policy_kwargs == expected_policy_kwargs
        assert policy_kwargs["features_extractor_class"] is sb3_ar4e.UniverseHeadExtractor
        wrappers, callbacks = entry.pop("vec_env_wrapper"), entry.pop("callback", [])
        assert entry.pop("n_envs") == config.n_envs
        assert entry.pop("policy") == ("CnnLstmPolicy" if algo == "recurrent_a2c" else "CnnPolicy")
        entry.pop("n_timesteps"), entry.pop("monitor_kwargs")
        assert entry == {key: value for key, value in expected.items() if key not in ("seed", "device")}
        assert wrappers[-1] == "sb3_ar4e.VecTimeoutAsTerminal" and config.timeout_as_terminal
        if method == "none":
            assert wrappers == ["sb3_ar4e.VecTimeoutAsTerminal"] and callbacks == []
            continue
        assert callbacks == ["sb3_ar4e.AR4ECallback"]
        wrapper = wrappers[0]["sb3_ar4e.AR4ERewardWrapper"]
        assert wrapper["module"] == method and wrapper["episodic_novelty"] == config.episodic_novelty
        module_kwargs = {
            "eta": config.eta,
            "beta": config.beta,
            "learning_rate": config.curiosity_learning_rate,
            "normalize_features": config.normalize_features,
            "normalize_reward": config.normalize_reward,
            "reward_gamma": config.gamma,
        }
        if method == "ar4e":
            module_kwargs |= {"gamma": config.triplet_gamma, "margin": config.margin, "losses": config.losses}
        assert wrapper["module_kwargs"] == module_kwargs


def test_hyperparams_path_names_what_exists() -> None:
    assert hyperparams_path("ppo").parent.name == "ar4e"
    with pytest.raises(ValueError, match="ships no hyper-parameters for algo 'dqn'.*'recurrent_a2c'"):
        hyperparams_path("dqn")
    with pytest.raises(ValueError, match="method must be one of"):
        hyperparams_path("ppo", "rnd")
