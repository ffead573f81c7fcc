"""Per-user cache of generated WADs: patched MyWayHome WADs and the mazes of :mod:`sb3_ar4e.envs.maze`.

Each is a pure function of its inputs (shipped WAD and spawn range; maze size and seed), so it is
rebuilt in memory (tens of KB, microseconds) on every call and compared with the cached copy by
SHA-256: a stale, truncated or hand-edited copy is replaced. Writes go to a temporary file in the
cache directory and are moved into place with :func:`os.replace`, which is atomic, so eight envs
starting at once each see either no file or a complete one.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from sb3_ar4e.atomic import write_atomic
from sb3_ar4e.envs.wad import patch_spawn_range, shipped_wad_path

CACHE_ENV_VAR = "SB3_AR4E_CACHE"


def default_cache_dir() -> Path:
    """The cache directory: ``$SB3_AR4E_CACHE``, else ``$XDG_CACHE_HOME/sb3_ar4e``, else ``~/.cache/sb3_ar4e``."""
    override = os.environ.get(CACHE_ENV_VAR)
    if override:
        return Path(override).expanduser()
    xdg_cache = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg_cache).expanduser() if xdg_cache else Path.home() / ".cache"
    return base / "sb3_ar4e"


def _sha256_of_file(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def patched_wad_path(
    start_id: int,
    n_points: int,
    source_wad: str | Path | None = None,
    cache_dir: str | Path | None = None,
) -> Path:
    """Path of a cached copy of the shipped WAD that spawns on TIDs ``start_id .. start_id+n_points-1``.

    :param start_id: first map spot TID (``map_point_start_id``; 10 for sparse, 15 for very sparse)
    :param n_points: number of consecutive TIDs to draw from (``map_points``; 1 for both sparse settings)
    :param source_wad: WAD to patch; ``None`` for the one shipped with ``vizdoom``
    :param cache_dir: where to keep the copy; ``None`` for :func:`default_cache_dir`
    :raises WadFormatError: if the source WAD is not shaped like the shipped ``my_way_home.wad``
    :raises OSError: if the cache directory cannot be written (set ``SB3_AR4E_CACHE`` elsewhere)
    """
    source = Path(source_wad) if source_wad is not None else shipped_wad_path()
    patched = patch_spawn_range(source.read_bytes(), start_id, n_points)
    return cached_wad(f"my_way_home_spawn{start_id}x{n_points}", patched, cache_dir, "patched MyWayHome WAD")


def cached_wad(stem: str, data: bytes, cache_dir: str | Path | None = None, what: str = "WAD") -> Path:
    """Path of a cached file ``<stem>_<digest>.wad`` holding ``data``, written (atomically) if missing or stale.

    :param stem: file name before the digest, e.g. ``"maze_3x3_seed0"``
    :param data: the whole WAD
    :param cache_dir: where to keep the copy; ``None`` for :func:`default_cache_dir`
    :param what: what the file is, for the error message
    :raises OSError: if the cache directory cannot be written (set ``SB3_AR4E_CACHE`` elsewhere)
    """
    digest = hashlib.sha256(data).hexdigest()
    directory = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    # The digest in the name keeps copies made from different vizdoom releases (or generator versions) apart.
    target = directory / f"{stem}_{digest[:16]}.wad"
    if _sha256_of_file(target) == digest:
        return target
    try:
        directory.mkdir(parents=True, exist_ok=True)
        write_atomic(target, data)
    except OSError as error:
        raise OSError(
            f"cannot write the {what} to {directory} ({error}); "
            f"point the {CACHE_ENV_VAR} environment variable at a writable directory"
        ) from error
    return target
