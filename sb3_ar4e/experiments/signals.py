"""Signals while training: SIGTERM ends a run like Ctrl-C, and neither may cut a checkpoint write in half."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

HELD_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def sigterm_as_interrupt() -> Iterator[None]:
    """Treat SIGTERM (``kill``, job schedulers, ``timeout``) like Ctrl-C while training: checkpoint, close the
    engines (a killed trainer would leave its ViZDoom processes running), exit 130."""

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def interrupts_held() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends, then deliver them to the handlers they had.

    A ``KeyboardInterrupt`` raised inside ``torch.save`` leaves its zip writer half-way and turns into a
    ``RuntimeError``, so the run would end without its checkpoint. Outside the main thread (where Python
    cannot set handlers) the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    previous = {signum: signal.signal(signum, lambda signum, frame: pending.append(signum)) for signum in HELD_SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        for signum in dict.fromkeys(pending):  # each held signal once, in the order it came
            signal.raise_signal(signum)


@contextlib.contextmanager
def handlers_restored() -> Iterator[None]:
    """Put SIGINT's and SIGTERM's handlers back as they were after the block: Ray Tune's ``fit`` installs its
    own and leaves them, so a later Ctrl-C would only "end the Tune run" that already ended."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {signum: signal.getsignal(signum) for signum in HELD_SIGNALS}
    try:
        yield
    finally:
        for signum, handler in previous.items():
            if handler is not None:  # None: set outside Python; nothing to put back
                signal.signal(signum, handler)
