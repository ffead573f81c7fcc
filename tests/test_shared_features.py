"""Shared features: the policy reads phi = f(s, no action) from the AR4E module's forward model, and the policy
gradient and the module's losses train the same tensors; rewards, save/load and bad input."""

from collections.abc import Iterator

import numpy as np
import pytest
import torch as th
from gymnasium import spaces
from stable_baselines3 import A2C
from stable_baselines3.common.utils import obs_as_tensor

from sb3_ar4e import (
    AR4ECallback,
    AR4EFeaturesExtractor,
    AR4EModule,
    AR4ERewardWrapper,
    ICMModule,
    RecurrentA2C,
    UniverseHeadExtractor,
    ar4e_policy_kwargs,
    share_forward_model,
)

FEATURES = 32
N_STEPS = 4  # a rollout is N_STEPS x 2 envs = 8 transitions


@pytest.fixture(autouse=True)
def single_torch_thread() -> Iterator[None]:
    """Tiny networks run faster on one thread, and far faster on a machine shared with other jobs."""
    threads = th.get_num_threads()
    th.set_num_threads(1)
    yield
    th.set_num_threads(threads)


def make_module(venv, seed: int = 0, **kwargs) -> AR4EModule:
    th.manual_seed(seed)
    kwargs = {"noop_action": 3, "feature_dim": FEATURES, **kwargs}
    return AR4EModule(venv.observation_space, venv.action_space, device="cpu", **kwargs)


def make_model(env, module, learning_rate: float = 1e-3, **policy_kwargs) -> RecurrentA2C:
    policy_kwargs = {"lstm_hidden_size": 16, **ar4e_policy_kwargs(module), **policy_kwargs}
    return RecurrentA2C(
        "CnnLstmPolicy",
        env,
        n_steps=N_STEPS,
        learning_rate=learning_rate,
        seed=0,
        device="cpu",
        policy_kwargs=policy_kwargs,
    )


def shared_setup(venv, learning_rate: float = 1e-3) -> tuple[AR4ERewardWrapper, AR4EModule, RecurrentA2C]:
    module = make_module(venv)
    env = AR4ERewardWrapper(venv, module=module)
    return env, module, share_forward_model(make_model(env, module, learning_rate), module)


def frames(n: int = 6, shape=(1, 16, 16)) -> np.ndarray:
    return np.random.default_rng(0).integers(0, 256, (n, *shape), dtype=np.uint8)


def snapshot(network: th.nn.Module) -> dict[str, th.Tensor]:
    return {name: tensor.detach().clone() for name, tensor in network.state_dict().items()}


def changed_children(before: dict[str, th.Tensor], after: dict[str, th.Tensor]) -> set[str]:
    """Children of a StateTransitionNetwork (trunk, arm, head) with a parameter that differs between two states."""
    return {name.split(".")[0] for name in before if not th.equal(before[name], after[name])}


@pytest.mark.parametrize("normalize_features", [False, True])
def test_the_extractor_gives_the_modules_phi(make_venv, normalize_features):
    venv = make_venv()
    module = make_module(venv, normalize_features=normalize_features)
    model = make_model(AR4ERewardWrapper(venv, module=module), module)
    extractor = model.policy.features_extractor
    assert isinstance(extractor, AR4EFeaturesExtractor) and extractor.features_dim == FEATURES
    assert model.policy.lstm_actor.input_size == FEATURES  # phi feeds the LSTM (section V.A)
    images = module.layout.to_tensor(frames(), module.device)
    with th.no_grad():
        assert not th.allclose(extractor(images), module.features(module.encode(images)))  # own init so far
    share_forward_model(model, module)
    for grad in (False, True):  # without gradients the module reads its cached ARM responses
        with th.set_grad_enabled(grad):
            assert th.equal(extractor(images), module.features(module.encode(images)))
    with th.no_grad():  # through SB3's preprocessing (x / 255 rather than x * (1 / 255): equal up to rounding)
        policy_phi = model.policy.extract_features(obs_as_tensor(frames(), model.device))
        module_phi = module.features(module.encode_observations(frames()))
    th.testing.assert_close(policy_phi, module_phi, rtol=1e-5, atol=1e-6)
    if normalize_features:
        th.testing.assert_close(policy_phi.norm(dim=1), th.ones(len(policy_phi)))


def test_channel_last_frames_and_sb3_a2c(make_venv):
    venv = make_venv(shape=(16, 16, 1))  # SB3 puts a VecTransposeImage over the wrapper
    module = make_module(venv)
    env = AR4ERewardWrapper(venv, module=module)
    model = A2C("CnnPolicy", env, n_steps=N_STEPS, policy_kwargs=ar4e_policy_kwargs(module), device="cpu")
    share_forward_model(model, module)
    assert module.forward_model is model.policy.features_extractor.forward_model
    raw = frames(shape=(16, 16, 1))
    with th.no_grad():
        policy_phi = model.policy.extract_features(obs_as_tensor(raw.transpose(0, 3, 1, 2), model.device))
        th.testing.assert_close(policy_phi, module.features(module.encode_observations(raw)), rtol=1e-5, atol=1e-6)
    before = snapshot(module.forward_model)
    model.learn(2 * N_STEPS)
    assert changed_children(before, module.forward_model.state_dict()) == {"trunk", "arm", "head"}


def test_the_module_and_both_optimizers_hold_the_policys_tensors(scripted_venv):
    _, module, model = shared_setup(scripted_venv)
    network = model.policy.features_extractor.forward_model
    assert module.forward_model is network
    shared = list(network.parameters())
    assert [p.data_ptr() for p in module.forward_model.parameters()] == [p.data_ptr() for p in shared]
    for optimizer in (model.policy.optimizer, module.optimizer):
        held = {id(p) for group in optimizer.param_groups for p in group["params"]}
        assert {id(p) for p in shared} <= held
    assert sum(len(group["params"]) for group in module.optimizer.param_groups) == len(list(module.parameters()))


def test_each_optimizer_moves_what_the_other_side_computes(scripted_venv):
    _, module, model = shared_setup(scripted_venv)
    extractor = model.policy.features_extractor
    images = module.layout.to_tensor(frames(), module.device)
    obs, next_obs = frames(8), frames(8)[::-1].copy()
    with th.no_grad():
        policy_phi = extractor(images)
    module.train_step(obs, np.arange(8) % 4, next_obs)
    with th.no_grad():
        assert not th.allclose(extractor(images), policy_phi)  # the module's Adam moved the policy's phi
        module_phi = module.features(module.encode(images))
    version = module.weights_version
    model.policy.optimizer.zero_grad()
    extractor(images).square().sum().backward()
    model.policy.optimizer.step()
    assert module.weights_version > version  # the policy's step expired the module's cached encodings
    with th.no_grad():
        assert not th.allclose(module.features(module.encode(images)), module_phi)


def test_one_rollout_trains_the_shared_weights_by_the_policy_loss_and_by_the_module(make_venv):
    results = {}
    for train_module in (False, True):  # the same seeds: the rollouts are the same, the module's step differs
        _, module, model = shared_setup(make_venv())
        before = snapshot(module.forward_model)
        version = module.weights_version
        model.learn(2 * N_STEPS, callback=AR4ECallback() if train_module else None)
        assert module.n_updates == int(train_module)
        assert module.weights_version > version
        network = model.policy.features_extractor.forward_model
        assert module.forward_model is network  # Adam updates in place: still the same tensors
        assert [p.data_ptr() for p in module.forward_model.parameters()] == [p.data_ptr() for p in network.parameters()]
        results[train_module] = before, snapshot(network)
    (initial, policy_only), (initial_again, joint) = results[False], results[True]
    assert all(th.equal(initial[name], initial_again[name]) for name in initial)
    # the policy gradient alone reached the trunk, the ARM (through the no-action code) and the head
    assert changed_children(initial, policy_only) == {"trunk", "arm", "head"}
    assert any(not th.equal(policy_only[name], joint[name]) for name in joint)  # the module's losses too


def rewards_and_recomputed(env: AR4ERewardWrapper, n_steps: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Step ``env`` (after a policy update) and recompute the same transitions' rewards from scratch."""
    env.pop_transitions()
    rng = np.random.default_rng(1)
    rewards = []
    for _ in range(n_steps):
        *_, infos = env.step(rng.integers(0, 4, env.num_envs))
        rewards.append([info["intrinsic_reward"] for info in infos])
    obs, actions, next_obs = env.pop_transitions().batch()
    return np.concatenate(rewards), env.module.intrinsic_reward(obs, actions, next_obs)


def test_rewards_after_a_policy_update_equal_a_fresh_computation(scripted_venv):
    env, module, model = shared_setup(scripted_venv, learning_rate=0.01)  # a large step: staleness would show
    model.learn(2 * N_STEPS)  # the module does not train: only the policy's optimizer changed its weights
    assert module.n_updates == 0
    streamed, fresh = rewards_and_recomputed(env)
    np.testing.assert_allclose(streamed, fresh, rtol=1e-4, atol=1e-8)  # batch sizes differ
    # the check can fail: without the hooks the first step after an update reads a stale encoding
    for handle in model.policy.features_extractor._sharing_hooks:
        handle.remove()
    model.learn(2 * N_STEPS, reset_num_timesteps=False)
    streamed, fresh = rewards_and_recomputed(env)
    assert not np.allclose(streamed, fresh, rtol=1e-4, atol=1e-8)


def test_save_load_and_share_again_resume_the_same_weights(make_venv, tmp_path):
    env, module, model = shared_setup(make_venv())
    model.learn(2 * N_STEPS, callback=AR4ECallback())
    model.save(tmp_path / "model.zip")
    module.save(tmp_path / "curiosity.pt")
    saved = snapshot(module.forward_model)
    saved_moments = [module.optimizer.state[p]["exp_avg"].clone() for p in module.forward_model.parameters()]

    venv = make_venv()
    restored = make_module(venv, seed=1)  # another init: every weight must come from the files
    restored.restore(tmp_path / "curiosity.pt")
    loaded = RecurrentA2C.load(tmp_path / "model.zip", env=AR4ERewardWrapper(venv, module=restored), device="cpu")
    pickled = loaded.policy_kwargs["features_extractor_kwargs"]  # plain data, not the module
    assert pickled == ar4e_policy_kwargs(module)["features_extractor_kwargs"]
    network = loaded.policy.features_extractor.forward_model
    assert restored.forward_model is not network  # a loaded model holds its own copy until shared again
    share_forward_model(loaded)  # the module of the model's AR4ERewardWrapper
    assert restored.forward_model is network and restored.n_updates == module.n_updates == 1
    assert [p.data_ptr() for p in restored.forward_model.parameters()] == [p.data_ptr() for p in network.parameters()]
    assert all(th.equal(tensor, saved[name]) for name, tensor in network.state_dict().items())
    for param, moment in zip(network.parameters(), saved_moments, strict=True):  # Adam's state was kept
        assert th.equal(restored.optimizer.state[param]["exp_avg"], moment)
    loaded.learn(2 * N_STEPS, callback=AR4ECallback(), reset_num_timesteps=False)
    assert restored.n_updates == 2 and changed_children(saved, network.state_dict()) == {"trunk", "arm", "head"}


def test_weights_from_policy_keeps_the_policys_weights(scripted_venv):
    module = make_module(scripted_venv)
    model = make_model(AR4ERewardWrapper(scripted_venv, module=module), module)
    policy_weights = snapshot(model.policy.features_extractor.forward_model)
    share_forward_model(model, module, weights_from="policy")
    assert all(th.equal(tensor, policy_weights[name]) for name, tensor in module.forward_model.state_dict().items())


def test_bad_input_is_named(make_venv):
    venv = make_venv()
    module = make_module(venv)
    env = AR4ERewardWrapper(venv, module=module)
    icm = ICMModule(venv.observation_space, venv.action_space)
    with pytest.raises(TypeError, match="need an AR4EModule"):
        ar4e_policy_kwargs(icm)
    model = make_model(env, module)
    with pytest.raises(TypeError, match="need an AR4EModule"):
        share_forward_model(model, icm)
    with pytest.raises(ValueError, match="weights_from"):
        share_forward_model(model, module, weights_from="both")
    universe_head = {"features_extractor_class": UniverseHeadExtractor}
    universe = RecurrentA2C("CnnLstmPolicy", env, n_steps=N_STEPS, policy_kwargs=universe_head)
    with pytest.raises(TypeError, match="ar4e_policy_kwargs"):
        share_forward_model(universe, module)
    mismatched = {
        "n_codes": make_module(venv, noop_action=None),  # "no action" is an extra, fifth code
        "feature_dim": make_module(venv, feature_dim=16),
        "normalize_features": make_module(venv, normalize_features=True),
        "image shape": make_module(make_venv(shape=(1, 32, 32))),
    }
    for name, other in mismatched.items():
        network = other.forward_model
        with pytest.raises(ValueError, match="does not match the module"):
            share_forward_model(model, other)
        assert other.forward_model is network, name  # a refused share leaves the module as it was
    unscaled = make_model(env, module, normalize_images=False)
    with pytest.raises(ValueError, match="normalize_images"):
        share_forward_model(unscaled, module)
    with pytest.raises(ValueError, match="no AR4ERewardWrapper"):
        share_forward_model(make_model(make_venv(), module))
    with pytest.raises(ValueError, match="3-D image Box"):
        AR4EFeaturesExtractor(spaces.Box(0, 255, (16, 16), np.uint8), n_codes=4, noop_code=3)
    with pytest.raises(ValueError, match="noop_code"):
        AR4EFeaturesExtractor(venv.observation_space, n_codes=4, noop_code=4)
    with pytest.raises(ValueError, match="parameter shapes"):
        module.replace_forward_model(make_module(venv, feature_dim=16).forward_model)
