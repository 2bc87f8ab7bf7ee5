"""Our modifiers on objects: adding or reusing the modifier (last in the stack), setting
its inputs from the model's parameters, telling whether it is current, showing its colour
attribute in the viewport, and removing it with everything it changed."""

from __future__ import annotations


import numpy as np

from ....core.models import Model
from ....core.node_plans import banded
from .. import nodes
from ...reading import versions
from .casters import Casters, Shadows, scene_casters, shadow_setup
from .groups import tree_version
from .modifier_tree import ATTRIBUTES, ensure_modifier_tree, modifier_key
from .ours import KEY_PROP, modifier_name, our_modifiers

ACTIVE_COLOR_PROP = "sm_active_color_before"  # on a mesh: its active colour attribute

def gouraud_domain(obj) -> str:
    """POINT where the mesh has one normal per vertex, else CORNER (as the numpy pass)."""
    return "POINT" if getattr(obj.data, "normals_domain", "CORNER") == "POINT" else "CORNER"

def view_mode(scene) -> tuple:
    """(mode, fixed position) for the scene's camera (see ``scene.scene_view``)."""
    from ...reading.scene import NO_CAMERA_VIEW

    if scene.camera is None:
        return "fixed", tuple(NO_CAMERA_VIEW.position)
    return ("orthographic" if scene.camera.data.type == "ORTHO" else "perspective"), \
        (0.0, 0.0, 10.0)

def stored_value(value):
    """An input's value as stored (ID property floats are float32): comparable."""
    if hasattr(value, "to_list"):
        value = value.to_list()
    elif hasattr(value, "__len__") and not isinstance(value, str):  # an RNA array (5.2+)
        value = tuple(value)
    if isinstance(value, (list, tuple)):
        return tuple(float(np.float32(v)) for v in value)
    if isinstance(value, float):
        return float(np.float32(value))
    return value

def set_inputs(modifier, model: Model, resolved: dict) -> bool:
    """The model's parameters into the modifier's inputs (the tree is left alone). Only
    values that differ are written, and the object is tagged only then (live mode calls
    this on every update: an unconditional tag would re-trigger it for ever). Returns
    whether anything changed."""
    items = {item.name: item for item in modifier.node_group.interface.items_tree
             if getattr(item, "in_out", None) == "INPUT"}
    changed = False
    for name, spec in model.inputs.items():
        item = items.get(name)
        if item is None:
            continue
        value = resolved[name]
        if spec.type == "color":
            value = (*(float(c) for c in value), 1.0)
        elif spec.type == "enum":
            value = spec.choices.index(value)
        elif spec.type == "bool":
            value = bool(value)
        elif spec.type == "int":  # an Integer socket's property takes ints only
            value = int(value)
        else:
            value = float(value)
        if stored_value(versions.modifier_input(modifier, item.identifier)) != stored_value(value):
            versions.set_modifier_input(modifier, item.identifier, value)
            changed = True
    if changed:  # an input set from Python may tag nothing: say the object changed
        modifier.id_data.update_tag()
    return changed

def attribute_domain(obj, frequency: str) -> str:
    return "FACE" if frequency == "flat" else gouraud_domain(obj)

def shadows_of(obj, light_objects, shadows, scene, casters) -> Shadows:
    if not any(o.data.use_shadow if shadows is None else shadows for o in light_objects):
        return Shadows()  # no depsgraph needed
    return shadow_setup(obj, light_objects, shadows,
                        casters if casters is not None else scene_casters(scene))

def is_current(obj, model: Model, frequency: str, light_objects, scene, shadows=None,
               casters: Casters | None = None, resolved: dict | None = None) -> bool:
    """True when ``obj``'s modifier tree is the one ``apply_to_object`` would use now (same
    model version, frequency, normal domain, lights and their kinds, camera kind, casting
    lights and shadow casters, and colour bands of the look ``resolved``: a band is a
    constant of the tree, None takes the defaults, every band off)."""
    model, bands = banded(model, resolved)
    found = our_modifiers(obj)
    if len(found) != 1 or found[0] != obj.modifiers[-1]:
        return False
    tree = found[0].node_group
    setup = shadows_of(obj, light_objects, shadows, scene, casters)
    key = modifier_key(model, frequency, attribute_domain(obj, frequency), light_objects,
                       *view_mode(scene), setup if setup.any else None, bands)
    return tree.get(KEY_PROP) == key and tree.get(nodes.VERSION_PROP) == tree_version(model, key)

def apply_to_object(obj, model: Model, frequency: str, resolved: dict, light_objects,
                    scene, shadows=None, casters: Casters | None = None):
    """Give ``obj`` our modifier (reusing one it has), last in its stack. shadows: the
    choice (None follows each light's Cast Shadow); casters: ``scene_casters`` (found
    here when not given; a caller doing many objects finds them once). Returns the
    modifier and its ``Shadows``. A colour band of ``resolved`` is a constant of the tree
    (``node_plans.banded``); the other parameters are the modifier's inputs."""
    built, bands = banded(model, resolved)
    domain = attribute_domain(obj, frequency)
    mode, position = view_mode(scene)
    setup = shadows_of(obj, light_objects, shadows, scene, casters)
    tree = ensure_modifier_tree(built, frequency, domain, light_objects, mode, position,
                                setup, bands)
    existing = our_modifiers(obj)
    modifier = existing[0] if existing else obj.modifiers.new(modifier_name(model, frequency),
                                                              "NODES")
    for extra in existing[1:]:
        obj.modifiers.remove(extra)
    modifier.name = modifier_name(model, frequency)
    if modifier.node_group is not tree:
        modifier.node_group = tree
    set_inputs(modifier, model, resolved)
    show_in_viewport(obj.data, ATTRIBUTES[frequency])
    index = list(obj.modifiers).index(modifier)
    if index != len(obj.modifiers) - 1:
        obj.modifiers.move(index, len(obj.modifiers) - 1)
    return modifier, setup

def show_in_viewport(mesh, name: str) -> None:
    """Make ``name`` the mesh's active colour attribute (Workbench and the viewport's
    Attribute colour show it; the name may exist only in the evaluated mesh). The name it
    had is kept on the mesh for ``remove_from_object``."""
    colors = mesh.color_attributes
    if mesh.get(ACTIVE_COLOR_PROP) is None:
        mesh[ACTIVE_COLOR_PROP] = colors.active_color_name or ""
    if colors.active_color_name != name:
        colors.active_color_name = name

def remove_from_object(obj) -> int:
    """Remove our modifiers from ``obj`` and give its mesh back its active colour
    attribute; the trees nothing uses go with ``applying._remove_unused``."""
    found = our_modifiers(obj) if hasattr(obj, "modifiers") else []
    for modifier in found:
        obj.modifiers.remove(modifier)
    mesh = getattr(obj, "data", None)
    if found and mesh is not None and mesh.get(ACTIVE_COLOR_PROP) is not None:
        mesh.color_attributes.active_color_name = mesh[ACTIVE_COLOR_PROP]
        del mesh[ACTIVE_COLOR_PROP]
    return len(found)
