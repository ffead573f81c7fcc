"""Self-imitation: sequences are stored once their episodes end, with the right Monte-Carlo returns, LSTM
states and priorities; replay is by priority; the loss only pulls towards steps whose return beat the value;
RecurrentA2C's self-imitation steps make the replayed actions more likely, a saved model keeps the settings
but not the buffer, and the buffer saves and loads on its own."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.vec_env import VecEnvWrapper

from sb3_ar4e import RecurrentA2C
from sb3_ar4e.recurrent_a2c.self_imitation import SelfImitationSamples, discounted_returns
from sb3_ar4e.recurrent_a2c.self_imitation_update import MIN_VALID_SAMPLES, self_imitation_loss

from .recurrent_a2c_helpers import CueMemoryEnv, EpisodeClockEnv, collect_rollout

GAMMA = 0.9


def test_discounted_returns_stop_at_episode_ends_and_leave_a_running_episode_unknown() -> None:
    rewards = np.array([0.0, 1.0, 0.0, 0.0, 2.0, 5.0])
    ends = np.array([False, True, False, False, True, False])
    returns = discounted_returns(rewards, ends, GAMMA)
    np.testing.assert_allclose(returns[:5], [GAMMA, 1.0, GAMMA**2 * 2, GAMMA * 2, 2.0])
    assert np.isnan(returns[5])


def clock_model(make_vec_env, **kwargs) -> RecurrentA2C:
    """Two envs of 5-step episodes (reward 1 at the last step), rollouts of 3 steps, self-imitation on."""
    return RecurrentA2C(
        "MlpLstmPolicy",
        make_vec_env(lambda: EpisodeClockEnv(episode_length=5), n_envs=2),
        n_steps=3,
        gamma=GAMMA,
        sil_updates=1,
        sil_batch_size=3,
        policy_kwargs=dict(lstm_hidden_size=4),
        seed=0,
        **kwargs,
    )


def test_sequences_are_stored_once_their_episodes_end_with_their_returns_states_and_priorities(
    make_vec_env,
) -> None:
    model = clock_model(make_vec_env)
    buffer = model.self_imitation
    assert buffer is not None
    initial_states, values = [], []
    for _ in range(4):
        collect_rollout(model)
        (pi_h, pi_c), (vf_h, vf_c) = model.rollout_buffer.initial_lstm_states
        initial_states.append(th.stack([pi_h, pi_c, vf_h, vf_c]).numpy())
        values.append(model.rollout_buffer.values.copy())
        buffer.add_rollout(model.rollout_buffer, model._last_episode_starts)
        # steps 0-4 are the first episode, 5-9 the second, 10-11 start the third
        stored_per_env = {1: 0, 2: 1, 3: 1, 4: 3}[len(initial_states)]
        assert len(buffer) == 2 * stored_per_env
        assert [len(pending) for pending in buffer.pending] == [len(initial_states) - stored_per_env] * 2

    # stored in order: both envs' first rollouts after rollout 2, then env 0's second and third, then env 1's
    slots = {(0, 0): 0, (1, 0): 1, (0, 1): 2, (0, 2): 3, (1, 1): 4, (1, 2): 5}
    episode_returns = [GAMMA**4, GAMMA**3, GAMMA**2, GAMMA, 1.0]
    expected = np.array(episode_returns + episode_returns[:4]).reshape(3, 3)
    for env in range(2):
        for rollout in range(3):
            slot = slots[env, rollout]
            np.testing.assert_allclose(buffer.returns[slot], expected[rollout], rtol=1e-6)
            np.testing.assert_array_equal(buffer.lstm_states[slot], initial_states[rollout][:, :, env])
            advantage = expected[rollout] - values[rollout][:, env]
            assert buffer.priorities[slot] == pytest.approx(max(advantage.max(), 0.0), rel=1e-5)
    np.testing.assert_array_equal(buffer.episode_starts[0], [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(buffer.episode_starts[2], [0.0, 0.0, 1.0])


class CuriosityBonus(VecEnvWrapper):
    """Adds 0.5 to every reward and keeps the env's own in ``info["extrinsic_reward"]``, as AR4ERewardWrapper."""

    def reset(self) -> np.ndarray:
        return self.venv.reset()

    def step_wait(self):
        observations, rewards, dones, infos = self.venv.step_wait()
        for info, reward in zip(infos, rewards, strict=True):
            info["extrinsic_reward"] = float(reward)
        return observations, rewards + 0.5, dones, infos


@pytest.mark.parametrize("sil_reward", ["total", "extrinsic"])
def test_extrinsic_self_imitation_takes_the_returns_of_the_envs_own_reward(make_vec_env, sil_reward) -> None:
    env = CuriosityBonus(make_vec_env(lambda: EpisodeClockEnv(episode_length=5), n_envs=2))
    model = RecurrentA2C(
        "MlpLstmPolicy",
        env,
        n_steps=3,
        gamma=GAMMA,
        sil_updates=1,
        sil_batch_size=3,
        sil_reward=sil_reward,
        policy_kwargs=dict(lstm_hidden_size=4),
        seed=0,
    )
    buffer = model.self_imitation
    assert buffer is not None
    for _ in range(2):  # steps 0-5: the first rollout's episode (steps 0-4) has ended
        collect_rollout(model)
        if sil_reward == "total":
            assert model._extrinsic_rewards is None
        else:
            np.testing.assert_array_equal(model.rollout_buffer.rewards - model._extrinsic_rewards, 0.5)
        buffer.add_rollout(model.rollout_buffer, model._last_episode_starts, rewards=model._extrinsic_rewards)
    rewards = np.array([0.0, 0.0, 0.0, 0.0, 1.0]) + (0.5 if sil_reward == "total" else 0.0)
    expected = discounted_returns(rewards, np.array([False] * 4 + [True]), GAMMA)
    assert len(buffer) == 2  # each env's first sequence
    np.testing.assert_allclose(buffer.returns[:2], [expected[:3]] * 2, rtol=1e-6)


def test_extrinsic_self_imitation_falls_back_to_the_reward_where_infos_lack_it(make_vec_env) -> None:
    returns = []
    for sil_reward in ("total", "extrinsic"):
        model = clock_model(make_vec_env, sil_reward=sil_reward)
        for _ in range(4):
            model.learn(model.n_steps * model.n_envs, reset_num_timesteps=False)
        assert model.self_imitation is not None and len(model.self_imitation) > 0
        returns.append(model.self_imitation.returns[: len(model.self_imitation)].copy())
    np.testing.assert_array_equal(returns[0], returns[1])
    with pytest.raises(ValueError, match=r"sil_reward must be one of \('total', 'extrinsic'\), got 'env'"):
        clock_model(make_vec_env, sil_reward="env")


def test_replay_draws_by_priority_with_the_stored_states_and_weights_at_most_one(make_vec_env) -> None:
    model = clock_model(make_vec_env)
    buffer = model.self_imitation
    assert buffer is not None
    assert buffer.sample(4, "cpu") is None  # nothing stored yet
    for _ in range(4):
        collect_rollout(model)
        buffer.add_rollout(model.rollout_buffer, model._last_episode_starts)
    buffer.priorities[: len(buffer)] = 0.0
    assert buffer.sample(4, "cpu") is None  # no stored step beats its value
    buffer.priorities[3] = 1.0
    samples = buffer.sample(5, "cpu")
    assert samples is not None
    np.testing.assert_array_equal(samples.indices, [3] * 5)
    assert samples.observations.shape == (15, 2) and samples.returns.shape == (15,)
    np.testing.assert_allclose(samples.returns[:3].numpy(), buffer.returns[3])
    assert samples.lstm_states.pi[0].shape == (1, 5, 4)
    np.testing.assert_array_equal(samples.lstm_states.vf[1][0, 2].numpy(), buffer.lstm_states[3, 3, 0])

    buffer.priorities[: len(buffer)] = np.linspace(0.1, 1.0, len(buffer))
    counts = np.bincount(buffer.sample(3000, "cpu").indices, minlength=len(buffer))
    assert counts[-1] > 2 * counts[0]
    samples = buffer.sample(50, "cpu")
    assert float(samples.weights.max()) == pytest.approx(1.0) and float(samples.weights.min()) > 0


def replayed(returns: list[float]) -> SelfImitationSamples:
    n = len(returns)
    return SelfImitationSamples(
        observations=th.zeros(n, 1),
        actions=th.zeros(n),
        returns=th.tensor(returns),
        episode_starts=th.zeros(n),
        lstm_states=None,  # type: ignore[arg-type]
        weights=th.ones(n),
        indices=np.zeros(1, dtype=int),
    )


def test_the_loss_pulls_only_towards_steps_whose_return_beat_the_value() -> None:
    values = th.tensor([0.5, 0.5, 0.5], requires_grad=True)
    log_prob = th.tensor([-1.0, -1.0, -8.0], requires_grad=True)
    policy_loss, value_loss, advantages = self_imitation_loss(values, log_prob, replayed([1.5, 0.2, 2.5]))
    np.testing.assert_allclose(advantages.numpy(), [1.0, 0.0, 2.0])
    # -log pi is clipped at 5; the mean is over at least MIN_VALID_SAMPLES steps
    assert policy_loss.item() == pytest.approx((1.0 * 1.0 + 2.0 * 5.0) / MIN_VALID_SAMPLES)
    assert value_loss.item() == pytest.approx(0.5 * (1.0 + 4.0) / MIN_VALID_SAMPLES)
    (policy_loss + value_loss).backward()
    assert log_prob.grad is not None and values.grad is not None
    # no pull from the step below its value, none through the clipped -log pi
    assert log_prob.grad[1] == 0 and log_prob.grad[2] == 0 and log_prob.grad[0] < 0
    assert values.grad[1] == 0 and values.grad[0] < 0


def test_self_imitation_steps_make_the_replayed_actions_more_likely(make_vec_env) -> None:
    model = RecurrentA2C(
        "MlpLstmPolicy",
        make_vec_env(CueMemoryEnv, n_envs=4),
        n_steps=5,
        learning_rate=3e-3,
        sil_updates=1,
        sil_batch_size=20,
        policy_kwargs=dict(lstm_hidden_size=8),
        seed=0,
    )
    buffer = model.self_imitation
    assert buffer is not None
    for _ in range(3):
        collect_rollout(model)
        buffer.add_rollout(model.rollout_buffer, model._last_episode_starts)
    assert len(buffer) > 0
    # every stored step took action 1 and returned far more than the value
    buffer.actions[: len(buffer)] = 1.0
    buffer.returns[: len(buffer)] = 10.0
    buffer.priorities[: len(buffer)] = 1.0

    def probability_of_action_1() -> float:
        samples = buffer.sample(len(buffer), model.device)
        assert samples is not None
        with th.no_grad():
            _, log_prob, _ = model.policy.evaluate_actions(
                samples.observations, th.ones(len(samples.returns)), samples.lstm_states, samples.episode_starts
            )
        return float(log_prob.exp().mean())

    before = probability_of_action_1()
    for _ in range(30):
        model._train_self_imitation()
    assert probability_of_action_1() > before + 0.1


def test_learn_runs_self_imitation_and_a_loaded_model_keeps_settings_not_the_buffer(make_vec_env, tmp_path) -> None:
    model = clock_model(make_vec_env, sil_buffer_size=30, sil_value_coef=0.5)
    model.learn(60)
    assert model.self_imitation is not None and len(model.self_imitation) > 0
    assert "train/sil_policy_loss" in model.logger.name_to_value
    model.save(tmp_path / "model.zip")
    loaded = RecurrentA2C.load(tmp_path / "model.zip", env=model.env)
    assert (loaded.sil_updates, loaded.sil_buffer_size, loaded.sil_value_coef) == (1, 30, 0.5)
    assert loaded.self_imitation is not None and len(loaded.self_imitation) == 0


def test_self_imitation_waits_for_its_learning_starts_while_the_buffer_fills(make_vec_env) -> None:
    model = clock_model(make_vec_env, sil_learning_starts=30)
    assert model.self_imitation is not None
    buffer, train_self_imitation = model.self_imitation, model._train_self_imitation
    calls: list[tuple[int, int]] = []  # (num_timesteps, stored transitions) at each self-imitation step

    def counted() -> None:
        calls.append((model.num_timesteps, len(buffer)))
        train_self_imitation()

    model._train_self_imitation = counted  # type: ignore[method-assign]
    model.learn(60)  # 10 rollouts of 2 envs x 3 steps
    assert [step for step, _ in calls] == list(range(30, 61, 6))  # one step per rollout from 30 on
    assert calls[0][1] >= 10  # the episodes before the start were stored


def test_without_self_imitation_there_is_no_buffer(make_vec_env) -> None:
    model = RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv), n_steps=5)
    assert model.sil_updates == 0 and model.self_imitation is None


def test_rewards_or_values_of_another_shape_are_refused(make_vec_env) -> None:
    model = clock_model(make_vec_env)
    assert model.self_imitation is not None
    collect_rollout(model)
    with pytest.raises(ValueError, match=r"rewards must have shape \(3, 2\), got \(2, 3\)"):
        model.self_imitation.add_rollout(model.rollout_buffer, model._last_episode_starts, rewards=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"values must have shape \(3, 2\), got \(3,\)"):
        model.self_imitation.add_rollout(model.rollout_buffer, model._last_episode_starts, values=np.zeros(3))
    assert len(model.self_imitation) == 0 and model.self_imitation.pending == [[], []]  # nothing half-added


def test_a_saved_buffer_loads_into_a_new_model_with_its_sequences_priorities_and_draws(make_vec_env, tmp_path) -> None:
    model = clock_model(make_vec_env, sil_buffer_size=12)  # 4 sequences of 3 steps: the FIFO wraps
    model.learn(66)  # 33 steps per env: an episode runs from step 30
    buffer = model.self_imitation
    assert buffer is not None and len(buffer) == buffer.n_sequences == 4 and buffer.pending != [[], []]
    model.save_self_imitation_buffer(tmp_path / "buffer.npz")
    loaded = clock_model(make_vec_env, sil_buffer_size=12)
    loaded.load_self_imitation_buffer(tmp_path / "buffer.npz")
    copy = loaded.self_imitation
    assert copy is not None and (len(copy), copy.pos) == (len(buffer), buffer.pos)
    for name in buffer.STORED:
        np.testing.assert_array_equal(getattr(copy, name), getattr(buffer, name), err_msg=name)
    assert copy.pending == [[], []]  # their episodes do not go on in a loaded model's envs
    drawn, drawn_again = buffer.sample(5, "cpu"), copy.sample(5, "cpu")
    assert drawn is not None and drawn_again is not None
    np.testing.assert_array_equal(drawn.indices, drawn_again.indices)  # the sampling RNG goes on where it was


def test_a_buffer_of_another_shape_or_no_buffer_is_refused_and_nothing_changes(make_vec_env, tmp_path) -> None:
    model = clock_model(make_vec_env)
    model.learn(30)
    model.save_self_imitation_buffer(tmp_path / "buffer.npz")
    other = RecurrentA2C(
        "MlpLstmPolicy",
        make_vec_env(lambda: EpisodeClockEnv(episode_length=5), n_envs=2),
        n_steps=5,
        sil_updates=1,
        sil_batch_size=5,
        policy_kwargs=dict(lstm_hidden_size=4),
    )
    with pytest.raises(
        ValueError,
        match=r"observations is float32 of shape \(10, 3, 2\); this buffer expects "
        r"float32 of shape \(10, 5, 2\)",
    ):
        other.load_self_imitation_buffer(tmp_path / "buffer.npz")
    assert other.self_imitation is not None and len(other.self_imitation) == 0
    np.savez(tmp_path / "other.npz", observations=np.zeros(3))
    with pytest.raises(ValueError, match="is not a saved self-imitation buffer: it lacks actions"):
        model.load_self_imitation_buffer(tmp_path / "other.npz")
    assert model.self_imitation is not None and len(model.self_imitation) > 0
    plain = RecurrentA2C("MlpLstmPolicy", make_vec_env(CueMemoryEnv), n_steps=5)
    with pytest.raises(ValueError, match=r"no self-imitation buffer \(sil_updates=0\)"):
        plain.save_self_imitation_buffer(tmp_path / "none.npz")
