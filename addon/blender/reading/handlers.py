"""Depsgraph bookkeeping for the software pass's cache.

Blender already knows what changed: after every evaluation ``depsgraph_update_post`` lists
the updated IDs with ``is_updated_geometry``. This module keeps one counter per original ID
(objects and meshes), bumped on each geometry update, so the pass can tell that a mesh is
unchanged without hashing its positions. Transforms, lights, the camera and parameters are
compared by value by the pass itself (a render can consume a transform update before the
view layer's depsgraph reports it; see docs/blender-notes.md).

``epoch`` changes whenever the counters stop being trustworthy (handlers installed anew, a
file loaded, a frame changed): cache entries from another epoch are never reused.
"""

from __future__ import annotations

import contextlib

import bpy
from bpy.app.handlers import persistent

from . import app_handlers

_geometry_versions: dict[int, int] = {}
_state = {"epoch": 0, "ignoring": 0}


def geometry_version(id_data) -> int:
    """How many geometry updates the depsgraph has reported for this original ID."""
    return _geometry_versions.get(id_data.as_pointer(), 0)


def geometry_versions_of(object_pointer: int, mesh_pointer: int) -> tuple:
    """The geometry versions of an object and its mesh by their ``as_pointer()``s (for the
    pass's check, which has them already): one call per object."""
    versions = _geometry_versions
    return versions.get(object_pointer, 0), versions.get(mesh_pointer, 0)


def epoch() -> int:
    return _state["epoch"]


def installed() -> bool:
    return _on_depsgraph_update in bpy.app.handlers.depsgraph_update_post


@contextlib.contextmanager
def ignoring():
    """Updates reported inside this block are the pass's own writes: not counted."""
    _state["ignoring"] += 1
    try:
        yield
    finally:
        _state["ignoring"] -= 1


def is_ignoring() -> bool:
    """True while the pass flushes its own writes (other handlers should skip them too)."""
    return _state["ignoring"] > 0


def _invalidate_all():
    _geometry_versions.clear()
    _state["epoch"] += 1


@persistent
def _on_depsgraph_update(_scene, depsgraph):
    if _state["ignoring"]:
        return
    for update in depsgraph.updates:
        if update.is_updated_geometry:
            original = update.id.original
            key = original.as_pointer()
            _geometry_versions[key] = _geometry_versions.get(key, 0) + 1


@persistent
def _on_invalidating_event(*_args):
    _invalidate_all()


_HANDLERS = (
    ("depsgraph_update_post", _on_depsgraph_update),
    ("load_post", _on_invalidating_event),
    ("frame_change_post", _on_invalidating_event),
    ("undo_post", _on_invalidating_event),
    ("redo_post", _on_invalidating_event),
)


def ensure_installed():
    """Install the handlers if they are not (the API works without the add-on registered)."""
    if not installed():
        register()


def register():
    unregister()
    for name, function in _HANDLERS:
        app_handlers.add(name, function)
    _invalidate_all()


def unregister():
    for name, function in _HANDLERS:
        app_handlers.remove(name, function)
    _invalidate_all()
