"""WAD parsing, spawn-range patching, the patched-WAD cache and the map geometry."""

from __future__ import annotations

import hashlib
import struct
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from sb3_ar4e.envs import wad
from sb3_ar4e.envs.wad import (
    ARMOUR_POSITION,
    SPARSE_SPAWN_POSITION,
    VERY_SPARSE_SPAWN_POSITION,
    WadFormatError,
    patch_spawn_range,
    read_lump_directory,
    read_map_geometry,
    read_spawn_range,
    shipped_wad_path,
)
from sb3_ar4e.envs.wad_cache import CACHE_ENV_VAR, default_cache_dir, patched_wad_path


@pytest.fixture(scope="module")
def shipped_bytes() -> bytes:
    return shipped_wad_path().read_bytes()


def _mini_offset(data: bytes) -> int:
    """File offset of the MINI values, found independently of the module: by the chunk id."""
    behavior = next(lump for lump in read_lump_directory(data) if lump.name == "BEHAVIOR")
    chunk = data.index(b"MINI\x14\x00\x00\x00", behavior.offset)
    return chunk + 8 + 4  # chunk header, first variable index


def test_lump_directory_of_shipped_wad(shipped_bytes: bytes) -> None:
    names = [lump.name for lump in read_lump_directory(shipped_bytes)]
    assert names[0] == "MAP01"
    assert {"TEXTMAP", "BEHAVIOR", "ENDMAP"} <= set(names)


def test_shipped_spawn_range_is_ten_to_twenty_six(shipped_bytes: bytes) -> None:
    assert read_spawn_range(shipped_bytes) == (10, 17)


@pytest.mark.parametrize("spawn_range", [(10, 1), (15, 1), (26, 1)])
def test_patch_changes_only_the_two_mini_values(shipped_bytes: bytes, spawn_range: tuple[int, int]) -> None:
    patched = patch_spawn_range(shipped_bytes, *spawn_range)
    assert len(patched) == len(shipped_bytes)
    assert read_spawn_range(patched) == spawn_range
    offset = _mini_offset(shipped_bytes)
    assert struct.unpack_from("<4i", patched, offset) == (0x05200000, 22, *spawn_range)
    differing = [i for i, (a, b) in enumerate(zip(shipped_bytes, patched, strict=True)) if a != b]
    assert all(offset + 8 <= i < offset + 16 for i in differing)


def test_patch_refuses_wad_with_other_mini_values(shipped_bytes: bytes) -> None:
    corrupted = bytearray(shipped_bytes)
    struct.pack_into("<i", corrupted, _mini_offset(shipped_bytes) + 4, 99)  # armour_tid 22 -> 99
    with pytest.raises(WadFormatError, match="armour_tid"):
        patch_spawn_range(bytes(corrupted), 10, 1)
    already_patched = patch_spawn_range(shipped_bytes, 10, 1)
    with pytest.raises(WadFormatError, match="spawn range"):
        patch_spawn_range(already_patched, 15, 1)


def test_patch_rejects_empty_spawn_range(shipped_bytes: bytes) -> None:
    with pytest.raises(ValueError, match="n_points"):
        patch_spawn_range(shipped_bytes, 10, 0)


@pytest.mark.parametrize(
    "corrupt, message",
    [
        (lambda data: b"JUNK" + data[4:], "magic"),
        (lambda data: data[:8], "too short"),
        (lambda data: data[: len(data) // 2], "does not fit|outside"),
        (lambda data: data.replace(b"BEHAVIOR", b"BEHAVIOX"), "BEHAVIOR"),
        (lambda data: data.replace(b"ACSe", b"ACSx"), "enhanced ACS"),
        (lambda data: data.replace(b"MINI", b"MOOO"), "MINI"),
    ],
)
def test_malformed_wad_fails_clearly(shipped_bytes: bytes, corrupt, message: str) -> None:
    with pytest.raises(WadFormatError, match=message):
        patch_spawn_range(corrupt(shipped_bytes), 10, 1)


def test_cached_copy_is_written_once_and_has_the_patched_content(tmp_path: Path, shipped_bytes: bytes) -> None:
    path = patched_wad_path(15, 1, cache_dir=tmp_path)
    assert path.parent == tmp_path
    assert path.read_bytes() == patch_spawn_range(shipped_bytes, 15, 1)
    first_inode = path.stat().st_ino
    assert patched_wad_path(15, 1, cache_dir=tmp_path) == path
    assert path.stat().st_ino == first_inode  # a valid copy is reused, not rewritten
    assert list(tmp_path.glob("*.tmp")) == []


@pytest.mark.parametrize("damage", [lambda data: data[:100], lambda data: data[:-1] + b"\xff"])
def test_truncated_or_altered_cache_is_rebuilt(tmp_path: Path, shipped_bytes: bytes, damage) -> None:
    path = patched_wad_path(10, 1, cache_dir=tmp_path)
    expected = path.read_bytes()
    path.write_bytes(damage(expected))
    assert patched_wad_path(10, 1, cache_dir=tmp_path) == path
    assert hashlib.sha256(path.read_bytes()).digest() == hashlib.sha256(expected).digest()


def test_concurrent_builds_all_see_a_complete_copy(tmp_path: Path, shipped_bytes: bytes) -> None:
    expected = patch_spawn_range(shipped_bytes, 15, 1)
    with ThreadPoolExecutor(max_workers=8) as pool:
        paths = list(pool.map(lambda _: patched_wad_path(15, 1, cache_dir=tmp_path), range(16)))
    assert len(set(paths)) == 1
    assert paths[0].read_bytes() == expected
    assert sorted(p.name for p in tmp_path.iterdir()) == [paths[0].name]


def test_cache_dir_follows_environment(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv(CACHE_ENV_VAR, str(tmp_path / "override"))
    assert default_cache_dir() == tmp_path / "override"
    monkeypatch.delenv(CACHE_ENV_VAR)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert default_cache_dir() == tmp_path / "xdg" / "sb3_ar4e"
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert default_cache_dir() == Path.home() / ".cache" / "sb3_ar4e"


def test_unwritable_cache_names_the_env_var(tmp_path: Path) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    with pytest.raises(OSError, match=CACHE_ENV_VAR):
        patched_wad_path(10, 1, cache_dir=blocker / "cache")


def test_map_geometry_of_shipped_map() -> None:
    geometry = read_map_geometry()
    assert geometry.vertices.ndim == 2 and geometry.vertices.shape[1] == 2
    assert geometry.linedefs.shape == (len(geometry.two_sided), 2)
    assert geometry.linedefs.min() >= 0 and geometry.linedefs.max() < len(geometry.vertices)
    assert 0 < geometry.two_sided.sum() < len(geometry.two_sided)  # walls and room openings
    spots = geometry.spawn_spots
    assert sorted(spots) == list(range(10, 27))
    np.testing.assert_allclose(spots[wad.SPARSE_SPAWN_TID], SPARSE_SPAWN_POSITION)
    np.testing.assert_allclose(spots[wad.VERY_SPARSE_SPAWN_TID], VERY_SPARSE_SPAWN_POSITION)
    # TID 22 is both a map spot and the armour; the armour is the type-2018 thing.
    assert geometry.armour_position == ARMOUR_POSITION
    assert spots[22] != ARMOUR_POSITION
    # Every spot lies inside the bounding box of the floor plan.
    low, high = geometry.vertices.min(axis=0), geometry.vertices.max(axis=0)
    assert all((low <= np.array(p)).all() and (np.array(p) <= high).all() for p in spots.values())


def test_map_geometry_of_patched_wad_is_the_same_map(tmp_path: Path) -> None:
    shipped = read_map_geometry()
    patched = read_map_geometry(patched_wad_path(15, 1, cache_dir=tmp_path))
    np.testing.assert_array_equal(shipped.vertices, patched.vertices)
    assert shipped.things == patched.things


def test_map_geometry_without_textmap_fails(tmp_path: Path, shipped_bytes: bytes) -> None:
    broken = tmp_path / "broken.wad"
    broken.write_bytes(shipped_bytes.replace(b"TEXTMAP", b"TEXTMAX"))
    with pytest.raises(WadFormatError, match="TEXTMAP"):
        read_map_geometry(broken)
