"""Live mode: when a light, the camera, a mesh or a parameter changes, update the objects
that show flat or Gouraud colours, and only those.

Objects with our Geometry Nodes modifier (``geometry_nodes``, what Apply builds) follow
lights, the camera, the mesh and its transform by themselves, without Python; here a
changed parameter only sets the modifier's inputs, and what Geometry Nodes cannot follow
alone (a light added, deleted, hidden, switched off or retyped, another model or frequency,
the mesh's normals changing between per-vertex and split, the camera turning orthographic)
applies the model again (``applying.refresh_live``). Objects that show colours the numpy
pass stored (baked, or applied with ``backend="software"``) are re-shaded by it.

``depsgraph_update_post`` collects what changed; a timer (``THROTTLE`` seconds) then runs
one pass over the affected objects, so dragging a light re-shades at most ~10 times a
second instead of on every mouse move. The pass's own cache skips objects whose inputs did
not change. Nothing runs while a render is going on, and the pending work is dropped on
file load, undo and redo (the objects it named may be gone). The handlers are
``@persistent`` and removed on unregister.

In the bpy module there is no event loop to fire timers: call ``flush()`` to run what is
pending (the tests do).
"""

from __future__ import annotations

import time

import bpy
from bpy.app.handlers import persistent

from . import library, preferences, properties
from ..reading import app_handlers, colour_bands, handlers
from ..backends import applying

THROTTLE = 0.1  # seconds between live passes

_state = {"pending": set(), "everything": False, "rendering": False, "timer": False,
          "last_seconds": 0.0, "last_report": None, "last_geometry_nodes": None,
          "bands": {}, "last_errors": []}


def vertex_limit() -> int:
    return preferences.live_vertex_limit()


def live_objects(scene):
    """Meshes that show a software pass (they carry its color attribute) and are light
    enough for live updates, with the frequency each shows."""
    from ..backends import geometry_nodes

    limit = vertex_limit()
    shown = []
    for obj in scene.objects:
        if obj.type != "MESH" or obj.data.library is not None \
                or geometry_nodes.our_modifiers(obj):
            continue
        frequency = properties.effective(obj, scene).frequency
        if frequency not in properties.SOFTWARE_FREQUENCIES:
            continue
        if f"sm_{frequency}" not in obj.data.attributes or len(obj.data.vertices) > limit:
            continue
        shown.append(obj)
    return shown


def band_edits(scene) -> bool:
    """Whether a band node of ours (``properties.BAND_PROP``) changed since the last look,
    and each changed band's interpolation setting brought in step with its node. The band
    node groups are used by no material, so the depsgraph does not list them among its
    updates (measured on 4.5 and 5.3: an edit still sends depsgraph_update_post, with no
    update of the tree): the handler compares each band's digest instead (a few
    microseconds a band)."""
    seen, changed = _state["bands"], []
    for tree in bpy.data.node_groups:
        name = tree.get(properties.BAND_PROP)
        node = colour_bands.band_node(tree, name) if isinstance(name, str) else None
        if node is None:
            continue
        digest = colour_bands.digest(node.color_ramp)
        key = tree.as_pointer()
        if key in seen and seen[key] != digest:
            changed.append(tree)
        seen[key] = digest
    if changed:
        owners = [scene, *(o for o in scene.objects
                           if getattr(getattr(o, "sm_settings", None), "override", False))]
        for owner in owners:
            for model in library.registry():
                group = getattr(owner.sm_settings, properties.params_attr(model.id), None)
                for band in (n for n, spec in model.inputs.items() if spec.type == "colorband"):
                    if group is not None and getattr(group, band) in changed:
                        properties.sync_band_interpolation(group, band)
                        if isinstance(owner, bpy.types.Object):
                            _state["pending"].add(owner.name)
                        else:
                            _state["everything"] = True
    return bool(changed)


@persistent
def _on_depsgraph_update(scene, depsgraph):
    if _state["rendering"] or handlers.is_ignoring():
        return  # during a render, or the pass's own color writes
    band_edits(scene)  # (also keeps the interpolation settings in step when not live)
    if not getattr(scene.sm_settings, "live", False):
        _state["pending"], _state["everything"] = set(), False
        return
    for update in depsgraph.updates:
        data = update.id.original if hasattr(update.id, "original") else update.id
        if isinstance(data, bpy.types.Object):
            if data.type in ("LIGHT", "CAMERA"):
                _state["everything"] = True
            elif data.type == "MESH":
                _state["pending"].add(data.name)
        elif isinstance(data, (bpy.types.Light, bpy.types.Camera, bpy.types.Scene)):
            _state["everything"] = True  # light power or color, the settings, the camera
        elif isinstance(data, bpy.types.Mesh):
            _state["pending"].update(o.name for o in scene.objects if o.data == data)
    _schedule()


def _schedule():
    if (_state["pending"] or _state["everything"]) and not _state["timer"]:
        _state["timer"] = True
        bpy.app.timers.register(_on_timer, first_interval=THROTTLE)


def settings_changed(group, _context=None):
    """The ``update`` of every generated setting (a model parameter, the model, the
    frequency): setting a property from Python tags no depsgraph update, so the settings
    say themselves what changed. An object's own settings re-shade that object; the
    scene's re-shade every live object (those with their own settings are skipped by the
    pass's cache, their inputs unchanged)."""
    owner = getattr(group, "id_data", None)
    if isinstance(owner, bpy.types.Object):
        _state["pending"].add(owner.name)
    elif isinstance(owner, bpy.types.Scene):
        if not getattr(owner.sm_settings, "live", False):
            return
        _state["everything"] = True
    else:
        return
    _schedule()


def _on_timer():
    _state["timer"] = False
    flush()
    return None  # do not repeat


def flush(scene=None):
    """Run the pending live pass now. Returns its ShadeReports (one per model group)."""
    from ..backends import software_pass

    scene = scene or bpy.context.scene
    pending, everything = _state["pending"], _state["everything"]
    _state["pending"], _state["everything"] = set(), False
    if _state["rendering"] or not scene.sm_settings.live or not (pending or everything):
        return []
    targets = [o for o in live_objects(scene) if everything or o.name in pending]
    started = time.perf_counter()
    reports = []
    _state["last_errors"] = []
    for model, frequency, params, objs in _settings_groups(targets, scene):
        reports.append(software_pass.shade(objs, model, frequency, params=params, scene=scene,
                                           shadows=properties.shadows_choice(scene)))
    _state["last_geometry_nodes"] = _refresh_geometry_nodes(scene, pending, everything)
    _state["last_seconds"] = time.perf_counter() - started
    _state["last_report"] = reports
    return reports


def _settings_groups(targets, scene) -> list:
    """``properties.settings_groups``; a setting the model refuses (a band's ColorRamp in
    HSV mode) is one line, remembered in ``last_errors``, and nothing is re-shaded."""
    try:
        return properties.settings_groups(targets, scene)
    except ValueError as exc:
        _state["last_errors"].append(str(exc))
        print(f"Shading Models: live: {exc}")
        return []


def geometry_nodes_objects(scene):
    """Meshes showing our Geometry Nodes modifier, with a flat or Gouraud setting."""
    from ..backends import geometry_nodes

    return [o for o in scene.objects if o.type == "MESH" and o.data.library is None
            and geometry_nodes.our_modifiers(o)
            and properties.effective(o, scene).frequency in properties.SOFTWARE_FREQUENCIES]


def _refresh_geometry_nodes(scene, pending, everything) -> dict:
    """Inputs set / objects re-applied, summed over the settings groups."""

    total = {"inputs": 0, "rebuilt": 0}
    targets = [o for o in geometry_nodes_objects(scene) if everything or o.name in pending]
    for model, frequency, params, objs in _settings_groups(targets, scene):
        try:
            done = applying.refresh_live(objs, model, frequency, params, scene=scene,
                                          shadows=properties.shadows_choice(scene))
        except ValueError as exc:  # a ramp look the modifier cannot carry: one line
            _state["last_errors"].append(str(exc))
            print(f"Shading Models: live: {exc}")
            continue
        for key in total:
            total[key] += done[key]
    return total


def _reset(*_args):
    _state["pending"], _state["everything"] = set(), False
    _state["bands"] = {}  # (pointers of another file, or of the state before an undo)


@persistent
def _on_load(*_args):
    _reset()
    prefs = preferences.current()
    for scene in bpy.data.scenes:  # scenes new to the add-on start from the preferences
        settings = scene.sm_settings
        if not settings.initialized and prefs is not None:
            if prefs.default_model in library.registry():
                settings.model = prefs.default_model
            settings.frequency = prefs.default_frequency
            settings.live = prefs.live_by_default
            settings.initialized = True


@persistent
def _on_render_pre(*_args):
    _state["rendering"] = True


@persistent
def _on_render_post(*_args):
    _state["rendering"] = False


@persistent
def _on_undo_redo(*_args):
    _reset()


HANDLERS = (
    ("depsgraph_update_post", _on_depsgraph_update),
    ("load_post", _on_load),
    ("render_pre", _on_render_pre),
    ("render_post", _on_render_post),
    ("render_cancel", _on_render_post),
    ("undo_post", _on_undo_redo),
    ("redo_post", _on_undo_redo),
)


def register():
    for name, handler in HANDLERS:
        app_handlers.add(name, handler)
    if settings_changed not in properties.SETTINGS_LISTENERS:
        properties.SETTINGS_LISTENERS.append(settings_changed)


def unregister():
    for name, handler in HANDLERS:
        app_handlers.remove(name, handler)
    if settings_changed in properties.SETTINGS_LISTENERS:
        properties.SETTINGS_LISTENERS.remove(settings_changed)
    if bpy.app.timers.is_registered(_on_timer):
        bpy.app.timers.unregister(_on_timer)
    _state["timer"] = False
    _reset()
