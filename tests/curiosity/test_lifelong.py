"""RandomNetworkDistillation and EpisodicAndLifelong: NGU's lifelong modulator on an episodic factor."""

import numpy as np
import pytest
import torch as th

from sb3_ar4e.curiosity import EpisodicAndLifelong, EpisodicNovelty, EpisodicReachability, RandomNetworkDistillation
from sb3_ar4e.curiosity.novelty import make_episodic_novelty

NONE = np.array([], dtype=int)


def room(place: int, n: int = 1) -> np.ndarray:
    """n 12x12 frames of one place: a 3x3 bright blob at one of 16 spots, on a grey of its own."""
    frame = np.full((1, 12, 12), 40 + 10 * place, np.uint8)
    row, column = 1 + 3 * (place // 4 % 4) - (place >= 16), 1 + 3 * (place % 4)
    frame[0, row : row + 3, column : column + 3] = 255
    return np.repeat(frame[None], n, axis=0)


def test_a_place_the_run_has_met_often_gets_1_and_a_new_one_more():
    # statistics over the last two calls: the errors of the first, untrained calls would dwarf the rest
    rnd = RandomNetworkDistillation(train_interval=1, updates=2, learning_rate=1e-3, window=16)
    familiar = np.concatenate([room(p, 2) for p in range(4)])  # the run lives in places 0-3
    for _ in range(30):
        rnd.modulator(familiar)
    assert rnd.n_updates == 60
    assert rnd.errors(room(9)).item() > 2 * rnd.errors(room(0)).item()
    alpha = rnd.modulator(np.concatenate([familiar, room(9)]))
    assert np.all((alpha >= 1.0) & (alpha <= rnd.max_modulator))
    assert alpha[:8].mean() < 1.3  # the familiar places: mostly at or below the usual error, so 1
    assert alpha[8] > max(1.5, alpha[:8].max())  # a place never met pays the most


def test_the_predictor_trains_every_interval_on_the_frames_met_since():
    rnd = RandomNetworkDistillation(train_interval=5, updates=2)
    for call in range(1, 13):
        rnd.modulator(room(call % 3, 4))
        assert rnd.n_updates == 2 * (call // 5)
    statistics = rnd.pop_statistics()
    assert statistics.keys() == {"error", "modulator_mean", "loss"} and rnd.pop_statistics() == {}
    assert 1.0 <= statistics["modulator_mean"] <= 5.0


def test_the_product_is_the_episodic_factor_times_alpha_and_keeps_its_code():
    positions = np.array([[0.0, 0.0], [0.0, 0.0], [500.0, 0.0]])
    frames = np.concatenate([room(0), room(0), room(7)])
    combined = EpisodicAndLifelong(EpisodicNovelty("position"), RandomNetworkDistillation(seed=3))
    plain, twin = EpisodicNovelty("position"), RandomNetworkDistillation(seed=3)
    assert combined.code == "position"
    modulated = []
    for visits in (1, 2, 3):
        factor = combined.factor(combined.codes(None, frames, positions=positions), NONE)
        episodic = plain.factor(plain.codes(None, frames, positions=positions), NONE)
        np.testing.assert_allclose(episodic, 1 / np.sqrt(visits))  # each env revisits its cell
        alpha = twin.modulator(frames)
        np.testing.assert_allclose(factor, episodic * alpha)
        modulated.append(alpha.max() > 1.0)
    assert any(modulated)  # so the product is not the episodic factor alone


def test_channels_last_frames_get_the_same_alpha():
    frames = np.concatenate([room(1), room(5)])
    first = EpisodicAndLifelong(EpisodicNovelty("frame"), RandomNetworkDistillation())
    second = EpisodicAndLifelong(EpisodicNovelty("frame"), RandomNetworkDistillation())
    left = first.factor(first.codes(None, frames), NONE)
    right = second.factor(second.codes(None, frames.transpose(0, 2, 3, 1), channels_first=False), NONE)
    np.testing.assert_allclose(left, right)


def test_a_state_round_trip_restores_the_predictor_its_optimizer_and_statistics():
    original = EpisodicAndLifelong(EpisodicNovelty("frame", lifelong=True), RandomNetworkDistillation(train_interval=1))
    for place in range(12):
        original.factor(original.codes(None, room(place % 4, 2)), NONE)
    state = original.get_state()
    assert state["lifelong"]["n_updates"] == 12 and sum(state["episodic"]["lifelong_counts"].values()) == 24
    restored = EpisodicAndLifelong(EpisodicNovelty("frame", lifelong=True), RandomNetworkDistillation(train_interval=1))
    restored.set_state(state)
    assert restored.episodic.lifelong_counts == original.episodic.lifelong_counts
    for place in (5, 6, 1):  # both train identically from here: the same Adam moments and error statistics
        frames = room(place, 2)
        np.testing.assert_allclose(original.lifelong.modulator(frames), restored.lifelong.modulator(frames))
    for key, tensor in original.lifelong.predictor.state_dict().items():
        assert th.equal(tensor, restored.lifelong.predictor.state_dict()[key]), key
    state["lifelong"]["predictor"]["0.convs.0.0.weight"].zero_()  # a copy, not the live weights
    assert original.lifelong.predictor[0].convs[0][0].weight.abs().sum() > 0


def test_make_episodic_novelty_builds_the_product_for_any_factor_and_refuses_what_it_cannot():
    combined = make_episodic_novelty("reachability", "rnd", updates=4, seed=7)
    assert isinstance(combined, EpisodicAndLifelong) and combined.keeps_run_state
    assert isinstance(combined.episodic, EpisodicReachability) and combined.episodic.updates == 4
    assert combined.lifelong.seed == 7
    with pytest.raises(ValueError, match="lifelong must be one of False, True, 'rnd', got 'counts'"):
        make_episodic_novelty("frame", "counts")


def test_bad_settings_and_frames_are_refused_with_what_was_expected():
    with pytest.raises(ValueError, match="max_modulator must be at least 1"):
        RandomNetworkDistillation(max_modulator=0.5)
    with pytest.raises(ValueError, match="train_interval and window >= 1"):
        RandomNetworkDistillation(train_interval=0)
    rnd = RandomNetworkDistillation()
    rnd.modulator(room(0))
    with pytest.raises(ValueError, match=r"built for frames \(1, 12, 12\), got \(1, 16, 16\)"):
        rnd.modulator(np.zeros((1, 1, 16, 16), np.uint8))
    with pytest.raises(ValueError, match="image batches"):
        EpisodicAndLifelong(EpisodicNovelty("frame")).codes(None, np.zeros((2, 12, 12), np.uint8))
