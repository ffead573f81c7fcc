"""plot: Fig. 6 curves grouped by method, ARM responses, exploration map; none of them blank."""

from __future__ import annotations

from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from sb3_ar4e.experiments import RunDirError, plot_arm_responses, plot_learning_curves, plot_runs
from sb3_ar4e.experiments.plotting.curves import learning_curves_figure, on_grid, rolling_mean
from sb3_ar4e.experiments.run_dir import read_run_config, write_run_config
from tests.experiments.conftest import make_synthetic_run

TAB_COLOURS = {"ar4e": (214, 39, 40), "icm": (31, 119, 180), "none": (44, 160, 44)}


def read_png(path: Path) -> np.ndarray:
    return (matplotlib.image.imread(path)[..., :3] * 255).round().astype(int)


def assert_not_blank(path: Path) -> np.ndarray:
    pixels = read_png(path)
    assert pixels.std() > 0
    assert len(np.unique(pixels.reshape(-1, 3), axis=0)) > 10
    return pixels


def has_colour(pixels: np.ndarray, colour: tuple[int, int, int]) -> bool:
    return bool(np.any(np.abs(pixels - np.array(colour)).max(axis=-1) <= 3))


def test_rolling_mean_and_grid_lookup():
    np.testing.assert_allclose(rolling_mean(np.array([1.0, 0.0, 1.0, 1.0]), 2), [1.0, 0.5, 0.5, 1.0])
    values = on_grid(np.array([10.0, 20.0]), np.array([0.25, 0.75]), np.array([0.0, 10.0, 15.0, 20.0, 25.0]))
    # past its last episode a run has no value: a seed that stopped sooner does not hold the group's mean
    np.testing.assert_allclose(values, [np.nan, 0.25, 0.25, 0.75, np.nan])
    assert np.isnan(on_grid(np.array([]), np.array([]), np.array([5.0]))).all()


def test_curves_draw_each_method_of_each_setting(tmp_path):
    runs = [make_synthetic_run(tmp_path, "ar4e", seed) for seed in (0, 1)]
    runs += [make_synthetic_run(tmp_path, "icm", 0), make_synthetic_run(tmp_path, "none", 0, setting="sparse")]
    pixels = assert_not_blank(plot_learning_curves(runs, tmp_path / "out" / "curves.png", window=10))
    for method in ("ar4e", "icm", "none"):
        assert has_colour(pixels, TAB_COLOURS[method]), method
    one_column = read_png(plot_learning_curves(runs[:1], tmp_path / "one.png"))
    assert pixels.shape[1] > 1.5 * one_column.shape[1]  # a column per setting


def test_arm_and_map_of_a_real_run(trained_run, tmp_path):
    written = plot_runs([trained_run], tmp_path)
    assert [p.name for p in written] == ["curves.png", "arm-ar4e-dense-s0.png", "map-ar4e-dense-s0.png"]
    for path in written:
        assert_not_blank(path)


def test_runs_without_ar4e_get_no_arm_picture(tmp_path):
    assert plot_arm_responses(make_synthetic_run(tmp_path, "icm", 0), tmp_path / "arm.png") is None
    assert not (tmp_path / "arm.png").exists()


def test_unreadable_run_directories_are_named(tmp_path):
    with pytest.raises(RunDirError, match="missing-run"):
        plot_runs([tmp_path / "missing-run"], tmp_path / "out")
    with pytest.raises(ValueError, match="curves, arm, map"):
        plot_runs([], tmp_path, kinds=["histogram"])


def test_a_maze_run_gets_its_own_column_and_a_map_of_its_rooms(tmp_path):
    from sb3_ar4e.envs.maze import make_maze_layout
    from sb3_ar4e.experiments.plotting.curves import read_run_curves
    from sb3_ar4e.experiments.plotting.exploration import maze_outlines

    run_dir = make_synthetic_run(tmp_path, "ar4e", 0)
    config = read_run_config(run_dir)
    config.task, config.env_kwargs = "maze", {"size": "small", "maze_seed": 1}
    write_run_config(run_dir, config)
    assert read_run_curves(run_dir).setting == "maze"
    layout = make_maze_layout("small", 1)
    # four rooms and three corridors, four sides each
    assert maze_outlines(layout).shape == ((layout.n_rooms + len(layout.edges)) * 4, 2, 2)
    written = plot_runs([run_dir], tmp_path / "plots", kinds=["curves", "map"])
    assert [path.name for path in written] == ["curves.png", f"map-{run_dir.name}.png"]
    assert all(path.stat().st_size > 10_000 for path in written)


def test_short_runs_get_whole_step_ticks_no_empty_legend_and_an_honest_window(tmp_path):
    empty = make_synthetic_run(tmp_path, "ar4e", 0, n_episodes=0)
    figure = learning_curves_figure([empty], window=100)
    figure.canvas.draw()  # tick labels are made at draw time
    labels = [tick.get_text() for axis in figure.axes for tick in axis.get_xticklabels()]
    assert labels and not any("m" in label for label in labels)  # no "200m" steps
    assert not figure.legends
    short = make_synthetic_run(tmp_path, "icm", 0, n_episodes=4)
    figure = learning_curves_figure([short], window=100)
    assert figure.axes[1].get_ylabel() == "success ratio (last 4 episodes)" and len(figure.legends) == 1


def test_a_folder_of_runs_is_named_with_a_hint(tmp_path):
    make_synthetic_run(tmp_path / "runs", "ar4e", 0)
    with pytest.raises(RunDirError, match=r"it holds runs \(ar4e-dense-s0\): pass them, e.g. .*runs/\*"):
        plot_runs([tmp_path / "runs"], tmp_path / "out")
