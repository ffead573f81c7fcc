"""train() on the real MyWayHome env, tiny budgets: the run directory, resume, Ctrl-C, SIGKILL, reports,
method none, pre-training then fine-tuning, and the other algorithms."""

from __future__ import annotations

import contextlib
import copy
import dataclasses
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from sb3_ar4e import AR4ERewardWrapper, CuriosityModule
from sb3_ar4e.callback import find_reward_wrapper
from sb3_ar4e.curiosity import EpisodicNovelty
from sb3_ar4e.envs import EngineError
from sb3_ar4e.experiments import (
    RunDirError,
    TrainingReport,
    latest_checkpoint,
    read_episodes,
    read_positions,
    read_run_config,
    summarize_episodes,
    train,
)
from sb3_ar4e.experiments.builders import algorithm_class
from sb3_ar4e.experiments.checkpoints import (
    ABLATION_FILE,
    FADE_FILE,
    MODEL_FILE,
    MODULE_FILE,
    NOVELTY_FILE,
    read_checkpoint_state,
)
from sb3_ar4e.experiments.run_dir import write_run_config
from tests.experiments.conftest import tiny_config

REPO_ROOT = Path(__file__).resolve().parents[2]


class CaptureAtStart(BaseCallback):
    """Copies the step count, the policy, both optimizers and the module when training starts."""

    def _on_training_start(self) -> None:
        self.steps = self.model.num_timesteps
        self.policy = copy.deepcopy(self.model.policy.state_dict())
        self.policy_optimizer = copy.deepcopy(self.model.policy.optimizer.state_dict())
        try:
            module = find_reward_wrapper(self.model.get_env()).module
        except ValueError:
            self.module = None
        else:
            self.module = copy.deepcopy(module.state_dict())
            self.module_optimizer = copy.deepcopy(module.optimizer.state_dict())
            self.eta = module.eta
            novelty = find_reward_wrapper(self.model.get_env()).episodic_novelty
            self.lifelong_counts = dict(novelty.lifelong_counts) if isinstance(novelty, EpisodicNovelty) else None
            self.novelty_state = copy.deepcopy(novelty.get_state()) if novelty is not None else None
            self.novelty_after_normalization = find_reward_wrapper(
                self.model.get_env()
            ).reward_stream.novelty_after_normalization
            fade = find_reward_wrapper(self.model.get_env()).success_fade
            self.successes = list(fade.successes) if fade is not None else None

    def _on_step(self) -> bool:
        return True


def logged(run_dir: Path, tag: str) -> list[float]:
    """The values a run logged to TensorBoard under ``tag``, in order (from its first events file)."""
    (events, *_) = sorted((run_dir / "tensorboard").rglob("events.out.tfevents.*"))
    accumulator = EventAccumulator(str(events))
    accumulator.Reload()
    return [event.value for event in accumulator.Scalars(tag)]


def assert_same_tensors(left: dict, right: dict) -> None:
    assert left.keys() == right.keys()
    for key in left:
        if isinstance(left[key], dict):
            assert_same_tensors(left[key], right[key])
        elif isinstance(left[key], th.Tensor):
            assert th.equal(left[key], right[key]), key
        else:
            assert left[key] == right[key], key


def assert_matches_checkpoint(capture: CaptureAtStart, checkpoint: Path, algo: str = "recurrent_a2c") -> None:
    model = algorithm_class(algo).load(checkpoint / MODEL_FILE, device="cpu")
    assert capture.steps == model.num_timesteps == read_checkpoint_state(checkpoint).num_timesteps
    assert_same_tensors(capture.policy, model.policy.state_dict())
    assert_same_tensors(capture.policy_optimizer["state"], model.policy.optimizer.state_dict()["state"])
    module = CuriosityModule.load(checkpoint / MODULE_FILE, device="cpu")
    assert_same_tensors(capture.module, module.state_dict())
    assert_same_tensors(capture.module_optimizer["state"], module.optimizer.state_dict()["state"])


def test_run_directory_holds_config_logs_checkpoints_and_tensorboard(trained_run):
    assert (trained_run / "config.json").is_file()
    assert list((trained_run / "tensorboard").glob("events.out.tfevents.*"))
    episodes = read_episodes(trained_run / "episodes.csv")
    assert len(episodes["step"]) == 4  # 60 steps of each of 2 envs, 30-step episodes
    assert np.all(np.diff(episodes["step"]) >= 0)
    assert set(episodes["length"]) == {30}  # 120 tics / action repeat 4, no armour reached from these spawns
    assert np.all(episodes["intrinsic_return"] > 0)  # AR4E's r_i, eta 10
    assert np.all(episodes["extrinsic_return"] < 0)  # the living reward only
    summary = summarize_episodes(trained_run / "episodes.csv", last=3)
    assert (summary["episodes"], summary["success_ratio"], summary["mean_length"]) == (3, 0.0, 30.0)
    positions = read_positions(trained_run / "positions.csv")
    assert len(positions["x"]) == 120  # every step of both envs (position_interval 1)
    names = sorted(p.name for p in (trained_run / "checkpoints").glob("step-*"))
    assert names == ["step-0000000040", "step-0000000080", "step-0000000120"]
    assert latest_checkpoint(trained_run).name == "step-0000000120"
    assert {p.name for p in latest_checkpoint(trained_run).iterdir()} == {
        "model.zip",
        "curiosity.pt",
        "rng.pt",
        "state.json",
    }


def test_ctrl_c_checkpoints_then_resume_continues_with_the_same_weights(tmp_path):
    def interrupt(report: TrainingReport) -> None:
        if report.steps >= 80:
            raise KeyboardInterrupt

    config = tiny_config(tmp_path, total_timesteps=400, checkpoint_freq=1000)
    with pytest.raises(KeyboardInterrupt):
        train(config, progress="none", report=interrupt)
    run_dir = tmp_path / config.run_name()
    checkpoint = latest_checkpoint(run_dir)
    assert checkpoint.name == "step-0000000080"
    rows_at_interrupt = read_episodes(run_dir / "episodes.csv")["step"]
    assert rows_at_interrupt.max() <= 80

    capture = CaptureAtStart()
    train(tiny_config(tmp_path, total_timesteps=160), run_dir, resume=True, progress="none", callbacks=[capture])
    assert_matches_checkpoint(capture, checkpoint)
    steps = read_episodes(run_dir / "episodes.csv")["step"]
    assert steps.max() > 80 and np.all(np.diff(steps) >= 0)
    assert latest_checkpoint(run_dir).name == "step-0000000160"


def test_sigkill_loses_nothing_before_the_last_checkpoint(tmp_path):
    command = [sys.executable, "-m", "sb3_ar4e", "train", "--timesteps", "100000", "--n-envs", "2", "--device", "cpu"]
    command += ["--checkpoint-freq", "40", "--logdir", str(tmp_path), "--progress", "none"]
    command += ["--set", 'env_kwargs={"episode_timeout": 120}', "--set", "keep_checkpoints=2"]
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    process = subprocess.Popen(command, env=environment, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    run_dir = tmp_path / "ar4e-dense-s0"
    try:
        deadline = time.monotonic() + 120
        while (latest_checkpoint(run_dir) is None or latest_checkpoint(run_dir).name < "step-0000000120") and (
            process.poll() is None and time.monotonic() < deadline
        ):
            time.sleep(0.2)
        assert process.poll() is None, process.stderr.read().decode()
    finally:
        engines = live_children(process.pid)
        process.send_signal(signal.SIGKILL)
        process.wait()
        for pid in engines:  # a SIGKILLed trainer cannot close its engines: the test does, or they leak
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
    checkpoint = latest_checkpoint(run_dir)
    at_checkpoint = read_checkpoint_state(checkpoint)

    capture = CaptureAtStart()
    config = dataclasses.replace(read_run_config(run_dir), total_timesteps=at_checkpoint.num_timesteps + 40)
    train(config, run_dir, resume=True, progress="none", callbacks=[capture])
    assert_matches_checkpoint(capture, checkpoint)
    steps = read_episodes(run_dir / "episodes.csv")["step"]
    assert np.all(np.diff(steps) >= 0)  # rows of the killed steps after the checkpoint were cut
    assert not list((run_dir / "checkpoints").glob(".tmp-*"))
    assert len(list((run_dir / "checkpoints").glob("step-*"))) == 2


def live_children(pid: int) -> set[int]:
    """Pids of a process's children that are still running (not zombies)."""
    found: set[int] = set()
    for path in Path(f"/proc/{pid}/task").glob("*/children"):
        found.update(int(child) for child in path.read_text().split())
    return found


def is_running(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(") ")[-1][0] != "Z"
    except OSError:
        return False


def test_sigterm_checkpoints_and_closes_the_engines(tmp_path):
    command = [sys.executable, "-m", "sb3_ar4e", "train", "--timesteps", "100000", "--n-envs", "2", "--device", "cpu"]
    command += ["--checkpoint-freq", "40", "--logdir", str(tmp_path), "--progress", "none"]
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    process = subprocess.Popen(command, env=environment, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    run_dir = tmp_path / "ar4e-dense-s0"
    try:
        deadline = time.monotonic() + 120
        while latest_checkpoint(run_dir) is None and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        engines = live_children(process.pid)
        assert process.poll() is None and len(engines) == 2, process.stderr.read().decode()
        process.send_signal(signal.SIGTERM)
        out, err = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 130, err.decode()
    assert b"Interrupted at step" in out and b"Resume with: python -m sb3_ar4e train --resume" in err
    # The interrupt's step is on disk: its own checkpoint, or the periodic one when SIGTERM came at that very
    # step (save_checkpoint keeps a complete folder of the same step: the state is the same).
    interrupted_at = int(re.search(rb"Interrupted at step (\d+)", out).group(1))
    assert latest_checkpoint(run_dir).name == f"step-{interrupted_at:010d}"
    assert read_checkpoint_state(latest_checkpoint(run_dir)).num_timesteps == interrupted_at >= 40
    assert not any(is_running(pid) for pid in engines)


def test_a_curious_run_repeats_episode_for_episode_from_its_seed(tmp_path):
    # the module's initial weights come from the run's seed too, not from whatever torch drew before
    def episodes(name: str, seed: int) -> list[str]:
        run = train(tiny_config(tmp_path / name, seed=seed, total_timesteps=240), progress="none")
        assert read_run_config(run).trains_curiosity_in_background
        return [",".join(row.split(",")[:-1]) for row in (run / "episodes.csv").read_text().splitlines()]  # no time_s

    first, again, other = episodes("first", 5), episodes("again", 5), episodes("other", 6)
    assert len(first) > 5 and first == again
    assert first != other


def test_method_none_has_no_wrapper_and_a_report_can_stop_the_run(tmp_path):
    reports: list[TrainingReport] = []

    def report(progress: TrainingReport) -> bool:
        reports.append(progress)
        return progress.steps < 80

    capture = CaptureAtStart()
    run_dir = train(
        tiny_config(tmp_path, method="none", total_timesteps=400), progress="none", report=report, callbacks=[capture]
    )
    assert capture.module is None and not isinstance(capture.model.get_env(), AR4ERewardWrapper)
    assert [r.steps for r in reports[:2]] == [40, 80]
    assert reports[1].episodes == 2 and reports[1].success_ratio == 0.0 and reports[1].steps_per_second > 0
    # it stops at the first step after the report that said so, and checkpoints there
    assert latest_checkpoint(run_dir).name == "step-0000000082" == f"step-{reports[-1].steps:010d}"
    assert not (latest_checkpoint(run_dir) / MODULE_FILE).exists()
    assert np.all(read_episodes(run_dir / "episodes.csv")["intrinsic_return"] == 0)


def test_a_run_directory_is_not_overwritten(trained_run):
    with pytest.raises(FileExistsError, match="resume"):
        train(tiny_config(trained_run.parent), trained_run)


def test_pretrain_then_finetune_starts_from_the_pretrained_weights_with_a_tenth_of_eta(tmp_path):
    pretrained = train(tiny_config(tmp_path, intrinsic_only=True, total_timesteps=40), progress="none")
    episodes = read_episodes(pretrained / "episodes.csv")
    capture = CaptureAtStart()
    config = tiny_config(tmp_path, setting="sparse", init_from=str(pretrained), total_timesteps=40)
    finetuned = train(config, progress="none", callbacks=[capture])
    assert finetuned.name == "ar4e-finetune-sparse-s0" and len(episodes["step"]) == 0
    assert capture.eta == pytest.approx(0.001)  # the normalised reward's 0.01 / 10, as the paper's 10 -> 1
    source = latest_checkpoint(pretrained)
    assert_same_tensors(capture.module, CuriosityModule.load(source / MODULE_FILE, device="cpu").state_dict())
    assert_same_tensors(capture.policy, algorithm_class("recurrent_a2c").load(source / MODEL_FILE).policy.state_dict())


@pytest.mark.parametrize(("method", "algo"), [("icm", "ppo"), ("none", "a2c"), ("ar4e", "recurrent_ppo")])
def test_other_algorithms_train_and_checkpoint(tmp_path, method, algo):
    run_dir = train(tiny_config(tmp_path, method=method, algo=algo, total_timesteps=40), progress="none")
    assert latest_checkpoint(run_dir).name == "step-0000000040"
    model = algorithm_class(algo).load(latest_checkpoint(run_dir) / MODEL_FILE, device="cpu")
    assert model.num_timesteps == 40


def test_a_run_that_cannot_start_leaves_no_run_directory(tmp_path):
    with pytest.raises(RunDirError, match="no-such-run"):
        train(tiny_config(tmp_path, init_from=str(tmp_path / "no-such-run")), progress="none")
    with pytest.raises(ValueError, match="frame_skip"):
        train(tiny_config(tmp_path, env_kwargs={"frame_skip": 0}), progress="none")
    assert not (tmp_path / "ar4e-dense-s0" / "config.json").exists()
    assert not (tmp_path / "ar4e-finetune-dense-s0").exists()


def test_tensorboard_logs_the_share_of_each_action(tmp_path):
    run_dir = train(tiny_config(tmp_path, method="none", total_timesteps=80, log_interval=1), progress="none")
    names = ("MOVE_FORWARD", "TURN_RIGHT", "TURN_LEFT", "NOOP")
    shares = [logged(run_dir, f"rollout/action_share/{name}")[-1] for name in names]
    assert sum(shares) == pytest.approx(1.0) and all(0 < share < 1 for share in shares)  # a fresh policy mixes


class CaptureSharing(BaseCallback):
    """Whether the module trains the policy's own forward model when training starts."""

    def _on_training_start(self) -> None:
        module = find_reward_wrapper(self.model.get_env()).module
        self.shared = module.forward_model is self.model.policy.features_extractor.forward_model

    def _on_step(self) -> bool:
        return True


def test_share_features_trains_one_forward_model_and_keeps_sharing_after_a_resume(tmp_path):
    config = tiny_config(tmp_path, total_timesteps=80, share_features=True, normalize_features=True)
    capture = CaptureSharing()
    run_dir = train(config, progress="none", callbacks=[capture])
    assert capture.shared
    checkpoint = latest_checkpoint(run_dir)
    policy = algorithm_class("recurrent_a2c").load(checkpoint / MODEL_FILE, device="cpu").policy.state_dict()
    module = CuriosityModule.load(checkpoint / MODULE_FILE, device="cpu").forward_model.state_dict()
    for name, weight in module.items():  # one network, saved twice
        assert th.equal(policy[f"features_extractor.forward_model.{name}"], weight), name
    resumed = CaptureAtStart()
    sharing = CaptureSharing()
    train(
        dataclasses.replace(config, total_timesteps=120),
        run_dir,
        resume=True,
        progress="none",
        callbacks=[resumed, sharing],
    )
    assert sharing.shared
    assert_matches_checkpoint(resumed, checkpoint)


def test_the_maze_task_trains_and_evaluates_like_mywayhome(tmp_path):
    from sb3_ar4e.experiments import evaluate_run

    config = tiny_config(tmp_path, task="maze", env_kwargs={"size": "small", "maze_seed": 1, "episode_timeout": 120})
    run_dir = train(config, progress="none")
    assert run_dir.name == "ar4e-maze-s0"
    assert len(read_episodes(run_dir / "episodes.csv")["step"]) >= 2
    result = evaluate_run(run_dir, n_episodes=2, n_envs=2)
    assert result.setting is None and len(result.successes) == 2
    assert (run_dir / "evaluation-maze-stochastic.json").is_file()


def test_a_resume_below_the_runs_step_is_refused_and_changes_nothing(trained_run):
    before = (trained_run / "config.json").read_text()
    with pytest.raises(ValueError, match="is at step 120.*give at least 120"):
        train(tiny_config(trained_run.parent, total_timesteps=40), trained_run, resume=True, progress="none")
    assert (trained_run / "config.json").read_text() == before


@pytest.mark.skipif(th.cuda.is_available(), reason="checks the message of a machine without a CUDA GPU")
def test_device_cuda_without_a_gpu_is_refused_before_the_run_exists(tmp_path):
    config = tiny_config(tmp_path, device="cuda")
    with pytest.raises(ValueError, match="no CUDA GPU"):
        train(config, progress="none")
    assert not (tmp_path / config.run_name()).exists()


def test_lifelong_counts_are_checkpointed_and_resumed_with_threaded_envs_and_background_training(tmp_path):
    config = tiny_config(
        tmp_path, total_timesteps=80, lifelong_novelty=True, curiosity_in_background=True, vec_env="threaded"
    )
    run_dir = train(config, progress="none")
    checkpoint = latest_checkpoint(run_dir)
    counts = th.load(checkpoint / NOVELTY_FILE, weights_only=False)["lifelong_counts"]
    assert sum(counts.values()) == read_checkpoint_state(checkpoint).num_timesteps == 80  # one code per env step
    resumed = CaptureAtStart()
    train(dataclasses.replace(config, total_timesteps=120), run_dir, resume=True, progress="none", callbacks=[resumed])
    assert resumed.lifelong_counts == counts
    assert_matches_checkpoint(resumed, checkpoint)
    assert (
        sum(th.load(latest_checkpoint(run_dir) / NOVELTY_FILE, weights_only=False)["lifelong_counts"].values()) == 120
    )


def test_the_reachability_network_is_logged_checkpointed_and_resumed_with_background_training(tmp_path):
    config = tiny_config(
        tmp_path,
        total_timesteps=80,
        episodic_novelty="reachability",
        novelty_after_normalization=True,
        curiosity_in_background=True,
    )
    run_dir = train(config, progress="none")
    checkpoint = latest_checkpoint(run_dir)
    state = th.load(checkpoint / NOVELTY_FILE, weights_only=False)
    assert state["n_updates"] > 0 and state["frame_shape"] == (1, 42, 42)  # trained on the runs' 30-step episodes
    resumed = CaptureAtStart()  # 40 steps per env: enough for a 30-step episode's pairs after the resume's reset
    train(dataclasses.replace(config, total_timesteps=160), run_dir, resume=True, progress="none", callbacks=[resumed])
    assert resumed.novelty_state["n_updates"] == state["n_updates"]
    assert resumed.novelty_after_normalization  # the config's field reached the wrapper's reward stream
    assert_same_tensors(resumed.novelty_state["network"], state["network"])
    assert th.load(latest_checkpoint(run_dir) / NOVELTY_FILE, weights_only=False)["n_updates"] > state["n_updates"]
    accuracy, factors = logged(run_dir, "reachability/accuracy"), logged(run_dir, "reachability/factor_mean")
    assert accuracy and all(0 <= value <= 1 for value in accuracy + factors)


def test_reachability_landmarks_are_counted_logged_checkpointed_and_resumed(tmp_path):
    config = tiny_config(
        tmp_path,
        total_timesteps=80,
        episodic_novelty="reachability",
        lifelong_novelty=True,
        novelty_kwargs={"landmark_start_updates": 0},  # a tiny run's network never trains 500 times
    )
    run_dir = train(config, progress="none")
    landmarks = th.load(latest_checkpoint(run_dir) / NOVELTY_FILE, weights_only=False)["landmarks"]
    assert landmarks["counts"].sum() == 80 and len(landmarks["frames"]) == len(landmarks["counts"])  # one per step
    assert landmarks["frames"].shape[1:] == (1, 42, 42)
    resumed = CaptureAtStart()
    train(dataclasses.replace(config, total_timesteps=120), run_dir, resume=True, progress="none", callbacks=[resumed])
    assert resumed.novelty_state["landmarks"]["counts"].tolist() == landmarks["counts"].tolist()
    final = th.load(latest_checkpoint(run_dir) / NOVELTY_FILE, weights_only=False)["landmarks"]
    assert final["counts"].sum() == 120
    assert logged(run_dir, "reachability/landmarks")[-1] >= 1
    assert all(value >= 1 for value in logged(run_dir, "reachability/landmark_visits"))


def test_the_lifelong_predictor_is_logged_checkpointed_and_resumed_with_the_reachability_network(tmp_path):
    config = tiny_config(tmp_path, total_timesteps=80, episodic_novelty="reachability", lifelong_novelty="rnd")
    run_dir = train(config, progress="none")
    state = th.load(latest_checkpoint(run_dir) / NOVELTY_FILE, weights_only=False)
    assert state["lifelong"]["n_updates"] == 2 and state["lifelong"]["pixel_statistics"][2] == 80  # a frame per step
    assert state["episodic"]["n_updates"] > 0  # the reachability network's state is saved beside it
    resumed = CaptureAtStart()
    train(dataclasses.replace(config, total_timesteps=120), run_dir, resume=True, progress="none", callbacks=[resumed])
    assert resumed.novelty_state["lifelong"]["error_statistics"] == state["lifelong"]["error_statistics"]
    assert_same_tensors(resumed.novelty_state["lifelong"]["predictor"], state["lifelong"]["predictor"])
    assert_same_tensors(resumed.novelty_state["episodic"]["network"], state["episodic"]["network"])
    assert th.load(latest_checkpoint(run_dir) / NOVELTY_FILE, weights_only=False)["lifelong"]["n_updates"] == 3
    modulators = logged(run_dir, "lifelong/modulator_mean")
    assert modulators and all(1.0 <= value <= 5.0 for value in modulators)
    assert logged(run_dir, "reachability/factor_mean")


def test_background_training_logs_each_episodes_intrinsic_return_and_may_be_switched_on_a_resume(tmp_path):
    run_dir = train(tiny_config(tmp_path, total_timesteps=80, curiosity_in_background=True), progress="none")
    episodes = read_episodes(run_dir / "episodes.csv")
    assert len(episodes["step"]) == 2  # one 30-step episode per env
    assert np.all(np.isfinite(episodes["intrinsic_return"])) and np.all(episodes["intrinsic_return"] > 0)
    config = tiny_config(tmp_path, total_timesteps=160, curiosity_in_background=False)
    train(config, run_dir, resume=True, progress="none")  # it changes the threads, not what is learnt
    assert read_episodes(run_dir / "episodes.csv")["step"][-1] > 80


def test_a_closed_stdout_does_not_stop_training(tmp_path):
    command = [sys.executable, "-m", "sb3_ar4e", "train", "--timesteps", "120", "--n-envs", "2", "--device", "cpu"]
    command += ["--checkpoint-freq", "40", "--logdir", str(tmp_path), "--progress", "lines"]
    command += ["--set", 'env_kwargs={"episode_timeout": 120}']
    environment = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO_ROOT), os.environ.get("PYTHONPATH", "")])}
    process = subprocess.Popen(command, env=environment, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        process.stdout.readline()  # like `train ... | head -1`: read a line, then close the pipe
        process.stdout.close()
        _, err = process.communicate(timeout=120)
    finally:
        process.kill()
    assert process.returncode == 0, err.decode()
    assert read_checkpoint_state(latest_checkpoint(tmp_path / "ar4e-dense-s0")).num_timesteps == 120


def test_a_run_stopped_before_its_first_checkpoint_starts_over_on_resume(tmp_path):
    config = tiny_config(tmp_path, total_timesteps=80)
    run_dir = tmp_path / "stopped"
    write_run_config(run_dir, config)
    (run_dir / "episodes.csv").write_text("step,extrinsic_return\n999,1.0\n")  # rows of the lost start
    with pytest.raises(FileExistsError, match="stopped before its first checkpoint"):
        train(config, run_dir, progress="none")
    train(config, run_dir, resume=True, progress="none")
    assert read_checkpoint_state(latest_checkpoint(run_dir)).num_timesteps == 80
    assert 999 not in read_episodes(run_dir / "episodes.csv")["step"]


class KillAnEngine(BaseCallback):
    """SIGKILLs one of the run's ViZDoom engines once the run reaches ``at_step``."""

    def __init__(self, engines: set[int], at_step: int) -> None:
        super().__init__()
        self.engines, self.at_step, self.killed_at = engines, at_step, None

    def _on_step(self) -> bool:
        if self.killed_at is None and self.num_timesteps >= self.at_step:
            os.kill(min(self.engines), signal.SIGKILL)
            self.killed_at = self.num_timesteps
            time.sleep(0.2)  # let the engine go before the next step
        return True


def test_a_dead_engine_stops_the_run_with_a_checkpoint_and_the_resume_goes_on(tmp_path, child_pids):
    config = tiny_config(tmp_path, total_timesteps=120)
    before = child_pids()
    killer = KillAnEngine(set(), at_step=50)

    class FindEngines(BaseCallback):
        def _on_training_start(self) -> None:
            killer.engines.update(child_pids() - before)

        def _on_step(self) -> bool:
            return True

    with pytest.raises(EngineError, match=r"ViZDoom engine.*\nStopped at step \d+: checkpoint written"):
        train(config, progress="none", callbacks=[FindEngines(), killer])
    run_dir = tmp_path / "ar4e-dense-s0"
    stopped_at = read_checkpoint_state(latest_checkpoint(run_dir)).num_timesteps
    assert len(killer.engines) == 2 and stopped_at >= killer.killed_at >= 50  # no step before the kill is lost
    assert not any(is_running(pid) for pid in killer.engines)
    train(config, run_dir, resume=True, progress="none")
    assert read_checkpoint_state(latest_checkpoint(run_dir)).num_timesteps >= 120


def test_an_unwritable_logdir_is_named_before_any_engine_starts(tmp_path, child_pids):
    (tmp_path / "a-file").write_text("not a folder")
    before = child_pids()
    with pytest.raises(RunDirError, match="cannot write the run directory .*a-file"):
        train(tiny_config(tmp_path / "a-file" / "runs"), progress="none")
    assert child_pids() == before


def test_a_failed_checkpoint_write_keeps_the_last_good_one(tmp_path, monkeypatch):
    from sb3_ar4e.experiments import checkpoints

    writes = []

    def rng_state_on_a_full_disk() -> dict:
        writes.append(1)
        if len(writes) == 2:
            raise OSError(28, "No space left on device")
        return real_rng_state()

    real_rng_state = checkpoints.rng_state
    monkeypatch.setattr(checkpoints, "rng_state", rng_state_on_a_full_disk)
    config = tiny_config(tmp_path, total_timesteps=120)
    with pytest.raises(OSError, match="No space left"):
        train(config, progress="none")
    run_dir = tmp_path / "ar4e-dense-s0"
    assert latest_checkpoint(run_dir).name == "step-0000000040"
    assert sorted(p.name for p in (run_dir / "checkpoints").iterdir()) == ["latest", "step-0000000040"]
    monkeypatch.setattr(checkpoints, "rng_state", real_rng_state)
    train(config, run_dir, resume=True, progress="none")
    assert read_checkpoint_state(latest_checkpoint(run_dir)).num_timesteps == 120


def test_stacked_frames_reach_the_policy_and_the_module_and_survive_a_resume(tmp_path):
    from sb3_ar4e.experiments import evaluate_run

    class SpacesAtStart(BaseCallback):
        def _on_training_start(self) -> None:
            wrapper = find_reward_wrapper(self.model.get_env())
            self.shapes = (self.model.observation_space.shape, wrapper.module.observation_space.shape)

        def _on_step(self) -> bool:
            return True

    config = tiny_config(tmp_path, total_timesteps=80, frame_stack=4)
    started = SpacesAtStart()
    run_dir = train(config, progress="none", callbacks=[started])
    assert started.shapes == ((4, 42, 42), (4, 42, 42))
    assert len(read_episodes(run_dir / "episodes.csv")["step"]) >= 2  # episodes ended across the stack
    resumed = SpacesAtStart()
    train(dataclasses.replace(config, total_timesteps=120), run_dir, resume=True, progress="none", callbacks=[resumed])
    assert resumed.shapes == started.shapes
    assert len(evaluate_run(run_dir, n_episodes=1, n_envs=1).successes) == 1
    with pytest.raises(ValueError, match="frame_stack must be at least 1"):
        tiny_config(tmp_path, frame_stack=0)


def test_the_novelty_ablations_means_are_checkpointed_and_resumed(tmp_path):
    config = tiny_config(tmp_path, total_timesteps=80, wrapper_kwargs={"ablate_novelty": True})
    run_dir = train(config, progress="none")

    def counted() -> int:
        means = th.load(latest_checkpoint(run_dir) / ABLATION_FILE, weights_only=False)["means"]
        return sum(mean["count"] for mean in means)

    assert counted() == 80  # every transition of both envs, whichever action
    train(dataclasses.replace(config, total_timesteps=200), run_dir, resume=True, progress="none")
    assert counted() == 200  # the resumed run went on from the saved means, not from none


def test_the_success_fades_outcomes_are_checkpointed_and_resumed(tmp_path):
    config = tiny_config(tmp_path, total_timesteps=80, success_fade=1.0)
    run_dir = train(config, progress="none")
    successes = th.load(latest_checkpoint(run_dir) / FADE_FILE, weights_only=False)["successes"]
    assert successes == [False, False]  # each env's first 30-step episode, none at the armour
    resumed = CaptureAtStart()
    train(dataclasses.replace(config, total_timesteps=200), run_dir, resume=True, progress="none", callbacks=[resumed])
    assert resumed.successes == successes
    # the resumed envs start new episodes at step 40 of each env: they end at its steps 70 and 100
    assert th.load(latest_checkpoint(run_dir) / FADE_FILE, weights_only=False)["successes"] == [False] * 6
    with pytest.raises(ValueError, match=r"success_fade .* in \(0, 1\], got 1.5"):
        tiny_config(tmp_path, success_fade=1.5)
