"""The Geometry Nodes backend of the formula IR: live flat and Gouraud colours, no Python.

``apply(objects, model, frequency, starts)`` gives each mesh object a Geometry Nodes
modifier, last in its stack, named ``Shading Models (<model>, <Frequency>)``, which stores
the model's colour of the evaluated mesh in ``sm_gouraud`` (POINT, or CORNER where the mesh
has split normals) or ``sm_flat`` (CORNER, one colour per face, as the numpy pass stores
it). The material that shows the attribute is the software pass's
(``materials.ensure_software_pass_group``). The groups:

``SM GN <model> shared`` and ``SM GN <model> (<kind> light)`` (the shading groups)
    emitted by the shader backend's own emitter (``nodes.TreeEmitter``): Math, Vector
    Math and Combine XYZ exist in both node systems, so the emitter is shared and only
    ``select`` differs (a Switch here, which evaluates one branch on a single-value
    condition). The light's *kind* is bound as constants (``light_w``, ``light_is_spot``,
    ``light_is_area``) so folding drops a sun's falloff and a point light's cone, and the
    IR is cut where light-dependent nodes read light-independent ones: the shared group
    computes those (N, V, ...) and the ambient term once per point, each light's group
    takes them as inputs (one group per kind, and per falloff variant, instanced once per
    light). One node per interned IR node. Model parameters are group inputs, fed by the
    modifier's inputs: a parameter change sets an input, never rebuilds the tree.
``SM GN Light <light>`` (a light rig, ``materials.ensure_light_rig`` for Geometry Nodes)
    world location and -Z axis from an Object Info node, power, colour, spot size and blend
    from SUM drivers (no Python expression), the cone and intensity maths shared with the
    shader rigs.
``SM GN Modifier <model> ...`` (the modifier's tree)
    world-space positions (Self Object > Object Info > the world matrix) and normals (its
    inverse transpose, as the numpy pass: not renormalized, the formulas normalize), the viewer from the Active Camera node where the model reads V,
    the rigs, the shading groups, their sum, Store Named Attribute; for a rigid transform
    a Switch shades in object space instead (lights and viewer brought in).

Lights that cannot contribute when the modifier is built (hidden, no power, black) build
no nodes; a light added, deleted or retyped is picked up when the model is applied again
(live mode does that, see ``live``). Shared trees: objects with the same model, frequency,
normal domain and lights share one modifier tree and its shading groups.
"""

from __future__ import annotations

import hashlib

import bpy
import numpy as np

from ..core import frequencies, ir, lighting
from ..core.lighting import Light
from ..core.models import Model
from . import nodes

SHARED_KIND = "gn_shared"
LIGHT_GROUP_KIND = "gn_light"
MODIFIER_KIND = "gn_modifier"
KEY_PROP = "sm_key"
ACTIVE_COLOR_PROP = "sm_active_color_before"  # on a mesh: its active colour attribute
TREE = "GeometryNodeTree"

#: Bump when the emitted structure changes: every tree is rebuilt on next use.
GN_EMITTER_VERSION = 1

#: Prelude inputs that the light rig gives per light (renamed per light in the IR).
LIGHT_SOCKETS = ("light_vector", "light_color", "spot_direction", "spot_cos_half_angle",
                 "spot_smooth")
#: Prelude inputs fixed by the light's kind: bound as constants, so the IR folds them.
KIND_CONSTANTS = ("light_w", "light_is_spot", "light_is_area")

ATTRIBUTES = frequencies.ATTRIBUTES
FREQUENCY_LABELS = frequencies.LABELS

#: What the viewer is, for models that read V: (view_w, how the tree finds view_vector).
VIEW_MODES = {"perspective": 1.0, "orthographic": 0.0, "fixed": 1.0}


def light_input(name: str, index: int) -> str:
    return f"{name} {index + 1}"


# --------------------------------------------------------------------------------------
# What the groups compute (pure IR)
# --------------------------------------------------------------------------------------

def _base(model: Model, view_w: float):
    """The model's plan (``nodes.plan``) with ``view_w`` bound: (radiance, ambient, terms)."""
    base = nodes.plan(model)
    view = {"view_w": ir.const(float(view_w))}
    exprs = ir.replace_inputs([base.outputs["Radiance"], base.outputs["Ambient"]]
                              + [e for _, e, _ in base.terms], view)
    terms = [(name, e, label) for (name, _, label), e in zip(base.terms, exprs[2:])]
    return exprs[0], exprs[1], terms


#: The falloff a light group may be specialized for (see ``variants``).
FAST_FALLOFF = "inverse_square"


def variants(model: Model, kind: str) -> list:
    """The falloffs to build light groups for: None (any, read from the ``falloff``
    input) and, for lights that fall off, the physical inverse square bound as a constant
    (``1 / (r r)`` instead of ``1 / (c + l r + q r^2)``: a *Switch* on the input picks it,
    and a Switch on a single value evaluates only the branch it takes)."""
    if kind == "SUN" or "falloff" not in model.inputs:
        return [None]
    return [None, FAST_FALLOFF]


def _kind_radiance(radiance: ir.Expr, terms, kind: str, falloff: str | None = None, model=None):
    """Radiance and terms for one light of ``kind`` (its kind's inputs bound, and the
    ``falloff`` choice when given). A term that the binding changed is named for the
    variant (``attenuation_linear (sun)``), so the shared group never gives two variants'
    different values one name."""
    constants = lighting.light_bindings(Light(kind, 1.0))
    mapping = {n: ir.const(constants[n]) for n in KIND_CONSTANTS}
    qualifier = kind.lower()
    if falloff is not None:
        mapping["falloff"] = ir.const(float(model.inputs["falloff"].choices.index(falloff)))
        qualifier += f", {falloff}"
    exprs = ir.replace_inputs([radiance] + [e for _, e, _ in terms], mapping)
    return exprs[0], [(n if e is old else f"{n} ({qualifier})", e, label)
                      for (n, old, label), e in zip(terms, exprs[1:])]


def _shared_name(expr: ir.Expr, names: dict) -> str:
    name = names.get(id(expr))
    if name is not None:
        return name
    return "shared " + hashlib.sha256(repr(expr).encode()).hexdigest()[:6]


def _frontier(radiance: ir.Expr) -> list:
    """The light-independent nodes that light-dependent nodes read (N, V, ...), in walk
    order: computed once per point in the shared group, inputs of each light's group."""
    depends: set[int] = set()
    frontier: dict[int, ir.Expr] = {}
    for node in ir.walk([radiance]):
        if node.op == "input" and node.value in LIGHT_SOCKETS:
            depends.add(id(node))
        elif any(id(a) in depends for a in node.args):
            depends.add(id(node))
            for a in node.args:
                if id(a) not in depends and a.op not in ("const", "input"):
                    frontier[id(a)] = a
    if id(radiance) not in depends and radiance.op not in ("const", "input"):
        frontier[id(radiance)] = radiance  # a model whose radiance ignores the light
    return list(frontier.values())


def _inputs(model: Model, used: dict, extra: dict) -> dict:
    """Socket order: model parameters, P, normal, view_vector, then ``extra``."""
    inputs = {n: s.ir_type for n, s in model.inputs.items() if n in used}
    for name in ("P", "normal", "view_vector"):
        if name in used:
            inputs[name] = lighting.PRELUDE_INPUTS[name]
    inputs.update({n: t for n, t in extra.items() if n in used})
    return inputs


def light_plan(model: Model, kind: str, view_w: float,
               falloff: str | None = None) -> nodes.GroupPlan:
    """One light of ``kind`` (and ``falloff``, see ``variants``): output ``Radiance``;
    inputs the parameters and prelude inputs it reads, the light's sockets
    (``LIGHT_SOCKETS``) and the shared values it reads (``shared_plan``'s outputs, by
    name)."""
    radiance, ambient, terms = _base(model, view_w)
    radiance, terms = _kind_radiance(radiance, terms, kind, falloff, model)
    names = {id(e): n for n, e, _ in terms}
    cut = {e: ir.inp(_shared_name(e, names), e.type) for e in _frontier(radiance)}
    exprs = ir.replace_nodes([radiance] + [e for _, e, _ in terms], cut)
    radiance = exprs[0]
    kept = [(n, e, f"{label}") for (n, _, label), e in zip(terms, exprs[1:])
            if e.op not in ("const", "input")]
    used = ir.inputs_of([radiance])
    extra = {node.value: node.type for node in cut.values()}
    extra.update({n: lighting.PRELUDE_INPUTS[n] for n in LIGHT_SOCKETS})
    return nodes.GroupPlan({"Radiance": radiance}, kept, _inputs(model, used, extra))


def shared_plan(model: Model, kinds, view_w: float) -> nodes.GroupPlan:
    """What every light reads and does not depend on the light (N, V, ...), once per
    point, and the ambient term: outputs ``Ambient`` then the shared values by name."""
    radiance, ambient, base_terms = _base(model, view_w)
    outputs = {"Ambient": ambient}
    terms = {}
    for kind in dict.fromkeys(kinds):
        for falloff in variants(model, kind):
            kind_radiance, kind_terms = _kind_radiance(radiance, base_terms, kind, falloff,
                                                       model)
            names = {id(e): n for n, e, _ in kind_terms}  # as light_plan names them
            for expr in _frontier(kind_radiance):
                outputs.setdefault(_shared_name(expr, names), expr)
            for term in kind_terms:
                terms.setdefault(id(term[1]), term)
    roots = list(outputs.values())
    reachable = {id(n) for n in ir.walk(roots)}
    kept = [(n, e, label) for n, e, label in terms.values() if id(e) in reachable]
    return nodes.GroupPlan(outputs, kept, _inputs(model, ir.inputs_of(roots), {}))


def reads_view(model: Model) -> bool:
    """True when the model's colour depends on where the viewer is."""
    base = nodes.plan(model)
    return "view_vector" in ir.inputs_of(list(base.outputs.values()))


# --------------------------------------------------------------------------------------
# Finding and building our trees
# --------------------------------------------------------------------------------------

def _find(kind: str, key: str):
    for group in bpy.data.node_groups:
        if group.bl_idname == TREE and group.library is None and nodes.is_ours(group, kind) \
                and group.get(KEY_PROP) == key:
            return group
    return None


def _version(model: Model, key: str) -> str:
    digest = hashlib.sha256(nodes.model_version(model).encode())
    digest.update(f"{GN_EMITTER_VERSION}:{key}".encode())
    return digest.hexdigest()[:16]


def _ensure(kind: str, key: str, name: str, model: Model, build):
    """The tree of ``kind`` for ``key``: reused when current, rebuilt in place otherwise."""
    version = _version(model, key)
    group = _find(kind, key)
    if group is not None and group.get(nodes.VERSION_PROP) == version:
        return group
    if group is None:
        group = bpy.data.node_groups.new(name, TREE)
    build(group)
    group[nodes.ID_PROP] = model.id
    group[nodes.KIND_PROP] = kind
    group[KEY_PROP] = key
    group[nodes.VERSION_PROP] = version
    return group


def _parameter_sockets(model: Model) -> list:
    return [("INPUT", name, nodes._socket_type(spec)) for name, spec in model.inputs.items()]


def _plan_group(kind_prop: str, key: str, name: str, model: Model, make_plan):
    """A group emitted from ``make_plan()`` by the shared emitter (``nodes.TreeEmitter``)."""

    def build(group):
        p = make_plan()
        wanted = [("OUTPUT", n, "NodeSocketColor" if n in ("Ambient", "Radiance")
                   else nodes._SOCKET_TYPES[e.type]) for n, e in p.outputs.items()]
        wanted += [("INPUT", n, nodes._socket_type(model.inputs[n]) if n in model.inputs
                    else nodes._SOCKET_TYPES[t]) for n, t in p.inputs.items()]
        sockets = nodes._sync_interface(group, wanted)
        for in_out, socket_name, _ in wanted:
            item = sockets[(in_out, socket_name)]
            if in_out == "INPUT" and socket_name in model.inputs:
                nodes._configure_input(item, model.inputs[socket_name])
            elif in_out == "INPUT":
                item.description = nodes.PRELUDE_SOCKETS.get(
                    socket_name, "a value every light reads, computed once per point")
        group.nodes.clear()
        nodes.TreeEmitter(group, p).emit()

    return _ensure(kind_prop, key, name, model, build)


def ensure_shared_group(model: Model, kinds, view_w: float):
    """``SM GN <model> shared``: per point, what every light reads (N, V, ...) and the
    ambient term."""
    kinds = tuple(sorted(set(kinds)))
    key = f"{model.id}|shared|{','.join(kinds)}|{view_w:g}"
    return _plan_group(SHARED_KIND, key, f"SM GN {model.name} shared", model,
                       lambda: shared_plan(model, kinds, view_w))


def ensure_light_group(model: Model, kind: str, view_w: float, falloff: str | None = None):
    """``SM GN <model> (<kind> light)``: one light's radiance; one group per light kind
    (and falloff variant), instanced once per light."""
    key = f"{model.id}|{kind}|{view_w:g}|{falloff or ''}"
    label = f"{kind.lower()} light" + (f", {falloff.replace('_', ' ')}" if falloff else "")
    return _plan_group(LIGHT_GROUP_KIND, key, f"SM GN {model.name} ({label})",
                       model, lambda: light_plan(model, kind, view_w, falloff))


def _lights_key(light_objects) -> str:
    return ";".join(f"{o.name}:{o.data.type}" for o in light_objects)


def corner_normals_native() -> bool:
    """True where the Normal node gives Blender's corner normals on the CORNER domain
    (4.3+: its ``legacy_corner_normals`` option off); 4.2 gives the face normal there."""
    return "legacy_corner_normals" in bpy.types.GeometryNodeInputNormal.bl_rna.properties


def _link(tree, a, b):
    tree.links.new(a, b)


def _node(tree, idname, location, label="", **props):
    node = tree.nodes.new(idname)
    node.location = location
    if label:
        node.label = label
    for name, value in props.items():
        setattr(node, name, value)
    return node


def _columns(tree, matrix, location, frame, count=4):
    """The first three rows of ``matrix``'s first ``count`` columns, as vectors."""
    x, y = location
    split = _node(tree, "FunctionNodeSeparateMatrix", (x, y))
    split.parent = frame
    _link(tree, matrix, split.inputs[0])
    columns = []
    for column in range(count):
        combine = _node(tree, "ShaderNodeCombineXYZ", (x + 200, y - 120 * column))
        combine.parent = frame
        for row in range(3):
            _link(tree, split.outputs[4 * column + row], combine.inputs[row])
        columns.append(combine.outputs[0])
    return columns


def _times(tree, columns, vector, translate: bool, location, label, frame):
    """The matrix of ``columns`` times ``vector``, plus the translation (the fourth column)
    when ``translate``, in Vector Math: Blender's Transform Point / Direction nodes took
    16 ms per million points here, against 3 ms for this (bpy 5.0.1). Returns the socket."""
    x, y = location
    components = _node(tree, "ShaderNodeSeparateXYZ", (x, y + 150))
    _link(tree, vector, components.inputs[0])
    made = [components]
    total = None
    for axis in range(3):
        scaled = _node(tree, "ShaderNodeVectorMath", (x + 200, y - 120 * axis),
                       operation="SCALE")
        _link(tree, columns[axis], scaled.inputs[0])
        _link(tree, components.outputs[axis], scaled.inputs["Scale"])
        made.append(scaled)
        total = scaled.outputs[0] if total is None else _add(tree, total, scaled.outputs[0],
                                                             (x + 400, y - 120 * axis), made)
    if translate:
        total = _add(tree, total, columns[3], (x + 400, y - 400), made)
    total.node.label = label
    for node in made:
        node.parent = frame
    return total


#: How far from orthonormal a world matrix may be and still count as a rotation (plus
#: translation, mirroring allowed): lengths and angles are then the same in object space.
RIGID_TOLERANCE = 1e-6


def _is_rigid(tree, columns, location, frame):
    """A single boolean: the matrix's 3x3 part is orthonormal (within RIGID_TOLERANCE)."""
    x, y = location
    product = None
    for i in range(3):
        for j in range(i, 3):
            dot = _node(tree, "ShaderNodeVectorMath", (x, y - 60 * (3 * i + j)),
                        operation="DOT_PRODUCT")
            _link(tree, columns[i], dot.inputs[0])
            _link(tree, columns[j], dot.inputs[1])
            near = _node(tree, "ShaderNodeMath", (x + 200, y - 60 * (3 * i + j)),
                         operation="COMPARE")
            _link(tree, dot.outputs["Value"], near.inputs[0])
            near.inputs[1].default_value = 1.0 if i == j else 0.0
            near.inputs[2].default_value = RIGID_TOLERANCE
            for node in (dot, near):
                node.parent = frame
            if product is None:
                product = near.outputs[0]
            else:
                both = _node(tree, "ShaderNodeMath", (x + 400, y - 60 * (3 * i + j)),
                             operation="MULTIPLY")
                both.parent = frame
                _link(tree, product, both.inputs[0])
                _link(tree, near.outputs[0], both.inputs[1])
                product = both.outputs[0]
    product.node.label = "rigid: shade in object space"
    return product


def _switch(tree, rigid, world, local, location, label):
    """``local`` when the transform is rigid, else ``world``: a Switch on a single value
    evaluates only the branch it takes."""
    switch = _node(tree, "GeometryNodeSwitch", location, label, input_type="VECTOR")
    _link(tree, rigid, switch.inputs["Switch"])
    _link(tree, world, switch.inputs["False"])
    _link(tree, local, switch.inputs["True"])
    return switch.outputs[0]


def _add(tree, a, b, location, made):
    node = _node(tree, "ShaderNodeVectorMath", location, operation="ADD")
    _link(tree, a, node.inputs[0])
    _link(tree, b, node.inputs[1])
    made.append(node)
    return node.outputs[0]


def _normal_source(tree, domain: str):
    """The object-space normal field for ``domain`` (see ``corner_normals_native``)."""
    normal = _node(tree, "GeometryNodeInputNormal", (-1400, -250))
    if hasattr(normal, "legacy_corner_normals"):
        normal.legacy_corner_normals = False
    if domain != "CORNER" or corner_normals_native():
        return normal.outputs[0]
    # Blender 4.2: a sharp face's corners take its face normal, a smooth face's corners the
    # vertex normal. Exact for meshes whose faces are all flat or all smooth with no sharp
    # edge or custom normal; an approximation where smooth faces meet sharp edges.
    on_points = _node(tree, "GeometryNodeFieldOnDomain", (-1200, -150), "vertex normal",
                      domain="POINT", data_type="FLOAT_VECTOR")
    _link(tree, normal.outputs[0], on_points.inputs[0])
    sharp = _node(tree, "GeometryNodeInputNamedAttribute", (-1400, -450), "sharp_face",
                  data_type="BOOLEAN")
    sharp.inputs["Name"].default_value = "sharp_face"
    switch = _node(tree, "GeometryNodeSwitch", (-1000, -250), "corner normal (4.2)",
                   input_type="VECTOR")
    _link(tree, sharp.outputs["Attribute"], switch.inputs["Switch"])
    _link(tree, on_points.outputs[0], switch.inputs["False"])
    _link(tree, normal.outputs[0], switch.inputs["True"])
    return switch.outputs[0]


def modifier_key(model: Model, frequency: str, domain: str, light_objects, view_mode: str,
                 camera_position=(0.0, 0.0, 10.0)) -> str:
    """What a modifier tree is built for: a tree of another key is another tree."""
    uses_view = reads_view(model)
    return (f"{model.id}|{frequency}|{domain}|{_lights_key(light_objects)}|"
            f"{view_mode if uses_view else '-'}|{tuple(camera_position) if uses_view else ''}")


def ensure_modifier_tree(model: Model, frequency: str, domain: str, light_objects,
                         view_mode: str, camera_position=(0.0, 0.0, 10.0)):
    """The modifier's tree: world-space geometry, rigs, the shading group, the store."""
    from . import materials

    light_objects = list(light_objects)
    kinds = [lighting_kind(o) for o in light_objects]
    uses_view = reads_view(model)
    view_w = VIEW_MODES[view_mode] if uses_view else 1.0
    key = modifier_key(model, frequency, domain, light_objects, view_mode, camera_position)

    def build(tree):
        wanted = [("OUTPUT", "Geometry", "NodeSocketGeometry"),
                  ("INPUT", "Geometry", "NodeSocketGeometry")] + _parameter_sockets(model)
        sockets = nodes._sync_interface(tree, wanted)
        for name, spec in model.inputs.items():
            nodes._configure_input(sockets[("INPUT", name)], spec)
        if tree.animation_data:
            tree.animation_data_clear()
        tree.nodes.clear()
        group_in = _node(tree, "NodeGroupInput", (-1700, 300))
        group_out = _node(tree, "NodeGroupOutput", (900, 300))

        frame = _node(tree, "NodeFrame", (0, 0), "world space: positions and normals as the "
                                                 "numpy pass (inverse transpose for normals)")
        self_object = _node(tree, "GeometryNodeSelfObject", (-1900, -100))
        info = _node(tree, "GeometryNodeObjectInfo", (-1750, -100), transform_space="ORIGINAL")
        _link(tree, self_object.outputs[0], info.inputs["Object"])
        position = _node(tree, "GeometryNodeInputPosition", (-1600, 0))
        invert = _node(tree, "FunctionNodeInvertMatrix", (-1750, -400))
        transpose = _node(tree, "FunctionNodeTransposeMatrix", (-1600, -400))
        _link(tree, info.outputs["Transform"], invert.inputs[0])
        _link(tree, invert.outputs["Matrix"], transpose.inputs[0])
        for node in (self_object, info, position, invert, transpose):
            node.parent = frame
        world = _columns(tree, info.outputs["Transform"], (-1600, 300), frame)
        normal_columns = _columns(tree, transpose.outputs[0], (-1600, -600), frame, 3)
        local = _columns(tree, invert.outputs["Matrix"], (-1600, -1000), frame)
        normal = _normal_source(tree, domain)
        rigid = _is_rigid(tree, world, (-1200, 800), frame)
        world_p = _times(tree, world, position.outputs[0], True, (-1200, 200), "P (world)",
                         frame)
        world_n = _times(tree, normal_columns, normal, False, (-1200, -300), "normal (world)",
                         frame)

        def object_space(socket, translate, label, y):
            """A single value in world space, in object space (for the rigid branch)."""
            return _times(tree, local, socket, translate, (-900, y), label, frame)

        shared = _node(tree, "GeometryNodeGroup", (-500, 200), f"{model.name}: shared")
        shared.node_tree = ensure_shared_group(model, kinds, view_w)
        view_socket = _view_vector(tree, view_mode, camera_position)
        sources = {"P": _switch(tree, rigid, world_p, position.outputs[0], (-700, 100), "P"),
                   "normal": _switch(tree, rigid, world_n, normal, (-700, -100), "normal")}
        if view_socket is not None:
            sources["view_vector"] = _switch(
                tree, rigid, view_socket,
                object_space(view_socket, view_mode != "orthographic", "viewer (object)", 600),
                (-700, 400), "view_vector")
        sources.update({n: group_in.outputs[n] for n in model.inputs})

        def light_sources(rig, kind, y, used):
            """The rig's outputs, position and directions in object space when rigid."""
            found = {n: rig.outputs[n] for n in LIGHT_SOCKETS}
            for name, translate in (("light_vector", kind != "SUN"), ("spot_direction", False)):
                if name not in used:
                    continue
                found[name] = _switch(tree, rigid, rig.outputs[name],
                                      object_space(rig.outputs[name], translate,
                                                   f"{name} (object)", y), (-400, y), name)
            return found

        def feed(node, extra):
            for socket in node.inputs:
                source = extra.get(socket.name, sources.get(socket.name))
                if source is not None:
                    _link(tree, source, socket)
                elif socket.name == "view_vector":
                    socket.default_value = tuple(camera_position)

        feed(shared, {})
        shared_out = {s.name: s for s in shared.outputs}
        total = shared_out["Ambient"]
        for index, light in enumerate(light_objects):
            y = -250 - 300 * index
            rig = _node(tree, "GeometryNodeGroup", (-500, y), light.name)
            rig.node_tree = materials.ensure_light_rig(light, rebuild=False, tree_type=TREE)
            instances = []
            for number, falloff in enumerate(variants(model, kinds[index])):
                one = _node(tree, "GeometryNodeGroup", (-250, y - 150 * number),
                            f"{model.name}: {light.name}" + (f" ({falloff})" if falloff else ""))
                one.node_tree = ensure_light_group(model, kinds[index], view_w, falloff)
                one.width = 220
                moved = light_sources(rig, kinds[index], y, {s.name for s in one.inputs})
                feed(one, {**shared_out, **moved})
                instances.append(one.outputs["Radiance"])
            radiance = instances[0]
            if len(instances) > 1:
                radiance = _falloff_switch(tree, group_in.outputs["falloff"], model,
                                           instances, (-50, y))
            add = _node(tree, "ShaderNodeVectorMath", (0, y), f"+ {light.name}",
                        operation="ADD")
            _link(tree, total, add.inputs[0])
            _link(tree, radiance, add.inputs[1])
            total = add.outputs[0]
        clamp = _node(tree, "ShaderNodeVectorMath", (150, 0), "max(colour, 0)",
                      operation="MAXIMUM")
        _link(tree, total, clamp.inputs[0])
        clamp.inputs[1].default_value = (0.0, 0.0, 0.0)
        color = clamp.outputs[0]
        if frequency == "flat":
            on_faces = _node(tree, "GeometryNodeFieldOnDomain", (150, 0),
                             "per face: centroid, true normal", domain="FACE",
                             data_type="FLOAT_COLOR")
            _link(tree, color, on_faces.inputs[0])
            color = on_faces.outputs[0]
        # flat: one colour per face, stored per corner as the numpy pass stores it (a FACE
        # attribute is not a colour attribute: Workbench and the viewport could not show it)
        store = _node(tree, "GeometryNodeStoreNamedAttribute", (450, 300),
                      data_type="FLOAT_COLOR", domain="CORNER" if frequency == "flat" else domain)
        store.inputs["Name"].default_value = ATTRIBUTES[frequency]
        _link(tree, group_in.outputs["Geometry"], store.inputs["Geometry"])
        _link(tree, color, next(s for s in store.inputs if s.name == "Value" and s.enabled))
        _link(tree, store.outputs[0], group_out.inputs["Geometry"])

    names = ", ".join(o.name for o in light_objects) or "no lights"
    name = f"SM GN Modifier {model.name} {FREQUENCY_LABELS[frequency]} ({names})"[:63]
    return _ensure(MODIFIER_KIND, key, name, model, build)


def _falloff_switch(tree, falloff, model, instances, location):
    """The specialized light group's radiance when the falloff input is FAST_FALLOFF, the
    general one's otherwise."""
    x, y = location
    index = model.inputs["falloff"].choices.index(FAST_FALLOFF)
    same = _node(tree, "FunctionNodeCompare", (x - 150, y - 100), f"falloff is {FAST_FALLOFF}",
                 data_type="INT", operation="EQUAL")
    _link(tree, falloff, same.inputs[2])  # the INT "A"
    same.inputs[3].default_value = index  # the INT "B"
    switch = _node(tree, "GeometryNodeSwitch", (x, y), "falloff", input_type="RGBA")
    _link(tree, same.outputs[0], switch.inputs["Switch"])
    _link(tree, instances[0], switch.inputs["False"])
    _link(tree, instances[1], switch.inputs["True"])
    return switch.outputs[0]


def _view_vector(tree, view_mode, camera_position):
    """view_vector from the Active Camera: its position (perspective) or the unit vector
    towards it (orthographic), as ``scene.view_from_camera``; without a camera the numpy
    pass's fixed viewer, a constant."""
    if view_mode == "fixed":
        fixed = _node(tree, "ShaderNodeCombineXYZ", (-800, 400), "viewer: no camera")
        for socket, value in zip(fixed.inputs, camera_position):
            socket.default_value = value
        return fixed.outputs[0]
    camera = _node(tree, "GeometryNodeInputActiveCamera", (-1000, 400))
    info = _node(tree, "GeometryNodeObjectInfo", (-800, 400), "viewer",
                 transform_space="ORIGINAL")
    _link(tree, camera.outputs[0], info.inputs["Object"])
    if view_mode == "perspective":
        return info.outputs["Location"]
    direction = _node(tree, "FunctionNodeTransformDirection", (-600, 400))
    direction.inputs["Direction"].default_value = (0.0, 0.0, 1.0)  # minus the -Z axis
    _link(tree, info.outputs["Transform"], direction.inputs["Transform"])
    unit = _node(tree, "ShaderNodeVectorMath", (-400, 400), "towards the camera",
                 operation="NORMALIZE")
    _link(tree, direction.outputs[0], unit.inputs[0])
    return unit.outputs[0]


def lighting_kind(light_obj) -> str:
    from .scene import LIGHT_KINDS

    return LIGHT_KINDS[light_obj.data.type]


# --------------------------------------------------------------------------------------
# Modifiers on objects
# --------------------------------------------------------------------------------------

def modifier_name(model: Model, frequency: str) -> str:
    return f"Shading Models ({model.name}, {FREQUENCY_LABELS[frequency]})"


def is_our_modifier(modifier) -> bool:
    group = getattr(modifier, "node_group", None)
    return modifier.type == "NODES" and group is not None and nodes.is_ours(group, MODIFIER_KIND)


def our_modifiers(obj) -> list:
    return [m for m in obj.modifiers if is_our_modifier(m)]


def gouraud_domain(obj) -> str:
    """POINT where the mesh has one normal per vertex, else CORNER (as the numpy pass)."""
    return "POINT" if getattr(obj.data, "normals_domain", "CORNER") == "POINT" else "CORNER"


def view_mode(scene) -> tuple:
    """(mode, fixed position) for the scene's camera (see ``scene.scene_view``)."""
    from .scene import NO_CAMERA_VIEW

    if scene.camera is None:
        return "fixed", tuple(NO_CAMERA_VIEW.position)
    return ("orthographic" if scene.camera.data.type == "ORTHO" else "perspective"), \
        (0.0, 0.0, 10.0)


def _stored(value):
    """An input's value as stored (ID property floats are float32): comparable."""
    if hasattr(value, "to_list"):
        value = value.to_list()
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
        if _stored(modifier.get(item.identifier)) != _stored(value):
            modifier[item.identifier] = value
            changed = True
    if changed:  # an ID property set from Python tags nothing: say the object changed
        modifier.id_data.update_tag()
    return changed


def _domain(obj, frequency: str) -> str:
    return "FACE" if frequency == "flat" else gouraud_domain(obj)


def is_current(obj, model: Model, frequency: str, light_objects, scene) -> bool:
    """True when ``obj``'s modifier tree is the one ``apply_to_object`` would use now (same
    model version, frequency, normal domain, lights and their kinds, camera kind)."""
    found = our_modifiers(obj)
    if len(found) != 1 or found[0] != obj.modifiers[-1]:
        return False
    tree = found[0].node_group
    key = modifier_key(model, frequency, _domain(obj, frequency), light_objects,
                       *view_mode(scene))
    return tree.get(KEY_PROP) == key and tree.get(nodes.VERSION_PROP) == _version(model, key)


def apply_to_object(obj, model: Model, frequency: str, resolved: dict, light_objects,
                    scene):
    """Give ``obj`` our modifier (reusing one it has), last in its stack."""
    domain = _domain(obj, frequency)
    mode, position = view_mode(scene)
    tree = ensure_modifier_tree(model, frequency, domain, light_objects, mode, position)
    existing = our_modifiers(obj)
    modifier = existing[0] if existing else obj.modifiers.new(modifier_name(model, frequency),
                                                              "NODES")
    for extra in existing[1:]:
        obj.modifiers.remove(extra)
    modifier.name = modifier_name(model, frequency)
    if modifier.node_group is not tree:
        modifier.node_group = tree
    set_inputs(modifier, model, resolved)
    _show_in_viewport(obj.data, ATTRIBUTES[frequency])
    index = list(obj.modifiers).index(modifier)
    if index != len(obj.modifiers) - 1:
        obj.modifiers.move(index, len(obj.modifiers) - 1)
    return modifier


def _show_in_viewport(mesh, name: str) -> None:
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
    attribute; the trees nothing uses go with ``materials._remove_unused``."""
    found = our_modifiers(obj) if hasattr(obj, "modifiers") else []
    for modifier in found:
        obj.modifiers.remove(modifier)
    mesh = getattr(obj, "data", None)
    if found and mesh is not None and mesh.get(ACTIVE_COLOR_PROP) is not None:
        mesh.color_attributes.active_color_name = mesh[ACTIVE_COLOR_PROP]
        del mesh[ACTIVE_COLOR_PROP]
    return len(found)
