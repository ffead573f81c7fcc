"""SuccessFade: the factor on r_i from the success share of recent episodes, its errors and its state."""

import numpy as np
import pytest

from sb3_ar4e import SuccessFade


def end(fade: SuccessFade, *outcomes: bool) -> None:
    fade.update([{"is_success": outcome} for outcome in outcomes], np.arange(len(outcomes)))


def test_the_factor_is_one_until_an_episode_ends_then_falls_with_the_success_share():
    fade = SuccessFade()
    assert fade.scale == 1.0
    end(fade, False, False, False)
    assert fade.scale == 1.0  # no goal found yet: curiosity in full
    end(fade, True)
    assert fade.scale == pytest.approx(0.75)


def test_full_at_sets_the_success_share_where_the_factor_reaches_zero_and_the_window_forgets():
    fade = SuccessFade(full_at=0.5, window=4)
    end(fade, True, False, False, False)
    assert fade.scale == pytest.approx(0.5)  # 25% success, half of full_at
    end(fade, True, True)
    assert fade.scale == 0.0  # 3 of the last 4 succeeded: past full_at, clipped at 0
    end(fade, False, False, False, False)
    assert fade.scale == 1.0  # the successes left the window


def test_only_the_rows_that_ended_count():
    fade = SuccessFade()
    fade.update([{"is_success": True}, {}, {"is_success": False}], np.array([2]))
    assert list(fade.successes) == [False]


def test_an_episode_end_without_is_success_and_bad_arguments_are_named():
    with pytest.raises(KeyError, match=r"needs info\['is_success'\] .* env 1's last info has only \['length'\]"):
        SuccessFade().update([{}, {"length": 3}], np.array([1]))
    with pytest.raises(ValueError, match=r"in \(0, 1\], got 0"):
        SuccessFade(full_at=0)
    with pytest.raises(ValueError, match="positive number of episodes, got 0"):
        SuccessFade(window=0)


def test_the_state_round_trips():
    fade = SuccessFade(window=3)
    end(fade, True, False, True, True)
    restored = SuccessFade(window=3)
    restored.set_state(fade.get_state())
    assert list(restored.successes) == [False, True, True] and restored.scale == fade.scale
