"""train() is A2C's update: with the LSTM replaced by the identity, the loss and every gradient equal a
hand computation of A2C's loss on the same rollout; with ``batch_size=n_steps`` it is A3C's, one step per
env's sequence in turn; truncations are bootstrapped with the right state, the extrinsic value head's with its own
value."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch as th
from torch import nn
from torch.nn import functional as F

from sb3_ar4e import RecurrentA2C
from sb3_ar4e.recurrent_a2c.extrinsic_value import extrinsic_value_head

from .recurrent_a2c_helpers import CueMemoryEnv, EpisodeClockEnv, collect_rollout
from .test_self_imitation import CuriosityBonus


class IdentityLSTM(nn.Module):
    """Stands in for ``nn.LSTM``: the output is the input, the states pass through unchanged.

    :param size: input and hidden size
    """

    def __init__(self, size: int) -> None:
        super().__init__()
        self.input_size = self.hidden_size = size
        self.num_layers = 1

    def forward(
        self, inputs: th.Tensor, states: tuple[th.Tensor, th.Tensor]
    ) -> tuple[th.Tensor, tuple[th.Tensor, th.Tensor]]:
        return inputs, states


def hand_returns(
    rewards: np.ndarray, episode_starts: np.ndarray, last_values: np.ndarray, last_dones: np.ndarray, gamma: float
) -> np.ndarray:
    """n-step discounted returns, bootstrapped with the last value unless the episode just ended."""
    returns = np.zeros_like(rewards)
    running, next_start = last_values, last_dones.astype(np.float32)
    for t in reversed(range(len(rewards))):
        running = rewards[t] + gamma * (1.0 - next_start) * running
        returns[t], next_start = running, episode_starts[t]
    return returns


def test_loss_and_gradients_equal_a_hand_computation_of_a2c(make_vec_env) -> None:
    gamma, ent_coef, vf_coef = 0.9, 0.05, 0.3
    model = RecurrentA2C(
        "MlpLstmPolicy",
        make_vec_env(lambda: CueMemoryEnv(delay=3), n_envs=3, seed=1),
        n_steps=7,
        gamma=gamma,
        ent_coef=ent_coef,
        vf_coef=vf_coef,
        max_grad_norm=1e9,  # no clipping, so the stored gradients are the loss's
        policy_kwargs=dict(lstm_hidden_size=3),
        seed=0,
    )
    model.policy.lstm_actor = IdentityLSTM(3)
    collect_rollout(model)
    buffer = model.rollout_buffer
    assert buffer.episode_starts[1:].any() and buffer.rewards.sum() > 0, "the rollout should cross episodes"
    reference = copy.deepcopy(model.policy)
    model.train()

    # A2C by hand, time-major: with the identity LSTM the heads read the observation itself
    observations = th.as_tensor(buffer.observations)
    actions = th.as_tensor(buffer.actions[..., 0]).long()
    with th.no_grad():
        last_values = reference.value_net(th.as_tensor(model._last_obs)).flatten().numpy()
    returns = hand_returns(buffer.rewards, buffer.episode_starts, last_values, model._last_episode_starts, gamma)
    np.testing.assert_allclose(buffer.returns, returns, rtol=1e-5, atol=1e-6)

    log_probs_all = F.log_softmax(reference.action_net(observations), dim=-1)
    log_probs = log_probs_all.gather(-1, actions[..., None]).squeeze(-1)
    entropy = -(log_probs_all.exp() * log_probs_all).sum(-1)
    values = reference.value_net(observations).squeeze(-1)
    returns_t = th.as_tensor(returns)
    advantages = returns_t - values.detach()
    loss = -(advantages * log_probs).mean() - ent_coef * entropy.mean() + vf_coef * ((returns_t - values) ** 2).mean()
    loss.backward()

    np.testing.assert_allclose(model.logger.name_to_value["train/loss"], loss.item(), rtol=1e-5)
    trained = dict(model.policy.named_parameters())
    for name, parameter in reference.named_parameters():
        assert parameter.grad is not None and trained[name].grad is not None, name
        th.testing.assert_close(trained[name].grad, parameter.grad, rtol=1e-5, atol=1e-7, msg=name)


def test_one_update_per_rollout_over_the_whole_rollout(make_vec_env) -> None:
    model = RecurrentA2C(
        "MlpLstmPolicy", make_vec_env(CueMemoryEnv, n_envs=2), n_steps=4, policy_kwargs=dict(lstm_hidden_size=4)
    )
    model.learn(5 * 4 * 2)
    assert model._n_updates == 5
    (samples,) = model.rollout_buffer.get()
    assert samples.observations.shape == (4 * 2, 3)
    # env-major: the first n_steps samples are env 0's sequence
    np.testing.assert_array_equal(samples.observations[:4].numpy(), model.rollout_buffer.observations[:, 0])


def _terminal_latent(policy, observations: np.ndarray) -> th.Tensor:
    """The critic's latent of an episode's true last observation (all ones), read with the LSTM state after
    replaying the episode's ``observations`` from a zero state."""
    with th.no_grad():
        features = policy.extract_features(th.as_tensor(observations))
        zeros = th.zeros(1, 1, 5)
        starts = th.tensor([1.0] + [0.0] * (len(observations) - 1))
        _, state = policy._process_sequence(features, (zeros, zeros), starts, policy.lstm_actor)
        return policy._latents(th.ones(1, 2), state, th.zeros(1))[1]


def test_truncation_is_bootstrapped_with_the_lstm_state_after_the_last_step(make_vec_env) -> None:
    gamma = 0.9
    model = RecurrentA2C(
        "MlpLstmPolicy",
        make_vec_env(lambda: EpisodeClockEnv(3, truncate=True), n_envs=2),
        n_steps=5,
        gamma=gamma,
        policy_kwargs=dict(lstm_hidden_size=5),
        seed=0,
    )
    collect_rollout(model)
    policy, buffer = model.policy, model.rollout_buffer
    with th.no_grad():  # env 0's first episode is its first 3 steps
        terminal_value = policy.value_net(_terminal_latent(policy, buffer.observations[:3, 0])).item()
    np.testing.assert_allclose(buffer.rewards[2], 1.0 + gamma * terminal_value, rtol=1e-5)
    np.testing.assert_array_equal(buffer.rewards[[0, 1, 3, 4]], 0.0)


@pytest.mark.parametrize("intrinsic_returns", ["episodic", "continuing"])
def test_the_extrinsic_value_head_bootstraps_its_own_value_at_a_truncation(make_vec_env, intrinsic_returns) -> None:
    gamma = 0.9
    model = RecurrentA2C(
        "MlpLstmPolicy",
        CuriosityBonus(make_vec_env(lambda: EpisodeClockEnv(3, truncate=True), n_envs=2)),
        n_steps=5,
        gamma=gamma,
        sil_updates=1,
        sil_batch_size=5,
        sil_reward="extrinsic",
        intrinsic_returns=intrinsic_returns,
        policy_kwargs=dict(lstm_hidden_size=5),
        seed=0,
    )
    collect_rollout(model)
    policy, head = model.policy, extrinsic_value_head(model.policy)
    assert head is not None and model._extrinsic_rewards is not None
    latent = _terminal_latent(policy, model.rollout_buffer.observations[:3, 0])
    with th.no_grad():
        head_value, critic_value = head(latent).item(), policy.value_net(latent).item()
    # r_e of 1 at the truncation plus the head's value, not the critic's (which values r_e + r_i)
    np.testing.assert_allclose(model._extrinsic_rewards[2], 1.0 + gamma * head_value, rtol=1e-5)
    np.testing.assert_array_equal(model._extrinsic_rewards[[0, 1, 3, 4]], 0.0)
    assert abs(head_value - critic_value) > 1e-3
    # continuing: the critic's reward is the 0.5 bonus alone, unbootstrapped; episodic: r_e + r_i + its value
    expected = 0.5 if intrinsic_returns == "continuing" else 1.5 + gamma * critic_value
    np.testing.assert_allclose(model.rollout_buffer.rewards[2], expected, rtol=1e-5)


def _a2c_step(policy, samples, ent_coef: float, vf_coef: float) -> None:
    """One Adam step of A2C's loss on ``samples`` with ``policy``'s own optimizer, written out here."""
    values, log_prob, entropy = policy.evaluate_actions(
        samples.observations, samples.actions.long().flatten(), samples.lstm_states, samples.episode_starts
    )
    loss = (
        -(samples.advantages * log_prob).mean()
        - ent_coef * entropy.mean()
        + vf_coef * F.mse_loss(samples.returns, values.flatten())
    )
    policy.optimizer.zero_grad()
    loss.backward()
    policy.optimizer.step()


def test_batch_size_n_steps_steps_once_per_envs_sequence_in_env_order(make_vec_env) -> None:
    n_envs, n_steps, ent_coef, vf_coef = 3, 5, 0.02, 0.4
    model = RecurrentA2C(
        "MlpLstmPolicy",
        make_vec_env(lambda: CueMemoryEnv(delay=2), n_envs=n_envs, seed=3),
        n_steps=n_steps,
        ent_coef=ent_coef,
        vf_coef=vf_coef,
        max_grad_norm=1e9,
        batch_size=n_steps,
        policy_kwargs=dict(lstm_hidden_size=4),
        learning_rate=1e-2,
        seed=0,
    )
    collect_rollout(model)  # a first rollout, so the second starts from LSTM states that are not zero
    model.train()
    collect_rollout(model)
    buffer = model.rollout_buffer
    assert all(state.abs().sum() > 0 for state in buffer.initial_lstm_states.pi)
    by_hand = copy.deepcopy(model.policy)
    (whole,) = buffer.get()
    batches = list(buffer.get(n_steps))
    updates = model._n_updates
    model.train()

    assert model._n_updates - updates == n_envs
    assert len(batches) == n_envs
    for env, samples in enumerate(batches):
        rows = slice(env * n_steps, (env + 1) * n_steps)
        th.testing.assert_close(samples.observations, whole.observations[rows])
        for state, whole_state in zip(samples.lstm_states.pi, whole.lstm_states.pi, strict=True):
            th.testing.assert_close(state, whole_state[:, env : env + 1])
        _a2c_step(by_hand, samples, ent_coef, vf_coef)  # each step sees the weights the previous one left
    for (name, trained), (_, expected) in zip(model.policy.named_parameters(), by_hand.named_parameters(), strict=True):
        th.testing.assert_close(trained, expected, rtol=1e-5, atol=1e-6, msg=name)


def test_batch_size_of_the_whole_rollout_is_a2cs_update(make_vec_env) -> None:
    models = [
        RecurrentA2C(
            "MlpLstmPolicy",
            make_vec_env(CueMemoryEnv, n_envs=2, seed=5),
            n_steps=4,
            batch_size=batch_size,
            policy_kwargs=dict(lstm_hidden_size=4),
            seed=1,
        ).learn(3 * 4 * 2)
        for batch_size in (None, 8)
    ]
    assert models[0]._n_updates == models[1]._n_updates == 3
    for first, second in zip(models[0].policy.parameters(), models[1].policy.parameters(), strict=True):
        th.testing.assert_close(first, second)
