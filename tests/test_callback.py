"""AR4ECallback: finds the wrapper, trains the module each rollout, logs under curiosity/, saves and loads."""

import csv

import numpy as np
import pytest
import torch as th
from stable_baselines3 import A2C, PPO
from stable_baselines3.common.logger import configure

from sb3_ar4e import AR4ECallback, AR4ERewardWrapper, ICMModule, UniverseHeadExtractor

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
