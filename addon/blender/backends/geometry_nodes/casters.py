"""The shadow casters a modifier tree reads: the scene's casting objects, and for a mesh
with live colours (or other modifiers) a caster proxy that carries a copy of its other
modifiers, so no tree reads its own output (no dependency cycle)."""

from __future__ import annotations


import bpy
import mathutils

from ...reading import occluders, versions
from .ours import is_our_modifier, our_modifiers, shaded_names
from .primitives import new_node


IDENTITY = mathutils.Matrix.Identity(4)

#: At most this many other objects get a Raycast of their own (per light); the smaller
#: ones beyond are joined into one geometry, whose BVH Blender builds anew on every
#: evaluation (1.4 s against 146 ms at 1M rays, issue 12) but whose node count stays
#: bounded (a Raycast per object would grow each tree with the scene).
SEPARATE_CASTERS = 8

def split_casters(found):
    """(separate, joined): the SEPARATE_CASTERS casters with the most faces, the rest."""
    if len(found) <= SEPARATE_CASTERS:
        return list(found), []
    size = {o.name: len(o.data.polygons) if o.type == "MESH" else 0 for o, _ in found}
    ranked = sorted(found, key=lambda entry: (-size[entry[0].name], entry[0].name))
    return ranked[:SEPARATE_CASTERS], ranked[SEPARATE_CASTERS:]

def object_info(tree, occluder, proxy, space, location, frame):
    node = new_node(tree, "GeometryNodeObjectInfo", location, occluder.name,
                 transform_space=space)
    node.inputs["Object"].default_value = caster_proxy(occluder) if proxy else occluder
    node.parent = frame
    return node

class Caster:
    """One shadow caster in the modifier's tree: its geometry in its own object space (the
    BVH Blender keeps between evaluations: Object Info *Original*; transforming the
    geometry into this object's space made Blender rebuild it on every evaluation, 400
    against 180 ms at 1M rays and 260k triangles here) and its world matrix."""

    def __init__(self, geometry, transform):
        self.geometry = geometry
        self.transform = transform

class Shadows:
    """What a modifier's shadows are built for: which lights cast (``casting``, one bool
    per light), whether the shaded object blocks light (``self_casts``: its own evaluated
    geometry, the modifier's input) and the other objects that do (``occluders``: (object,
    through its caster proxy), by name). ``left_out``: (name, why) of casters the tree
    cannot see."""

    def __init__(self, casting=(), self_casts=False, occluders=(), left_out=()):
        self.casting = tuple(casting)
        self.self_casts = self_casts
        self.occluders = tuple(occluders)
        self.left_out = tuple(left_out)

    @property
    def any(self) -> bool:
        return any(self.casting) and (self.self_casts or bool(self.occluders))

    def key(self) -> str:
        if not self.any:
            return ""
        flags = "".join("1" if c else "0" for c in self.casting)
        names = ",".join(o.name + ("*" if proxy else "") for o, proxy in self.occluders)
        return f"|shadows {flags} self {int(self.self_casts)} {names}"

class Casters:
    """The scene's shadow casters as modifier trees see them (``scene_casters``):
    ``found`` {name: (object, through its caster proxy)}, ``left_out`` [(name, why)]
    (those still cast on themselves, through their own geometry)."""

    def __init__(self, found=None, left_out=()):
        self.found = found or {}
        self.left_out = tuple(left_out)

    def casts(self, name: str) -> bool:
        return name in self.found or any(n == name for n, _ in self.left_out)

def scene_casters(scene, shaded=None) -> Casters:
    """The numpy pass's casters (``occluders.casts_shadow``: the evaluated scene's objects
    visible to shadow rays and not hidden for render), once per call of ``apply`` (and of
    live mode's refresh): the caster proxies that exist get their modifier stacks brought
    up to date here (``sync_caster_stack``, writing only what differs).

    A mesh that shows (or, in ``shaded``, ``shaded_names``, is getting) live colours, or
    has no modifier but ours, is seen through its caster proxy (``caster_proxy``): an
    Object Info node of an object that shows this modifier would read the geometry this
    modifier makes, and two such objects casting on each other are a dependency cycle
    (Blender then gives one of them no geometry at all: measured). The proxy carries a
    copy of the object's other modifiers, so it casts the shape they make. Left out:
    instances (an Object Info node sees objects), a mesh with live colours whose other
    modifiers read an object with live colours (its proxy would depend on that object,
    which reads the proxy: a cycle) or simulate (``SIMULATIONS``: a copy would simulate
    anew)."""
    if shaded is None:
        shaded = shaded_names(scene)
    depsgraph = bpy.context.evaluated_depsgraph_get() if scene == bpy.context.scene \
        else scene.view_layers[0].depsgraph
    found, left_out = {}, []
    for instance in depsgraph.object_instances:
        evaluated = instance.object
        if evaluated.type not in occluders.GEOMETRY_TYPES:
            continue
        parent = instance.parent if instance.is_instance else None
        if not occluders.casts_shadow(evaluated, parent):
            continue
        original = evaluated.original
        others = [m for m in original.modifiers if not is_our_modifier(m)] \
            if original.type == "MESH" else []
        live = original.type == "MESH" and (bool(our_modifiers(original))
                                             or original.name in shaded)
        if instance.is_instance:
            left_out.append((original.name, "an instance"))
        elif original.type != "MESH" or (others and not live):
            found[original.name] = (original, False)
        elif any(o.name in shaded for m in others for o in objects_read(m)):
            left_out.append((original.name, "modifiers that read live colours"))
        elif any(m.type in SIMULATIONS for m in others):
            left_out.append((original.name, "a simulation among its modifiers"))
        else:
            found[original.name] = (original, True)
    proxies = {o.parent.name: o for o in bpy.data.objects  # one pass: scenes of 1000s
               if o.get(CASTER_PROP) is not None and o.parent is not None
               and o.library is None}
    for obj, proxy in found.values():
        if proxy and obj.name in proxies:
            sync_caster_stack(proxies[obj.name], obj)
    return Casters(found, sorted(set(left_out)))

def shadow_setup(obj, light_objects, shadows, casters: Casters) -> Shadows:
    """The ``Shadows`` of ``obj`` under ``light_objects`` for the ``shadows`` choice (None:
    each light's Cast Shadow, True: all, False: none) among ``casters``: itself through
    its own geometry (an Object Info node of itself would be a cycle), the others as
    ``scene_casters`` found them."""
    casting = [bool(o.data.use_shadow if shadows is None else shadows) for o in light_objects]
    if not any(casting):
        return Shadows(casting)
    self_casts = casters.casts(obj.name)
    others = [casters.found[n] for n in sorted(casters.found) if n != obj.name]
    return Shadows(casting, self_casts, others,
                   [(n, why) for n, why in casters.left_out if n != obj.name])

CASTER_PROP = "sm_caster_of"  # on a caster proxy: the name of the object it stands for

def existing_proxy(obj):
    for other in bpy.data.objects:
        if other.get(CASTER_PROP) is not None and other.parent == obj \
                and other.library is None:
            return other
    return None

def caster_proxy(obj):
    """The object that casts ``obj``'s shadows into modifier trees: it shares ``obj``'s
    mesh, carries a copy of ``obj``'s modifiers but ours (``sync_caster_stack``) and
    follows its world matrix (a child with identity transforms), and is in no collection
    (so nothing renders it and the numpy pass does not see it; the trees' Object Info
    nodes keep it in the file). It depends on the mesh, on ``obj``'s transform and on
    what the copied modifiers read, never on ``obj``'s own modifiers: no cycle."""
    proxy = existing_proxy(obj)
    if proxy is None:
        proxy = bpy.data.objects.new(f"SM caster {obj.name}"[:63], obj.data)
        proxy.parent = obj
        proxy.hide_render = True
        proxy.hide_select = True
    proxy[CASTER_PROP] = obj.name
    if proxy.data != obj.data:
        proxy.data = obj.data
    if proxy.matrix_parent_inverse != IDENTITY or proxy.matrix_basis != IDENTITY:
        proxy.matrix_parent_inverse = IDENTITY
        proxy.matrix_basis = IDENTITY
    sync_caster_stack(proxy, obj)
    return proxy

#: Modifiers a caster proxy cannot copy: a copy would simulate anew, from its own cache.
SIMULATIONS = frozenset({"CLOTH", "SOFT_BODY", "FLUID", "DYNAMIC_PAINT"})

#: Modifiers a proxy leaves out: they change no shape, and a copy would be one more
#: collider, force-field surface or particle emitter in the scene.
NOT_SHAPE = frozenset({"COLLISION", "SURFACE", "PARTICLE_SYSTEM"})

#: On a caster proxy: the modifier settings (``index:name``) its copies refused.
REFUSED_PROP = "sm_caster_refused"

#: Modifier properties a copy leaves alone: identity, UI state, and what Blender sets.
UNCOPIED = frozenset({"rna_type", "name", "type", "is_active", "is_override_data",
                       "show_expanded", "persistent_uid", "execution_time"})

def modifier_settings(modifier) -> dict:
    """A modifier's settings as a copy needs them: its writable RNA properties (pointers
    too: an Array's offset object, a Nodes modifier's group) and, for a Nodes modifier,
    its inputs (``versions.modifier_input_values``)."""
    found = {}
    for prop in modifier.bl_rna.properties:
        if prop.identifier in UNCOPIED or prop.is_readonly or prop.type == "COLLECTION":
            continue
        value = getattr(modifier, prop.identifier)
        found[prop.identifier] = tuple(value) if getattr(prop, "is_array", False) else value
    if modifier.type == "NODES":
        for key, value in versions.modifier_input_values(modifier).items():
            found[INPUT_PREFIX + key] = value
    return found

#: How ``modifier_settings`` names a Nodes modifier's input setting beside its RNA properties.
INPUT_PREFIX = "input:"

def objects_read(modifier) -> list:
    """The objects a modifier's settings point at (its copy on a proxy depends on them)."""
    return [v for v in modifier_settings(modifier).values() if isinstance(v, bpy.types.Object)]

def sync_caster_stack(proxy, obj) -> bool:
    """Give ``proxy`` a copy of ``obj``'s modifiers but ours, in order, so it casts the
    shape they make (a Subdivision, an Array); only when they differ (a rebuild tags the
    proxy, and live mode calls this on every update). Settings Blender keeps outside RNA
    (a Mesh Deform's or Surface Deform's binding, a Multires' levels data on the mesh are
    shared) are not copied. Returns whether anything changed."""
    wanted = [m for m in obj.modifiers if not is_our_modifier(m) and m.type not in NOT_SHAPE]
    have = list(proxy.modifiers)
    refused = set(proxy.get(REFUSED_PROP, ()))

    def same(a, b, index):
        mine, theirs = modifier_settings(a), modifier_settings(b)
        return a.type == b.type and a.name == b.name and all(
            mine.get(k) == v for k, v in theirs.items() if f"{index}:{k}" not in refused)

    if len(have) == len(wanted) and all(same(a, b, i)
                                        for i, (a, b) in enumerate(zip(have, wanted))):
        return False
    proxy.modifiers.clear()
    refused = []
    for index, source in enumerate(wanted):
        copy = proxy.modifiers.new(source.name, source.type)
        for name, value in modifier_settings(source).items():
            try:
                if name.startswith(INPUT_PREFIX):
                    versions.set_modifier_input(copy, name[len(INPUT_PREFIX):], value)
                else:
                    setattr(copy, name, value)
            except (AttributeError, TypeError, ValueError, RuntimeError):
                # a setting this modifier refuses in its state: remembered, so the next
                # sync does not take the difference for a change and rebuild forever
                refused.append(f"{index}:{name}")
    proxy[REFUSED_PROP] = refused
    return True

def remove_unused_casters() -> int:
    """Remove the caster proxies no modifier tree reads any more."""
    unused = [o for o in bpy.data.objects
              if o.get(CASTER_PROP) is not None and o.users == 0 and o.library is None]
    for proxy in unused:
        bpy.data.objects.remove(proxy)
    return len(unused)
