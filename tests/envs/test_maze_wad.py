"""The generated maze: layout (a spanning tree, goal farthest from the start), its UDMF map and PWAD, the cache."""

from __future__ import annotations

import re
from collections import Counter
from itertools import pairwise
from pathlib import Path

import numpy as np
import pytest

from sb3_ar4e.envs import MAZE_SIZES, make_maze_layout, maze_wad_path, parse_maze_size, read_map_geometry
from sb3_ar4e.envs.maze import GOAL_MARKER_TYPE, PITCH, PLAYER_START_TYPE, maze_textmap, maze_wad_bytes
from sb3_ar4e.envs.wad import read_lump, read_lump_directory

SIZES = [*MAZE_SIZES, (2, 4), (3, 1)]


def _grid_neighbours(a: int, b: int, cols: int) -> bool:
    (ra, ca), (rb, cb) = divmod(a, cols), divmod(b, cols)
    return abs(ra - rb) + abs(ca - cb) == 1


@pytest.mark.parametrize("size", SIZES)
@pytest.mark.parametrize("seed", [0, 1, 7, 12345])
def test_layout_is_a_spanning_tree_with_the_goal_farthest(size, seed: int) -> None:
    layout = make_maze_layout(size, seed)
    assert (layout.rows, layout.cols) == parse_maze_size(size)
    assert len(layout.edges) == layout.n_rooms - 1  # a tree: connected with n - 1 corridors
    assert all(_grid_neighbours(a, b, layout.cols) and a < b for a, b in layout.edges)
    distances = layout.distances(layout.start_room)
    assert sorted(distances) == list(range(layout.n_rooms))  # every room is reachable
    assert layout.start_room == 0 and distances[layout.goal_room] == max(distances.values())
    path = layout.path(layout.start_room, layout.goal_room)
    assert path[0] == layout.start_room and path[-1] == layout.goal_room
    assert all(tuple(sorted(pair)) in layout.edges for pair in pairwise(path))
    assert layout.room_at(layout.goal_position) == layout.goal_room
    assert layout.room_at((PITCH - 10.0, 128.0)) is None  # a corridor between rooms 0 and 1


def test_seeds_give_different_mazes_and_each_seed_always_the_same() -> None:
    assert make_maze_layout("medium", 3) == make_maze_layout("medium", 3)
    assert maze_wad_bytes(make_maze_layout("medium", 3)) == maze_wad_bytes(make_maze_layout("medium", 3))
    assert len({make_maze_layout("medium", seed).edges for seed in range(10)}) >= 5


def test_wad_is_a_pwad_with_one_udmf_map(tmp_path: Path) -> None:
    path, layout = maze_wad_path("medium", 2, cache_dir=tmp_path)
    data = path.read_bytes()
    assert data[:4] == b"PWAD"
    assert [lump.name for lump in read_lump_directory(data)] == ["MAP01", "TEXTMAP", "ENDMAP"]
    assert read_lump(data, "TEXTMAP").decode("ascii").startswith('namespace = "zdoom";')
    geometry = read_map_geometry(path)
    things = {thing.type: (thing.x, thing.y) for thing in geometry.things}
    assert things == {PLAYER_START_TYPE: layout.start_position, GOAL_MARKER_TYPE: layout.goal_position}
    # Two openings per corridor (one into each room) are the only two-sided lines.
    assert geometry.two_sided.sum() == 2 * len(layout.edges)
    low, high = geometry.vertices.min(axis=0), geometry.vertices.max(axis=0)
    np.testing.assert_array_equal(low, [0, 0])
    np.testing.assert_array_equal(high, [2 * PITCH + 256, 2 * PITCH + 256])


@pytest.mark.parametrize("size", SIZES)
def test_every_sector_outline_is_closed(size) -> None:
    # Each sector's lines must form closed loops: every vertex on them is met by an even number of its lines.
    text = maze_textmap(make_maze_layout(size, 5))
    blocks = [
        (kind, dict(re.findall(r"(\w+) = ([^;]+);", body)))
        for kind, body in re.findall(r"(\w+) // \d+\n\{\n(.*?)\}", text, re.S)
    ]
    sides = [int(fields["sector"]) for kind, fields in blocks if kind == "sidedef"]
    degree: Counter[tuple[int, str]] = Counter()
    for kind, fields in blocks:
        if kind == "linedef":
            for side in ("sidefront", "sideback"):
                if side in fields:
                    sector = sides[int(fields[side])]
                    degree.update({(sector, fields["v1"]): 1, (sector, fields["v2"]): 1})
    assert degree and all(count % 2 == 0 for count in degree.values())
    n_sectors = sum(kind == "sector" for kind, _ in blocks)
    assert {sector for sector, _ in degree} == set(range(n_sectors))


def test_cached_wad_is_written_once_and_rebuilt_when_damaged(tmp_path: Path) -> None:
    path, _ = maze_wad_path("small", 4, cache_dir=tmp_path)
    inode = path.stat().st_ino
    assert maze_wad_path("small", 4, cache_dir=tmp_path)[0] == path
    assert path.stat().st_ino == inode  # reused, not rewritten
    expected = path.read_bytes()
    path.write_bytes(expected[:50])
    assert maze_wad_path("small", 4, cache_dir=tmp_path)[0].read_bytes() == expected
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


@pytest.mark.parametrize(
    "size, message",
    [
        ("huge", "unknown maze size 'huge'; expected one of 'small', 'medium', 'large' or \\(rows, cols\\)"),
        ((0, 3), "bad maze size"),
        ((1, 1), "at least 2 rooms"),
        ((3,), "bad maze size"),
        ((9, 9), "ints in 1..8"),
        ((2.0, 2), "bad maze size"),
        (3, "bad maze size"),
    ],
)
def test_bad_size_names_the_valid_ones(size, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        make_maze_layout(size, 0)


@pytest.mark.parametrize("seed", ["1", 1.5, None, -1, True])
def test_bad_seed_asks_for_a_non_negative_int(seed) -> None:
    with pytest.raises(ValueError, match="maze_seed must be a non-negative int"):
        make_maze_layout("small", seed)
    with pytest.raises(ValueError, match="maze_seed must be a non-negative int"):
        maze_wad_path("small", seed)
