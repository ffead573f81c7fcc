import numpy as np
import pytest
from gymnasium import spaces

from sb3_ar4e.curiosity.spaces import action_indices, spaces_match


def test_action_indices_returns_plain_ints_and_names_the_parameter_and_the_range_when_wrong() -> None:
    assert action_indices("paid_actions", None, 4) is None
    indices = action_indices("paid_actions", np.array([0, 2]), 4)
    assert indices == (0, 2) and all(type(a) is int for a in indices)
    assert action_indices("moving_actions", [7]) == (7,)  # no bound without the env's number of actions
    for wrong in ([], [4], [-1], [0.5]):
        with pytest.raises(
            ValueError, match=r"paid_actions must be None or indices of the env's 4 actions \(ints 0 to 3\)"
        ):
            action_indices("paid_actions", wrong, 4)
    with pytest.raises(ValueError, match=r"moving_actions must be None or action indices \(ints >= 0\), got \(-1,\)"):
        action_indices("moving_actions", [-1])


def test_spaces_match_ignores_bounds_but_not_shape_dtype_or_the_discrete_start() -> None:
    frames = spaces.Box(0, 255, (1, 42, 42), np.uint8)
    assert spaces_match(frames, spaces.Box(0, 10, (1, 42, 42), np.uint8))
    assert not spaces_match(frames, spaces.Box(0, 255, (1, 42, 42), np.float32))
    assert not spaces_match(frames, spaces.Box(0, 255, (42, 42, 1), np.uint8))
    assert spaces_match(spaces.Discrete(4), spaces.Discrete(4))
    assert not spaces_match(spaces.Discrete(4), spaces.Discrete(4, start=1))
