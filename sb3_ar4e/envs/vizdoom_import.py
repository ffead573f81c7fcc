"""Import ``vizdoom`` lazily, so that ``import sb3_ar4e`` works without it and a missing or broken
install fails with an error that says how to fix it."""

from __future__ import annotations

from types import ModuleType

_INSTALL_HINT = "install it with `pip install vizdoom` (the MyWayHome envs need the ViZDoom engine)"


def import_vizdoom() -> ModuleType:
    """Return the ``vizdoom`` module.

    :raises ImportError: naming ``pip install vizdoom`` if the package is missing or fails to load
    """
    try:
        import vizdoom
    except ImportError as error:
        raise ImportError(f"Could not import vizdoom ({error}); {_INSTALL_HINT}") from error
    except Exception as error:  # a broken binary wheel can fail with OSError and the like
        raise ImportError(f"vizdoom is installed but failed to load ({error!r}); {_INSTALL_HINT}") from error
    if not hasattr(vizdoom, "DoomGame") or not hasattr(vizdoom, "scenarios_path"):
        raise ImportError(f"the imported vizdoom module ({vizdoom!r}) has no DoomGame; {_INSTALL_HINT}")
    return vizdoom
