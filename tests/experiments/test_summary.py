"""summary.json: what train() writes at the end of a run, per window of env steps."""

import json
import shutil

import numpy as np
import pytest

from sb3_ar4e.experiments import summary, train
from sb3_ar4e.experiments.episodes import read_episodes
from sb3_ar4e.experiments.summary import window_rows, write_summary
from tests.experiments.conftest import tiny_config


def test_a_finished_run_has_a_summary_with_the_curiosity_diagnostics(trained_run):
    summary = json.loads((trained_run / "summary.json").read_text())
    episodes = read_episodes(trained_run / "episodes.csv")
    assert summary["episodes"] == len(episodes["step"]) > 0
    assert summary["success_all"] == pytest.approx(episodes["success"].mean())
    (window,) = summary["windows"]  # 120 steps fit one 100k window
    assert window["until_step"] == 100_000 and window["episodes"] == summary["episodes"]
    for tag in ("curiosity/feature_norm", "curiosity/relative_forward_error", "rollout/action_share/TURN_LEFT"):
        assert window[tag] is not None and window[tag] >= 0
    assert window["curiosity/intrinsic_reward_by_action/MOVE_FORWARD"] > 0
    assert window["cells_per_episode"] >= 1


def test_a_self_imitation_run_has_its_pull_in_the_summary(tmp_path, trained_run):
    run = train(tiny_config(tmp_path, sil_updates=2, n_steps=10), progress="none")
    (window,) = json.loads((run / "summary.json").read_text())["windows"]
    assert window["train/sil_policy_loss"] > 0
    assert 0 < window["train/sil_valid_fraction"] <= 1
    (plain,) = json.loads((trained_run / "summary.json").read_text())["windows"]
    assert "train/sil_policy_loss" not in plain  # no self-imitation, no such scalar


def test_windows_split_episodes_by_the_step_they_ended(trained_run):
    rows = window_rows(trained_run, window=40)
    steps = read_episodes(trained_run / "episodes.csv")["step"]
    assert [row["until_step"] for row in rows] == [40, 80, 120]
    assert [row["episodes"] for row in rows] == [
        sum((s > end - 40) & (s <= end) for s in steps) for end in (40, 80, 120)
    ]
    with pytest.raises(ValueError, match="window"):
        window_rows(trained_run, window=0)


def test_write_summary_rewrites_the_file(trained_run):
    path = write_summary(trained_run, window=60)
    assert json.loads(path.read_text())["window_steps"] == 60
    write_summary(trained_run)


def test_an_episode_logged_while_the_summary_reads_is_left_out(trained_run, tmp_path, monkeypatch):
    run = shutil.copytree(trained_run, tmp_path / "run")
    episodes_before = len(read_episodes(run / "episodes.csv")["step"])
    real_cells = summary.cells_per_episode

    def cells_after_one_more_episode(positions_path, episodes):
        with open(run / "episodes.csv", "a") as episodes_file:  # a live run ends an episode as the summary reads
            episodes_file.write("120,-0.21,30,0,0.5,0,1.0\n")
        return real_cells(positions_path, episodes)

    monkeypatch.setattr(summary, "cells_per_episode", cells_after_one_more_episode)
    (row,) = summary.window_rows(run)
    assert row["episodes"] == episodes_before
    assert row["cells_per_episode"] >= 1


def _run_with_episodes(run_dir, cells, intrinsic_returns, lengths):
    """A run dir whose env-0 episodes visit ``cells[k]`` distinct map cells and earn ``intrinsic_returns[k]``."""
    (run_dir / "tensorboard").mkdir(parents=True)
    ends = np.cumsum(lengths)
    with open(run_dir / "episodes.csv", "w") as episodes, open(run_dir / "positions.csv", "w") as positions:
        episodes.write("step,extrinsic_return,length,success,intrinsic_return,env,time_s\n")
        positions.write("step,env,x,y\n")
        for end, length, n_cells, intrinsic in zip(ends, lengths, cells, intrinsic_returns, strict=True):
            episodes.write(f"{end},0,{length},0,{intrinsic},0,1.0\n")
            for j in range(n_cells):  # one position in each of n_cells cells, 64 map units apart
                positions.write(f"{end - length + 1 + j},0,{64 * j + 1},1\n")
    return run_dir


@pytest.mark.parametrize("sign", [1, -1])
def test_the_summary_says_whether_the_episodes_that_cover_more_earn_more_intrinsic_reward(tmp_path, sign):
    cells = [1, 2, 3, 4, 5]
    # the same r_i per step times a length that varies: per step the reward follows the cells exactly
    lengths = [10, 20, 10, 20, 10]
    per_step = [0.01 * (1 + sign * 0.1 * c) for c in cells]
    run = _run_with_episodes(tmp_path, cells, [r * n for r, n in zip(per_step, lengths, strict=True)], lengths)
    (row,) = window_rows(run)
    assert row["cells_per_episode"] == pytest.approx(3.0)
    assert row["cells_intrinsic_reward_correlation"] == pytest.approx(sign * 1.0)


def test_the_correlation_is_none_without_a_spread(tmp_path):
    run = _run_with_episodes(tmp_path, [3, 3, 3, 3], [0.5, 0.6, 0.7, 0.8], [10, 10, 10, 10])
    (row,) = window_rows(run)
    assert row["cells_intrinsic_reward_correlation"] is None
