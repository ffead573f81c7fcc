"""visited_cells counts distinct map cells of a positions CSV, within a step window."""

from __future__ import annotations

import pytest

from sb3_ar4e.experiments.coverage import visited_cells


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
