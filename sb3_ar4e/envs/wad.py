"""Read and patch the ``my_way_home.wad`` shipped with the ``vizdoom`` wheel.

A WAD is a 12-byte header (``"PWAD"``, number of lumps, directory offset) followed by lumps and a
directory of 16-byte entries (offset, size, 8-byte name). MyWayHome's ``BEHAVIOR`` lump is compiled
ACS whose ``MINI`` chunk holds the map variables ``armour_x``, ``armour_tid``,
``map_point_start_id`` and ``map_points``; the ENTER script teleports the player to a random map
spot with a TID in ``[map_point_start_id, map_point_start_id + map_points - 1]``. Rewriting the last
two gives the sparse and very sparse settings of the ICM and AR4E papers from the shipped file.
:func:`read_map_geometry` reads the floor plan and map things from the UDMF ``TEXTMAP`` lump;
:func:`pack_wad` writes a PWAD (the generated mazes of :mod:`sb3_ar4e.envs.maze`).
"""

from __future__ import annotations

import re
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SHIPPED_WAD_NAME = "my_way_home.wad"
SHIPPED_CFG_NAME = "my_way_home.cfg"

# Map spots the dense setting spawns on, and the spot each sparse setting always uses.
SPAWN_TID_START = 10
SPAWN_TID_COUNT = 17
SPARSE_SPAWN_TID = 10
VERY_SPARSE_SPAWN_TID = 15
ARMOUR_TID = 22
# Doom editor numbers of the things involved.
MAP_SPOT_TYPE = 9001
ARMOUR_TYPE = 2018

# Positions in map units, as written in the TEXTMAP lump (and as POSITION_X/Y report them).
ARMOUR_POSITION = (1040.0, -352.0)
SPARSE_SPAWN_POSITION = (240.0, -176.0)
VERY_SPARSE_SPAWN_POSITION = (543.986, -672.089)

# MINI chunk of the shipped BEHAVIOR lump: armour_x = 1312.0 in 16.16 fixed point, armour_tid = 22,
# then map_point_start_id = 10 and map_points = 17.
_MINI_EXPECTED = (0x05200000, ARMOUR_TID, SPAWN_TID_START, SPAWN_TID_COUNT)
_MINI_SPAWN_INDEX = 2  # index of map_point_start_id among the MINI values

_HEADER = struct.Struct("<4sii")
_DIR_ENTRY = struct.Struct("<ii8s")


class WadFormatError(ValueError):
    """The WAD is not shaped like the ``my_way_home.wad`` this module knows how to patch."""


@dataclass(frozen=True)
class Lump:
    """One entry of a WAD's lump directory.

    :param name: lump name (at most 8 ASCII characters)
    :param offset: byte offset of the lump's data in the file
    :param size: size of the lump's data in bytes
    """

    name: str
    offset: int
    size: int


def shipped_wad_path() -> Path:
    """Path of ``my_way_home.wad`` inside the installed ``vizdoom`` package."""
    from sb3_ar4e.envs.vizdoom_import import import_vizdoom

    return Path(import_vizdoom().scenarios_path) / SHIPPED_WAD_NAME


def read_lump_directory(data: bytes) -> list[Lump]:
    """Parse the lump directory of a WAD file.

    :param data: the whole WAD file
    :return: the lumps in directory order
    :raises WadFormatError: if the header or directory is malformed
    """
    if len(data) < _HEADER.size:
        raise WadFormatError(f"WAD too short ({len(data)} bytes) for its 12-byte header")
    magic, n_lumps, dir_offset = _HEADER.unpack_from(data, 0)
    if magic not in (b"PWAD", b"IWAD"):
        raise WadFormatError(f"WAD magic is {magic!r}, expected b'PWAD' or b'IWAD'")
    if n_lumps < 0 or dir_offset < _HEADER.size or dir_offset + n_lumps * _DIR_ENTRY.size > len(data):
        raise WadFormatError(
            f"WAD directory ({n_lumps} lumps at offset {dir_offset}) does not fit in {len(data)} bytes"
        )
    lumps = []
    for index in range(n_lumps):
        offset, size, raw_name = _DIR_ENTRY.unpack_from(data, dir_offset + index * _DIR_ENTRY.size)
        name = raw_name.rstrip(b"\0").decode("ascii", errors="replace")
        if offset < 0 or size < 0 or offset + size > len(data):
            raise WadFormatError(f"lump {name!r} (offset {offset}, size {size}) lies outside the WAD")
        lumps.append(Lump(name=name, offset=offset, size=size))
    return lumps


def pack_wad(lumps: Sequence[tuple[str, bytes]]) -> bytes:
    """Build a PWAD from named lumps, in order: header, lump data, then the directory.

    :param lumps: ``(name, data)`` pairs; names of at most 8 ASCII characters (a map is its marker lump,
        e.g. ``("MAP01", b"")``, then ``TEXTMAP`` and ``ENDMAP``)
    """
    body, directory, offset = bytearray(), bytearray(), _HEADER.size
    for name, data in lumps:
        raw_name = name.encode("ascii")
        if not 1 <= len(raw_name) <= 8:
            raise ValueError(f"lump names are 1 to 8 ASCII characters, got {name!r}")
        directory += _DIR_ENTRY.pack(offset, len(data), raw_name)
        body += data
        offset += len(data)
    return _HEADER.pack(b"PWAD", len(lumps), offset) + bytes(body) + bytes(directory)


def find_lump(data: bytes, name: str) -> Lump:
    """Find the single lump called ``name``.

    :param data: the whole WAD file
    :param name: lump name, e.g. ``"BEHAVIOR"`` or ``"TEXTMAP"``
    :raises WadFormatError: if there is no such lump or more than one
    """
    matches = [lump for lump in read_lump_directory(data) if lump.name == name]
    if len(matches) != 1:
        raise WadFormatError(f"expected exactly one {name!r} lump in the WAD, found {len(matches)}")
    return matches[0]


def read_lump(data: bytes, name: str) -> bytes:
    """Return the bytes of the single lump called ``name``.

    :param data: the whole WAD file
    :param name: lump name
    """
    lump = find_lump(data, name)
    return data[lump.offset : lump.offset + lump.size]


def _acs_chunks(behavior: bytes) -> dict[str, tuple[int, int]]:
    """Map chunk id -> (data offset, data size) of an enhanced-format (ACSE/ACSe) BEHAVIOR lump."""
    if len(behavior) < 8 or behavior[:4] != b"ACS\0":
        raise WadFormatError(f"BEHAVIOR lump starts with {behavior[:4]!r}, expected b'ACS\\x00'")
    (dir_offset,) = struct.unpack_from("<i", behavior, 4)
    # Enhanced ACS keeps an old-style directory at dir_offset for old ports, preceded by the
    # marker (dir_offset - 4) and the offset of the first chunk (dir_offset - 8); chunks end there.
    chunks_end = dir_offset - 8
    if not 8 <= chunks_end <= len(behavior) - 8 or behavior[dir_offset - 4 : dir_offset] not in (
        b"ACSE",
        b"ACSe",
    ):
        raise WadFormatError("BEHAVIOR lump is not in the enhanced ACS format (no ACSE/ACSe marker)")
    (chunks_offset,) = struct.unpack_from("<i", behavior, chunks_end)
    if not 8 <= chunks_offset <= chunks_end:
        raise WadFormatError(f"ACS chunk offset {chunks_offset} lies outside the BEHAVIOR code area")
    chunks: dict[str, tuple[int, int]] = {}
    position = chunks_offset
    while position + 8 <= chunks_end:
        raw_id, size = struct.unpack_from("<4si", behavior, position)
        if size < 0 or position + 8 + size > chunks_end:
            raise WadFormatError(f"ACS chunk {raw_id!r} at {position} overruns the chunk area")
        chunks.setdefault(raw_id.decode("ascii", errors="replace"), (position + 8, size))
        position += 8 + size
    return chunks


def _mini_values_offset(data: bytes) -> int:
    """Absolute file offset of the four MINI values, after checking they are the shipped ones."""
    lump = find_lump(data, "BEHAVIOR")
    behavior = data[lump.offset : lump.offset + lump.size]
    chunks = _acs_chunks(behavior)
    if "MINI" not in chunks:
        raise WadFormatError("BEHAVIOR lump has no MINI chunk (map variable initial values)")
    offset, size = chunks["MINI"]
    expected_size = 4 * (1 + len(_MINI_EXPECTED))  # first variable index, then the values
    if size != expected_size:
        raise WadFormatError(f"MINI chunk is {size} bytes, expected {expected_size}")
    first_index, *values = struct.unpack_from(f"<{1 + len(_MINI_EXPECTED)}i", behavior, offset)
    if first_index != 0 or tuple(values[:_MINI_SPAWN_INDEX]) != _MINI_EXPECTED[:_MINI_SPAWN_INDEX]:
        raise WadFormatError(
            f"MINI chunk holds (first index {first_index}, values {values}); expected index 0 and "
            f"armour_x=0x{_MINI_EXPECTED[0]:08x}, armour_tid={_MINI_EXPECTED[1]} first"
        )
    return lump.offset + offset + 4


def read_spawn_range(data: bytes) -> tuple[int, int]:
    """Read ``(map_point_start_id, map_points)`` from a MyWayHome WAD.

    :param data: the whole WAD file
    """
    offset = _mini_values_offset(data) + 4 * _MINI_SPAWN_INDEX
    start_id, n_points = struct.unpack_from("<ii", data, offset)
    return start_id, n_points


def patch_spawn_range(data: bytes, start_id: int, n_points: int) -> bytes:
    """Return a copy of the shipped WAD whose ENTER script spawns on TIDs ``start_id .. start_id+n_points-1``.

    :param data: the whole shipped ``my_way_home.wad``
    :param start_id: first map spot TID (``map_point_start_id``)
    :param n_points: number of consecutive TIDs to draw from (``map_points``), at least 1
    :raises WadFormatError: if the WAD does not hold the shipped MINI values (10, 17)
    """
    if n_points < 1:
        raise ValueError(f"n_points must be at least 1, got {n_points}")
    current = read_spawn_range(data)
    if current != _MINI_EXPECTED[_MINI_SPAWN_INDEX:]:
        raise WadFormatError(
            f"MINI spawn range is {current}, expected the shipped {_MINI_EXPECTED[_MINI_SPAWN_INDEX:]}"
        )
    offset = _mini_values_offset(data) + 4 * _MINI_SPAWN_INDEX
    patched = bytearray(data)
    struct.pack_into("<ii", patched, offset, start_id, n_points)
    return bytes(patched)


@dataclass(frozen=True)
class MapThing:
    """A thing placed on the map (player start, map spot, item).

    :param tid: thing id (``0`` when the thing has none)
    :param type: Doom editor number (1: player start, 9001: map spot, 2018: green armour)
    :param x: x position in map units
    :param y: y position in map units
    :param angle: facing angle in degrees
    """

    tid: int
    type: int
    x: float
    y: float
    angle: int


@dataclass(frozen=True)
class MapGeometry:
    """Floor plan and things of a UDMF map, for drawing exploration maps.

    :param vertices: ``(n_vertices, 2)`` float array of (x, y)
    :param linedefs: ``(n_linedefs, 2)`` int array of vertex indices (v1, v2)
    :param two_sided: ``(n_linedefs,)`` bool array, True where a linedef has a back side (not a wall)
    :param things: every thing on the map, in TEXTMAP order
    """

    vertices: np.ndarray
    linedefs: np.ndarray
    two_sided: np.ndarray
    things: tuple[MapThing, ...]

    @property
    def spawn_spots(self) -> dict[int, tuple[float, float]]:
        """TID -> (x, y) of the map spots (type 9001) the dense setting spawns on (TIDs 10..26)."""
        spawn_tids = range(SPAWN_TID_START, SPAWN_TID_START + SPAWN_TID_COUNT)
        return {t.tid: (t.x, t.y) for t in self.things if t.type == MAP_SPOT_TYPE and t.tid in spawn_tids}

    @property
    def armour_position(self) -> tuple[float, float]:
        """(x, y) of the green armour (TID 22, type 2018), the goal."""
        for thing in self.things:
            if thing.tid == ARMOUR_TID and thing.type == ARMOUR_TYPE:
                return (thing.x, thing.y)
        raise WadFormatError(f"no armour (type {ARMOUR_TYPE}, TID {ARMOUR_TID}) on the map")


# One UDMF block: "name // optional comment { key = value; ... }".
_UDMF_BLOCK = re.compile(r"^\s*(\w+)\s*(?://[^\n]*)?\s*\{([^}]*)\}", re.MULTILINE)
_UDMF_FIELD = re.compile(r"(\w+)\s*=\s*(\"[^\"]*\"|[^;]+);")


def _udmf_value(raw: str) -> str | float | bool:
    raw = raw.strip()
    if raw.startswith('"'):
        return raw[1:-1]
    if raw in ("true", "false"):
        return raw == "true"
    return float(raw)


def read_map_geometry(wad_path: str | Path | None = None) -> MapGeometry:
    """Read vertices, linedefs and things from a WAD's UDMF ``TEXTMAP`` lump.

    All three MyWayHome settings share the shipped map, so the default is the shipped WAD.

    :param wad_path: WAD to read; ``None`` for the shipped ``my_way_home.wad``
    :raises WadFormatError: if the WAD has no parseable TEXTMAP lump
    """
    data = Path(wad_path if wad_path is not None else shipped_wad_path()).read_bytes()
    text = read_lump(data, "TEXTMAP").decode("utf-8", errors="replace")
    blocks: dict[str, list[dict[str, str | float | bool]]] = {}
    for match in _UDMF_BLOCK.finditer(text):
        fields = {key: _udmf_value(value) for key, value in _UDMF_FIELD.findall(match.group(2))}
        blocks.setdefault(match.group(1).lower(), []).append(fields)
    try:
        vertices = np.array([(v["x"], v["y"]) for v in blocks.get("vertex", [])], dtype=np.float64)
        linedefs = np.array([(ld["v1"], ld["v2"]) for ld in blocks.get("linedef", [])], dtype=np.int64)
        two_sided = np.array(["sideback" in ld for ld in blocks.get("linedef", [])], dtype=bool)
        things = tuple(
            MapThing(
                tid=int(t.get("id", 0)),
                type=int(t["type"]),
                x=float(t["x"]),
                y=float(t["y"]),
                angle=int(t.get("angle", 0)),
            )
            for t in blocks.get("thing", [])
        )
    except KeyError as error:
        raise WadFormatError(f"TEXTMAP block lacks the required field {error}") from error
    if len(vertices) == 0 or len(linedefs) == 0:
        raise WadFormatError("TEXTMAP lump has no vertices or no linedefs")
    if linedefs.min() < 0 or linedefs.max() >= len(vertices):
        raise WadFormatError("TEXTMAP linedef refers to a vertex that does not exist")
    return MapGeometry(vertices=vertices.reshape(-1, 2), linedefs=linedefs, two_sided=two_sided, things=things)
