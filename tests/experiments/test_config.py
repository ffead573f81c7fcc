"""TrainConfig: paper defaults, canonical names that list the valid values, JSON and resume checks."""

from __future__ import annotations

import dataclasses

import pytest

from sb3_ar4e.experiments import ConfigMismatchError, TrainConfig
from sb3_ar4e.experiments.labels import distinguishing_labels
from sb3_ar4e.experiments.presets import preset_values
from sb3_ar4e.experiments.run_dir import RunDirError, read_run_config, write_run_config


def test_defaults_are_the_papers_values_but_the_measured_remedies():
    ar4e = TrainConfig(method="ar4e").resolved()
    assert (ar4e.beta, ar4e.triplet_gamma, ar4e.margin) == (0.4, 1.0, 3e-5)
    # the remedies that measured best (docs/results.md), eta then the scale of the normalised reward
    assert (ar4e.normalize_features, ar4e.normalize_reward, ar4e.episodic_novelty) == ("reward", "action", "frame")
    assert ar4e.timeout_as_terminal and ar4e.adam_eps == 1e-8 and ar4e.eta == 0.01
    paper = TrainConfig(method="ar4e", **preset_values("paper")).resolved()
    assert paper.eta == 10.0 and paper.curiosity_learning_rate == 1e-4 and paper.share_features
    assert (ar4e.learning_rate, ar4e.lstm_hidden_size) == (1e-4, 256)
    assert ar4e.curiosity_learning_rate == 1e-3  # not the paper's 1e-4: see docs/results.md
    assert (ar4e.n_steps, ar4e.gamma, ar4e.gae_lambda, ar4e.ent_coef, ar4e.max_grad_norm) == (20, 0.99, 1.0, 0.01, 40)
    icm = TrainConfig(method="icm", normalize_reward=None).resolved()
    assert (icm.eta, icm.beta) == (0.01, 0.2)
    paper_finetune = TrainConfig(method="ar4e", init_from="runs/pre", **preset_values("paper")).resolved()
    assert paper_finetune.eta == 1.0  # Table II fine-tuning
    assert TrainConfig(method="ar4e", init_from="runs/pre").resolved().eta == 0.001  # a tenth, as 10 -> 1
    assert TrainConfig(method="ar4e", eta=3.0, init_from="runs/pre").resolved().eta == 3.0


@pytest.mark.parametrize(
    ("changes", "listed"),
    [
        ({"method": "rnd"}, "ar4e, icm, none"),
        ({"algo": "dqn"}, "recurrent_a2c, a2c, ppo, recurrent_ppo"),
        ({"setting": "medium"}, "'dense', 'sparse', 'very_sparse'"),
        ({"losses": "L_F3"}, "L_I, L_F, L_F1+L_I, L_F2+L_I, L_F+L_I"),
    ],
)
def test_unknown_values_list_the_valid_ones(changes, listed):
    with pytest.raises(ValueError, match="valid|expected") as error:
        TrainConfig(**changes)
    assert listed in str(error.value)


def test_names_and_canonical_spellings():
    assert TrainConfig().run_name() == "ar4e-dense-s0"
    config = TrainConfig(method="AR4E", setting="very-sparse", losses="l_f1 + l_i", seed=2)
    assert (config.method, config.setting, config.losses) == ("ar4e", "very_sparse", "L_F1+L_I")
    assert config.run_name() == "ar4e-L_F1+L_I-very_sparse-s2"
    assert TrainConfig(method="none", algo="ppo").run_name() == "none-ppo-dense-s0"
    assert TrainConfig(method="none").label() == "A2C without curiosity"
    assert TrainConfig(intrinsic_only=True).run_name() == "ar4e-intrinsic-dense-s0"


def test_json_round_trip_and_unknown_fields(tmp_path):
    config = TrainConfig(method="icm", env_kwargs={"actions": ("MOVE_FORWARD", "NOOP")}).resolved()
    write_run_config(tmp_path, config)
    assert read_run_config(tmp_path) == config
    with pytest.raises(ValueError, match="learning_rat"):
        TrainConfig.from_dict({"learning_rat": 1e-3})


def test_resume_check_names_every_differing_field(tmp_path):
    run = TrainConfig(seed=0, n_envs=8).resolved()
    run.check_resumable(TrainConfig(seed=0, n_envs=8, total_timesteps=10**6, device="cpu"), tmp_path)
    with pytest.raises(ConfigMismatchError) as error:
        run.check_resumable(TrainConfig(seed=1, n_envs=4, eta=2.0), tmp_path)
    assert set(error.value.differences) == {"seed", "n_envs", "eta"}
    assert "seed: run has 0, requested 1" in str(error.value)


def test_unreadable_run_directories_are_named(tmp_path):
    with pytest.raises(RunDirError, match="nowhere"):
        read_run_config(tmp_path / "nowhere")
    (tmp_path / "config.json").write_text("{not json")
    with pytest.raises(RunDirError, match=str(tmp_path)):
        read_run_config(tmp_path)


def test_label_names_changed_hyperparameters_so_curves_never_merge_them():
    assert TrainConfig(method="ar4e", seed=3, total_timesteps=10**6, logdir="elsewhere").label() == "AR4E"
    assert TrainConfig(method="ar4e", eta=0.01).label() == "AR4E"  # the default value, spelled out
    changed = TrainConfig(method="icm", eta=0.1, learning_rate=7e-4)
    assert changed.changed_hyperparameters() == {"eta": 0.1, "learning_rate": 7e-4}
    assert changed.label() == "ICM (eta=0.1, learning_rate=0.0007)"
    assert (
        TrainConfig(method="none", env_kwargs={"frame_repeat": 2}).label()
        == "A2C without curiosity (env_kwargs.frame_repeat=2)"
    )


def test_label_names_the_preset_a_run_holds_and_what_it_changes_from_it():
    search = TrainConfig.from_preset("search", method="ar4e")
    assert search.nearest_preset() == "search" and search.label() == "AR4E (search)"
    assert TrainConfig.from_preset("search", method="ar4e", eta=0.05).label() == "AR4E (search, eta=0.05)"
    assert TrainConfig.from_preset("search", method="none").label() == "A2C without curiosity (search)"
    assert TrainConfig.from_preset("paper", method="icm").label() == "ICM (paper)"
    # a run built field by field is named by what it holds; the field defaults on a tie
    assert TrainConfig(method="ar4e", **preset_values("sil")).label() == "AR4E (sil)"
    assert TrainConfig(method="ar4e", learning_rate=7e-4).label() == "AR4E (learning_rate=0.0007)"
    # a factor other than the preset's takes none of its settings, as `train` builds it
    position = TrainConfig.from_preset("search", method="ar4e", episodic_novelty="position")
    assert position.novelty_kwargs == {} and position.label() == "AR4E (search, episodic_novelty=position)"
    # the maze's env_kwargs add to the preset's living_reward: only the key it adds is named
    maze = TrainConfig.from_preset("search", task="maze", env_kwargs={"size": [2, 3]})
    assert maze.label() == "AR4E (search, env_kwargs.size=[2, 3])"


def test_label_names_the_keys_of_a_dict_that_differ_from_the_presets():
    # a changed key of the preset's own dict, a key it lacks, and one of its keys dropped (built field by field)
    updates = TrainConfig.from_preset("search", method="ar4e", novelty_kwargs={"updates": 8})
    assert updates.label() == "AR4E (search, novelty_kwargs.updates=8)"
    search = TrainConfig.from_preset("search", method="ar4e")
    dropped = dataclasses.replace(search, env_kwargs={"size": [2, 3]}, task="maze")
    assert dropped.label() == "AR4E (search, env_kwargs.size=[2, 3], no env_kwargs.living_reward)"
    # so two runs whose dicts differ in any key never share a label
    assert dropped.label() != dataclasses.replace(search, env_kwargs={"size": [2, 3], "living_reward": 0}).label()


def test_distinguishing_labels_name_the_preset_only_where_the_runs_hold_several():
    search = [TrainConfig.from_preset("search", method=method) for method in ("ar4e", "none")]
    assert distinguishing_labels(search) == ["AR4E", "A2C without curiosity"]
    mixed = [*search, TrainConfig(method="ar4e"), TrainConfig.from_preset("search", method="ar4e", eta=0.05)]
    assert distinguishing_labels(mixed) == [
        "AR4E (search)",
        "A2C without curiosity (search)",
        "AR4E",
        "AR4E (search, eta=0.05)",
    ]


def test_distinguishing_labels_name_only_what_differs_among_the_runs():
    shared = {"n_envs": 2, "env_kwargs": {"episode_timeout": 120}}
    configs = [TrainConfig(method="ar4e", **shared), TrainConfig(method="ar4e", eta=1.0, **shared)]
    configs.append(TrainConfig(method="none", **shared))
    assert distinguishing_labels(configs) == ["AR4E", "AR4E (eta=1)", "A2C without curiosity"]
    assert distinguishing_labels(configs[:1]) == ["AR4E"]  # alone, nothing distinguishes it


def test_the_paper_preset_restores_the_papers_values_and_leaves_a_run_without_curiosity_alone():
    from sb3_ar4e.experiments.presets import PRESETS, preset_values

    paper = TrainConfig(**preset_values("paper"))
    assert paper.curiosity_learning_rate == 1e-4 and paper.learning_rate == 1e-4
    assert not paper.normalize_features and paper.normalize_reward is None and paper.episodic_novelty is None
    assert not paper.timeout_as_terminal and paper.total_reward_clip is None
    none = TrainConfig(method="none", **preset_values("paper", "none"))  # no module field for method none
    assert none.learning_rate == 1e-4
    assert set(PRESETS["paper"]) >= set(preset_values("paper", "none"))
    with pytest.raises(ValueError, match="valid: paper, sil, search, base"):
        preset_values("fast")


def test_the_sil_preset_is_the_dense_learner_and_a_run_without_curiosity_imitates_its_one_reward():
    from sb3_ar4e.experiments.builders import algorithm_kwargs
    from sb3_ar4e.experiments.presets import preset_values

    ar4e = algorithm_kwargs(TrainConfig(method="ar4e", **preset_values("sil")))
    assert (ar4e["learning_rate"], ar4e["sil_updates"], ar4e["sil_reward"]) == (7e-4, 2, "extrinsic")
    assert not TrainConfig(**preset_values("sil")).timeout_as_terminal
    none = TrainConfig(method="none", **preset_values("sil", "none"))
    assert (none.sil_updates, none.sil_reward) == (2, "total")  # the docs' no-curiosity rows


def test_from_preset_builds_what_train_starts_a_new_run_from():
    from sb3_ar4e.experiments.presets import preset_values

    ar4e = TrainConfig.from_preset(setting="very_sparse", seed=1)
    assert ar4e == TrainConfig(setting="very_sparse", seed=1, **preset_values("search"))
    assert (ar4e.episodic_novelty, ar4e.sil_replay, ar4e.env_kwargs) == (
        "reachability",
        "rewarded",
        {"living_reward": 0},
    )
    none = TrainConfig.from_preset(method="none")
    assert (none.gamma, none.sil_updates, none.curiosity_epochs) == (0.999, 2, 1)  # no module field, r_e at 0.999
    assert TrainConfig.from_preset(algo="ppo") == TrainConfig(algo="ppo")  # self-imitation is RecurrentA2C's
    assert TrainConfig.from_preset("base") == TrainConfig()
    maze = TrainConfig.from_preset(task="maze", env_kwargs={"size": [2, 3]})
    assert maze.env_kwargs == {"living_reward": 0, "size": [2, 3]}  # adds to the preset's keys
    assert TrainConfig.from_preset(episodic_novelty="position").novelty_kwargs == {}  # reachability's settings go
    with pytest.raises(ValueError, match="unknown preset 'fast'"):
        TrainConfig.from_preset("fast")


def test_a_config_saved_before_the_remedy_fields_reads_back_as_it_was_trained(tmp_path):
    from sb3_ar4e.experiments.presets import ADDED_FIELDS

    old = {k: v for k, v in TrainConfig(method="ar4e", setting="sparse").to_dict().items() if k not in ADDED_FIELDS}
    config = TrainConfig.from_saved(old)
    for name, value in ADDED_FIELDS.items():
        assert getattr(config, name) == value, name
    # a saved config keeps its own values, and a new run takes today's defaults
    assert TrainConfig.from_saved({**old, "episodic_novelty": "frame"}).episodic_novelty == "frame"
    assert TrainConfig.from_dict(old).to_dict() == TrainConfig(method="ar4e", setting="sparse").to_dict()


def test_a_run_without_curiosity_saved_with_the_papers_values_still_reads_back(tmp_path):
    saved = TrainConfig(method="none").to_dict()
    saved.update(normalize_features=False, normalize_reward=None, episodic_novelty=None)  # as before the defaults
    assert TrainConfig.from_saved(saved).normalize_features is False
