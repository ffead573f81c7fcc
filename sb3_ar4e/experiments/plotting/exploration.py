"""Exploration map: where the agent went during training, over MyWayHome's floor plan as its WAD draws it, or
over the maze's rooms and corridors."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from sb3_ar4e.envs import SPARSE_SPAWN_POSITION, VERY_SPARSE_SPAWN_POSITION, MapGeometry, read_map_geometry
from sb3_ar4e.envs.maze import CORRIDOR_UNITS, DOOR_UNITS, PITCH, ROOM_UNITS, MazeLayout, make_maze_layout
from sb3_ar4e.experiments.episodes import read_positions
from sb3_ar4e.experiments.run_dir import RunDirError, RunPaths, read_run_config


def spawn_points(geometry: MapGeometry, setting: str) -> list[tuple[float, float]]:
    """Where episodes of a setting start: the 17 map spots (dense) or its one spot.

    :param geometry: the map
    :param setting: the setting
    """
    if setting == "sparse":
        return [SPARSE_SPAWN_POSITION]
    if setting == "very_sparse":
        return [VERY_SPARSE_SPAWN_POSITION]
    return list(geometry.spawn_spots.values())


def draw_floor_plan(axis, geometry: MapGeometry) -> None:
    """Walls (one-sided linedefs) in black, passable two-sided lines in light grey.

    :param axis: a matplotlib Axes
    :param geometry: the map
    """
    for two_sided, colour, width in ((True, "0.75", 0.6), (False, "black", 1.4)):
        segments = geometry.vertices[geometry.linedefs[geometry.two_sided == two_sided]]
        axis.add_collection(LineCollection(segments, colors=colour, linewidths=width, capstyle="round", zorder=2))


def maze_outlines(layout: MazeLayout) -> np.ndarray:
    """The outline of every room and corridor of a maze, as line segments.

    :param layout: the maze
    :return: shape (n, 2, 2): n segments of two (x, y) points
    """
    boxes = []
    for room in range(layout.n_rooms):
        row, col = divmod(room, layout.cols)
        boxes.append((col * PITCH, row * PITCH, ROOM_UNITS, ROOM_UNITS))
    for a, b in layout.edges:
        (ax, ay), (bx, by) = layout.room_center(a), layout.room_center(b)
        if ay == by:  # a corridor along x between two rooms of one row
            boxes.append((min(ax, bx) + ROOM_UNITS / 2, ay - DOOR_UNITS / 2, CORRIDOR_UNITS, DOOR_UNITS))
        else:
            boxes.append((ax - DOOR_UNITS / 2, min(ay, by) + ROOM_UNITS / 2, DOOR_UNITS, CORRIDOR_UNITS))
    segments = []
    for x, y, width, height in boxes:
        corners = [(x, y), (x + width, y), (x + width, y + height), (x, y + height), (x, y)]
        segments += list(zip(corners[:-1], corners[1:], strict=True))
    return np.asarray(segments, dtype=np.float64)


def plot_exploration_map(
    run_dir: str | os.PathLike, out_path: str | os.PathLike, cell: float = 16.0, geometry: MapGeometry | None = None
) -> Path:
    """Visit counts of the agent's sampled training positions on the floor plan, spawn and armour marked.

    :param run_dir: a run directory (its ``positions.csv``)
    :param out_path: the PNG to write
    :param cell: side of a histogram cell in map units (the player is 32 units wide)
    :param geometry: the map (default read from the shipped WAD)
    :return: ``out_path``
    """
    config = read_run_config(run_dir)
    try:
        positions = read_positions(RunPaths.of(run_dir).positions)
    except (OSError, ValueError) as error:
        raise RunDirError(f"{run_dir}: cannot read positions.csv: {error}") from error
    layout = None
    if config.task == "maze":
        layout = make_maze_layout(config.env_kwargs.get("size", "medium"), config.env_kwargs.get("maze_seed", 0))
        outlines = maze_outlines(layout)
        corners = outlines.reshape(-1, 2)
    else:
        geometry = geometry or read_map_geometry()
        corners = geometry.vertices
    (x_low, y_low), (x_high, y_high) = corners.min(axis=0) - cell, corners.max(axis=0) + cell
    x_edges = np.arange(x_low, x_high + cell, cell)
    y_edges = np.arange(y_low, y_high + cell, cell)
    counts, _, _ = np.histogram2d(positions["x"], positions["y"], bins=(x_edges, y_edges))
    figure = Figure(figsize=(9.0, 7.0 * (y_high - y_low) / (x_high - x_low) + 0.8), layout="constrained")
    axis = figure.subplots()
    if counts.any():
        visits = np.ma.masked_equal(counts.T, 0)
        mesh = axis.pcolormesh(x_edges, y_edges, visits, cmap="plasma", norm=LogNorm(1, counts.max()), zorder=1)
        figure.colorbar(mesh, ax=axis, shrink=0.7, label=f"position samples per {cell:g}x{cell:g} cell")
    if layout is not None:
        axis.add_collection(LineCollection(outlines, colors="black", linewidths=1.2, zorder=2))
        spawns, goal, where = (
            np.array([layout.room_center(layout.start_room)]),
            layout.room_center(layout.goal_room),
            "maze",
        )
    else:
        draw_floor_plan(axis, geometry)
        spawns, goal, where = np.array(spawn_points(geometry, config.setting)), geometry.armour_position, config.setting
    axis.scatter(*spawns.T, marker="^", s=70, color="tab:cyan", edgecolor="black", zorder=3, label="spawn")
    axis.scatter(*goal, marker="*", s=320, color="lime", edgecolor="black", zorder=3, label="goal")
    axis.set_aspect("equal")
    axis.set_xlim(x_low, x_high)
    axis.set_ylim(y_low, y_high)
    axis.set_xlabel("x (map units)")
    axis.set_ylabel("y (map units)")
    axis.legend(loc="lower left", fontsize="small", framealpha=0.9)
    steps = positions["step"]
    span = f"steps {int(steps.min()):,}-{int(steps.max()):,}" if len(steps) else "no positions recorded yet"
    axis.set_title(f"Exploration of {Path(run_dir).name} ({where}): {len(steps):,} samples, {span}")
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out_path, dpi=110)
    return out_path
