"""EpisodicReachability: a learned place memory per episode, 1 - similarity of s_t+1 to it."""

import numpy as np
import pytest
import torch as th

from sb3_ar4e.curiosity.novelty import make_episodic_novelty
from sb3_ar4e.curiosity.reachability import EpisodicReachability

NONE = np.array([], dtype=int)


def corridor_frame(x: int) -> np.ndarray:
    """A 12x12 frame of a corridor walked one cell per step: a 2x2 blob at place x (0-99)."""
    frame = np.zeros((1, 12, 12), np.uint8)
    row, column = 1 + x // 10, 1 + x % 10
    frame[0, row : row + 2, column : column + 2] = 255
    return frame


def step(novelty: EpisodicReachability, frames: np.ndarray, done_rows: np.ndarray = NONE) -> np.ndarray:
    return novelty.factor(novelty.codes(None, frames), done_rows)


def test_training_pairs_stay_inside_one_episode_at_the_asked_gaps():
    novelty = EpisodicReachability(reachable_steps=3, unreachable_steps=10, history=50, updates=0)
    for t in range(130):  # env 0's episodes end every 40 steps, env 1's every 25
        frames = np.zeros((2, 1, 4, 4), np.uint8)
        frames[0, 0, 0, :2] = (t % 40, t // 40)  # (step in the episode, episode)
        frames[1, 0, 0, :2] = (t % 25, t // 25)
        step(novelty, frames, np.array([i for i, n in enumerate((40, 25)) if t % n == n - 1]))
    first, second, labels = novelty.sample_pairs(400)
    assert set(labels) == {0.0, 1.0} and abs(labels.mean() - 0.5) < 0.05
    assert np.array_equal(first[:, 0, 0, 1], second[:, 0, 0, 1])  # the same episode
    gaps = np.abs(first[:, 0, 0, 0].astype(int) - second[:, 0, 0, 0].astype(int))
    assert gaps[labels == 1].min() >= 1 and gaps[labels == 1].max() <= 3
    assert gaps[labels == 0].min() >= 10
    assert novelty.sample_pairs(400) is not None and novelty.n_updates == 0  # updates=0 never trains


def test_revisits_label_a_far_pair_positive_where_the_later_frame_repeats_one_near_the_earlier():
    views = np.random.default_rng(0).integers(0, 256, size=(30, 1, 12, 12), dtype=np.uint8)  # a full turn: 30 views
    relabelled = {}
    for share in (None, 0.5):
        novelty = EpisodicReachability(history=200, updates=0, revisit_share=share)
        for t in range(200):  # one episode turning in place: view t % 30 at step t
            step(novelty, views[t % 30][None])
        first, second, labels = novelty.sample_pairs(2000)
        view_of = {view.tobytes(): i for i, view in enumerate(views)}
        apart = np.array(
            [(view_of[b.tobytes()] - view_of[a.tobytes()]) % 30 for a, b in zip(first, second, strict=True)]
        )
        turns_apart = np.minimum(apart, 30 - apart)  # how far the two views lie on the turn
        negatives = np.arange(len(labels)) >= len(labels) // 2  # the second half were drawn 25+ steps apart
        relabelled[share] = labels[negatives] == 1
        if share is not None:  # a negative is relabelled where its views lie within 5 steps on the turn, only there
            near = turns_apart[negatives] <= 5  # (a few near the ring's oldest frame lack the frames before them)
            assert not (relabelled[share] & ~near).any() and relabelled[share].sum() >= 0.95 * near.sum()
            assert 0 < novelty.pop_statistics()["revisits"] == relabelled[share].mean() < 1
    assert not relabelled[None].any()  # by time apart alone, every far pair is a negative
    walker = EpisodicReachability(history=200, updates=0, revisit_share=0.5)
    for x in range(200):  # episodes of 100 steps down the corridor: no frame of one comes back in it
        step(walker, corridor_frame(x % 100)[None], np.array([0]) if x % 100 == 99 else NONE)
    assert walker.sample_pairs(200) is not None and walker.pop_statistics()["revisits"] == 0.0
    with pytest.raises(ValueError, match="revisit_share must be None or above 0"):
        EpisodicReachability(revisit_share=0)


def walker_pairs(**settings: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs drawn after a walker that turns 7 times at each place of a corridor, then moves on (actions 1, turn,
    and 0, forward): how many places and how many steps apart each pair lies, and its label."""
    novelty = EpisodicReachability(reachable_steps=3, unreachable_steps=10, history=250, updates=0, **settings)
    for t in range(250):
        place, heading = divmod(t, 8)
        frame = np.zeros((1, 1, 4, 4), np.uint8)
        frame[0, 0, 0, :2] = (place, heading)
        novelty.factor(novelty.codes(None, frame, actions=np.array([0 if heading == 0 else 1])), NONE)
    first, second, labels = novelty.sample_pairs(400)
    assert (labels == 0).sum() == (labels == 1).sum() == 200
    (place, heading), (other_place, other_heading) = first[:, 0, 0, :2].T.astype(int), second[:, 0, 0, :2].T
    return np.abs(place - other_place), np.abs(8 * place + heading - 8 * other_place - other_heading), labels


def spinner_pairs(**settings: object) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Pairs drawn after 100 turns in place (action 1)."""
    spinner = EpisodicReachability(reachable_steps=3, unreachable_steps=10, history=250, updates=0, **settings)
    for _ in range(100):
        spinner.codes(None, np.zeros((1, 1, 4, 4), np.uint8), actions=np.array([1]))
    return spinner.sample_pairs(64)


def test_moving_actions_count_only_the_steps_that_moved_so_a_turn_in_place_keeps_one_place():
    places_apart, steps_apart, labels = walker_pairs(moving_actions=None)
    assert places_apart[labels == 0].min() <= 1  # by steps, two places side by side are "far"
    assert steps_apart[labels == 1].max() <= 3  # and the views of one place more than 3 steps apart never "near"
    places_apart, steps_apart, labels = walker_pairs(moving_actions=[0])
    assert places_apart[labels == 1].max() <= 3 and places_apart[labels == 0].min() >= 10
    assert steps_apart[labels == 1].max() > 7  # views of one place a whole turn apart are "near"
    # turning in place: no pair is ever 10 moves apart, so there is nothing to learn "far" from
    assert spinner_pairs(moving_actions=[0]) is None
    with pytest.raises(ValueError, match="pass each step's actions"):
        EpisodicReachability(moving_actions=[0]).codes(None, np.zeros((1, 1, 4, 4), np.uint8))
    with pytest.raises(ValueError, match=r"moving_actions must be None or action indices \(ints >= 0\), got \(\)"):
        EpisodicReachability(moving_actions=[])


def test_moves_for_negatives_labels_only_the_pairs_on_which_steps_and_moves_agree():
    places_apart, steps_apart, labels = walker_pairs(moving_actions=[0], moves_for="negatives")
    assert steps_apart[labels == 1].max() <= 3  # the positives stay a few steps apart: the views of one turn
    assert places_apart[labels == 0].min() >= 10  # and the negatives ten places
    # a turn in place: its far views are never called far, so there is no batch to learn from
    assert spinner_pairs(moving_actions=[0], moves_for="negatives") is None
    with pytest.raises(ValueError, match=r"moves_for must be one of \('both', 'negatives'\), got 'positives'"):
        EpisodicReachability(moving_actions=[0], moves_for="positives")


def test_a_history_shorter_than_the_ring_still_gives_a_full_batch():
    novelty = EpisodicReachability(updates=0)  # a ring of 300 frames, negatives 25 or more steps apart
    for x in range(40):  # one episode of 40 steps, as at a run's start or after a resume
        step(novelty, grey_frame(x)[None])
    first, second, labels = novelty.sample_pairs(64)
    assert (labels == 0).sum() == (labels == 1).sum() == 32
    gaps = np.abs(first[:, 0, 0, 0].astype(int) - second[:, 0, 0, 0].astype(int)) // 5
    assert gaps[labels == 0].min() >= 25 and gaps[labels == 1].max() <= 5


def test_memory_starts_empty_fills_to_its_capacity_and_empties_at_an_episode_end():
    novelty = EpisodicReachability(memory_capacity=3, novelty_threshold=1.0, updates=0)  # every state is novel
    frames = np.stack([corridor_frame(0), corridor_frame(50)])
    assert step(novelty, frames).tolist() == [1.0, 1.0]  # an empty memory: nothing is near
    sizes, factors = [], []
    for t in range(5):
        factors.append(step(novelty, frames, np.array([1]) if t == 3 else NONE))
        sizes.append(novelty.pop_statistics()["memory_size"])
    assert sizes == [1.5, 3.0, 3.0, 1.5, 2.0]  # both envs grow to 3; env 1's episode ends at t=3
    factors = np.array(factors)
    assert factors[4, 1] == 1.0  # env 1's new episode starts with an empty memory
    assert np.all((factors[:, 0] > 0) & (factors[:, 0] < 1))  # an untrained network is unsure of every pair


def grey_frame(x: int) -> np.ndarray:
    """A 4x4 frame of place x (0-49) on a corridor walked one place per step: brightness 5x."""
    return np.full((1, 4, 4), 5 * x, np.uint8)


def trained_on_the_corridor(**settings: object) -> tuple[EpisodicReachability, dict[str, float]]:
    """A network trained on 4 episodes of two envs walking the corridor, half a corridor apart."""
    novelty = EpisodicReachability(
        train_interval=1, batch_size=32, learning_rate=3e-3, history=50, unreachable_steps=15, seed=0, **settings
    )
    for _ in range(4):
        for x in range(50):
            step(novelty, np.stack([grey_frame(x), grey_frame((x + 25) % 50)]), np.array([0, 1]) if x == 49 else NONE)
        statistics = novelty.pop_statistics()
    return novelty, statistics


def test_a_trained_network_tells_near_from_far_and_pays_a_new_place_more_than_a_revisit():
    novelty, statistics = trained_on_the_corridor()
    assert statistics["accuracy"] > 0.85 and 150 < novelty.n_updates < 200  # no negative pair before step 16
    with th.no_grad():
        near, far = th.sigmoid(novelty.network(_images(20, 20), _images(22, 45))).tolist()
    assert near > 0.5 > far
    novelty.reset()
    for x in range(20):
        step(novelty, grey_frame(x)[None])
    revisit, new = step(novelty, grey_frame(3)[None]), step(novelty, grey_frame(45)[None])
    assert new[0] > 0.5 > revisit[0]


def test_paying_visits_pays_a_new_place_1_and_a_place_met_again_less_each_time():
    novelty, _ = trained_on_the_corridor(pay="visits")
    novelty.updates = 0  # the same network for both pays
    paid = {}
    for pay in ("similarity", "visits"):
        novelty.pay = pay
        novelty.reset()
        for x in range(20):
            step(novelty, grey_frame(x)[None])
        paid[pay] = [step(novelty, grey_frame(3)[None])[0] for _ in range(4)] + [step(novelty, grey_frame(45)[None])[0]]
    # 1 - similarity pays each return to place 3 alike; visits pay 1 / sqrt(n) for n = k, k + 1, ... of its entry
    assert len(set(np.round(paid["similarity"][:4], 9))) == 1
    np.testing.assert_allclose(np.diff(1.0 / np.square(paid["visits"][:4])), 1.0)
    assert paid["visits"][3] <= 0.5 and paid["visits"][4] == 1.0  # place 45 is new: it enters the memory
    with pytest.raises(ValueError, match=r"pay must be one of \('similarity', 'visits'\), got 'counts'"):
        EpisodicReachability(pay="counts")


def _images(*places: int) -> th.Tensor:
    return th.as_tensor(np.stack([grey_frame(x) for x in places]), dtype=th.float32) / 255.0


def test_a_state_round_trip_restores_the_network_and_its_optimizer():
    settings = {"train_interval": 1, "history": 40, "unreachable_steps": 10}
    novelty = EpisodicReachability(**settings)
    for x in range(30):
        step(novelty, grey_frame(x)[None])
    assert novelty.n_updates > 0
    copy = EpisodicReachability(**settings)  # a resume builds it from the run's config
    copy.set_state(novelty.get_state())
    assert copy.n_updates == novelty.n_updates
    with th.no_grad():
        np.testing.assert_array_equal(novelty.network(_images(1), _images(9)), copy.network(_images(1), _images(9)))
    assert copy.optimizer.state_dict()["state"].keys() == novelty.optimizer.state_dict()["state"].keys()
    novelty.reset()  # frames are not kept: from the same frames on, the copy draws the same pairs and trains alike
    for x in range(30):
        step(novelty, grey_frame(x)[None])
        step(copy, grey_frame(x)[None])
    assert copy.n_updates == novelty.n_updates > 0
    with th.no_grad():
        np.testing.assert_array_equal(novelty.network(_images(1), _images(9)), copy.network(_images(1), _images(9)))
    assert EpisodicReachability().get_state() == {}  # nothing built yet, nothing to keep


def test_bad_settings_and_frames_are_refused_with_what_was_expected():
    with pytest.raises(ValueError, match="reachable_steps < unreachable_steps < history"):
        EpisodicReachability(reachable_steps=5, unreachable_steps=5)
    with pytest.raises(ValueError, match="percentile"):
        EpisodicReachability(percentile=101)
    with pytest.raises(ValueError, match="memory_capacity"):
        EpisodicReachability(memory_capacity=0)
    novelty = EpisodicReachability()
    with pytest.raises(ValueError, match=r"image batches \(B, C, H, W\)"):
        novelty.codes(None, np.zeros((2, 12, 12), np.uint8))
    novelty.codes(None, np.zeros((2, 1, 12, 12), np.uint8))
    with pytest.raises(ValueError, match=r"built for frames \(1, 12, 12\)"):
        novelty.codes(None, np.zeros((2, 1, 10, 10), np.uint8))
    assert isinstance(make_episodic_novelty("reachability"), EpisodicReachability)
    tuned = make_episodic_novelty("reachability", updates=4, learning_rate=1e-3)
    assert (tuned.updates, tuned.learning_rate) == (4, 1e-3)
    assert make_episodic_novelty("frame", lifelong=True, levels=8).levels == 8
    with pytest.raises(ValueError, match="EpisodicReachability has no setting updatez; valid: memory_capacity"):
        make_episodic_novelty("reachability", updatez=4)
    with pytest.raises(ValueError, match="EpisodicNovelty has no setting code; valid: bits"):
        make_episodic_novelty("frame", code="phi")  # the name picks the code
    with pytest.raises(ValueError, match="'reachability'"):
        make_episodic_novelty("places")
