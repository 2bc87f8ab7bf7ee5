"""Blender lights and cameras -> the core's Light and View (world space)."""

from __future__ import annotations

import math

import bpy

from ...core import Light, View

#: Blender light type -> core light kind. Area lights are a point at their centre.
LIGHT_KINDS = {"POINT": "POINT", "SUN": "SUN", "SPOT": "SPOT", "AREA": "AREA"}

#: What is assumed when a scene has no camera: a viewer 10 m up the +Z axis, looking down.
NO_CAMERA_VIEW = View(position=(0.0, 0.0, 10.0), direction=(0.0, 0.0, -1.0))


def _unit_axis(z_column) -> tuple:
    """The local -Z axis in world space (where lights and cameras point) from a world
    matrix's z column: -z_column, unit length ((0, 0, -1) for a zero column)."""
    v = tuple(-c for c in z_column)
    length = math.sqrt(sum(c * c for c in v))
    return tuple(c / length for c in v) if length > 0 else (0.0, 0.0, -1.0)


def _placement(matrix) -> tuple:
    """What a light's or camera's world matrix says about it: (translation, z column),
    as floats, exactly."""
    return matrix.translation[:], matrix.col[2][:3]


#: Per light object (by pointer): (what its Light is made from, the Light). A Light is a
#: function of exactly these values, so an entry is reused when they are equal, whichever
#: object the pointer is now: a pass that finds its lights unchanged reads them (about 2
#: us a light) instead of making them again (4.4 us; 12 of the 30 us of re-shading one
#: unchanged object went to its one light).
_light_memo: dict[int, tuple] = {}
_MEMO_SIZE = 256


def light_from_object(obj, shadows=None) -> Light:
    """The core Light for a Blender light object (its evaluated world transform); its
    ``casts_shadow`` as ``scene_lights`` says. The world matrix is read once, a spot's
    cone only for a spot (a missing attribute costs an exception inside getattr), and the
    Light is made only when a value it is made from changed."""
    data = obj.data
    kind = data.type
    made_from = (kind, data.energy, data.color[:], obj.name,
                 bool(data.use_shadow) if shadows is None else bool(shadows),
                 (data.spot_size, data.spot_blend) if kind == "SPOT" else None,
                 _placement(obj.matrix_world))
    pointer = obj.as_pointer()
    memo = _light_memo.get(pointer)
    if memo is not None and memo[0] == made_from:
        return memo[1]
    kind, energy, color, name, casts, cone, (translation, z_column) = made_from
    cone = ({"spot_size": float(cone[0]), "spot_blend": float(cone[1])}
            if cone else {})  # other kinds keep Light's defaults
    light = Light(kind=LIGHT_KINDS[kind], power=float(energy), color=color,
                  position=translation, direction=_unit_axis(z_column), name=name, **cone,
                  casts_shadow=casts)
    if len(_light_memo) >= _MEMO_SIZE:
        _light_memo.clear()
    _light_memo[pointer] = (made_from, light)
    return light


#: The ``shadows`` choice of every entry point (API, CLI, panel).
SHADOW_CHOICES = {None: "follow the scene (each light's Cast Shadow)", True: "every light casts",
                  False: "no shadows: the classic formula alone"}


def check_shadows(shadows) -> str:
    """'' for a valid ``shadows`` choice, else the message saying what is allowed."""
    if shadows is None or shadows is True or shadows is False:
        return ""
    return f"shadows must be None (follow the scene), True or False; got {shadows!r}"


def scene_lights(scene, view_layer=None, shadows=None):
    """Lights that render in ``scene``: (lights, skipped) where skipped is a list of
    (name, reason) for lights that are hidden or cannot contribute. Each light's
    ``casts_shadow`` follows the ``shadows`` choice: None keeps the light's own Cast
    Shadow (``use_shadow``), True makes every light cast, False none."""
    view_layer = view_layer or scene.view_layers[0]
    lights, skipped = [], []
    for obj in scene.objects:
        if obj.type != "LIGHT":
            continue
        if obj.hide_render or not obj.visible_get(view_layer=view_layer):
            skipped.append((obj.name, "hidden"))
            continue
        light = light_from_object(obj, shadows)
        if not light.contributes:
            skipped.append((obj.name, "no power or black color"))
            continue
        lights.append(light)
    return lights, skipped


def view_from_camera(camera) -> View:
    """The View of a camera object; a panoramic camera is treated as perspective. Made
    again only when a value it is made from changed (as lights are, above)."""
    if camera is None:
        return NO_CAMERA_VIEW
    made_from = (camera.data.type == "ORTHO", _placement(camera.matrix_world))
    memo = _view_memo[0]
    if memo is not None and memo[0] == made_from:
        return memo[1]
    orthographic, (translation, z_column) = made_from
    view = View(position=translation, direction=_unit_axis(z_column),
                orthographic=orthographic)
    _view_memo[0] = (made_from, view)
    return view


_view_memo: list = [None]  # the last camera's (what its View is made from, the View)


def scene_view(scene):
    """(view, note): the scene camera's view, or the assumed one with a note saying so."""
    if scene.camera is None:
        return NO_CAMERA_VIEW, ("the scene has no camera: shading as seen from "
                                "(0, 0, 10) looking down -Z")
    return view_from_camera(scene.camera), ""


def is_linked(id_data) -> bool:
    """True for data that comes from a library file and so cannot be written here."""
    return id_data.library is not None


# --------------------------------------------------------------------------------------
# The objects an entry point is given
# --------------------------------------------------------------------------------------

class Unusable:
    """An entry of an object list that is not a usable object: ``label`` and ``reason``
    ('no object named ...', 'was removed')."""

    __slots__ = ("label", "reason")

    def __init__(self, label: str, reason: str):
        self.label, self.reason = label, reason


#: Looked up once: ``bpy.types.Object`` costs 0.4 us per lookup here, ten times the
#: isinstance test itself (2000 objects: 1.1 ms of a 12 ms re-shade of unchanged objects).
OBJECT, ID = bpy.types.Object, bpy.types.ID


def objects_from(objects) -> list:
    """An object, a name, or an iterable of those -> a list of Objects and Unusable entries
    (a name that is not in the file, an object that was removed). Anything else (None, a
    number, a mesh) is one TypeError, raised before anything is read or changed."""
    expected = "an object, an object's name, or a list of those"
    if objects is None:
        raise TypeError(f"expected {expected}; got None")
    if isinstance(objects, (str, OBJECT)):
        objects = [objects]
    elif isinstance(objects, (bytes, ID)) or not hasattr(objects, "__iter__"):
        raise TypeError(f"expected {expected}; got {type(objects).__name__}")
    result = []
    for item in objects:
        if isinstance(item, str):
            found = bpy.data.objects.get(item)
            result.append(found if found is not None else
                          Unusable(item, f"no object named {item!r} in this file"))
        elif isinstance(item, OBJECT):
            try:
                item.name  # a removed object's RNA raises here
                result.append(item)
            except ReferenceError:
                result.append(Unusable("<removed object>", "was removed from the file"))
        else:
            raise TypeError(f"expected {expected}; got a list holding a "
                            f"{type(item).__name__}")
    return result


def usable_or_raise(objects) -> list:
    """``objects_from`` for entry points that change things: any Unusable entry is a
    ValueError naming them all, before anything changes."""
    items = objects_from(objects)
    bad = [f"{u.label} ({u.reason})" for u in items if isinstance(u, Unusable)]
    if bad:
        raise ValueError(f"cannot use {', '.join(bad)}; nothing was changed")
    return items
