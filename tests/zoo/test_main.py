"""``python -m sb3_ar4e.zoo``: the zoo's train, enjoy and optimize on the real engine, with small budgets."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

SPARSE = "sb3_ar4e/MyWayHome-Sparse-v0"
RUN = "sb3_ar4e-MyWayHome-Sparse-v0_1"  # the zoo's folder name for the env id's first run
SHORT_EPISODES = ["--env-kwargs", "episode_timeout:200"]  # 50 steps: several episodes end in a small budget


def _tensorboard_tags(folder: Path) -> set[str]:
    (events,) = folder.rglob("events.out.tfevents.*")
    accumulator = EventAccumulator(str(events), size_guidance={"scalars": 0})
    accumulator.Reload()
    return set(accumulator.Tags()["scalars"])


def _mean_reward(output: str) -> float:
    match = re.search(r"Mean reward: (-?[\d.]+)", output)
    assert match, output
    return float(match.group(1))


@pytest.mark.parametrize("algo", ["ppo", "recurrent_a2c"])
def test_train_writes_the_zoos_logs_with_curiosity_and_enjoy_replays_the_model(run_zoo, tmp_path, algo) -> None:
    trained = run_zoo(
        "train", "--algo", algo, "--env", SPARSE, "-n", "960", "--eval-freq", "480", "--eval-episodes", "1",
        "--seed", "0", "-tb", "tb", *SHORT_EPISODES,
    )  # fmt: skip
    assert trained.returncode == 0, trained.stderr[-3000:]
    run = tmp_path / "logs" / algo / RUN
    assert (run / f"{SPARSE.replace('/', '-')}.zip").is_file()
    config = yaml.load((run / SPARSE.replace("/", "-") / "config.yml").read_text(), Loader=yaml.UnsafeLoader)
    assert "sb3_ar4e.AR4ERewardWrapper" in str(config)  # what enjoy rebuilds the env from
    episodes = [
        row for monitor in run.glob("*.monitor.csv") for row in csv.DictReader(monitor.read_text().splitlines()[1:])
    ]
    assert len(episodes) >= 8 and all(row["is_success"] in ("True", "False") for row in episodes)
    assert all(float(row["r"]) < 0 for row in episodes)  # Monitor is inside the wrapper: the game's reward only
    assert np.load(run / "evaluations.npz")["results"].shape[0] == 2
    tags = _tensorboard_tags(tmp_path / "tb")
    assert {"curiosity/inverse", "curiosity/intrinsic_reward_mean", "curiosity/feature_norm"} <= tags
    assert any(tag.startswith("curiosity/intrinsic_reward_by_action/") for tag in tags)

    watched = run_zoo("enjoy", "--algo", algo, "--env", SPARSE, "-f", "logs", "-n", "120", *SHORT_EPISODES)
    assert watched.returncode == 0, watched.stderr[-3000:]
    assert "Episodes" in watched.stdout and "Success rate: 0.00%" in watched.stdout
    # the rebuilt wrapper pays no r_i of its untrained module: 50 steps of the sparse time penalty, no armour
    assert _mean_reward(watched.stdout) == pytest.approx(-0.02, abs=0.005)


def test_optimize_tunes_the_curiosity_values_and_reports(run_zoo, tmp_path) -> None:
    tuned = run_zoo(
        "train", "--algo", "ppo", "--env", SPARSE, "-n", "320", "-optimize", "--n-trials", "2",
        "--n-evaluations", "1", "--eval-episodes", "1", "--seed", "0", "--no-optim-plots", *SHORT_EPISODES,
    )  # fmt: skip
    assert tuned.returncode == 0, tuned.stderr[-3000:]
    assert "Number of finished trials:  2" in tuned.stdout
    (report,) = (tmp_path / "logs" / "ppo").glob("report_*.csv")
    trials = list(csv.DictReader(report.read_text().splitlines()))
    assert [trial["state"] for trial in trials] == ["COMPLETE", "COMPLETE"]
    assert {"params_eta", "params_beta", "params_learning_rate", "params_episodic_novelty"} <= set(trials[0])
    assert "params_n_steps_pow" not in trials[0]  # the algorithm's values stay those of the file
    assert trials[0]["params_eta"] != trials[1]["params_eta"]
    assert float(trials[0]["value"]) < 0  # the extrinsic evaluation return


def test_bad_hyperparameters_get_the_plugins_error(run_zoo, tmp_path) -> None:
    (tmp_path / "bad.yml").write_text(
        f"{SPARSE}:\n  policy: CnnPolicy\n  n_envs: 1\n  n_timesteps: 100\n"
        "  vec_env_wrapper:\n    - sb3_ar4e.AR4ERewardWrapper:\n        module: rnd\n"
        "CartPole-v1:\n  policy: MlpPolicy\n  n_envs: 1\n  n_timesteps: 100\n"
        "  vec_env_wrapper: sb3_ar4e.AR4ERewardWrapper\n"
    )
    unknown = run_zoo("train", "--env", SPARSE, "-c", "bad.yml", "--eval-freq", "-1")
    assert unknown.returncode == 2
    assert unknown.stderr.strip().splitlines()[-1] == (
        "python -m sb3_ar4e.zoo train: error: Unknown curiosity method 'rnd': expected one of ['ar4e', 'icm']"
    )
    assert "Traceback" not in unknown.stderr
    not_image = run_zoo("train", "--env", "CartPole-v1", "-c", "bad.yml")
    assert not_image.returncode == 2 and "Traceback" not in not_image.stderr
    assert "Curiosity needs an image Box" in not_image.stderr and "got a Box of shape (4,)" in not_image.stderr
    no_file = run_zoo("train", "--algo", "dqn", "--env", SPARSE)
    assert no_file.returncode == 2 and "ships no hyper-parameters for algo 'dqn'" in no_file.stderr
