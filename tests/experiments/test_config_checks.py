"""The checks a TrainConfig passes: each bad value or contradicting pair of options is refused by name."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from sb3_ar4e.experiments import TrainConfig
from sb3_ar4e.experiments.config_checks import POSITIVE_FIELDS, check_field_types


def test_inconsistent_options_are_refused():
    with pytest.raises(ValueError, match="intrinsic_only"):
        TrainConfig(method="none", intrinsic_only=True)
    with pytest.raises(ValueError, match="method='ar4e'"):
        TrainConfig(method="icm", losses="L_F1+L_I")
    with pytest.raises(ValueError, match="n_envs"):
        TrainConfig(n_envs=0)
    assert TrainConfig(episodic_novelty="reachability", lifelong_novelty=True).lifelong_novelty is True  # landmarks
    assert TrainConfig(episodic_novelty="reachability").episodic_novelty == "reachability"
    assert TrainConfig(episodic_novelty="reachability", lifelong_novelty="rnd").lifelong_novelty == "rnd"
    with pytest.raises(ValueError, match="lifelong_novelty must be one of False, True, 'rnd', got 'counts'"):
        TrainConfig(lifelong_novelty="counts")
    with pytest.raises(ValueError, match="lifelong_novelty acts on the factor of episodic_novelty"):
        TrainConfig(episodic_novelty=None, lifelong_novelty="rnd")
    with pytest.raises(ValueError, match="novelty_kwargs sets the episodic factor's class: set episodic_novelty"):
        TrainConfig(episodic_novelty=None, novelty_kwargs={"updates": 4})
    with pytest.raises(ValueError, match="novelty_kwargs: EpisodicReachability has no setting updatez"):
        TrainConfig(episodic_novelty="reachability", novelty_kwargs={"updatez": 4})
    with pytest.raises(ValueError, match="novelty_kwargs: train_interval >= 1, batch_size >= 2 and updates >= 0"):
        TrainConfig(episodic_novelty="reachability", novelty_kwargs={"updates": -1})


def test_remedy_fields_are_checked_and_refused_without_curiosity():
    with pytest.raises(ValueError, match="episodic_novelty must be one of"):
        TrainConfig(episodic_novelty="pixels")
    with pytest.raises(ValueError, match="normalize_features set the curiosity module"):
        TrainConfig(method="none", normalize_features=True)
    assert TrainConfig(method="none", timeout_as_terminal=True).timeout_as_terminal  # the agent's, not the module's


def test_a_non_number_in_a_numeric_field_is_named():
    with pytest.raises(ValueError, match="learning_rate must be a number, got 'abc'"):
        TrainConfig(learning_rate="abc")
    with pytest.raises(ValueError, match="n_envs must be an int"):
        TrainConfig(n_envs=2.5)
    with pytest.raises(ValueError, match="novelty_after_normalization must be True or False, got 'yes'"):
        TrainConfig(novelty_after_normalization="yes")


@pytest.mark.parametrize("name", POSITIVE_FIELDS)
def test_a_count_below_one_is_refused_by_name(name):
    with pytest.raises(ValueError, match=f"{name} must be at least 1, got 0"):
        TrainConfig(**{name: 0})


def test_field_types_are_read_from_the_annotations_of_any_dataclass():
    @dataclass
    class Settings:
        rate: float | None = None
        count: int = 1
        flag: bool = False

    check_field_types(Settings(rate=None, count=3, flag=True))
    check_field_types(Settings(rate=1))  # an int is a number
    with pytest.raises(ValueError, match="count must be an int, got True"):
        check_field_types(Settings(count=True))
    with pytest.raises(ValueError, match="flag must be True or False, got 1"):
        check_field_types(Settings(flag=1))
