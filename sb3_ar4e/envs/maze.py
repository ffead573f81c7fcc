"""Generated Doom mazes: a grid of square rooms joined by corridors along a seeded random spanning tree.

The map is written as a UDMF ``TEXTMAP`` lump (namespace ``"zdoom"``; the engine builds the BSP nodes
itself) inside a PWAD cached by :func:`~sb3_ar4e.envs.wad_cache.cached_wad`. Room ``(row, col)`` spans
``[col * PITCH, col * PITCH + ROOM_UNITS]`` in x and likewise ``row`` in y; the player starts at the centre
of room ``(0, 0)`` and the goal, a tall green column, stands at the centre of the room farthest from it.
Wall and floor textures change from room to room (all exist in ``freedoom2.wad``), so frames tell rooms apart.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

import numpy as np

from sb3_ar4e.envs.wad import pack_wad
from sb3_ar4e.envs.wad_cache import cached_wad

#: Named maze sizes, ``(rows, cols)``.
MAZE_SIZES: dict[str, tuple[int, int]] = {"small": (2, 2), "medium": (3, 3), "large": (4, 4)}
MAX_SIDE = 8  # rooms per side; beyond it the default timeout cannot cover the maze
ROOM_UNITS = 256  # side of a room, map units
CORRIDOR_UNITS = 64  # length of a corridor between two rooms
DOOR_UNITS = 96  # width of a corridor (the player is 32 units wide)
PITCH = ROOM_UNITS + CORRIDOR_UNITS
CEILING_UNITS = 128
GOAL_MARKER_TYPE = 30  # tall green column: solid and never picked up, so it stays in view
PLAYER_START_TYPE = 1
# One look per room, cycled past 16 rooms.
ROOM_TEXTURES = (
    "STARTAN2", "BRICK1", "GRAY1", "WOOD1", "TEKGREN1", "MARBLE1", "STONE2", "METAL1",
    "BROWN1", "CEMENT1", "ROCK1", "SILVER1", "ZIMMER1", "ASHWALL2", "BIGBRIK1", "PIPE2",
)  # fmt: skip
ROOM_FLOORS = ("FLOOR0_1", "FLOOR4_8", "FLAT5", "FLOOR0_3", "FLAT14", "FLOOR5_1", "FLAT1", "FLOOR7_1")
CORRIDOR_TEXTURE = "SHAWN2"
CEILING_FLAT = "CEIL1_1"
_THING_FLAGS = "".join(f"{flag} = true;\n" for flag in (*(f"skill{i}" for i in range(1, 6)), "single", "coop", "dm"))


def parse_maze_size(size: str | tuple[int, int]) -> tuple[int, int]:
    """``(rows, cols)`` of a maze size.

    :param size: ``"small"`` (2x2), ``"medium"`` (3x3), ``"large"`` (4x4) or ``(rows, cols)``
    :raises ValueError: naming the valid sizes
    """
    expected = f"expected one of {', '.join(map(repr, MAZE_SIZES))} or (rows, cols) of ints in 1..{MAX_SIDE}"
    if isinstance(size, str):
        key = size.strip().lower()
        if key in MAZE_SIZES:
            return MAZE_SIZES[key]
        raise ValueError(f"unknown maze size {size!r}; {expected}")
    ok = isinstance(size, (tuple, list)) and len(size) == 2
    ok = ok and all(isinstance(s, (int, np.integer)) and not isinstance(s, bool) and 1 <= s <= MAX_SIDE for s in size)
    if not ok or size[0] * size[1] < 2:
        raise ValueError(f"bad maze size {size!r}; {expected}, with at least 2 rooms")
    return int(size[0]), int(size[1])


def check_maze_seed(seed: int) -> int:
    """The maze seed as an int.

    :param seed: a non-negative int
    :raises ValueError: for anything else (bools, floats, strings, None, negatives)
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"maze_seed must be a non-negative int, got {seed!r}")
    return int(seed)


@dataclass(frozen=True)
class MazeLayout:
    """Rooms on a ``rows`` x ``cols`` grid, numbered ``row * cols + col``, and the corridors between them.

    :param rows: rooms along y
    :param cols: rooms along x
    :param seed: the seed the spanning tree was drawn with
    :param edges: corridors, as ``(a, b)`` room pairs with ``a < b``, sorted
    :param start_room: the player's room, ``0`` (the corner at the origin)
    :param goal_room: the room farthest from the start along the corridors
    """

    rows: int
    cols: int
    seed: int
    edges: tuple[tuple[int, int], ...]
    start_room: int
    goal_room: int

    @property
    def n_rooms(self) -> int:
        """Number of rooms."""
        return self.rows * self.cols

    def neighbours(self, room: int) -> list[int]:
        """Rooms joined to ``room`` by a corridor, ascending.

        :param room: room number
        """
        return sorted({b for a, b in self.edges if a == room} | {a for a, b in self.edges if b == room})

    def distances(self, room: int) -> dict[int, int]:
        """Corridors to walk from ``room`` to every room it connects to (breadth-first).

        :param room: room number
        """
        found, queue = {room: 0}, deque([room])
        while queue:
            current = queue.popleft()
            for neighbour in self.neighbours(current):
                if neighbour not in found:
                    found[neighbour] = found[current] + 1
                    queue.append(neighbour)
        return found

    def path(self, source: int, target: int) -> list[int]:
        """Rooms from ``source`` to ``target`` inclusive, along the corridors.

        :param source: first room
        :param target: last room
        """
        to_target = self.distances(target)
        if source not in to_target:
            raise ValueError(f"room {target} is not reachable from room {source}")
        rooms = [source]
        while rooms[-1] != target:
            rooms.append(min(self.neighbours(rooms[-1]), key=lambda r: to_target.get(r, math.inf)))
        return rooms

    def room_center(self, room: int) -> tuple[float, float]:
        """(x, y) of a room's centre, map units.

        :param room: room number
        """
        row, col = divmod(room, self.cols)
        return (col * PITCH + ROOM_UNITS / 2, row * PITCH + ROOM_UNITS / 2)

    def room_at(self, position: tuple[float, float]) -> int | None:
        """The room holding ``position``, or ``None`` in a corridor or outside the map.

        :param position: (x, y) map units
        """
        col, x_in = divmod(position[0], PITCH)
        row, y_in = divmod(position[1], PITCH)
        if 0 <= row < self.rows and 0 <= col < self.cols and x_in <= ROOM_UNITS and y_in <= ROOM_UNITS:
            return int(row) * self.cols + int(col)
        return None

    @property
    def start_position(self) -> tuple[float, float]:
        """Centre of the start room, where the player spawns."""
        return self.room_center(self.start_room)

    @property
    def goal_position(self) -> tuple[float, float]:
        """Centre of the goal room, where the goal marker stands."""
        return self.room_center(self.goal_room)

    @property
    def start_angle(self) -> int:
        """The player's facing angle at the start (degrees, counter-clockwise from east): towards the first
        corridor on the way to the goal."""
        first = self.path(self.start_room, self.goal_room)[1]
        (x0, y0), (x1, y1) = self.room_center(self.start_room), self.room_center(first)
        return int(round(math.degrees(math.atan2(y1 - y0, x1 - x0)))) % 360


def make_maze_layout(size: str | tuple[int, int] = "medium", seed: int = 0) -> MazeLayout:
    """A perfect maze (exactly one path between any two rooms) by a seeded randomised depth-first search.

    :param size: see :func:`parse_maze_size`
    :param seed: maze seed, a non-negative int; the same seed always gives the same maze
    """
    rows, cols = parse_maze_size(size)
    seed = check_maze_seed(seed)
    rng = np.random.default_rng(seed)
    visited, stack, edges = {0}, [0], set()
    while stack:
        row, col = divmod(stack[-1], cols)
        options = [
            r * cols + c
            for r, c in ((row - 1, col), (row + 1, col), (row, col - 1), (row, col + 1))
            if 0 <= r < rows and 0 <= c < cols and r * cols + c not in visited
        ]
        if not options:
            stack.pop()
            continue
        chosen = options[int(rng.integers(len(options)))]
        edges.add((min(stack[-1], chosen), max(stack[-1], chosen)))
        visited.add(chosen)
        stack.append(chosen)
    layout = MazeLayout(rows=rows, cols=cols, seed=seed, edges=tuple(sorted(edges)), start_room=0, goal_room=0)
    distances = layout.distances(0)
    goal = max(distances, key=lambda room: (distances[room], room))  # ties: the higher room number
    return MazeLayout(rows=rows, cols=cols, seed=seed, edges=layout.edges, start_room=0, goal_room=goal)


class _TextMap:
    """Accumulates UDMF blocks; vertices are shared by position."""

    def __init__(self) -> None:
        self.vertex_index: dict[tuple[int, int], int] = {}
        self.blocks: dict[str, list[str]] = {"thing": [], "vertex": [], "linedef": [], "sidedef": [], "sector": []}

    def vertex(self, point: tuple[int, int]) -> int:
        if point not in self.vertex_index:
            self.vertex_index[point] = len(self.blocks["vertex"])
            self.blocks["vertex"].append(f"x = {point[0]:.3f};\ny = {point[1]:.3f};\n")
        return self.vertex_index[point]

    def sidedef(self, sector: int, texture: str | None) -> int:
        self.blocks["sidedef"].append(f"sector = {sector};\n" + (f'texturemiddle = "{texture}";\n' if texture else ""))
        return len(self.blocks["sidedef"]) - 1

    def wall(self, start: tuple[int, int], end: tuple[int, int], sector: int, texture: str) -> None:
        """One-sided wall; the sector lies on its right (Doom's front side), so outlines run clockwise."""
        front = self.sidedef(sector, texture)
        v1, v2 = self.vertex(start), self.vertex(end)
        self.blocks["linedef"].append(f"v1 = {v1};\nv2 = {v2};\nsidefront = {front};\nblocking = true;\n")

    def opening(self, start: tuple[int, int], end: tuple[int, int], front_sector: int, back_sector: int) -> None:
        """Two-sided line between a room (right) and a corridor (left); equal heights need no textures."""
        front, back = self.sidedef(front_sector, None), self.sidedef(back_sector, None)
        v1, v2 = self.vertex(start), self.vertex(end)
        self.blocks["linedef"].append(
            f"v1 = {v1};\nv2 = {v2};\nsidefront = {front};\nsideback = {back};\ntwosided = true;\n"
        )

    def sector(self, floor: str, light: int) -> int:
        self.blocks["sector"].append(
            f'heightfloor = 0;\nheightceiling = {CEILING_UNITS};\ntexturefloor = "{floor}";\n'
            f'textureceiling = "{CEILING_FLAT}";\nlightlevel = {light};\n'
        )
        return len(self.blocks["sector"]) - 1

    def thing(self, type_: int, position: tuple[float, float], angle: int) -> None:
        x, y = position
        self.blocks["thing"].append(f"x = {x:.3f};\ny = {y:.3f};\nangle = {angle};\ntype = {type_};\n{_THING_FLAGS}")

    def text(self) -> str:
        parts = ['namespace = "zdoom";\n']
        for kind, bodies in self.blocks.items():
            parts += [f"{kind} // {index}\n{{\n{body}}}\n" for index, body in enumerate(bodies)]
        return "\n".join(parts)


def maze_textmap(layout: MazeLayout) -> str:
    """The UDMF ``TEXTMAP`` of a maze: one sector per room and per corridor.

    :param layout: the maze
    """
    textmap = _TextMap()
    edges = set(layout.edges)
    room_sectors = [
        textmap.sector(ROOM_FLOORS[room % len(ROOM_FLOORS)], 192 if room % 2 else 176) for room in range(layout.n_rooms)
    ]
    corridor_sectors = {edge: textmap.sector("FLAT5_4", 176) for edge in layout.edges}
    low, high = (ROOM_UNITS - DOOR_UNITS) // 2, (ROOM_UNITS + DOOR_UNITS) // 2  # door span along a side
    for room in range(layout.n_rooms):
        row, col = divmod(room, layout.cols)
        x0, y0, size = col * PITCH, row * PITCH, ROOM_UNITS
        texture = ROOM_TEXTURES[room % len(ROOM_TEXTURES)]
        # Sides clockwise (west, north, east, south), each with the room it would open onto.
        corners = [(x0, y0), (x0, y0 + size), (x0 + size, y0 + size), (x0 + size, y0), (x0, y0)]
        beyond = [(row, col - 1), (row + 1, col), (row, col + 1), (row - 1, col)]
        for (start, end), (r, c) in zip(pairwise(corners), beyond, strict=True):
            edge = (min(room, r * layout.cols + c), max(room, r * layout.cols + c))
            if not (0 <= r < layout.rows and 0 <= c < layout.cols and edge in edges):
                textmap.wall(start, end, room_sectors[room], texture)
                continue
            step = ((end[0] - start[0]) // size, (end[1] - start[1]) // size)
            door_a = (start[0] + step[0] * low, start[1] + step[1] * low)
            door_b = (start[0] + step[0] * high, start[1] + step[1] * high)
            textmap.wall(start, door_a, room_sectors[room], texture)
            textmap.opening(door_a, door_b, room_sectors[room], corridor_sectors[edge])
            textmap.wall(door_b, end, room_sectors[room], texture)
    for (a, b), sector in corridor_sectors.items():
        row, col = divmod(a, layout.cols)
        x0, y0 = col * PITCH, row * PITCH
        if a // layout.cols == b // layout.cols:  # east-west corridor: its north wall runs east, its south wall west
            textmap.wall((x0 + ROOM_UNITS, y0 + high), (x0 + PITCH, y0 + high), sector, CORRIDOR_TEXTURE)
            textmap.wall((x0 + PITCH, y0 + low), (x0 + ROOM_UNITS, y0 + low), sector, CORRIDOR_TEXTURE)
        else:  # north-south corridor: its west wall runs north, its east wall south
            textmap.wall((x0 + low, y0 + ROOM_UNITS), (x0 + low, y0 + PITCH), sector, CORRIDOR_TEXTURE)
            textmap.wall((x0 + high, y0 + PITCH), (x0 + high, y0 + ROOM_UNITS), sector, CORRIDOR_TEXTURE)
    textmap.thing(PLAYER_START_TYPE, layout.start_position, layout.start_angle)
    textmap.thing(GOAL_MARKER_TYPE, layout.goal_position, 0)
    return textmap.text()


def maze_wad_bytes(layout: MazeLayout) -> bytes:
    """A PWAD holding the maze as ``MAP01``: marker lump, ``TEXTMAP``, ``ENDMAP``.

    :param layout: the maze
    """
    return pack_wad([("MAP01", b""), ("TEXTMAP", maze_textmap(layout).encode("ascii")), ("ENDMAP", b"")])


def maze_wad_path(
    size: str | tuple[int, int] = "medium", seed: int = 0, cache_dir: str | Path | None = None
) -> tuple[Path, MazeLayout]:
    """The cached WAD of a maze (written on first use) and its layout.

    :param size: see :func:`parse_maze_size`
    :param seed: maze seed, a non-negative int
    :param cache_dir: where to keep the WAD; ``None`` for :func:`~sb3_ar4e.envs.wad_cache.default_cache_dir`
    :raises OSError: if the cache directory cannot be written (set ``SB3_AR4E_CACHE`` elsewhere)
    """
    layout = make_maze_layout(size, seed)
    stem = f"maze_{layout.rows}x{layout.cols}_seed{layout.seed}"
    return cached_wad(stem, maze_wad_bytes(layout), cache_dir, "maze WAD"), layout
