"""The curiosity sampler: its values reach the module and the wrapper that a trial trains with."""

from __future__ import annotations

import copy

import optuna
import pytest
from rl_zoo3.utils import get_wrapper_class

from sb3_ar4e import VecTimeoutAsTerminal
from sb3_ar4e.callback import find_reward_wrapper
from sb3_ar4e.zoo import CURIOSITY_SEARCH_SPACE, sample_curiosity_params
from sb3_ar4e.zoo.tuning import with_curiosity_params

ENTRY = [
    {"sb3_ar4e.AR4ERewardWrapper": {"module": "icm", "module_kwargs": {"eta": 0.01, "beta": 0.2}}},
    "sb3_ar4e.VecTimeoutAsTerminal",
]
POINT = {
    "eta": 0.05,
    "beta": 0.3,
    "learning_rate": 5e-4,
    "normalize_reward": "balanced",
    "episodic_novelty": "phi",
}


def test_the_sampler_draws_every_parameter_within_its_space() -> None:
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for _ in range(20):
        trial = study.ask()
        module_kwargs, wrapper_kwargs = sample_curiosity_params(trial)
        assert set(module_kwargs) | set(wrapper_kwargs) == set(CURIOSITY_SEARCH_SPACE) == set(trial.params)
        assert set(wrapper_kwargs) == {"episodic_novelty"}
        for name, value in trial.params.items():
            space = CURIOSITY_SEARCH_SPACE[name]
            if isinstance(space, list):
                assert value in space
            else:
                assert space[1] <= value <= space[2]
        study.tell(trial, 0.0)
    assert len({trial.params["eta"] for trial in study.trials}) == 20


def test_a_trials_values_reach_the_module_and_the_wrapper(make_venv) -> None:
    given = copy.deepcopy(ENTRY)
    module_kwargs, wrapper_kwargs = sample_curiosity_params(optuna.trial.FixedTrial(POINT))
    entry = with_curiosity_params(given, module_kwargs, wrapper_kwargs)
    assert given == ENTRY  # the file's entry stays as it was for the next trial

    env = get_wrapper_class({"vec_env_wrapper": entry}, "vec_env_wrapper")(make_venv())
    assert isinstance(env, VecTimeoutAsTerminal)
    wrapper = find_reward_wrapper(env)
    module = wrapper.module
    assert type(module).__name__ == "ICMModule"  # the file's method is kept
    assert module.eta == 0.05 and module.beta == 0.3
    assert module.optimizer.param_groups[0]["lr"] == 5e-4
    assert module.reward_normalizer.mode == "balanced"
    assert wrapper.episodic_novelty.code == "phi"


def test_tuning_needs_a_curiosity_wrapper_in_the_entry() -> None:
    with pytest.raises(ValueError, match="has no sb3_ar4e.AR4ERewardWrapper"):
        with_curiosity_params(["sb3_ar4e.VecTimeoutAsTerminal"], {}, {})
    assert with_curiosity_params("sb3_ar4e.AR4ERewardWrapper", {"eta": 0.1}, {}) == [
        {"sb3_ar4e.AR4ERewardWrapper": {"module_kwargs": {"eta": 0.1}}}
    ]
