"""The builders turn a TrainConfig's curiosity fields into the module the run trains."""

from __future__ import annotations

import pytest
import torch as th

from sb3_ar4e import AR4EModule, ICMModule
from sb3_ar4e.callback import find_reward_wrapper
from sb3_ar4e.curiosity import EpisodicReachability
from sb3_ar4e.experiments import TrainConfig
from sb3_ar4e.experiments.builders import make_curiosity_module, make_env, make_training_env


@pytest.mark.parametrize(("method", "module_class"), [("ar4e", AR4EModule), ("icm", ICMModule)])
def test_the_modules_reward_fields_come_from_the_config(method, module_class):
    bound = {"feature_norm_coef": 1.0, "feature_norm_level": 20.0}  # as `--set 'curiosity_kwargs={...}'` gives it
    config = TrainConfig(method=method, n_envs=1, device="cpu", center_reward=True, eta=0.02, curiosity_kwargs=bound)
    venv = make_env(config)
    try:
        module = make_curiosity_module(config, venv)
    finally:
        venv.close()
    assert isinstance(module, module_class)
    assert module.center_reward and module.reward_center is not None
    assert (module.eta, module.normalize_reward) == (0.02, "action")
    assert (module.feature_norm_coef, module.feature_norm_level) == (1.0, 20.0)


@pytest.mark.parametrize("method", ["ar4e", "icm"])
def test_the_modules_initial_weights_follow_the_runs_seed_and_leave_torchs_generator_alone(method):
    venv = make_env(TrainConfig(method=method, n_envs=1, device="cpu"))
    try:
        before = th.random.get_rng_state()
        first, again, other = (
            make_curiosity_module(TrainConfig(method=method, n_envs=1, device="cpu", seed=seed), venv).state_dict()
            for seed in (3, 3, 4)
        )
        assert th.equal(th.random.get_rng_state(), before)
    finally:
        venv.close()
    assert all(th.equal(first[name], again[name]) for name in first)
    assert not all(th.equal(first[name], other[name]) for name in first)


def test_the_episodic_factors_settings_and_order_reach_the_wrapper():
    config = TrainConfig(
        n_envs=1,
        device="cpu",
        episodic_novelty="reachability",
        novelty_kwargs={"updates": 4, "learning_rate": 1e-3},  # as `--set 'novelty_kwargs={...}'` gives it
        novelty_after_normalization=True,
    )
    venv = make_env(config)
    try:
        wrapper = find_reward_wrapper(make_training_env(config, venv, make_curiosity_module(config, venv)))
        novelty = wrapper.episodic_novelty
        assert isinstance(novelty, EpisodicReachability) and (novelty.updates, novelty.learning_rate) == (4, 1e-3)
        assert wrapper.reward_stream.novelty_after_normalization
    finally:
        venv.close()


@pytest.mark.parametrize(("novelty_kwargs", "expected_seed"), [({}, 3), ({"seed": 7}, 7)])
def test_the_episodic_factor_is_seeded_by_the_run_unless_its_settings_name_a_seed(novelty_kwargs, expected_seed):
    config = TrainConfig(n_envs=1, device="cpu", seed=3, episodic_novelty="reachability", novelty_kwargs=novelty_kwargs)
    venv = make_env(config)
    try:
        wrapper = find_reward_wrapper(make_training_env(config, venv, make_curiosity_module(config, venv)))
        assert wrapper.episodic_novelty.seed == expected_seed
    finally:
        venv.close()


def test_centring_is_a_curiosity_field():
    with pytest.raises(ValueError, match="center_reward set the curiosity module; method 'none' has none"):
        TrainConfig(method="none", center_reward=True)
    assert (
        TrainConfig.from_saved({k: v for k, v in TrainConfig().to_dict().items() if k != "center_reward"}).center_reward
        is False
    )


def test_self_imitation_reaches_recurrent_a2c_and_is_refused_for_other_algorithms():
    from sb3_ar4e.experiments.builders import algorithm_kwargs

    assert algorithm_kwargs(TrainConfig(sil_updates=2))["sil_updates"] == 2
    assert algorithm_kwargs(TrainConfig())["sil_updates"] == 0
    with pytest.raises(ValueError, match=r"sil_updates \(self-imitation\) is a RecurrentA2C option; got algo='ppo'"):
        TrainConfig(algo="ppo", sil_updates=1)
    # a run saved before the field existed had no self-imitation
    saved = {k: v for k, v in TrainConfig().to_dict().items() if k != "sil_updates"}
    assert TrainConfig.from_saved(saved).sil_updates == 0


def test_sil_reward_reaches_recurrent_a2c_and_needs_self_imitation():
    from sb3_ar4e.experiments.builders import algorithm_kwargs

    config = TrainConfig(sil_updates=2, sil_reward="extrinsic")
    assert algorithm_kwargs(config)["sil_reward"] == "extrinsic"
    assert "sil_reward" not in algorithm_kwargs(TrainConfig())  # no self-imitation, nothing to pick
    with pytest.raises(ValueError, match=r"sil_reward must be one of \('total', 'extrinsic'\), got 'intrinsic'"):
        TrainConfig(sil_updates=2, sil_reward="intrinsic")
    with pytest.raises(
        ValueError, match=r"sil_reward='extrinsic' picks what self-imitation replays: set sil_updates > 0"
    ):
        TrainConfig(sil_reward="extrinsic")
    saved = {k: v for k, v in TrainConfig(sil_updates=2).to_dict().items() if k != "sil_reward"}
    assert TrainConfig.from_saved(saved).sil_reward == "total"


def test_continuing_intrinsic_returns_reach_recurrent_a2c_and_need_curiosity():
    from sb3_ar4e.experiments.builders import algorithm_kwargs

    config = TrainConfig(intrinsic_returns="continuing", sil_updates=2, sil_reward="extrinsic")
    assert algorithm_kwargs(config)["intrinsic_returns"] == "continuing"
    assert "intrinsic_returns" not in algorithm_kwargs(TrainConfig())
    with pytest.raises(ValueError, match=r"needs a curiosity method and algo='recurrent_a2c'; got method='none'"):
        TrainConfig(method="none", intrinsic_returns="continuing")
    with pytest.raises(ValueError, match=r"got method='ar4e', algo='ppo'"):
        TrainConfig(algo="ppo", intrinsic_returns="continuing")
    with pytest.raises(ValueError, match=r"use sil_reward='extrinsic'"):
        TrainConfig(intrinsic_returns="continuing", sil_updates=2)
    saved = {k: v for k, v in TrainConfig().to_dict().items() if k != "intrinsic_returns"}
    assert TrainConfig.from_saved(saved).intrinsic_returns == "episodic"


def test_extrinsic_gamma_reaches_recurrent_a2c_and_needs_a_head_of_r_e():
    from sb3_ar4e.experiments.builders import algorithm_kwargs

    config = TrainConfig(sil_updates=2, sil_reward="extrinsic", extrinsic_gamma=0.999)
    assert algorithm_kwargs(config)["extrinsic_gamma"] == 0.999
    assert "extrinsic_gamma" not in algorithm_kwargs(TrainConfig(sil_updates=2, sil_reward="extrinsic"))
    with pytest.raises(ValueError, match=r"only sil_reward='extrinsic' \(with sil_updates > 0\) or intrinsic_"):
        TrainConfig(sil_updates=2, extrinsic_gamma=0.999)
    with pytest.raises(ValueError, match=r"extrinsic_gamma is a RecurrentA2C option; got algo='ppo'"):
        TrainConfig(algo="ppo", extrinsic_gamma=0.999)
    with pytest.raises(ValueError, match=r"extrinsic_gamma must be a number, got 'high'"):
        TrainConfig(sil_updates=2, sil_reward="extrinsic", extrinsic_gamma="high")
    saved = {k: v for k, v in config.to_dict().items() if k != "extrinsic_gamma"}
    assert TrainConfig.from_saved(saved).extrinsic_gamma is None


def test_self_imitation_replay_options_reach_recurrent_a2c_and_need_self_imitation():
    from sb3_ar4e.experiments.builders import algorithm_kwargs

    config = TrainConfig(sil_updates=2, sil_reward="extrinsic", sil_timeout_bootstrap=False, sil_replay="rewarded")
    kwargs = algorithm_kwargs(config)
    assert (kwargs["sil_timeout_bootstrap"], kwargs["sil_replay"]) == (False, "rewarded")
    with pytest.raises(ValueError, match=r"pick what self-imitation replays: set sil_updates > 0"):
        TrainConfig(sil_timeout_bootstrap=False)
    with pytest.raises(ValueError, match=r"sil_replay='rewarded' .* set sil_timeout_bootstrap=False"):
        TrainConfig(sil_updates=2, sil_replay="rewarded")
    with pytest.raises(ValueError, match=r"sil_timeout_bootstrap must be True or False, got 'no'"):
        TrainConfig(sil_updates=2, sil_timeout_bootstrap="no")
    saved = {k: v for k, v in config.to_dict().items() if k not in ("sil_timeout_bootstrap", "sil_replay")}
    restored = TrainConfig.from_saved(saved)
    assert (restored.sil_timeout_bootstrap, restored.sil_replay) == (True, "beating")
