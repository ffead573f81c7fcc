"""AR4ERewardWrapper: rewards, terminal observations across episode ends, infos, modes, wrapper chains."""

import copy

import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecMonitor, VecNormalize, VecTransposeImage

from sb3_ar4e import AR4EModule, AR4ERewardWrapper, ICMModule, VecTimeoutAsTerminal
from sb3_ar4e.curiosity.reachability import EpisodicReachability

from .conftest import ScriptedImageEnv


def run(env, n_steps: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    env.reset()
    steps = []
    for _ in range(n_steps):
        actions = rng.integers(0, 4, env.num_envs)
        steps.append((actions, *env.step(actions)))
    return steps


def test_default_module_uses_the_envs_noop(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv)
    assert isinstance(env.module, AR4EModule) and env.module.noop_code == 3


def test_transitions_across_episode_ends_use_the_terminal_observation(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv)
    steps = run(env, 12)
    assert sum(dones.sum() for _, _, _, dones, _ in steps) >= 4  # several episode ends were crossed
    obs, actions, next_obs = env.pop_transitions().batch()
    # Within an episode the scripted frame code goes up by one each step, the last step included.
    np.testing.assert_array_equal(next_obs[:, 0, 0, 0], obs[:, 0, 0, 0] + 1)
    np.testing.assert_array_equal(actions, np.concatenate([a for a, *_ in steps]))


def test_reward_is_extrinsic_plus_eta_times_the_modules_distance(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv)
    steps = run(env, 8)
    obs, actions, next_obs = env.pop_transitions().batch()
    intrinsic = np.concatenate([[info["intrinsic_reward"] for info in infos] for *_, infos in steps])
    recomputed = env.module.intrinsic_reward(obs, actions, next_obs)
    np.testing.assert_allclose(intrinsic, recomputed, rtol=1e-4, atol=1e-8)  # batch sizes differ
    rewards = np.concatenate([r for _, _, r, _, _ in steps])
    extrinsic = np.concatenate([[info["extrinsic_reward"] for info in infos] for *_, infos in steps])
    np.testing.assert_array_equal(extrinsic, actions)  # the scripted env pays the action taken
    np.testing.assert_allclose(rewards, extrinsic + intrinsic, rtol=1e-5)
    assert (intrinsic > 0).all()


def test_episode_intrinsic_return_is_reported_at_episode_ends(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv)
    steps = run(env, 3)  # env 0's episodes last 3 steps
    infos = [infos[0] for *_, infos in steps]
    assert "intrinsic_return" not in infos[0]
    assert infos[2]["intrinsic_return"] == pytest.approx(sum(info["intrinsic_reward"] for info in infos))


def test_intrinsic_only_drops_the_extrinsic_reward(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv, intrinsic_only=True)
    for _, _, rewards, _, infos in run(env, 5):
        np.testing.assert_allclose(rewards, [info["intrinsic_reward"] for info in infos], rtol=1e-6)


def test_extrinsic_only_pays_the_game_and_still_reports_the_intrinsic_reward(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv, extrinsic_only=True)
    for _, _, rewards, _, infos in run(env, 5):
        np.testing.assert_array_equal(rewards, [info["extrinsic_reward"] for info in infos])
        assert all(info["intrinsic_reward"] > 0 for info in infos)
    with pytest.raises(ValueError, match="exclude each other"):
        AR4ERewardWrapper(scripted_venv, intrinsic_only=True, extrinsic_only=True)


def test_a_module_named_with_its_kwargs_is_built_for_the_env(scripted_venv):
    icm = AR4ERewardWrapper(scripted_venv, module="icm", module_kwargs={"eta": 0.5, "beta": 0.3})
    assert isinstance(icm.module, ICMModule) and (icm.module.eta, icm.module.beta) == (0.5, 0.3)
    ar4e = AR4ERewardWrapper(scripted_venv, module="ar4e", module_kwargs={"margin": 1e-3})
    assert isinstance(ar4e.module, AR4EModule) and ar4e.module.noop_code == 3 and ar4e.module.margin == 1e-3
    with pytest.raises(ValueError, match=r"Unknown curiosity method 'rnd': expected one of \['ar4e', 'icm'\]"):
        AR4ERewardWrapper(scripted_venv, module="rnd")
    with pytest.raises(TypeError, match="ICMModule: .*unexpected keyword argument 'margin'"):
        AR4ERewardWrapper(scripted_venv, module="icm", module_kwargs={"margin": 1e-3})
    with pytest.raises(ValueError, match="module_kwargs builds a module by name"):
        AR4ERewardWrapper(scripted_venv, module=icm.module, module_kwargs={"eta": 1.0})
    with pytest.raises(TypeError, match="module must be a CuriosityModule, 'ar4e', 'icm' or None, got int"):
        AR4ERewardWrapper(scripted_venv, module=3)


def test_icm_through_the_same_api(scripted_venv):
    module = ICMModule(scripted_venv.observation_space, scripted_venv.action_space)
    env = AR4ERewardWrapper(scripted_venv, module=module)
    run(env, 4)
    assert env.module is module and len(env.pop_transitions()) == 8


def test_vec_monitor_inside_logs_extrinsic_returns_and_outside_the_total(make_venv):
    inside = AR4ERewardWrapper(VecMonitor(make_venv()))
    outside = VecMonitor(AR4ERewardWrapper(make_venv()))
    for env in (inside, outside):
        steps = run(env, 3)
        info = steps[2][-1][0]
        extrinsic = sum(float(a[0]) for a, *_ in steps)
        assert info["episode"]["r"] == pytest.approx(extrinsic if env is inside else sum(s[2][0] for s in steps), 1e-4)


def test_frame_stack_transpose_and_normalize_chains(make_venv):
    stacked = AR4ERewardWrapper(VecFrameStack(make_venv(), 2))
    assert stacked.module.layout.channels == 2
    transposed = AR4ERewardWrapper(VecTransposeImage(make_venv(shape=(16, 16, 1))))
    channel_last = AR4ERewardWrapper(make_venv(shape=(16, 16, 1)))
    assert channel_last.module.layout.channels_first is False
    normalized_inside = AR4ERewardWrapper(VecNormalize(make_venv()))
    assert normalized_inside.module.layout.scale == 1.0  # VecNormalize's float observations
    normalized_outside = VecNormalize(AR4ERewardWrapper(make_venv()))
    for env in (stacked, transposed, channel_last, normalized_inside, normalized_outside):
        steps = run(env, 7)
        assert all(np.isfinite(rewards).all() for _, _, rewards, _, _ in steps)
    obs, _, next_obs = stacked.pop_transitions().batch()
    np.testing.assert_array_equal(next_obs[:, -1, 0, 0], obs[:, -1, 0, 0] + 1)


def test_a_module_built_for_other_spaces_is_refused(scripted_venv):
    other = AR4EModule(spaces.Box(0, 255, (1, 42, 42), np.uint8), spaces.Discrete(4))
    with pytest.raises(ValueError, match="built for observations"):
        AR4ERewardWrapper(scripted_venv, module=other)


def test_step_before_reset_and_no_recording_are_named(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv, record_transitions=False)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(np.zeros(2, dtype=int))
    run(env, 2)
    with pytest.raises(RuntimeError, match="record_transitions=False"):
        env.pop_transitions()


def test_reward_stream_reuses_encodings_and_matches_the_plain_reward(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv)
    encoded_frames = []
    env.module.forward_model.trunk.register_forward_hook(lambda m, args, out: encoded_frames.append(len(args[0])))
    steps = run(env, 9)
    # The reset frames once, then per step s_t+1 only, plus the reset frames where episodes ended.
    n_ends = sum(int(dones.sum()) for _, _, _, dones, _ in steps)
    assert sum(encoded_frames) == 2 + 9 * 2 + n_ends
    obs, actions, next_obs = env.pop_transitions().batch()
    plain = env.module.intrinsic_reward(obs, actions, next_obs)
    streamed = np.concatenate([[info["intrinsic_reward"] for info in infos] for *_, infos in steps])
    np.testing.assert_allclose(streamed, plain, rtol=1e-4, atol=1e-8)


def test_reward_stream_expires_after_training(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv)
    run(env, 2)
    env.module.train_step(*env.pop_transitions().batch())
    actions = np.array([0, 1])
    before = env._observations
    _, _, _, infos = env.step(actions)
    after_obs = env.pop_transitions().batch()
    expected = env.module.intrinsic_reward(before, actions, after_obs[2])
    np.testing.assert_allclose([info["intrinsic_reward"] for info in infos], expected, rtol=1e-4, atol=1e-8)


def test_a_plain_gym_env_gets_an_error_that_asks_for_a_vecenv(scripted_venv):
    with pytest.raises(TypeError, match="wraps a VecEnv"):
        AR4ERewardWrapper(scripted_venv.envs[0])


def test_timeouts_as_terminal_drop_the_flag_so_sb3_does_not_bootstrap(make_venv):
    venv = make_venv()
    venv.envs[0].step = lambda action, env=venv.envs[0]: (*type(env).step(env, action)[:2], False, True, {})
    for env in (AR4ERewardWrapper(venv), VecTimeoutAsTerminal(AR4ERewardWrapper(venv))):
        env.reset()
        *_, dones, infos = env.step(np.zeros(2, dtype=np.int64))
        assert dones[0] and ("TimeLimit.truncated" in infos[0]) is not isinstance(env, VecTimeoutAsTerminal)
        assert "terminal_observation" in infos[0]


def test_total_reward_clip_bounds_extrinsic_plus_intrinsic(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv, total_reward_clip=0.5)
    for _, _, rewards, _, infos in run(env, 6):
        totals = [info["extrinsic_reward"] + info["intrinsic_reward"] for info in infos]
        np.testing.assert_allclose(rewards, np.clip(totals, -0.5, 0.5), rtol=1e-6)
    with pytest.raises(ValueError, match="total_reward_clip"):
        AR4ERewardWrapper(scripted_venv, total_reward_clip=0.0)


def test_intrinsic_reward_by_action_is_the_mean_of_each_actions_rewards(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv)
    steps = run(env, 10)
    actions = np.concatenate([a for a, *_ in steps])
    intrinsic = np.concatenate([[info["intrinsic_reward"] for info in infos] for *_, infos in steps])
    means = env.pop_intrinsic_by_action()
    for action in range(4):
        taken = actions == action
        expected = intrinsic[taken].mean() if taken.any() else np.nan
        np.testing.assert_allclose(means[action], expected, rtol=1e-5)
    assert np.isnan(env.pop_intrinsic_by_action()).all()  # popped


def test_paid_actions_pay_r_i_after_those_actions_only_and_the_module_still_sees_every_transition(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv, paid_actions=[0, 2])
    steps = run(env, 8)
    obs, actions, next_obs = env.pop_transitions().batch()  # every transition, the unpaid ones too
    np.testing.assert_array_equal(actions, np.concatenate([a for a, *_ in steps]))
    intrinsic = np.concatenate([[info["intrinsic_reward"] for info in infos] for *_, infos in steps])
    unpaid_reward = env.module.intrinsic_reward(obs, actions, next_obs)
    paid_rows = np.isin(actions, [0, 2])
    assert paid_rows.any() and not paid_rows.all() and (unpaid_reward > 0).all()
    np.testing.assert_allclose(intrinsic[paid_rows], unpaid_reward[paid_rows], rtol=1e-4, atol=1e-8)
    assert (intrinsic[~paid_rows] == 0).all()
    rewards = np.concatenate([r for _, _, r, _, _ in steps])
    np.testing.assert_allclose(rewards, actions + intrinsic, rtol=1e-5)  # the scripted env pays the action taken
    means = env.pop_intrinsic_by_action()
    assert means[1] == means[3] == 0.0 and means[0] > 0
    for wrong in ([], [4], [0.5]):
        with pytest.raises(ValueError, match=r"paid_actions must be None or indices of the env's 4 actions"):
            AR4ERewardWrapper(scripted_venv, paid_actions=wrong)


def test_min_frame_change_pays_r_i_only_where_s_t_to_s_t_plus_1_changed_that_much(make_venv):
    """Every scripted transition, across episode ends too, raises the frame by 1 grey level."""
    module = AR4EModule(spaces.Box(0, 255, (1, 16, 16), np.uint8), spaces.Discrete(4), noop_action=3)
    paid = AR4ERewardWrapper(make_venv(), module, min_frame_change=1.0)
    unpaid = AR4ERewardWrapper(make_venv(), module, min_frame_change=1.01)
    intrinsic = {}
    for name, env in (("paid", paid), ("unpaid", unpaid)):
        steps = run(env, 8)
        assert any(dones.any() for *_, dones, _ in steps)
        intrinsic[name] = np.concatenate([[info["intrinsic_reward"] for info in infos] for *_, infos in steps])
    obs, actions, next_obs = paid.pop_transitions().batch()
    np.testing.assert_allclose(intrinsic["paid"], module.intrinsic_reward(obs, actions, next_obs), rtol=1e-4)
    assert (intrinsic["paid"] > 0).all() and (intrinsic["unpaid"] == 0).all()


def test_ablate_novelty_pays_each_transition_its_actions_running_mean_of_the_modules_r_i(make_venv):
    module = AR4EModule(spaces.Box(0, 255, (1, 16, 16), np.uint8), spaces.Discrete(4), noop_action=3)
    plain = AR4ERewardWrapper(make_venv(), copy.deepcopy(module))
    ablated = AR4ERewardWrapper(make_venv(), module, ablate_novelty=True, paid_actions=[0, 1, 2])
    plain_steps, ablated_steps = run(plain, 6), run(ablated, 6)  # the same actions, the same frames
    sums, counts = np.zeros(4), np.zeros(4)
    for (actions, _, _, _, plain_infos), (_, _, rewards, _, infos) in zip(plain_steps, ablated_steps, strict=True):
        own = np.array([info["intrinsic_reward"] for info in plain_infos])
        np.add.at(sums, actions, own)
        np.add.at(counts, actions, 1)
        paid = np.array([info["intrinsic_reward"] for info in infos])
        expected = np.where(actions == 3, 0.0, sums[actions] / counts[actions])  # then paid_actions zeroes action 3
        np.testing.assert_allclose(paid, expected, rtol=1e-5)
        np.testing.assert_allclose(rewards, actions + paid, rtol=1e-5)
    own_all = np.concatenate([[info["intrinsic_reward"] for info in infos] for *_, infos in plain_steps])
    assert np.unique(own_all).size == own_all.size  # the module's own r_i differs by state: the control evens it


def test_episodic_novelty_divides_a_revisited_states_reward_by_the_root_of_its_visits(make_venv):
    module = AR4EModule(spaces.Box(0, 255, (1, 16, 16), np.uint8), spaces.Discrete(4), noop_action=3)
    plain = AR4ERewardWrapper(make_venv(), module)
    counted = AR4ERewardWrapper(make_venv(), module, episodic_novelty="frame")
    # Every frame of a scripted env is uniform grey, so the coarse frame code repeats within an episode only
    # where the grey levels fall into one bucket: codes 0..63 share the first of 4 levels.
    plain_steps, counted_steps = run(plain, 2), run(counted, 2)
    for (_, _, _, _, plain_infos), (_, _, _, _, counted_infos), visits in zip(
        plain_steps, counted_steps, (1, 2), strict=True
    ):
        assert counted_infos[0]["intrinsic_reward"] == pytest.approx(
            plain_infos[0]["intrinsic_reward"] / np.sqrt(visits), rel=1e-5
        )


@pytest.mark.parametrize("after", [False, True])
def test_a_factor_after_the_normalization_leaves_the_normalizer_the_plain_errors(make_venv, after):
    plain_module = AR4EModule(
        spaces.Box(0, 255, (1, 16, 16), np.uint8), spaces.Discrete(4), noop_action=3, normalize_reward="action"
    )
    counted_module = copy.deepcopy(plain_module)
    plain = AR4ERewardWrapper(make_venv(), plain_module)
    counted = AR4ERewardWrapper(
        make_venv(), counted_module, episodic_novelty="frame", novelty_after_normalization=after
    )
    plain_steps, counted_steps = run(plain, 2), run(counted, 2)
    # the second step revisits the first step's frame code (see the test above): its factor is 1 / sqrt(2)
    (*_, plain_infos), (*_, counted_infos) = plain_steps[1], counted_steps[1]
    expected = plain_infos[0]["intrinsic_reward"] / np.sqrt(2)
    if after:  # the action means saw the same errors as the plain wrapper's, so only the factor differs
        assert counted_infos[0]["intrinsic_reward"] == pytest.approx(expected, rel=1e-5)
    else:  # the action means took in the factor and divided part of it back out
        assert counted_infos[0]["intrinsic_reward"] > expected * 1.01


def test_the_wrapper_gives_reachability_each_steps_actions_to_count_its_moves(make_venv):
    novelty = EpisodicReachability(updates=0, moving_actions=[0])
    steps = run(AR4ERewardWrapper(make_venv(), episodic_novelty=novelty), 12)
    forward = np.array([actions == 0 for actions, *_ in steps]).T  # (env, step)
    for env, length in enumerate((3, 4)):  # the scripted envs' episode lengths
        moved = forward[env].reshape(-1, length).cumsum(axis=1).ravel()  # counted from each episode's start
        np.testing.assert_array_equal(novelty._recent._moves[env, :12], moved)
    assert novelty._recent._moves.max() >= 2 and 0 < forward.mean() < 1


class WalkingEnv(ScriptedImageEnv):
    """A scripted env whose agent walks 40 map units along x per step, reported in ``info["position"]``."""

    def step(self, action: int):
        frame, reward, terminated, truncated, info = super().step(action)
        return frame, reward, terminated, truncated, {"position": (40.0 * self.t - 20.0, 3.0)}


def test_a_position_code_divides_the_reward_of_a_revisited_map_cell():
    module = AR4EModule(spaces.Box(0, 255, (1, 16, 16), np.uint8), spaces.Discrete(4), noop_action=3)
    plain = AR4ERewardWrapper(DummyVecEnv([lambda: WalkingEnv(0, episode_length=10)]), module)
    counted = AR4ERewardWrapper(
        DummyVecEnv([lambda: WalkingEnv(0, episode_length=10)]), module, episodic_novelty="position"
    )
    try:
        plain_steps, counted_steps = run(plain, 4), run(counted, 4)
    finally:
        plain.close()
        counted.close()
    # positions 20, 60, 100, 140: 64-unit cells 0, 0, 1, 2, so the second step revisits the first one's cell
    for (*_, plain_infos), (*_, counted_infos), visits in zip(plain_steps, counted_steps, (1, 2, 1, 1), strict=True):
        assert counted_infos[0]["intrinsic_reward"] == pytest.approx(
            plain_infos[0]["intrinsic_reward"] / np.sqrt(visits), rel=1e-5
        )


def test_a_position_code_names_an_env_without_positions(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv, episodic_novelty="position")
    env.reset()
    with pytest.raises(ValueError, match=r"needs each step's info\['position'\]"):
        env.step(np.zeros(env.num_envs, dtype=np.int64))


class SuccessEnv(ScriptedImageEnv):
    """A scripted env whose even-numbered episodes end at the goal (``info["is_success"]``)."""

    def step(self, action: int):
        frame, reward, terminated, truncated, info = super().step(action)
        return frame, reward, terminated, truncated, {"is_success": self.episode % 2 == 0} if terminated else {}


def test_success_fade_scales_r_i_by_one_minus_the_success_share_of_the_episodes_ended_before():
    module = AR4EModule(spaces.Box(0, 255, (1, 16, 16), np.uint8), spaces.Discrete(4), noop_action=3)
    envs = [
        AR4ERewardWrapper(DummyVecEnv([lambda: SuccessEnv(0, episode_length=3)]), module, success_fade=fade)
        for fade in (None, 1.0, 1.0)
    ]
    envs[2].defer_rewards = True  # paid at the rollout's end, with each step's own factor
    try:
        plain, faded, deferred = (run(env, 12) for env in envs)
        envs[2].pay_deferred_rewards()
    finally:
        for env in envs:
            env.close()
    # episodes end at steps 3, 6, 9, 12: a success, a failure, a success; an end counts from the next step
    expected = np.repeat([1.0, 0.0, 0.5, 1 / 3], 3)
    plain_rewards = np.array([infos[0]["intrinsic_reward"] for *_, infos in plain])
    for steps in (faded, deferred):
        np.testing.assert_allclose(
            [infos[0]["intrinsic_reward"] for *_, infos in steps], plain_rewards * expected, 1e-5
        )
    extrinsic = np.array([actions[0] for actions, *_ in faded], dtype=np.float64)  # the scripted env pays the action
    np.testing.assert_allclose(
        [rewards[0] for _, _, rewards, _, _ in faded], extrinsic + plain_rewards * expected, 1e-5
    )
    assert envs[1].success_fade.scale == pytest.approx(1 / 2)  # 2 of the 4 episodes succeeded


def test_success_fade_names_an_env_without_is_success(scripted_venv):
    env = AR4ERewardWrapper(scripted_venv, success_fade=1.0)
    env.reset()
    with pytest.raises(KeyError, match=r"needs info\['is_success'\]"):
        for _ in range(3):  # env 0's episode ends at its third step
            env.step(np.zeros(env.num_envs, dtype=np.int64))
