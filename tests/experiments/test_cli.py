"""python -m sb3_ar4e: help texts, every subcommand on a tiny real run, and bad input that lists the valid values."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from sb3_ar4e.experiments.episodes import read_episodes
from tests.experiments.conftest import run_cli


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        ((), ("train", "evaluate", "plot", "python -m sb3_ar4e train --method ar4e")),
        (("train",), ("--method {ar4e,icm,none}", "--losses ROW", "--resume RUN", "--init-from RUN", "(default: 8)")),
        (("evaluate",), ("--episodes", "--deterministic", "--setting", "success ratio")),
        (("plot",), ("--out", "Fig. 6", "Fig. 3", "floor plan")),
    ],
)
def test_help_texts(capsys, argv, expected):
    status, out, _ = run_cli(capsys, *argv, "--help")
    assert status == 0
    words = " ".join(out.split())  # argparse wraps lines at the terminal width
    for text in expected:
        assert text in words


@pytest.mark.parametrize(
    ("argv", "listed"),
    [
        (("train", "--method", "rnd"), "choose from ar4e, icm, none"),
        (("train", "--setting", "medium"), "choose from dense, sparse, very_sparse"),
        (("train", "--algo", "dqn"), "choose from recurrent_a2c, a2c, ppo, recurrent_ppo"),
        (("train", "--losses", "L_F3"), "L_I, L_F, L_F1+L_I, L_F2+L_I, L_F+L_I"),
        (("train", "--set", "learning_rat=1"), "learning_rate"),
        (("train", "--method", "icm", "--losses", "L_F1+L_I", "--timesteps", "0"), "needs method=ar4e"),
        (("plot", "nowhere/at-all"), "nowhere/at-all is not a run directory"),
        (("evaluate", "nowhere/at-all"), "nowhere/at-all is not a run directory"),
    ],
)
def test_bad_input_is_named_with_the_valid_values(capsys, argv, listed):
    status, _, err = run_cli(capsys, *argv)
    assert status == 2
    assert listed in err.replace("'", "")  # argparse quotes the choices in some Python versions


def test_resume_with_another_config_says_what_differs(capsys, trained_run):
    status, _, err = run_cli(capsys, "train", "--resume", str(trained_run), "--seed", "3", "--method", "icm")
    assert status == 2
    assert "method: run has 'ar4e', requested 'icm'" in err and "seed: run has 0, requested 3" in err


def test_train_evaluate_plot(capsys, tmp_path):
    # 50 steps run as two whole rollouts of 20 x 2 envs: the progress total says 80, not 80/50 (160%)
    train_args = ["train", "--method", "icm", "--setting", "sparse", "--timesteps", "50", "--n-envs", "2"]
    train_args += ["--logdir", str(tmp_path), "--device", "cpu", "--progress", "lines"]
    status, out, _ = run_cli(capsys, *train_args, "--set", 'env_kwargs={"episode_timeout": 80}')
    run_dir = tmp_path / "icm-sparse-s0"
    assert status == 0 and f"Run directory: {run_dir}" in out and f") on sparse into {run_dir}" in out
    assert "step 80/80 (100%)" in out and "steps/s" in out and "success 0% (last 2 ep)" in out
    assert len(read_episodes(run_dir / "episodes.csv")["step"]) == 4  # 40 steps per env, 20-step episodes

    status, out, _ = run_cli(capsys, "evaluate", str(run_dir), "--episodes", "2", "--episode-timeout", "40")
    assert status == 0 and "success ratio  0.00 +/- 0.00 %" in out
    assert "episode 1/2 | success 0/1" in out and "episode 2/2 | success 0/2" in out  # progress on a pipe
    assert (run_dir / "evaluation-sparse-stochastic.json").is_file()

    status, out, _ = run_cli(capsys, "plot", str(run_dir), "--out", str(tmp_path / "plots"))
    assert status == 0
    assert sorted(p.name for p in (tmp_path / "plots").iterdir()) == ["curves.png", "map-icm-sparse-s0.png"]


def test_train_names_the_maze_not_a_reward_setting(capsys, tmp_path):
    args = ["train", "--task", "maze", "--method", "none", "--timesteps", "40", "--n-envs", "2"]
    args += ["--logdir", str(tmp_path), "--device", "cpu", "--progress", "lines"]
    status, out, _ = run_cli(capsys, *args, "--set", 'env_kwargs={"size": "small", "episode_timeout": 80}')
    assert status == 0 and f"on maze into {tmp_path / 'none-maze-s0'}" in out and "on dense" not in out


def test_preset_paper_sets_the_papers_values_under_the_options_given(tmp_path):
    from sb3_ar4e.experiments import TrainConfig
    from sb3_ar4e.experiments.cli import build_parser, config_overrides

    args = build_parser().parse_args(["train", "--preset", "paper", "--set", "learning_rate=7e-4"])
    overrides = config_overrides(args)
    assert overrides["curiosity_learning_rate"] == 1e-4 and overrides["learning_rate"] == 7e-4
    args = build_parser().parse_args(["train", "--preset", "paper", "--method", "none"])
    assert "curiosity_learning_rate" not in config_overrides(args)
    # the paper's ICM row keeps its own policy CNN: phi is AR4E's forward model's
    icm = TrainConfig.from_dict(
        config_overrides(build_parser().parse_args(["train", "--preset", "paper", "--method", "icm"]))
    )
    assert icm.curiosity_learning_rate == 1e-4 and not icm.share_features
    args = build_parser().parse_args(["train", "--preset", "search", "--set", 'env_kwargs={"living_reward": -1e-4}'])
    assert config_overrides(args)["env_kwargs"] == {"living_reward": -1e-4}  # a key given wins over the preset's


def test_preset_settings_of_a_factor_are_dropped_with_the_factor():
    from sb3_ar4e.experiments import TrainConfig
    from sb3_ar4e.experiments.cli import build_parser, config_overrides

    # search's novelty_kwargs are reachability's: the position code would refuse them
    args = build_parser().parse_args(["train", "--preset", "search", "--set", "episodic_novelty=position"])
    overrides = config_overrides(args)
    assert "novelty_kwargs" not in overrides and overrides["episodic_novelty"] == "position"
    assert TrainConfig.from_dict(overrides).resolved().novelty_kwargs == {}
    argv = ["--set", "episodic_novelty=reachability", "--set", 'novelty_kwargs={"updates": 2}']
    args = build_parser().parse_args(["train", "--preset", "search", *argv])
    assert config_overrides(args)["novelty_kwargs"] == {"updates": 2, "learning_rate": 1e-3}  # the same factor


@pytest.mark.parametrize(
    ("argv", "preset", "method"),
    [
        ([], "search", "ar4e"),
        (["--method", "none"], "search", "none"),
        (["--algo", "ppo"], "base", "ar4e"),  # self-imitation is RecurrentA2C's
        (["--preset", "base"], "base", "ar4e"),
        (["--preset", "sil", "--method", "icm"], "sil", "icm"),
    ],
)
def test_a_new_run_starts_from_the_default_preset(argv, preset, method):
    from sb3_ar4e.experiments import TrainConfig
    from sb3_ar4e.experiments.cli import build_parser, config_overrides
    from sb3_ar4e.experiments.presets import preset_values

    args = build_parser().parse_args(["train", *argv])
    config = TrainConfig.from_dict(config_overrides(args, new_run=True)).resolved()
    expected = TrainConfig.from_dict({**preset_values(preset, method), **config_overrides(args)}).resolved()
    assert config == expected
    assert (config.sil_updates, config.episodic_novelty) == {
        "search": (2, "reachability" if method != "none" else "frame"),
        "sil": (2, "frame"),
        "base": (0, "frame"),
    }[preset]


def test_a_resumed_run_keeps_its_own_values(capsys, tmp_path):
    from sb3_ar4e.experiments.run_dir import read_run_config

    args = ["--method", "none", "--n-envs", "2", "--logdir", str(tmp_path), "--device", "cpu", "--progress", "none"]
    args += ["--set", 'env_kwargs={"episode_timeout": 80}']
    assert run_cli(capsys, "train", *args, "--preset", "base", "--timesteps", "40")[0] == 0
    run_dir = tmp_path / "none-dense-s0"
    # a default preset applied to the resume would differ from the run's config, which train refuses
    status, out, err = run_cli(capsys, "train", "--resume", str(run_dir), "--timesteps", "80", "--progress", "none")
    assert status == 0, err
    assert f"Resuming {run_dir}" in out and read_run_config(run_dir).sil_updates == 0


KEPT_RUNS = Path(__file__).parents[2] / "docs" / "results" / "remedies"
# where a run is kept and how long it runs, not what it trains
_NOT_TRAINING = {"logdir", "name", "total_timesteps", "checkpoint_freq", "progress", "device"}


MAZE_2X3 = ["--task", "maze", "--set", 'env_kwargs={"size": [2, 3]}']  # living_reward 0 comes from the preset


@pytest.mark.parametrize(
    ("argv", "kept_run"),
    [
        (["--setting", "very_sparse", "--seed", "1"], "ar4e-vsparse-sil-rewarded-u8-reach-u4-s1"),
        (["--method", "none", "--setting", "very_sparse", "--seed", "0"], "none-vsparse-sil-rewarded-g999-s0"),
        ([*MAZE_2X3, "--seed", "0"], "ar4e-maze2x3-sil-rewarded-u8-reach-u4-s0"),
    ],
)
def test_preset_search_is_the_screened_configuration(argv, kept_run):
    from sb3_ar4e.experiments import TrainConfig
    from sb3_ar4e.experiments.cli import build_parser, config_overrides

    args = build_parser().parse_args(["train", "--preset", "search", *argv])
    config = TrainConfig(**config_overrides(args)).resolved().to_dict()
    kept = TrainConfig.from_saved(json.loads((KEPT_RUNS / kept_run / "config.json").read_text())).resolved().to_dict()
    differences = {k: (config[k], kept[k]) for k in config if k not in _NOT_TRAINING and config[k] != kept[k]}
    assert differences == {}
