"""ReachabilityLandmarks and EpisodicReachability(lifelong=True): visits of learned places over the whole run."""

import numpy as np
import pytest
import torch as th

from sb3_ar4e.curiosity.landmarks import ReachabilityLandmarks
from sb3_ar4e.curiosity.novelty import make_episodic_novelty
from sb3_ar4e.curiosity.reachability import EpisodicReachability, ReachabilityNetwork

NONE = np.array([], dtype=int)


def network_that_finds(reachable: bool) -> ReachabilityNetwork:
    """A comparator that calls every pair reachable (similarity 1) or none (similarity 0)."""
    network = ReachabilityNetwork(1, 12, 12)
    with th.no_grad():
        network.head[-1].weight.zero_()
        network.head[-1].bias.fill_(20.0 if reachable else -20.0)
    return network


def visit(landmarks: ReachabilityLandmarks, network: ReachabilityNetwork, frames: np.ndarray) -> list[int]:
    with th.no_grad():
        codes = network.embedding(th.as_tensor(frames, dtype=th.float32) / 255.0)
        states, memories = network.state_side(codes), network.memory_side(codes)
    return landmarks.visit(network, states, memories, frames).tolist()


def frames_of(*values: int) -> np.ndarray:
    return np.stack([np.full((1, 12, 12), v, np.uint8) for v in values])


def test_unreached_states_become_landmarks_until_capacity_then_count_on_the_nearest():
    landmarks, network = ReachabilityLandmarks(capacity=3), network_that_finds(False)
    assert visit(landmarks, network, frames_of(10, 20)) == [1, 1] and len(landmarks) == 2
    assert visit(landmarks, network, frames_of(30, 40)) == [1, 2]  # full at 3: the 4th counts on its nearest
    assert len(landmarks) == 3 and landmarks.counts[:3].tolist() == [2, 1, 1]
    np.testing.assert_array_equal(landmarks.frames[:3], frames_of(10, 20, 30))


def test_envs_in_one_new_place_make_one_landmark_and_each_counts_a_visit():
    landmarks, network = ReachabilityLandmarks(), network_that_finds(True)
    assert visit(landmarks, network, frames_of(*[7] * 8)) == list(range(1, 9))
    assert len(landmarks) == 1
    assert visit(landmarks, network, frames_of(99)) == [9]  # reached from the landmark: a visit, not a landmark


def test_landmarks_are_re_embedded_with_the_network_and_survive_a_state_round_trip():
    landmarks, network = ReachabilityLandmarks(), network_that_finds(False)
    visit(landmarks, network, frames_of(10, 60, 200))
    with th.no_grad():
        network.memory_side.weight.mul_(2.0)  # as training steps would change it
    before = landmarks._projection[:3].copy()
    for _ in range(landmarks.refresh_every - 1):
        landmarks.refresh(network)
    np.testing.assert_array_equal(landmarks._projection[:3], before)  # not re-embedded at every update
    landmarks.refresh(network)
    with th.no_grad():
        expected = network.memory_side(network.embedding(th.as_tensor(frames_of(10, 60, 200)) / 255.0))
    np.testing.assert_allclose(landmarks._projection[:3], expected.numpy(), rtol=1e-5)
    copy = ReachabilityLandmarks()
    copy.set_state(landmarks.get_state(), network)
    assert len(copy) == 3 and copy.counts[:3].tolist() == [1, 1, 1]
    np.testing.assert_allclose(copy._projection[:3], landmarks._projection[:3])
    assert ReachabilityLandmarks().get_state() == {}
    with pytest.raises(ValueError, match="more than capacity 2"):
        ReachabilityLandmarks(capacity=2).set_state(landmarks.get_state(), network)


def grey_frame(x: int) -> np.ndarray:
    """A 4x4 frame of place x (0-49) on a corridor walked one place per step: brightness 5x."""
    return np.full((1, 4, 4), 5 * x, np.uint8)


def step(novelty: EpisodicReachability, frames: np.ndarray, done_rows: np.ndarray = NONE) -> np.ndarray:
    return novelty.factor(novelty.codes(None, frames), done_rows)


def test_the_lifelong_factor_is_the_episodic_one_over_the_root_of_its_landmarks_visits():
    settings = {"train_interval": 1, "batch_size": 32, "learning_rate": 3e-3, "history": 50, "unreachable_steps": 15}
    plain = EpisodicReachability(**settings)
    lifelong = EpisodicReachability(lifelong=True, landmark_start_updates=0, **settings)
    ratios = []
    for _ in range(4):  # every episode walks from the corridor's start to its middle
        for x in range(25):
            frames, done = grey_frame(x)[None], np.array([0]) if x == 24 else NONE
            ratios.append(step(plain, frames, done) / step(lifelong, frames, done))
    visits = np.concatenate(ratios) ** 2  # the twins train alike; the landmarks only divide
    np.testing.assert_allclose(visits, np.round(visits), rtol=1e-6)
    assert visits[:25].min() == 1.0  # the first episode makes landmarks as it goes
    assert lifelong.landmarks.counts.sum() == 100  # each state met is one landmark's visit
    assert len(lifelong.landmarks) < 25  # the episodes walk the same 25 places: they share landmarks
    assert visits[-25:].mean() > visits[:25].mean()  # and each episode finds them more visited
    statistics = lifelong.pop_statistics()
    assert 1 <= statistics["landmarks"] < 100 and statistics["landmark_visits"] >= 1
    copy = EpisodicReachability(lifelong=True, landmark_start_updates=0, **settings)
    copy.set_state(lifelong.get_state())
    assert len(copy.landmarks) == len(lifelong.landmarks)
    assert copy.landmarks.counts.tolist() == lifelong.landmarks.counts.tolist()


def test_the_count_starts_once_the_network_has_trained_enough():
    novelty = EpisodicReachability(lifelong=True, landmark_start_updates=10, train_interval=1, history=40)
    counted = []
    for x in range(40):
        step(novelty, grey_frame(x)[None])
        counted.append(len(novelty.landmarks))
    first = counted.index(1)  # the step after the 10th update: the count starts with one landmark
    assert novelty.n_updates > 10 and first > 0 and counted[first - 1] == 0
    assert novelty.landmarks.counts.sum() == 40 - first
    with pytest.raises(ValueError, match="landmark_start_updates must be 0 or more, got -1"):
        EpisodicReachability(lifelong=True, landmark_start_updates=-1)


def test_make_episodic_novelty_counts_landmarks_for_reachability_and_bad_settings_are_refused():
    counted = make_episodic_novelty("reachability", True, landmark_capacity=50)
    assert counted.lifelong and counted.landmarks.capacity == 50 and counted.keeps_run_state
    assert not make_episodic_novelty("reachability").lifelong
    with pytest.raises(ValueError, match="capacity, refresh_every and refresh_batch must be at least 1, got 0"):
        ReachabilityLandmarks(capacity=0)
    with pytest.raises(ValueError, match=r"novelty_threshold must lie in \(0, 1\]"):
        ReachabilityLandmarks(novelty_threshold=0.0)
    landmarks, network = ReachabilityLandmarks(), network_that_finds(True)
    with pytest.raises(ValueError, match="one .C, H, W. frame per state"):
        landmarks.visit(network, th.zeros(2, 128), th.zeros(2, 128), frames_of(1))
