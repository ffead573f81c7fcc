"""EpisodicNovelty: 1 / sqrt(episodic visits of a state's code), per env, reset at episode ends."""

import numpy as np
import pytest

from sb3_ar4e.curiosity.novelty import EpisodicNovelty


def test_factor_is_one_over_the_square_root_of_the_visits_in_the_episode():
    novelty = EpisodicNovelty("phi")
    codes = [b"a", b"b"]
    factors = [novelty.factor(codes, np.array([], dtype=int)) for _ in range(4)]
    np.testing.assert_allclose([f[0] for f in factors], 1 / np.sqrt([1, 2, 3, 4]))
    assert novelty.factor([b"c", b"b"], np.array([], dtype=int)).tolist() == pytest.approx([1.0, 1 / np.sqrt(5)])


def test_counts_restart_after_the_last_step_of_an_episode_and_stay_per_env():
    novelty = EpisodicNovelty("phi")
    novelty.factor([b"a", b"a"], np.array([], dtype=int))
    second = novelty.factor([b"a", b"a"], np.array([0]))  # env 0's episode ends at this (second) visit
    np.testing.assert_allclose(second, 1 / np.sqrt(2))
    third = novelty.factor([b"a", b"a"], np.array([], dtype=int))
    np.testing.assert_allclose(third, [1.0, 1 / np.sqrt(3)])
    np.testing.assert_array_equal(novelty.distinct_codes(), [1, 1])


def test_phi_codes_are_simhash_sign_patterns_equal_for_equal_directions():
    novelty = EpisodicNovelty("phi", bits=12, seed=3)
    rng = np.random.default_rng(0)
    phi = rng.standard_normal((3, 256)).astype(np.float32)
    phi[1] = 5.0 * phi[0]  # the same direction, another length
    codes = novelty.codes(phi, np.zeros((3, 1, 4, 4), np.uint8))
    assert codes[0] == codes[1] and codes[0] != codes[2] and len(codes[0]) == 2  # 12 bits in 2 bytes
    with pytest.raises(ValueError, match="features"):
        novelty.codes(None, np.zeros((1, 1, 4, 4), np.uint8))


def test_frame_codes_ignore_small_pixel_noise_and_tell_different_scenes_apart():
    novelty = EpisodicNovelty("frame", frame_size=(6, 6), levels=8)
    rng = np.random.default_rng(0)
    scene = np.repeat(np.linspace(8, 232, 42), 42).reshape(1, 42, 42).astype(np.uint8)
    noisy = np.clip(scene.astype(int) + rng.integers(-2, 3, scene.shape), 0, 255).astype(np.uint8)
    other = scene[:, ::-1].copy()
    codes = novelty.codes(None, np.stack([scene, noisy, other.transpose(0, 2, 1)]))
    assert codes[0] == codes[1] and codes[0] != codes[2]


def test_position_codes_are_map_cells():
    novelty = EpisodicNovelty("position", cell_size=64.0)
    codes = novelty.codes(
        None, np.zeros((4, 1, 4, 4), np.uint8), positions=np.array([[1, 1], [63, 0], [64, 0], [-1, 0]])
    )
    assert codes[0] == codes[1] and len(set(codes)) == 3  # cells (0, 0), (0, 0), (1, 0), (-1, 0)
    with pytest.raises(ValueError, match=r"info\['position'\]"):
        novelty.codes(None, np.zeros((1, 1, 4, 4), np.uint8))
    with pytest.raises(ValueError, match="cell_size"):
        EpisodicNovelty("position", cell_size=0)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="'frame', 'phi'"):
        EpisodicNovelty("pixels")
    with pytest.raises(ValueError, match="bits"):
        EpisodicNovelty(bits=0)
    with pytest.raises(ValueError, match="levels"):
        EpisodicNovelty(levels=3)


def test_frame_codes_read_channel_last_frames_as_the_same_scene():
    novelty = EpisodicNovelty("frame")
    rng = np.random.default_rng(1)
    scenes = rng.integers(0, 256, (3, 3, 42, 42), dtype=np.uint8)
    assert novelty.codes(None, scenes) == novelty.codes(None, scenes.transpose(0, 2, 3, 1), channels_first=False)


def test_lifelong_counts_carry_over_episodes_envs_and_resets_and_survive_a_state_round_trip():
    novelty = EpisodicNovelty("frame", lifelong=True)
    none = np.array([], dtype=int)
    first = novelty.factor([b"a", b"a"], np.array([0, 1]))  # both envs end their episode on this visit
    np.testing.assert_allclose(first, [1.0, 1 / np.sqrt(1 * 2)])  # env 1's visit is the code's second
    novelty.reset()
    again = novelty.factor([b"a", b"b"], none)  # new episodes: each env's first visit, the code's third
    np.testing.assert_allclose(again, [1 / np.sqrt(1 * 3), 1.0])
    copy = EpisodicNovelty("frame", lifelong=True)
    copy.set_state(novelty.get_state())
    assert copy.lifelong_counts == {b"a": 3, b"b": 1}
    np.testing.assert_allclose(copy.factor([b"b"], none), 1 / np.sqrt(1 * 2))
    episodic_only = EpisodicNovelty("frame")
    episodic_only.factor([b"a"], np.array([0]))
    assert episodic_only.factor([b"a"], none).tolist() == [1.0] and not episodic_only.lifelong_counts
