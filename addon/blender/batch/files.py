"""Opening and saving .blend files for the command line's jobs (the command line checks the
paths and turns ``Failed`` into its one-line message, exit 1)."""

from __future__ import annotations

from pathlib import Path

import bpy

from ...core import interrupts
from ...core.console import captured_output
from ...core.imageio import staged


class Failed(RuntimeError):
    """A job's step Blender could not do (read or save a file, the pass refused its input):
    the message is the line for the user."""


def current_path() -> Path | None:
    """The file Blender has open (``blender -b FILE ...``, or the last one opened), or None."""
    return Path(bpy.data.filepath) if bpy.data.filepath else None


def current_scene():
    return bpy.context.scene


def open_file(path) -> object:
    """Open the .blend ``path`` (an existing file) in place of the open one; its scene."""
    path = Path(path)
    try:
        with interrupts.deferred(), captured_output():  # Blender's "Read blend:" lines
            bpy.ops.wm.open_mainfile(filepath=str(path.resolve()), load_ui=False)
    except RuntimeError as exc:
        reason = str(exc).strip().splitlines()
        reason = reason[-1] if reason else "not a .blend file Blender can read"
        raise Failed(f"cannot open {path}: {reason.removeprefix('Error: ')}") from None
    return bpy.context.scene


def save_copy(target) -> None:
    """Save the open file, compressed, to ``target`` under a temporary name first (a
    failure leaves nothing); the open file keeps its own path (``copy=True``)."""
    target = Path(target)
    interrupts.check()
    try:
        with staged(target) as inner, interrupts.deferred(), captured_output():  # "Saved:"
            bpy.ops.wm.save_as_mainfile(filepath=str(inner), copy=True, compress=True)
    except (OSError, RuntimeError) as exc:
        raise Failed(f"cannot save {target}: {exc}") from None
