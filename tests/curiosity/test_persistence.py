"""Saving a curiosity module: a loaded or restored module trains and rewards as the saved one; a file of another
class or no module at all is refused by name."""

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from sb3_ar4e import AR4EModule, ICMModule
from sb3_ar4e.curiosity import CuriosityModule

OBS = spaces.Box(0, 255, (1, 42, 42), np.uint8)
ACTIONS = spaces.Discrete(4)


def batch(n: int = 6, seed: int = 0):
    rng = np.random.default_rng(seed)
    obs = rng.integers(0, 256, (n, 1, 42, 42), dtype=np.uint8)
    return obs, rng.integers(0, 4, n), rng.integers(0, 256, (n, 1, 42, 42), dtype=np.uint8)


def test_save_and_load_restore_weights_optimizer_and_rewards(tmp_path):
    module = AR4EModule(OBS, ACTIONS, noop_action=3, normalize_reward=True, losses="L_F1+L_I")
    obs, actions, next_obs = batch()
    module.train_step(obs, actions, next_obs)
    module.intrinsic_reward(obs, actions, next_obs)
    module.save(tmp_path / "module.pt")
    loaded = CuriosityModule.load(tmp_path / "module.pt")
    assert isinstance(loaded, AR4EModule) and loaded.config == module.config
    assert loaded.n_updates == 1 and loaded.reward_normalizer.count == module.reward_normalizer.count
    assert loaded.optimizer.state_dict()["state"][0]["step"] == 1
    # Same state: the same next update and the same rewards.
    module.reward_normalizer.update(np.ones(1)), loaded.reward_normalizer.update(np.ones(1))
    np.testing.assert_allclose(
        loaded.intrinsic_reward(obs, actions, next_obs), module.intrinsic_reward(obs, actions, next_obs)
    )
    loaded.train_step(obs, actions, next_obs), module.train_step(obs, actions, next_obs)
    for key, value in module.state_dict().items():
        th.testing.assert_close(loaded.state_dict()[key], value)
    (tmp_path / "broken.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="broken.pt"):
        AR4EModule.load(tmp_path / "broken.pt")


def test_a_state_is_a_copy_that_later_training_leaves_as_it_was():
    module = ICMModule(OBS, ACTIONS)
    obs, actions, next_obs = batch()
    module.train_step(obs, actions, next_obs)
    state = module.get_state()
    saved = {key: value.clone() for key, value in state["weights"].items()}
    module.train_step(obs, actions, next_obs)
    for key, value in state["weights"].items():
        assert th.equal(value, saved[key]), key
    assert state["optimizer"]["state"][0]["step"] == 1 and state["n_updates"] == 1
    restored = ICMModule(OBS, ACTIONS)
    restored.set_state(state)
    assert restored.n_updates == 1


def test_a_state_of_another_class_is_refused_by_name(tmp_path):
    icm = ICMModule(OBS, ACTIONS)
    with pytest.raises(ValueError, match="State of a ICMModule cannot be loaded into a AR4EModule"):
        AR4EModule(OBS, ACTIONS).set_state(icm.get_state())
    icm.save(tmp_path / "icm.pt")
    with pytest.raises(ValueError, match="holds a 'ICMModule', not a AR4EModule"):
        AR4EModule.load(tmp_path / "icm.pt")
    assert isinstance(CuriosityModule.load(tmp_path / "icm.pt"), ICMModule)
