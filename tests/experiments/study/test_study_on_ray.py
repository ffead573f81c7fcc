"""Studies on a local Ray (2 CPUs, started once for the module): a 2 x 1 x 2 grid on tiny budgets completes
and writes its report, a resume reruns nothing that finished, and a failing trial is reported with its error
while the others finish."""

from __future__ import annotations

import csv
import json
import signal
from collections.abc import Iterator
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

from sb3_ar4e.experiments import TrainConfig, read_episodes  # noqa: E402 - after the skip
from sb3_ar4e.experiments.checkpoints import MODEL_FILE, MODULE_FILE, read_checkpoint_state  # noqa: E402
from sb3_ar4e.experiments.cli import main  # noqa: E402
from sb3_ar4e.experiments.labels import distinguishing_labels  # noqa: E402
from sb3_ar4e.experiments.run_dir import read_run_config  # noqa: E402
from sb3_ar4e.experiments.signals import handlers_restored  # noqa: E402
from sb3_ar4e.experiments.study import StudySpec, read_outcomes, run_study, write_report  # noqa: E402
from tests.experiments.conftest import SHORT_EPISODES, run_cli  # noqa: E402

#: 2 envs x 20-step rollouts, 30-step episodes: 120 steps are 3 rollouts, 4 episodes, checkpoints at 60, 120.
TINY = ["--timesteps", "120", "--n-envs", "2", "--checkpoint-freq", "60", "--report-interval", "40"]
TINY += ["--set", f"env_kwargs={json.dumps(SHORT_EPISODES)}", "--set", 'device="cpu"', "--cpus-per-trial", "1"]


@pytest.fixture(scope="module", autouse=True)
def local_ray() -> Iterator[None]:
    """One local Ray for the module; the study code uses it instead of starting its own."""
    with handlers_restored():  # Ray's SIGTERM handler would outlive the module
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
        yield
        ray.shutdown()


def snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder`` with its size and modification time."""
    return {
        str(p.relative_to(folder)): (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*") if p.is_file()
    }


@pytest.fixture(scope="module")
def finished_study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int]:
    """A study of AR4E and no curiosity on dense, seeds 0 and 1, run by the CLI; its folder and exit status."""
    study = tmp_path_factory.mktemp("studies") / "grid"
    grid = ["--methods", "ar4e,none", "--settings", "dense", "--seeds", "0,1", "--window", "2"]
    status = main(["study", "--out", str(study), *grid, *TINY])
    return study, status


def test_grid_completes_and_writes_the_report(finished_study):
    study, status = finished_study
    assert status == 0
    names = ["ar4e-dense-s0", "none-dense-s0", "ar4e-dense-s1", "none-dense-s1"]
    outcomes = read_outcomes(study)
    assert list(outcomes) == names
    for name, outcome in outcomes.items():
        assert outcome.status == "finished", outcome.error
        # what each trial reported to Tune
        assert outcome.metrics["steps"] == 120 and outcome.metrics["episodes"] == 4
        assert {"extrinsic_return", "success_ratio", "steps_per_second"} <= outcome.metrics.keys()
        assert len(read_episodes(study / "runs" / name / "episodes.csv")["step"]) == 4
        # the checkpoints went through Tune: its storage holds the last one, policy and module
        tune_checkpoints = sorted((study / "tune" / name).glob("checkpoint_*"))
        assert tune_checkpoints and read_checkpoint_state(tune_checkpoints[-1]).num_timesteps == 120
        assert (tune_checkpoints[-1] / MODEL_FILE).is_file()
        assert (tune_checkpoints[-1] / MODULE_FILE).is_file() == name.startswith("ar4e")
    report = study / "report"
    assert (report / "curves.png").stat().st_size > 10_000
    rows = (report / "success.csv").read_text().splitlines()
    # each cell is named by its config's label; the cells start from train's default preset for their method
    labels = distinguishing_labels([read_run_config(study / "runs" / name) for name in names])
    assert labels[:2] == ["AR4E", "A2C without curiosity"]  # both cells hold the search preset, which no label names
    assert read_run_config(study / "runs" / names[0]).label().startswith("AR4E (search, ")  # and its test sizes
    assert list(csv.reader(rows[1:]))[0][:3] == [labels[0], "dense", "2"]
    assert list(csv.reader(rows[1:]))[1][:3] == [labels[1], "dense", "2"]
    assert all(f"| {name} | finished | 120 / 120 | 4 |" in (report / "success.md").read_text() for name in names)


def test_resume_reruns_nothing_that_finished(finished_study, capfd):
    study, _ = finished_study
    before = {part: snapshot(study / part) for part in ("runs", "tune")}
    results_before = {p.parent.name: p.read_text() for p in (study / "tune").glob("*/result.json")}
    status, out, err = run_cli(capfd, "study", "--resume", str(study))
    assert status == 0, err
    assert snapshot(study / "runs") == before["runs"]
    assert {p.parent.name: p.read_text() for p in (study / "tune").glob("*/result.json")} == results_before
    assert "ar4e-dense-s1: finished" in out
    status, _, err = run_cli(capfd, "study", "--resume", str(study), "--seeds", "0,1,2")
    assert status == 2 and "drop seeds" in err


def test_new_study_refuses_a_folder_that_holds_one(finished_study, capfd):
    study, _ = finished_study
    status, _, err = run_cli(capfd, "study", "--out", str(study), "--methods", "none", *TINY)
    assert status == 2 and "already holds a study" in err


def test_failing_trial_is_reported_with_its_error_and_the_others_finish(tmp_path, capfd):
    good = TrainConfig(
        method="none", n_envs=1, total_timesteps=60, checkpoint_freq=60, device="cpu", env_kwargs=SHORT_EPISODES
    )
    bad = TrainConfig(
        method="none",
        seed=1,
        n_envs=1,
        total_timesteps=60,
        device="cpu",
        env_kwargs={**SHORT_EPISODES, "no_such_option": 1},
    )
    handlers = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    outcomes = run_study(tmp_path, StudySpec([good, bad], cpus_per_trial=1, window=1))
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers  # Tune's are gone
    by_name = {outcome.name: outcome for outcome in outcomes}
    assert by_name["none-dense-s0"].status == "finished" and by_name["none-dense-s0"].metrics["steps"] == 60
    assert by_name["none-dense-s1"].status == "error"
    assert (
        by_name["none-dense-s1"].error.startswith("TypeError: ") and "no_such_option" in by_name["none-dense-s1"].error
    )
    assert "make_my_way_home_vec_env" in Path(by_name["none-dense-s1"].error_file).read_text()  # the traceback
    report = write_report(tmp_path)
    assert report.trials["none-dense-s0"] == "finished"
    assert report.trials["none-dense-s1"].startswith("error: ") and "no_such_option" in report.trials["none-dense-s1"]
    assert "no_such_option" in (tmp_path / "report" / "success.md").read_text()

    # a resume retries the failed trial (which fails again) and leaves the finished one alone
    finished = snapshot(tmp_path / "runs" / "none-dense-s0")
    status, _, err = run_cli(capfd, "study", "--resume", str(tmp_path))
    assert status == 1
    assert "none-dense-s1: error" in err and "no_such_option" in err and "--resume" in err
    assert snapshot(tmp_path / "runs" / "none-dense-s0") == finished
