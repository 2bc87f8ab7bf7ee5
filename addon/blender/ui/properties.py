"""Settings: one PropertyGroup per owner. ``Object.sm_settings`` (the object's model and
parameters, used when ``override`` is on) and ``Scene.sm_settings`` (the defaults).

Each model's parameters are a PropertyGroup generated from its file's inputs (names,
defaults, ranges and descriptions), so a new model file gets its UI with no code.
"""

from __future__ import annotations

import math

import bpy

from ...core import frequencies
from ..reading import colour_bands
from . import library

_DESCRIPTIONS = {
    frequencies.GOURAUD: "One color per vertex, interpolated (Gouraud 1971), computed live by a "
                         "Geometry Nodes modifier",
    frequencies.FLAT: "One color per face, from its true normal at its centroid, computed live "
                      "by a Geometry Nodes modifier",
    frequencies.PHONG: "Node group: the model evaluated at every pixel with the smooth normal",
    frequencies.FLAT_NORMAL: "Node group: evaluated at every pixel with the face's true (flat) "
                             "normal",
}
#: The panel's frequency choices (Blender enum items), Gouraud first.
FREQUENCY_ITEMS = tuple((f, frequencies.LABELS[f], _DESCRIPTIONS[f]) for f in
                    (frequencies.GOURAUD, frequencies.FLAT, frequencies.PHONG, frequencies.FLAT_NORMAL))
SOFTWARE_FREQUENCIES = frequencies.SOFTWARE

_classes: list = []


def params_attr(model_id: str) -> str:
    return f"params_{model_id}"


def _float_limits(spec) -> dict:
    limits = {}
    if math.isfinite(spec.min):
        limits["min"] = spec.min
    if math.isfinite(spec.max):
        limits["max"] = spec.max
    if spec.soft_max is not None:
        limits["soft_max"] = float(spec.soft_max)
    return limits


#: Called with (settings group, context) when any setting changes: live mode listens
#: (``live.register``) and re-shades what the change affects.
SETTINGS_LISTENERS: list = []


def _changed(group, context):
    """Every setting's update: tell the listeners."""
    for listener in list(SETTINGS_LISTENERS):
        listener(group, context)


def settings_groups(objects, scene):
    """Objects grouped by the (model, frequency, parameters) their settings ask for."""
    groups: dict = {}
    for obj in objects:
        settings = effective(obj, scene)
        model = library.registry().models.get(settings.model)
        if model is None:
            continue
        params = params_of(settings, model)
        key = (model.id, settings.frequency, tuple(sorted(params.items())))
        groups.setdefault(key, (model, settings.frequency, params, []))[3].append(obj)
    return list(groups.values())


_UPDATE = {"update": _changed}


# --------------------------------------------------------------------------------------
# Colour bands: a band is not a Blender property type, so its setting is a pointer to a
# node group of ours (BAND_PROP) holding one ColorRamp node named after the input: the
# panel's widget edits that node, the file saves it (the pointer is its user), undo
# restores it with everything else, and ``params_of`` reads the band and its
# interpolation from it (``reading.colour_bands``). Until the node is made (switching the
# band on, or ``set_band``) the setting is the model's default band.
# --------------------------------------------------------------------------------------

#: On a band's node group: the input it holds.
BAND_PROP = "sm_band"


def band_node(group, name: str):
    """The ColorRamp node holding band ``name`` of a params group, or None (not made yet)."""
    return colour_bands.band_node(getattr(group, name, None), name)


def _band_model(group):
    return library.registry().models.get(getattr(group, "sm_model_id", ""))


def ensure_band(group, name: str):
    """The band's ColorRamp node, made (with the model's default band and the group's
    interpolation) when there is none. Writes ID data: not from a panel's draw()."""
    node = band_node(group, name)
    if node is not None:
        return node
    tree = getattr(group, name)
    if tree is None:
        owner = group.id_data
        tree = bpy.data.node_groups.new(f".SM Band {owner.name} {name}", "ShaderNodeTree")
        tree[BAND_PROP] = name
        setattr(group, name, tree)
    node = tree.nodes.new(colour_bands.NODE_IDNAME)
    node.name = node.label = name
    model = _band_model(group)
    spec = model.inputs[name] if model is not None else None
    interpolation = colour_bands.interpolation_input(model, name) if model else None
    if spec is not None:
        colour_bands.write(node.color_ramp, spec.default,
                           getattr(group, interpolation) if interpolation else None)
    return node


def set_band(group, name: str, band, interpolation: str | None = None) -> None:
    """Store ``band`` (canonical: validated by the caller) and, when given, its
    interpolation choice in the group's band node (made if needed); the model's
    interpolation setting follows."""
    node = ensure_band(group, name)
    colour_bands.write(node.color_ramp, band, interpolation)
    model = _band_model(group)
    setting = colour_bands.interpolation_input(model, name) if model else None
    if setting and interpolation and getattr(group, setting) != interpolation:
        setattr(group, setting, interpolation)


def sync_band_interpolation(group, name: str) -> bool:
    """The model's interpolation setting of band ``name`` set to its node's (the widget's),
    when they differ; True when it was set."""
    node, model = band_node(group, name), _band_model(group)
    setting = colour_bands.interpolation_input(model, name) if model else None
    if node is None or setting is None:
        return False
    choice = colour_bands.CHOICES.get(node.color_ramp.interpolation)
    if choice is None or getattr(group, setting) == choice:
        return False
    setattr(group, setting, choice)
    return True


def _switch_update(band):
    def update(group, context):
        if getattr(group, "use_" + band):
            ensure_band(group, band)
        _changed(group, context)
    return update


def _interpolation_update(band):
    def update(group, context):
        node = band_node(group, band)
        item = colour_bands.INTERPOLATIONS.get(getattr(group, band + colour_bands.INTERPOLATION_SUFFIX))
        if node is not None and item is not None and node.color_ramp.interpolation != item:
            node.color_ramp.interpolation = item
        _changed(group, context)
    return update


def _is_shader_tree(_group, tree) -> bool:
    return tree.bl_idname == "ShaderNodeTree"


def _property(spec, model=None):
    """The bpy property for one model input."""
    name = spec.name.replace("_", " ").title()
    update = _UPDATE
    bands = {n for n, s in (model.inputs.items() if model else ()) if s.type == "colorband"}
    if spec.type == "bool" and spec.name.removeprefix("use_") in bands:
        update = {"update": _switch_update(spec.name.removeprefix("use_"))}
    for band in bands:
        if colour_bands.interpolation_input(model, band) == spec.name:
            update = {"update": _interpolation_update(band)}
    common = {"name": name, "description": spec.description, **update}
    if spec.type == "colorband":
        # (the ColorRamp node named after the input, in the node group this points to)
        return bpy.props.PointerProperty(type=bpy.types.NodeTree, name=name,
                                         poll=_is_shader_tree, description=spec.description)
    if spec.type == "color":
        return bpy.props.FloatVectorProperty(subtype="COLOR", size=3, default=spec.default,
                                             **common, **_float_limits(spec))
    if spec.type == "float":
        return bpy.props.FloatProperty(default=spec.default, **common, **_float_limits(spec))
    if spec.type == "int":
        return bpy.props.IntProperty(default=spec.default, **common,
                                     **{k: int(v) for k, v in _float_limits(spec).items()})
    if spec.type == "bool":
        return bpy.props.BoolProperty(default=spec.default, **common)
    items = [(c, c.replace("_", " ").title(), spec.description) for c in spec.choices]
    return bpy.props.EnumProperty(items=items, default=spec.default, **common)


def _params_class(model):
    annotations = {name: _property(spec, model) for name, spec in model.inputs.items()}
    return type(f"SM_PG_params_{model.id}", (bpy.types.PropertyGroup,),
                {"__annotations__": annotations, "sm_model_id": model.id})


def _settings_class(name: str, param_classes: dict, extra: dict):
    items = library.model_items()
    annotations = {
        "model": bpy.props.EnumProperty(name="Model", items=items, default=items[0][0],
                                        description="The shading model", **_UPDATE),
        "frequency": bpy.props.EnumProperty(name="Frequency", items=FREQUENCY_ITEMS,
                                            default="gouraud", **_UPDATE,
                                            description="Where the model is evaluated"),
        **{params_attr(mid): bpy.props.PointerProperty(type=cls)
           for mid, cls in param_classes.items()},
        **extra,
    }
    return type(name, (bpy.types.PropertyGroup,), {"__annotations__": annotations})


#: The panel's Shadows setting -> the API's ``shadows`` choice (scene.SHADOW_CHOICES).
SHADOW_ITEMS = [
    ("SCENE", "Follow Scene", "Each light's Cast Shadow and each object's shadow visibility"),
    ("ON", "All Lights", "Every light casts shadows"),
    ("OFF", "Off", "No shadows: the classic formula alone"),
]
_SHADOW_CHOICE = {"SCENE": None, "ON": True, "OFF": False}


def shadows_choice(scene):
    """The scene's Shadows setting as the API's choice (None, True or False)."""
    settings = getattr(scene, "sm_settings", None)
    return _SHADOW_CHOICE.get(getattr(settings, "shadows", "SCENE"), None)


def params_of(settings, model) -> dict:
    """The parameter dict (the model file's names) held by ``settings`` for ``model``."""
    group = getattr(settings, params_attr(model.id))
    values = {}
    for name, spec in model.inputs.items():
        if spec.type == "colorband":
            continue
        value = getattr(group, name)
        values[name] = tuple(value) if spec.type == "color" else value
    values.update(_bands(model, lambda name: getattr(group, name)))
    return values


def _bands(model, tree_of) -> dict:
    """{band: its stops, its interpolation input: the node's} of every band of ``model``
    (``tree_of(name)``: the node group its setting points to); a band without its node is
    the model's default (its interpolation the setting's). A ColorRamp the model cannot
    take (HSV colour mode) is a ValueError naming the setting."""
    values = {}
    for name, spec in model.inputs.items():
        if spec.type != "colorband":
            continue
        tree = tree_of(name)
        node = colour_bands.band_node(tree if isinstance(tree, bpy.types.NodeTree) else None,
                                      name)
        if node is None:
            values[name] = spec.default
            continue
        try:
            band, interpolation = colour_bands.read(node.color_ramp)
        except colour_bands.BandError as exc:
            raise ValueError(f"{model.name}: {name} ({node.id_data.name}): {exc}") from None
        values[name] = band
        setting = colour_bands.interpolation_input(model, name)
        if setting is not None:
            values[setting] = interpolation
    return values


def own_params(obj) -> dict:
    """{model id: {name: value}} of the parameters an object with Own Settings has set
    (changed from their defaults) for each model; {} without Own Settings. Read through
    the registered properties, or, where the add-on's properties are not registered (the
    bpy module CLI: registering a property with an update callback makes the 4.2 module
    crash at exit), from the ID properties the file stores, which hold exactly the values
    that were set (a choice as its index)."""
    settings = getattr(obj, "sm_settings", None)
    if settings is not None:
        if not settings.override:
            return {}
        return _set_values(lambda model: getattr(settings, params_attr(model.id), None),
                           lambda group, name: group.is_property_set(name),
                           lambda group, name, spec: getattr(group, name),
                           lambda group: (lambda name: getattr(group, name)))
    raw = obj.get("sm_settings") if hasattr(obj, "get") else None
    if raw is None or not hasattr(raw, "get") or not raw.get("override"):
        return {}

    def stored(group, name, spec):
        value = group[name]
        if spec.type == "enum":
            return spec.choices[int(value)] if 0 <= int(value) < len(spec.choices) else None
        if spec.type == "color":
            return tuple(float(c) for c in value)
        return value

    return _set_values(lambda model: raw.get(params_attr(model.id)),
                       lambda group, name: name in group, stored,
                       lambda group: group.get)


def _set_values(group_of, is_set, value_of, trees_of) -> dict:
    found = {}
    for model in library.registry():
        group = group_of(model)
        if group is None:
            continue
        values = {}
        try:  # the bands whose node was made (their interpolation is the node's)
            made = {n for n, s in model.inputs.items()
                    if s.type == "colorband" and is_set(group, n)}
            bands = _bands(model, trees_of(group)) if made else {}
        except ValueError:
            bands = {}  # a band the model cannot take: its defaults
        for name, value in bands.items():  # a made band, a made band's interpolation
            if name in made or model.inputs[name].type != "colorband":
                values[name] = value
        for name, spec in model.inputs.items():
            if not is_set(group, name) or spec.type == "colorband" or name in values:
                continue
            try:
                values[name] = spec.validate(value_of(group, name, spec))
            except (TypeError, ValueError):
                continue  # a value this version of the model does not take: its default
        if values:
            found[model.id] = values
    return found


def effective(obj, scene):
    """The settings that apply to ``obj``: its own when it overrides, else the scene's."""
    own = getattr(obj, "sm_settings", None) if obj is not None else None
    return own if own is not None and own.override else scene.sm_settings


def _second_model(items) -> str:
    ids = [item[0] for item in items]
    return library.DEFAULT_MODEL_B if library.DEFAULT_MODEL_B in ids else ids[min(1, len(ids) - 1)]


def register():
    library.reload()
    param_classes = {}
    for model in list(library.registry()):
        try:  # a user's model Blender refuses is dropped with its reason; the rest register
            cls = _params_class(model)
            bpy.utils.register_class(cls)
        except Exception as exc:
            library.reject(model, exc)
            continue
        _classes.append(cls)
        param_classes[model.id] = cls
    object_cls = _settings_class("SM_PG_object_settings", param_classes, {
        "override": bpy.props.BoolProperty(
            name="Own Settings", default=False,
            description="Use this object's own model and parameters instead of the scene's"),
    })
    items = library.model_items()
    scene_cls = _settings_class("SM_PG_scene_settings", param_classes, {
        "initialized": bpy.props.BoolProperty(
            default=False, options={"HIDDEN"},
            description="Set once the add-on's preferences gave this scene its defaults"),
        "shadows": bpy.props.EnumProperty(
            name="Shadows", items=SHADOW_ITEMS, default="SCENE",
            description="Which lights cast shadows in the software pass (flat, Gouraud)"),
        "live": bpy.props.BoolProperty(
            name="Live", default=False,
            description="Follow parameter changes and added or retyped lights (the Geometry Nodes "
                        "modifier follows moved lights by itself); re-run the software pass "
                        "for baked colors"),
        "model_a": bpy.props.EnumProperty(name="A", items=items, default=items[0][0],
                                          description="First model of the A/B toggle"),
        "model_b": bpy.props.EnumProperty(name="B", items=items,
                                          default=_second_model(items),
                                          description="Second model of the A/B toggle"),
    })
    for cls in (object_cls, scene_cls):
        bpy.utils.register_class(cls)
        _classes.append(cls)
    bpy.types.Object.sm_settings = bpy.props.PointerProperty(type=object_cls)
    bpy.types.Scene.sm_settings = bpy.props.PointerProperty(type=scene_cls)


def unregister():
    for owner in (bpy.types.Scene, bpy.types.Object):
        if hasattr(owner, "sm_settings"):
            del owner.sm_settings
    while _classes:
        bpy.utils.unregister_class(_classes.pop())
