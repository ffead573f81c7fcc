"""Self-imitation's returns at a time-limit truncation: with the value's bootstrap (the default) or cut there
(``sil_timeout_bootstrap=False``), for returns of the total reward and of r_e alone; the value heads keep their
bootstrap either way."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_ar4e import RecurrentA2C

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
