"""visited_cells counts distinct map cells of a positions CSV, within a step window."""

from __future__ import annotations

import numpy as np
import pytest

from sb3_ar4e.experiments.coverage import cells_per_episode, visited_cells


@pytest.fixture
def positions_csv(tmp_path):
    rows = [(0, 0, 10, 10), (0, 1, 20, 30), (4, 0, 70, 10), (4, 1, -10, 5), (8, 0, 70, 60), (8, 1, 130, -130)]
    path = tmp_path / "positions.csv"
    path.write_text("step,env,x,y\n" + "".join(f"{s},{e},{x},{y}\n" for s, e, x, y in rows))
    return path


def test_counts_distinct_cells(positions_csv):
    # cells of 64: (0,0) twice, (1,0), (-1,0), (1,0) again, (2,-3)
    assert visited_cells(positions_csv) == 4
    assert visited_cells(positions_csv, cell_size=1000) == 3  # (0,0), (-1,0) and (0,-1)


def test_step_window(positions_csv):
    assert visited_cells(positions_csv, since_step=4) == 3
    assert visited_cells(positions_csv, since_step=4, until_step=8) == 2
    assert visited_cells(positions_csv, since_step=100) == 0


def test_rejects_a_non_positive_cell_size(positions_csv):
    with pytest.raises(ValueError, match="positive number of map units"):
        visited_cells(positions_csv, cell_size=0)
    with pytest.raises(ValueError, match="positive number of map units"):
        cells_per_episode(positions_csv, positions_csv, cell_size=-1)


def test_cells_per_episode_splits_samples_at_each_envs_episode_ends(positions_csv, tmp_path):
    episodes = tmp_path / "episodes.csv"
    # env 0 ends episodes at steps 4 and 8; env 1 ends one at step 0 and has an unfinished one after it
    episodes.write_text("step,env\n0,1\n4,0\n8,0\n")
    # env 1 at step 0: cell (0,0); env 0 steps 0-4: (0,0) and (1,0); env 0 step 8: (1,0)
    np.testing.assert_array_equal(cells_per_episode(positions_csv, episodes), [1, 2, 1])
    np.testing.assert_array_equal(cells_per_episode(positions_csv, episodes, cell_size=1000), [1, 1, 1])
    columns = {"step": np.array([0.0, 4.0, 8.0]), "env": np.array([1.0, 0.0, 0.0])}  # the same, already read
    np.testing.assert_array_equal(cells_per_episode(positions_csv, columns), [1, 2, 1])
