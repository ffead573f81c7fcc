import numpy as np
import pytest

from sb3_ar4e.paid_transitions import PaidTransitions, frame_change


def frames(values: list[float], shape: tuple[int, ...] = (1, 4, 4)) -> np.ndarray:
    return np.stack([np.full(shape, v, dtype=np.uint8) for v in values])


def test_frame_change_is_the_mean_absolute_change_per_pixel_without_uint8_wraparound() -> None:
    before = frames([10, 200, 7])
    after = frames([12, 100, 7])
    after[2, 0, 0, :2] = 15  # 2 of 16 pixels up by 8
    np.testing.assert_allclose(frame_change(before, after), [2.0, 100.0, 1.0])


def test_min_frame_change_pays_nothing_where_the_frame_stayed_and_paid_actions_combine_with_it() -> None:
    intrinsic = np.array([0.5, 0.25, 0.125, 0.0625], dtype=np.float32)
    actions = np.array([0, 0, 1, 1])
    before, after = frames([50, 50, 50, 50]), frames([50, 53, 51, 60])  # changes 0, 3, 1, 10
    by_frame = PaidTransitions(4, min_frame_change=2.5)
    np.testing.assert_array_equal(by_frame(intrinsic, actions, before, after), [0.0, 0.25, 0.0, 0.0625])
    both = PaidTransitions(4, paid_actions=[0], min_frame_change=2.5)
    np.testing.assert_array_equal(both(intrinsic, actions, before, after), [0.0, 0.25, 0.0, 0.0])
    by_action = PaidTransitions(4, paid_actions=[1])
    np.testing.assert_array_equal(by_action(intrinsic, actions, before, after), [0.0, 0.0, 0.125, 0.0625])
    assert PaidTransitions(4).pays_all and not by_frame.pays_all and not by_action.pays_all
    for wrong in (0.0, -1.0):
        with pytest.raises(ValueError, match=r"min_frame_change must be None or a mean change per pixel above 0"):
            PaidTransitions(4, min_frame_change=wrong)
