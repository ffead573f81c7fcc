"""The parts of studies that need no Ray: the grid, the spec, the tables and report, Tune checkpoint bundles
on a node without the run directory, and the install hint when Ray is missing."""

from __future__ import annotations

import dataclasses
import json
import shutil
import sys
import types

import numpy as np
import pytest

from sb3_ar4e.experiments import TrainConfig, latest_checkpoint, read_episodes, train
from sb3_ar4e.experiments.checkpoints import MODEL_FILE, MODULE_FILE, STATE_FILE, read_checkpoint_state
from sb3_ar4e.experiments.study import (
    StudyError,
    StudyPaths,
    StudySpec,
    build_grid,
    parse_seeds,
    read_spec,
    steps_to_success,
    write_report,
)
from sb3_ar4e.experiments.study.bundle import BUNDLE_EPISODES, pack_bundle, unpack_bundle
from sb3_ar4e.experiments.study.spec import write_spec
from sb3_ar4e.experiments.study.tables import cell_rows, read_run_row
from tests.experiments.conftest import make_synthetic_run, run_cli, tiny_config


def test_grid_is_every_cell_seed_first_with_loss_rows_for_ar4e_only():
    base = TrainConfig(total_timesteps=500, n_envs=2)
    configs = build_grid(["ar4e", "icm", "none"], ["dense", "very-sparse"], [0, 1], base, ["L_F+L_I", "l_f1 + l_i"])
    names = [config.run_name() for config in configs]
    assert len(names) == len(set(names)) == 2 * 2 * (2 + 1 + 1)
    assert names[:4] == ["ar4e-dense-s0", "ar4e-L_F1+L_I-dense-s0", "icm-dense-s0", "none-dense-s0"]
    assert all(c.seed == 0 for c in configs[:8]) and all(c.seed == 1 for c in configs[8:])
    assert {c.losses for c in configs if c.method != "ar4e"} == {"L_F+L_I"}
    assert all(c.total_timesteps == 500 and c.n_envs == 2 for c in configs)


def test_grid_names_the_cell_a_value_breaks():
    with pytest.raises(ValueError, match="cell none/dense/seed 0: eta and beta"):
        build_grid(["ar4e", "none"], ["dense"], [0], TrainConfig(eta=1.0))
    with pytest.raises(ValueError, match="unknown method 'rnd'"):
        build_grid(["rnd"], ["dense"], [0])
    with pytest.raises(ValueError, match="at least one of seeds"):
        build_grid(["ar4e"], ["dense"], [])


def test_grid_takes_one_base_per_method():
    bases = {"ar4e": TrainConfig(eta=1.0), "none": TrainConfig(method="none", learning_rate=7e-4)}
    ar4e, none = build_grid(["ar4e", "none"], ["dense"], [0], bases)
    assert (ar4e.eta, ar4e.learning_rate) == (1.0, 1e-4) and (none.eta, none.learning_rate) == (None, 7e-4)
    with pytest.raises(ValueError, match="no base config for method 'icm'"):
        build_grid(["icm"], ["dense"], [0], bases)


def test_study_cells_start_from_their_methods_preset_values(capsys, tmp_path):
    from sb3_ar4e.experiments.cli import build_parser
    from sb3_ar4e.experiments.study.cli import spec_from_args

    argv = ["study", "--out", str(tmp_path), "--methods", "AR4E,none", "--settings", "dense", "--seeds", "0"]
    ar4e, none = spec_from_args(build_parser().parse_args(argv)).configs
    assert (ar4e.method, ar4e.episodic_novelty, ar4e.gamma) == ("ar4e", "reachability", 0.99)
    assert (none.method, none.sil_updates, none.gamma) == ("none", 2, 0.999)  # no module field, r_e at 0.999


def test_parse_seeds_takes_lists_and_ranges():
    assert parse_seeds("0,1, 2") == [0, 1, 2]
    assert parse_seeds("3-5,9") == [3, 4, 5, 9]
    with pytest.raises(ValueError):
        parse_seeds("a")


def test_spec_round_trips_and_rejects_duplicate_cells(tmp_path):
    spec = StudySpec(build_grid(["ar4e", "none"], ["sparse"], [0, 1]), gpus_per_trial=0.5, max_concurrent=3)
    write_spec(tmp_path, spec)
    again = read_spec(tmp_path)
    assert again.names() == spec.names() and again.configs == spec.configs
    assert again.resources() == {"cpu": 1.0, "gpu": 0.5} and again.max_concurrent == 3
    with pytest.raises(ValueError, match="share run name"):
        StudySpec([TrainConfig(), TrainConfig()])
    with pytest.raises(StudyError, match="is not a study"):
        read_spec(tmp_path / "nothing")


def test_default_cpus_per_trial_follows_torch_threads():
    assert StudySpec([TrainConfig(n_envs=16)]).cpus_per_trial == 1.0
    assert StudySpec([TrainConfig(torch_threads=3)]).cpus_per_trial == 3.0


def test_steps_to_success_needs_a_full_window():
    steps = np.arange(1, 9) * 100
    success = np.array([1, 0, 1, 1, 0, 1, 1, 1])
    # windows of 3 ending at episodes 3..8: 2/3, 2/3, 2/3, 2/3, 2/3, 3/3
    assert steps_to_success(steps, success, 0.5, 3) == 300
    assert steps_to_success(steps, success, 0.9, 3) == 800
    assert steps_to_success(steps, success, 0.9, 1) == 100  # the first episode alone, with a window of 1
    assert steps_to_success(steps[:2], success[:2], 0.5, 3) is None
    assert steps_to_success(steps, np.zeros(8), 0.5, 3) is None


def make_synthetic_study(root, methods=("ar4e", "none"), seeds=(0, 1)):
    """A study folder whose runs are synthetic (no env): success rises from 0 to 1 over 60 episodes."""
    configs = build_grid(list(methods), ["dense"], list(seeds), TrainConfig(total_timesteps=10**9))
    write_spec(root, StudySpec(configs, window=10))
    for config in configs:
        make_synthetic_run(StudyPaths(root).runs, config.method, config.seed)
    return configs


def test_tables_average_the_seeds_of_each_method_and_setting(tmp_path):
    make_synthetic_study(tmp_path)
    paths = StudyPaths(tmp_path)
    rows = [read_run_row(paths.run(name), window=10) for name in read_spec(tmp_path).names()]
    cells = cell_rows(rows)
    assert [(cell.label, cell.setting, len(cell.runs)) for cell in cells] == [
        ("AR4E", "dense", 2),
        ("A2C without curiosity", "dense", 2),
    ]
    ar4e = cells[0]
    per_seed = [read_episodes(paths.run(f"ar4e-dense-s{seed}") / "episodes.csv")["success"].mean() for seed in (0, 1)]
    assert ar4e.mean_std("success_ratio") == pytest.approx((np.mean(per_seed), np.std(per_seed)))
    median, reached = ar4e.steps_to(0.5)
    assert reached == sum(run.steps_to[0.5] is not None for run in ar4e.runs) > 0
    assert median == np.median([run.steps_to[0.5] for run in ar4e.runs if run.steps_to[0.5] is not None])


def test_report_writes_curves_and_tables_without_ray(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # the report reads run directories only
    make_synthetic_study(tmp_path)
    report = write_report(tmp_path)
    names = {path.name for path in report.files}
    assert names == {"curves.png", "success.md", "success.csv", "runs.csv"}
    assert (tmp_path / "report" / "curves.png").stat().st_size > 10_000
    table = (tmp_path / "report" / "success.csv").read_text().splitlines()
    assert table[0].startswith("method,setting,seeds,") and "steps_to_50_median" in table[0]
    assert [line.split(",")[:3] for line in table[1:]] == [
        ["AR4E", "dense", "2"],
        ["A2C without curiosity", "dense", "2"],
    ]
    markdown = (tmp_path / "report" / "success.md").read_text()
    assert "| AR4E | dense | 2 |" in markdown and "steps to 90%" in markdown
    # synthetic runs have no checkpoint: their steps are their last episode's, short of the budget
    assert set(report.trials.values()) == {"running or stopped (" + f"{row.steps:,}" + " steps)" for row in report.runs}


def test_study_without_ray_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)
    status, _, err = run_cli(capsys, "study", "--out", str(tmp_path / "s"), "--methods", "none", "--seeds", "0")
    assert status == 2
    assert 'pip install "sb3-ar4e[study]"' in err
    assert not (tmp_path / "s").exists()


def test_study_with_a_ray_older_than_2_41_says_so(tmp_path, monkeypatch, capsys):
    old_ray, old_tune = types.ModuleType("ray"), types.ModuleType("ray.tune")  # Ray 2.40 has no ray.tune.report
    old_ray.__version__, old_ray.tune = "2.40.0", old_tune
    monkeypatch.setitem(sys.modules, "ray", old_ray)
    monkeypatch.setitem(sys.modules, "ray.tune", old_tune)
    status, _, err = run_cli(capsys, "study", "--out", str(tmp_path / "s"), "--methods", "none", "--seeds", "0")
    assert status == 2
    assert "Ray Tune 2.41 or later, this is Ray 2.40.0" in err and "sb3-ar4e[study]" in err


def test_study_help_and_dry_run(capsys, tmp_path):
    status, out, _ = run_cli(capsys, "study", "--help")
    words = " ".join(out.split())
    assert status == 0
    for text in ("--methods", "--settings", "--seeds", "--resume DIR", "--report DIR", "--address", "--cpus-per-trial"):
        assert text in words
    status, out, _ = run_cli(capsys, "study", "--out", str(tmp_path), "--dry-run", "--seeds", "0-1", "--timesteps", "9")
    assert status == 0 and "18 trials, 9 steps" in out and "very_sparse-s1" in out
    assert not (tmp_path / "study.json").exists()
    status, _, err = run_cli(capsys, "study", "--out", str(tmp_path), "--methods", "none", "--set", "eta=1")
    assert status == 2 and "the cells of method none: eta and beta" in err


def test_bundle_rebuilds_a_run_on_a_node_without_its_directory(tmp_path):
    config = tiny_config(tmp_path, method="icm", total_timesteps=120)  # 30-step episodes end at 60 and 120
    run_dir = train(config, tmp_path / "origin", progress="none")
    checkpoint = run_dir / "checkpoints" / "step-0000000080"
    state = read_checkpoint_state(checkpoint)
    bundle = pack_bundle(checkpoint, run_dir)
    assert {p.name for p in bundle.iterdir()} >= {MODEL_FILE, MODULE_FILE, STATE_FILE, BUNDLE_EPISODES}
    assert (bundle / BUNDLE_EPISODES).stat().st_size == state.episodes_bytes
    stored = shutil.copytree(bundle, tmp_path / "tune-storage")  # what Tune keeps
    shutil.rmtree(bundle)

    elsewhere = tmp_path / "other-node" / run_dir.name
    start = unpack_bundle(stored, elsewhere)
    assert read_checkpoint_state(start).num_timesteps == 80
    assert json.loads((elsewhere / "config.json").read_text())["method"] == "icm"
    kept = (run_dir / "episodes.csv").read_bytes()[: state.episodes_bytes]
    assert (elsewhere / "episodes.csv").read_bytes() == kept
    train(dataclasses.replace(config, total_timesteps=160), elsewhere, resume=start, progress="none")
    assert read_checkpoint_state(latest_checkpoint(elsewhere)).num_timesteps == 160
    steps = read_episodes(elsewhere / "episodes.csv")["step"]
    assert list(steps[:2]) == [60, 60] and steps[-1] == 140  # the two episodes before 80, then new ones
    # on a node that has the run directory, the run's own checkpoint is used as it is
    assert unpack_bundle(stored, run_dir) == checkpoint
