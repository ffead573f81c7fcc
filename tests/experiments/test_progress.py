"""Tests for sb3_ar4e.experiments.progress: the total a run's progress counts to."""

from types import SimpleNamespace

import pytest

from sb3_ar4e.experiments.progress import final_step


@pytest.mark.parametrize(
    ("start", "total", "end"), [(0, 2000, 2000), (0, 50, 80), (0, 2001, 2040), (40, 50, 80), (80, 50, 80)]
)
def test_the_final_step_rounds_the_budget_up_to_whole_rollouts(start, total, end):
    model = SimpleNamespace(n_steps=20, env=SimpleNamespace(num_envs=2))
    assert final_step(model, start, total) == end
