"""Ctrl+C for the command line, also while Blender renders.

Python raises KeyboardInterrupt where the signal lands. Inside a render that is Cycles'
own Python callback, where Blender prints the exception and ends the render early; the
operator then returns as if it had finished, with a partial image. Inside Blender's file
loading it leaves Blender half-initialised (seen: a crash at exit). So the handler also
records the interrupt, ``deferred()`` keeps it from being raised inside such calls, and
``check()`` raises it at the next safe point (after a render or a load, before a file is
moved into place), where the staged writes leave nothing behind.
"""

from __future__ import annotations

import contextlib
import signal
import threading

_state = {"requested": False, "deferring": 0}


def _handler(_signum, _frame):
    _state["requested"] = True
    if not _state["deferring"]:
        raise KeyboardInterrupt


@contextlib.contextmanager
def deferred():
    """Ctrl+C inside the block is only recorded; it is raised when the block ends."""
    _state["deferring"] += 1
    try:
        yield
    finally:
        _state["deferring"] -= 1
    check()


def requested() -> bool:
    return _state["requested"]


def check() -> None:
    """Raise KeyboardInterrupt if Ctrl+C was pressed, even if something swallowed it."""
    if _state["requested"]:
        raise KeyboardInterrupt


@contextlib.contextmanager
def handled():
    """Install the handler for the duration (main thread only; elsewhere a no-op), unless
    SIGINT is ignored (a background job started by a non-interactive shell)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous == signal.SIG_IGN:
        yield
        return
    _state["requested"] = False
    signal.signal(signal.SIGINT, _handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        _state["requested"] = False
