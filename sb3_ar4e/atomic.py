"""Files written through a temporary file and a rename, so a reader (or a resumed run) never sees half of one."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO


@contextmanager
def atomic_open(path: str | os.PathLike, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file beside ``path``; on success flush it to disk and rename it over ``path``,
    on an error remove it (the old ``path``, if any, stays as it was).

    :param path: destination
    :param mode: "w" for text or "wb" for bytes
    :return: the open temporary file
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}-", suffix=".tmp")
    try:
        os.chmod(tmp, 0o644)  # mkstemp makes it private; results and caches are for every reader
        with os.fdopen(fd, mode) as file:
            yield file
            file.flush()
            os.fsync(file.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_atomic(path: str | os.PathLike, content: str | bytes) -> None:
    """Write a whole file atomically.

    :param path: destination
    :param content: text or bytes
    """
    with atomic_open(path, "wb" if isinstance(content, bytes) else "w") as file:
        file.write(content)
