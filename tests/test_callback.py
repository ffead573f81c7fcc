"""AR4ECallback: finds the wrapper, trains the module each rollout, logs under curiosity/, saves and loads."""

import csv

import numpy as np
import pytest
import torch as th
from stable_baselines3 import A2C, DQN, PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecNormalize

from sb3_ar4e import (
    AR4ECallback,
    AR4EModule,
    AR4ERewardWrapper,
    ICMModule,
    RecurrentA2C,
    UniverseHeadExtractor,
    ar4e_policy_kwargs,
    share_forward_model,
)

POLICY = {"features_extractor_class": UniverseHeadExtractor}  # NatureCNN needs 36 px; the frames are 16


@pytest.mark.parametrize("algo", [A2C, PPO])
def test_learn_trains_the_module_every_rollout_and_logs(algo, make_venv, tmp_path):
    env = AR4ERewardWrapper(make_venv(shape=(16, 16, 1)))  # channel-last: SB3 adds VecTransposeImage on top
    kwargs = {"n_steps": 8} if algo is A2C else {"n_steps": 8, "batch_size": 16, "n_epochs": 1}
    model = algo("CnnPolicy", env, seed=0, policy_kwargs=POLICY, **kwargs)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    before = [p.detach().clone() for p in env.module.parameters()]
    callback = AR4ECallback(n_epochs=2, batch_size=8)
    model.learn(48, callback=callback, log_interval=1)
    assert callback.wrapper is env
    assert env.module.n_updates == 3 * 2 * 2  # 3 rollouts x 2 epochs x (16 transitions / 8)
    assert any(not th.equal(a, b) for a, b in zip(before, env.module.parameters(), strict=True))
    with open(tmp_path / "progress.csv") as file:
        rows = list(csv.DictReader(file))
    for key in ("total", "forward_regression", "forward_triplet", "inverse", "inverse_accuracy"):
        assert np.isfinite(float(rows[-1][f"curiosity/{key}"])), key
    assert float(rows[-1]["curiosity/intrinsic_reward_mean"]) > 0
    assert 0 <= float(rows[-1]["curiosity/extrinsic_reward_mean"]) <= 3  # the scripted env pays the action


def test_per_action_rewards_stay_out_of_sb3s_stdout_table(make_venv, tmp_path, capsys):
    venv = make_venv(shape=(16, 16, 1))
    venv.set_attr("action_names", ["TURN_LEFT", "TURN_RIGHT", "MOVE_FORWARD", "NOOP"])
    model = A2C("CnnPolicy", AR4ERewardWrapper(venv), n_steps=8, seed=0, policy_kwargs=POLICY)
    # stdout truncates names to 36 characters, which would make TURN_LEFT's and TURN_RIGHT's one name and raise
    model.set_logger(configure(str(tmp_path), ["stdout", "csv"]))
    model.learn(16, callback=AR4ECallback(), log_interval=1)
    assert "intrinsic_reward_mean" in capsys.readouterr().out
    with open(tmp_path / "progress.csv") as file:
        row = list(csv.DictReader(file))[-1]
    assert {f"curiosity/intrinsic_reward_by_action/{name}" for name in ("TURN_LEFT", "TURN_RIGHT")} <= set(row)


def test_save_and_load_path_resume_the_same_module(make_venv, tmp_path):
    venv = make_venv()
    module = ICMModule(venv.observation_space, venv.action_space)
    env = AR4ERewardWrapper(venv, module=module)
    path = tmp_path / "curiosity.pt"
    A2C("CnnPolicy", env, n_steps=4, policy_kwargs=POLICY).learn(16, callback=AR4ECallback(save_path=path))
    assert path.exists()
    resumed_env = AR4ERewardWrapper(make_venv(), module=ICMModule(env.observation_space, env.action_space))
    callback = AR4ECallback(load_path=path)
    callback.init_callback(A2C("CnnPolicy", resumed_env, n_steps=4, policy_kwargs=POLICY))
    callback.on_training_start({}, {})
    assert resumed_env.module.n_updates == module.n_updates == 2  # 16 steps = 2 rollouts of 4 x 2 envs
    for a, b in zip(module.parameters(), resumed_env.module.parameters(), strict=True):
        assert th.equal(a, b)


def test_a_model_without_the_wrapper_is_named(make_venv):
    with pytest.raises(ValueError, match="no AR4ERewardWrapper"):
        A2C("CnnPolicy", make_venv(), n_steps=4, policy_kwargs=POLICY).learn(8, callback=AR4ECallback())
    with pytest.raises(ValueError, match="n_epochs"):
        AR4ECallback(n_epochs=0)


class RecordRollouts(BaseCallback):
    """At each rollout end (after AR4ECallback's): the buffer's rewards and returns, and the r_i and
    intrinsic returns the wrapper wrote into the rollout's infos."""

    def __init__(self) -> None:
        super().__init__()
        self.rollouts: list[dict[str, np.ndarray]] = []
        self.paid_in_step: list[bool] = []  # whether each step's infos had r_i when the step returned
        self._infos: list[dict] = []

    def _on_step(self) -> bool:
        self._infos.extend(self.locals["infos"])
        self.paid_in_step.append(all("intrinsic_reward" in info for info in self.locals["infos"]))
        return True

    def _on_rollout_end(self) -> None:
        buffer = self.model.rollout_buffer
        self.rollouts.append(
            {
                "rewards": buffer.rewards.copy(),
                "returns": buffer.returns.copy(),
                "intrinsic": np.array([info["intrinsic_reward"] for info in self._infos]),
                "intrinsic_returns": np.array([info["intrinsic_return"] for info in self._infos if "episode" in info]),
            }
        )
        self._infos = []


def learn_rollouts(make_venv, algo, train_in_background: bool, **wrapper_kwargs):
    """``algo`` with AR4E for 4 rollouts of 4 steps x 2 envs (Monitor-wrapped, episodes of 3 and 4 steps)."""
    th.manual_seed(0)
    venv = make_venv()
    venv.envs = [Monitor(env) for env in venv.envs]
    env = AR4ERewardWrapper(venv, episodic_novelty="frame", **wrapper_kwargs)
    env.module.generator = th.Generator().manual_seed(5)  # both paths draw a~ alike, apart from the policy
    record = RecordRollouts()
    policy = "CnnLstmPolicy" if algo is RecurrentA2C else "CnnPolicy"
    model = algo(policy, env, n_steps=4, seed=0, policy_kwargs=POLICY)
    model.learn(32, callback=[AR4ECallback(seed=0, train_in_background=train_in_background), record])
    return env, record, model


@pytest.mark.parametrize("algo", [A2C, RecurrentA2C])
def test_background_training_pays_the_plain_paths_rewards_and_updates_alike(make_venv, algo):
    plain, plain_record, plain_model = learn_rollouts(make_venv, algo, train_in_background=False)
    background, background_record, background_model = learn_rollouts(make_venv, algo, train_in_background=True)
    assert all(plain_record.paid_in_step) and not any(background_record.paid_in_step)  # paid at the rollout end
    assert not background.defer_rewards  # training ended: stepped by hand, the wrapper pays in step again
    assert background.module.n_updates == plain.module.n_updates == 4
    for a, b in zip(plain.module.parameters(), background.module.parameters(), strict=True):
        assert th.equal(a, b)  # the same updates on the same transitions
    for a, b in zip(plain_model.policy.parameters(), background_model.policy.parameters(), strict=True):
        assert th.equal(a, b)  # the policy's updates saw the same returns
    for rollout, (expected, paid) in enumerate(zip(plain_record.rollouts, background_record.rollouts, strict=True)):
        assert len(paid["intrinsic_returns"]) > 0
        for key, values in expected.items():
            np.testing.assert_array_equal(paid[key], values, err_msg=f"{key} of rollout {rollout}")


class StopAtStep(BaseCallback):
    """Keeps every step's infos; stops learn() after ``stop_at`` of its steps (mid-rollout)."""

    def __init__(self, stop_at: int | None = None) -> None:
        super().__init__()
        self.stop_at, self.infos = stop_at, []

    def _on_step(self) -> bool:
        self.infos.extend(self.locals["infos"])
        return self.stop_at is None or len(self.infos) < self.stop_at * self.training_env.num_envs


def test_a_learn_stopped_mid_rollout_pays_its_steps_and_goes_on_as_in_step(make_venv):
    def intrinsic_rewards(train_in_background: bool) -> np.ndarray:
        th.manual_seed(0)
        env = AR4ERewardWrapper(make_venv())
        env.module.generator = th.Generator().manual_seed(5)
        model = A2C("CnnPolicy", env, n_steps=4, seed=0, policy_kwargs=POLICY)
        callback = AR4ECallback(seed=0, train_in_background=train_in_background)
        first, second = StopAtStep(stop_at=6), StopAtStep()
        model.learn(100, callback=[callback, first])  # stops 2 steps into the second rollout
        model.learn(16, callback=[callback, second], reset_num_timesteps=False)
        return np.array([info["intrinsic_reward"] for info in first.infos + second.infos])

    np.testing.assert_array_equal(intrinsic_rewards(True), intrinsic_rewards(False))


def test_background_training_refuses_a_forward_model_shared_with_the_policy(make_venv):
    venv = make_venv()
    env = AR4ERewardWrapper(venv, module=AR4EModule(venv.observation_space, venv.action_space, noop_action=3))
    model = share_forward_model(
        RecurrentA2C("CnnLstmPolicy", env, n_steps=4, policy_kwargs=ar4e_policy_kwargs(env.module))
    )
    with pytest.raises(ValueError, match="shares its forward model with the policy"):
        model.learn(8, callback=AR4ECallback(train_in_background=True))


def test_background_training_pays_rewards_from_a_module_loaded_at_the_start(make_venv, tmp_path):
    venv = make_venv()
    saved = ICMModule(venv.observation_space, venv.action_space)
    for parameter in saved.parameters():
        parameter.data.add_(0.02)  # weights no fresh module has
    saved.save(tmp_path / "curiosity.pt")

    def first_rewards(load_path, train_in_background: bool) -> np.ndarray:
        th.manual_seed(0)
        env = AR4ERewardWrapper(make_venv(), module=ICMModule(venv.observation_space, venv.action_space))
        record = RecordRollouts()
        callback = AR4ECallback(load_path=load_path, train_in_background=train_in_background)
        A2C("CnnPolicy", env, n_steps=4, seed=0, policy_kwargs=POLICY).learn(8, callback=[callback, record])
        return record.rollouts[0]["intrinsic"]

    loaded = first_rewards(tmp_path / "curiosity.pt", train_in_background=True)
    np.testing.assert_array_equal(loaded, first_rewards(tmp_path / "curiosity.pt", train_in_background=False))
    assert not np.allclose(loaded, first_rewards(None, train_in_background=True))


def test_background_training_refuses_an_off_policy_algorithm(make_venv):
    model = DQN("CnnPolicy", AR4ERewardWrapper(make_venv()), learning_starts=0, policy_kwargs=POLICY, buffer_size=64)
    with pytest.raises(ValueError, match="DQN has none .*on-policy"):
        model.learn(8, callback=AR4ECallback(train_in_background=True))


def test_background_training_refuses_rewards_normalised_outside_the_wrapper(make_venv):
    env = VecNormalize(AR4ERewardWrapper(make_venv()), norm_obs=False, norm_reward=True)
    with pytest.raises(ValueError, match="inside the AR4ERewardWrapper or set norm_reward=False"):
        A2C("CnnPolicy", env, n_steps=4, policy_kwargs=POLICY).learn(8, callback=AR4ECallback(train_in_background=True))
    # inside it, or without norm_reward, is fine
    env = VecNormalize(AR4ERewardWrapper(make_venv()), norm_obs=False, norm_reward=False)
    A2C("CnnPolicy", env, n_steps=4, policy_kwargs=POLICY).learn(8, callback=AR4ECallback(train_in_background=True))
