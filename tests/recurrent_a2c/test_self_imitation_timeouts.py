"""Self-imitation's returns at a time-limit truncation: with the value's bootstrap (the default) or cut there
(``sil_timeout_bootstrap=False``), for returns of the total reward and of r_e alone; the value heads keep their
bootstrap either way. And ``sil_replay="rewarded"``: only sequences with a reward ahead, never out of the replay."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnvWrapper

from sb3_ar4e import RecurrentA2C
from sb3_ar4e.recurrent_a2c.self_imitation import MIN_PRIORITY, SelfImitationBuffer, rewarded_ahead

from .recurrent_a2c_helpers import EpisodeClockEnv
from .test_self_imitation import CuriosityBonus

GAMMA = 0.9


def truncating_model(make_vec_env, sil_reward: str, sil_timeout_bootstrap: bool) -> RecurrentA2C:
    """3-step episodes cut by a time limit with r_e = 1 at the cut (and a bonus of 0.5 at every step), in
    rollouts of 3 steps: each stored sequence is one whole episode."""
    return RecurrentA2C(
        "MlpLstmPolicy",
        CuriosityBonus(make_vec_env(lambda: EpisodeClockEnv(3, truncate=True), n_envs=2)),
        n_steps=3,
        gamma=GAMMA,
        sil_updates=1,
        sil_batch_size=3,
        sil_reward=sil_reward,
        sil_timeout_bootstrap=sil_timeout_bootstrap,
        policy_kwargs=dict(lstm_hidden_size=4),
        seed=0,
    )


@pytest.mark.parametrize("sil_reward", ["total", "extrinsic"])
def test_cut_returns_are_what_the_episode_collected_and_bootstrapped_ones_add_the_value(
    make_vec_env, sil_reward
) -> None:
    bonus = 0.5 if sil_reward == "total" else 0.0
    collected = np.array([bonus, bonus, 1.0 + bonus])
    expected_cut = [collected[0] + GAMMA * collected[1] + GAMMA**2 * collected[2], collected[1] + GAMMA * collected[2]]
    for bootstrap in (False, True):
        model = truncating_model(make_vec_env, sil_reward, bootstrap)
        model.learn(3 * 2 * 2)
        buffer = model.self_imitation
        assert buffer is not None and len(buffer) == 4  # two rollouts of two envs, each a whole episode
        returns = buffer.returns[:4]
        if bootstrap:
            # the last step's return is 1 (+ bonus) plus gamma * V(s_T): not what the episode collected
            assert np.all(np.abs(returns[:, 2] - collected[2]) > 1e-4)
        else:
            np.testing.assert_allclose(returns[:, 2], collected[2], rtol=1e-6)
            np.testing.assert_allclose(returns[:, :2], [expected_cut] * 4, rtol=1e-6)
        # the value heads' own rewards keep their bootstrap
        value_rewards = model.rollout_buffer.rewards if model._extrinsic_rewards is None else model._extrinsic_rewards
        assert np.all(np.abs(value_rewards[2] - collected[2]) > 1e-4)


def test_a_timeout_bootstrap_that_is_not_a_bool_is_refused(make_vec_env) -> None:
    with pytest.raises(ValueError, match="sil_timeout_bootstrap must be True or False, got 'no'"):
        truncating_model(make_vec_env, "extrinsic", "no")  # type: ignore[arg-type]


def test_rewarded_ahead_looks_forward_within_episodes_only() -> None:
    rewards = np.array([0.0, 1.0, 0.0, 0.0, 0.0, 2.0, 0.0])
    episode_ends = np.array([False, False, True, False, True, False, False])
    # the last episode runs on past its reward at step 5: step 6 has none ahead that is known
    expected = [True, True, False, False, False, True, False]
    np.testing.assert_array_equal(rewarded_ahead(rewards, episode_ends), expected)


def rewarded_model(make_vec_env, sil_replay: str, episode_length: int = 3) -> RecurrentA2C:
    """Episodes of ``episode_length`` steps cut by a time limit, r_e = 1 at the cut of env 0's episodes only."""
    env = make_vec_env(lambda: EpisodeClockEnv(episode_length, truncate=True), n_envs=2)
    return RecurrentA2C(
        "MlpLstmPolicy",
        CuriosityBonus(OnlyFirstEnvRewarded(env)),
        n_steps=3,
        gamma=GAMMA,
        sil_updates=1,
        sil_batch_size=3,
        sil_reward="extrinsic",
        sil_timeout_bootstrap=False,
        sil_replay=sil_replay,
        policy_kwargs=dict(lstm_hidden_size=4),
        seed=0,
    )


class OnlyFirstEnvRewarded(VecEnvWrapper):
    """Sets every env's reward but the first one's to 0, so that only env 0's episodes are rewarded."""

    def reset(self) -> np.ndarray:
        return self.venv.reset()

    def step_wait(self):
        observations, rewards, dones, infos = self.venv.step_wait()
        rewards = rewards.copy()
        rewards[1:] = 0.0
        return observations, rewards, dones, infos


def test_rewarded_replay_keeps_only_rewarded_sequences_and_keeps_drawing_them_after_the_value_caught_up(
    make_vec_env,
) -> None:
    beating, rewarded = rewarded_model(make_vec_env, "beating"), rewarded_model(make_vec_env, "rewarded")
    for model in (beating, rewarded):
        model.learn(3 * 2 * 2)
    assert beating.self_imitation is not None and rewarded.self_imitation is not None
    assert len(beating.self_imitation) == 4  # both envs' episodes of two rollouts
    assert len(rewarded.self_imitation) == 2  # env 0's only
    np.testing.assert_allclose(rewarded.self_imitation.returns[:2], [[GAMMA**2, GAMMA, 1.0]] * 2, rtol=1e-6)
    # once the value has caught up with every return, "beating" stops drawing; "rewarded" keeps its floor
    for buffer in (beating.self_imitation, rewarded.self_imitation):
        buffer.update_priorities(np.arange(len(buffer)), np.zeros(len(buffer) * 3))
    assert beating.self_imitation.sample(2, "cpu") is None
    samples = rewarded.self_imitation.sample(2, "cpu")
    assert samples is not None
    np.testing.assert_allclose(rewarded.self_imitation.priorities[:2], MIN_PRIORITY)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(sil_replay="best"), r"sil_replay must be one of \('beating', 'rewarded'\), got 'best'"),
        (dict(sil_replay="rewarded"), "set sil_timeout_bootstrap=False"),
    ],
)
def test_an_unknown_replay_or_rewarded_replay_with_the_timeout_bootstrap_is_refused(
    make_vec_env, kwargs, match
) -> None:
    env = CuriosityBonus(make_vec_env(lambda: EpisodeClockEnv(3, truncate=True), n_envs=2))
    with pytest.raises(ValueError, match=match):
        RecurrentA2C("MlpLstmPolicy", env, n_steps=3, sil_updates=1, sil_batch_size=3, sil_reward="extrinsic", **kwargs)


def test_a_buffer_of_an_unknown_replay_is_refused() -> None:
    with pytest.raises(ValueError, match=r"replay must be one of \('beating', 'rewarded'\), got 'all'"):
        SelfImitationBuffer(30, 3, 2, spaces.Box(0.0, 1.0, (2,)), 1, (1, 4), replay="all")
