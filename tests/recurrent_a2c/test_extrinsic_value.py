"""The extrinsic value head of self-imitation: n-step returns by hand, the head learns the return of r_e
alone while the critic learns r_e + r_i, it is trained and saved with the policy, and only exists when asked."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.save_util import load_from_zip_file

from sb3_ar4e import RecurrentA2C
from sb3_ar4e.recurrent_a2c.extrinsic_value import (
    extrinsic_value_head,
    n_step_returns,
    with_new_extrinsic_value_head,
)

from .recurrent_a2c_helpers import CueMemoryEnv, EpisodeClockEnv
from .test_self_imitation import CuriosityBonus


def test_n_step_returns_bootstrap_after_the_rollout_and_stop_at_episode_ends() -> None:
    rewards = np.array([[1.0, 0.0], [0.0, 0.0], [2.0, 1.0]])
    episode_starts = np.array([[1.0, 1.0], [0.0, 1.0], [1.0, 0.0]])  # env 0: a new episode at step 2
    returns = n_step_returns(rewards, episode_starts, np.array([0.0, 1.0]), np.array([10.0, 10.0]), 0.5)
    np.testing.assert_allclose(returns[:, 0], [1.0, 0.0, 2.0 + 0.5 * 10.0])
    # env 1: its episode from step 1 ends after the rollout, so no bootstrap
    np.testing.assert_allclose(returns[:, 1], [0.0, 0.5, 1.0])


def one_step_model(make_vec_env, **kwargs) -> RecurrentA2C:
    """One-step episodes with r_e = 1 and a bonus of 0.5 on top, as a curiosity wrapper gives."""
    env = CuriosityBonus(make_vec_env(lambda: EpisodeClockEnv(episode_length=1), n_envs=2))
    return RecurrentA2C(
        "MlpLstmPolicy",
        env,
        n_steps=3,
        learning_rate=1e-2,
        sil_updates=1,
        sil_batch_size=3,
        policy_kwargs=dict(lstm_hidden_size=8),
        seed=0,
        **kwargs,
    )


def values_at_start(model: RecurrentA2C) -> tuple[float, float]:
    policy, head = model.policy, extrinsic_value_head(model.policy)
    assert head is not None
    obs = th.ones(1, 2)
    states = (th.zeros(1, 1, 8), th.zeros(1, 1, 8))
    with th.no_grad():
        _, latent_vf, _ = policy._latents(obs, states, th.ones(1))
        return float(policy.value_net(latent_vf)), float(head(latent_vf))


def test_the_head_learns_the_extrinsic_return_where_the_critic_learns_the_total(make_vec_env) -> None:
    model = one_step_model(make_vec_env, sil_reward="extrinsic")
    head = extrinsic_value_head(model.policy)
    assert head is not None
    in_optimizer = {id(p) for group in model.policy.optimizer.param_groups for p in group["params"]}
    assert all(id(p) in in_optimizer for p in head.parameters())
    model.learn(3 * 2 * 300)
    total, extrinsic = values_at_start(model)
    assert total == pytest.approx(1.5, abs=0.1)
    assert extrinsic == pytest.approx(1.0, abs=0.1)
    # the priorities compare the returns with the head, so nothing beats a value that is already right
    assert model.self_imitation is not None
    assert model.self_imitation.priorities[: len(model.self_imitation)].max() < 0.2


def test_the_head_is_saved_and_loaded_with_the_policy(make_vec_env, tmp_path) -> None:
    model = one_step_model(make_vec_env, sil_reward="extrinsic")
    model.learn(3 * 2 * 5)
    model.save(tmp_path / "model")
    loaded = RecurrentA2C.load(tmp_path / "model", env=model.get_env())
    assert loaded.sil_reward == "extrinsic"
    saved, restored = extrinsic_value_head(model.policy), extrinsic_value_head(loaded.policy)
    assert saved is not None and restored is not None
    for a, b in zip(saved.parameters(), restored.parameters(), strict=True):
        th.testing.assert_close(a, b)
    loaded.learn(3 * 2 * 2, reset_num_timesteps=False)  # its optimizer state fits the head too


@pytest.mark.parametrize("kwargs", [dict(sil_updates=1), dict(sil_reward="extrinsic")])
def test_no_head_without_extrinsic_self_imitation(make_vec_env, kwargs) -> None:
    model = RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv), n_steps=4, **kwargs)
    assert extrinsic_value_head(model.policy) is None


def test_a_policy_saved_without_the_head_loads_into_one_with_a_new_head(make_vec_env, tmp_path) -> None:
    plain = one_step_model(make_vec_env)
    plain.learn(3 * 2 * 5)
    plain.save(tmp_path / "plain")
    model = one_step_model(make_vec_env, sil_reward="extrinsic")
    head = extrinsic_value_head(model.policy)
    assert head is not None
    new_head = [p.detach().clone() for p in head.parameters()]
    _, params, _ = load_from_zip_file(tmp_path / "plain.zip", load_data=False)
    with pytest.raises(RuntimeError, match="extrinsic_value_net"):
        model.set_parameters(params, exact_match=True)
    model.set_parameters(with_new_extrinsic_value_head(params, model.policy), exact_match=True)
    for name, tensor in plain.policy.state_dict().items():
        th.testing.assert_close(model.policy.state_dict()[name], tensor)
    for before, after in zip(new_head, head.parameters(), strict=True):
        th.testing.assert_close(before, after)
    saved_moments = plain.policy.optimizer.state_dict()["state"]
    loaded_moments = model.policy.optimizer.state_dict()["state"]
    assert set(loaded_moments) == set(saved_moments)  # the head's Adam state starts empty
    model.learn(3 * 2 * 2)
    assert set(model.policy.optimizer.state_dict()["state"]) == set(range(len(list(model.policy.parameters()))))


def test_a_policy_without_the_critic_latent_is_refused(make_vec_env) -> None:
    from sb3_contrib.common.recurrent.policies import RecurrentActorCriticPolicy

    with pytest.raises(
        ValueError,
        match=r"sil_reward='extrinsic' and intrinsic_returns='continuing' need .*not RecurrentActorCriticPolicy",
    ):
        RecurrentA2C(
            RecurrentActorCriticPolicy, make_vec_env(CueMemoryEnv), n_steps=4, sil_updates=1, sil_reward="extrinsic"
        )


def test_extrinsic_gamma_discounts_the_head_and_self_imitation_while_gamma_discounts_the_critic(make_vec_env) -> None:
    env = CuriosityBonus(make_vec_env(lambda: EpisodeClockEnv(episode_length=2), n_envs=2))
    model = RecurrentA2C(
        "MlpLstmPolicy",
        env,
        n_steps=3,
        learning_rate=1e-2,
        gamma=0.5,
        extrinsic_gamma=0.9,
        sil_updates=1,
        sil_batch_size=3,
        sil_reward="extrinsic",
        policy_kwargs=dict(lstm_hidden_size=8),
        seed=0,
    )
    model.learn(3 * 2 * 300)
    total, extrinsic = values_at_start(model)
    assert total == pytest.approx(0.5 + 0.5 * 1.5, abs=0.1)  # r_e + r_i = 0.5, then 1.5, at gamma
    assert extrinsic == pytest.approx(0.9 * 1.0, abs=0.1)  # r_e = 0, then 1, at extrinsic_gamma
    buffer = model.self_imitation
    assert buffer is not None
    # an episode's first step has the return 0.9, its second 1.0
    np.testing.assert_allclose(np.unique(buffer.returns[: len(buffer)].round(6)), [0.9, 1.0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(extrinsic_gamma=0.999), r"extrinsic_gamma discounts the returns of r_e's own value head"),
        (dict(extrinsic_gamma=0.999, sil_reward="extrinsic"), r"extrinsic_gamma discounts"),  # no self-imitation
        (dict(extrinsic_gamma=1.5, sil_updates=1, sil_reward="extrinsic"), r"in \(0, 1\] or None, got 1.5"),
        (dict(extrinsic_gamma=True, sil_updates=1, sil_reward="extrinsic"), r"in \(0, 1\] or None, got True"),
    ],
)
def test_extrinsic_gamma_without_a_head_or_out_of_range_is_refused(make_vec_env, kwargs, match) -> None:
    with pytest.raises(ValueError, match=match):
        RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv), n_steps=4, **kwargs)
