"""Fixtures for the rl-zoo3 tests: the zoo's commands run as subprocesses, as a user runs them, each in a
folder of its own; a process's engines end with it."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

pytest.importorskip("rl_zoo3", reason="the zoo extra: pip install 'sb3-ar4e[zoo]'")


@pytest.fixture
def run_zoo(tmp_path: Path) -> Callable[..., subprocess.CompletedProcess]:
    """Run ``python -m sb3_ar4e.zoo <arguments>`` in ``tmp_path``; returns the finished process."""

    def run(*arguments: str, module: str = "sb3_ar4e.zoo") -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, "-m", module, *arguments], cwd=tmp_path, capture_output=True, text=True, timeout=240
        )

    return run
