"""L_I weighted by the actions' running shares (``balance_inverse``)."""

import numpy as np
import pytest
import torch as th
import torch.nn.functional as F
from gymnasium import spaces

from sb3_ar4e import AR4EModule, ICMModule
from sb3_ar4e.curiosity.action_balance import ActionFrequency

OBS = spaces.Box(0, 255, (1, 42, 42), np.uint8)
ACTIONS = spaces.Discrete(4)


def skewed_transitions(n: int = 64, seed: int = 0):
    """Transitions of a policy that takes action 1 in all but 4 of ``n`` steps."""
    rng = np.random.default_rng(seed)
    actions = np.ones(n, dtype=np.int64)
    actions[:4] = [0, 2, 3, 0]
    obs = rng.integers(0, 256, (n, *OBS.shape), dtype=np.uint8)
    return obs, actions, rng.integers(0, 256, (n, *OBS.shape), dtype=np.uint8)


def test_shares_follow_the_policy_and_weights_even_out_the_actions():
    frequency = ActionFrequency(4, window=100)
    th.testing.assert_close(frequency.weights(), th.ones(4))
    for _ in range(20):
        frequency.update(np.array([1] * 9 + [0]))
    # 200 transitions against a 100-transition window: the shares are those of the recent batches
    np.testing.assert_allclose(frequency.shares, [0.1, 0.9, 0.0, 0.0], atol=0.01)
    weights = frequency.weights().numpy()
    # each action's total weight in a batch is its share times its weight: alike for the actions taken
    assert 0.1 * weights[0] == pytest.approx(0.9 * weights[1], rel=0.05)
    # an action never taken is bounded by the floor of its share
    assert weights[2] == pytest.approx(1.0 / (4 * 1e-3), rel=0.05)


@pytest.mark.parametrize("bad", [{"window": 0}, {"min_share": 0.0}, {"min_share": 0.5}])
def test_bad_arguments_name_what_was_expected(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        ActionFrequency(4, **bad)


@pytest.mark.parametrize("module_class", [AR4EModule, ICMModule])
def test_balanced_inverse_loss_is_the_class_weighted_cross_entropy(module_class):
    module = module_class(OBS, ACTIONS, balance_inverse=True)
    with th.no_grad():  # an inverse model that favours the common action, so the two losses differ clearly
        [layer for layer in module.inverse_model.modules() if isinstance(layer, th.nn.Linear)][-1].bias[1] += 3.0
    obs, actions, next_obs = skewed_transitions()
    module.action_frequency.update(actions)  # as a training step does before its loss
    weights = module.action_frequency.weights()
    assert weights[1] < 1.0 < weights[0]
    with th.no_grad():
        phi = module.features(module.encode_observations(np.concatenate([obs, next_obs])))
        logits = module.inverse_model(th.cat([phi[: len(obs)], phi[len(obs) :]], dim=1))
    target = th.as_tensor(actions)
    balanced = module.loss(obs, actions, next_obs)["inverse"]
    assert balanced == pytest.approx(float(F.cross_entropy(logits, target, weight=weights)), rel=1e-4)
    assert balanced != pytest.approx(float(F.cross_entropy(logits, target)), rel=1e-3)
    module.action_frequency = None  # the plain module
    assert module.loss(obs, actions, next_obs)["inverse"] == pytest.approx(
        float(F.cross_entropy(logits, target)), rel=1e-4
    )


def test_a_training_step_counts_its_batch_before_its_loss():
    module = AR4EModule(OBS, ACTIONS, noop_action=3, balance_inverse=True)
    module.train_step(*skewed_transitions())
    assert module.action_frequency.count == 64
    np.testing.assert_allclose(module.action_frequency.shares, [2 / 64, 60 / 64, 1 / 64, 1 / 64])


def test_balance_survives_save_and_load(tmp_path):
    module = AR4EModule(OBS, ACTIONS, noop_action=3, balance_inverse=True)
    module.train_step(*skewed_transitions())
    module.save(tmp_path / "module.pt")
    loaded = AR4EModule.load(tmp_path / "module.pt")
    assert loaded.balance_inverse
    np.testing.assert_allclose(loaded.action_frequency.shares, module.action_frequency.shares)
    assert loaded.action_frequency.count == module.action_frequency.count == 64


def test_without_balance_a_module_keeps_no_action_shares():
    module = AR4EModule(OBS, ACTIONS, noop_action=3)
    module.train_step(*skewed_transitions())
    assert module.action_frequency is None and module.get_state()["action_frequency"] is None
