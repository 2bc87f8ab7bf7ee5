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
    IR is rewritten for Blender's field evaluator (``for_fields``: fewer per-point
    operations, the same values) and cut where light-dependent nodes read
    light-independent ones: the shared group computes those (N, V, ...) and the ambient
    term once per point (a second one, ``(unit normals)``, skips normalize(N) for a rigid
    transform), each light's group takes them as inputs (one group per kind, and per
    falloff variant, instanced once per light). One node per interned IR node. Model
    parameters are group inputs, fed by the modifier's inputs: a parameter change sets an
    input, never rebuilds the tree.
``SM GN Light <light>`` (a light rig, ``light_rigs.ensure_light_rig`` for Geometry Nodes)
    world location and -Z axis from an Object Info node, power, colour, spot size and blend
    from SUM drivers (no Python expression), the cone and intensity maths shared with the
    shader rigs.
``SM GN Modifier <model> ...`` (the modifier's tree)
    world-space positions (Self Object > Object Info > the world matrix) and normals (its
    inverse transpose, as the numpy pass: not renormalized, the formulas normalize), the viewer from the Active Camera node where the model reads V,
    the rigs, the shading groups, their sum, Store Named Attribute; for a rigid transform
    a Switch shades in object space instead (lights and viewer brought in).
``SM GN shadow ray``, ``SM GN caster size`` (one each per file)
    shadows: per casting light and caster, the numpy pass's shadow ray (``core.raycast``'s
    self-hit rule, ``SELF_HIT_RELATIVE_DISTANCE``) as Raycast nodes against the caster's
    own geometry (Blender 5.0 keeps its BVH between evaluations), and the casters' size
    that rule scales with. The casters are the shaded mesh itself (the modifier's input)
    and the scene's other casters (``scene_casters``; a mesh with live colours, or no other
    modifier, through its ``caster_proxy``, which carries a copy of the object's other
    modifiers: no dependency cycle). Degenerate and non-finite points are
    black as in the numpy pass (``_black_where_bad``).

Lights that cannot contribute when the modifier is built (hidden, no power, black) build
no nodes; a light added, deleted or retyped is picked up when the model is applied again
(live mode does that, see ``live``). Shared trees: objects with the same model, frequency,
normal domain, lights and shadow casters share one modifier tree and its shading groups.
"""

from __future__ import annotations

import hashlib

import bpy
import mathutils
import numpy as np

from ..core import frequencies, ir, lighting
from ..core.lighting import Light
from ..core.models import Model
from ..core.numerics import DEGENERATE_FACE_RELATIVE_AREA, SELF_HIT_RELATIVE_DISTANCE
from . import light_rigs, nodes, occluders, versions
from .node_build import math_node
from .sockets import MATH_INPUTS, XYZ, matrix_output, socket_in, socket_out

SHARED_KIND = "gn_shared"
LIGHT_GROUP_KIND = "gn_light"
MODIFIER_KIND = "gn_modifier"
KEY_PROP = "sm_key"
ACTIVE_COLOR_PROP = "sm_active_color_before"  # on a mesh: its active colour attribute
TREE = "GeometryNodeTree"

#: Bump when the emitted structure changes: every tree is rebuilt on next use.
GN_EMITTER_VERSION = 5

#: Prelude inputs that the light rig gives per light (renamed per light in the IR).
LIGHT_SOCKETS = ("light_vector", "light_color", "spot_direction", "spot_cos_half_angle",
                 "spot_smooth")
#: Prelude inputs fixed by the light's kind: bound as constants, so the IR folds them.
KIND_CONSTANTS = ("light_w", "light_is_spot", "light_is_area")

ATTRIBUTES = frequencies.ATTRIBUTES
FREQUENCY_LABELS = frequencies.LABELS

#: What the viewer is, for models that read V: (view_w, how the tree finds view_vector).
VIEW_MODES = {"perspective": 1.0, "orthographic": 0.0, "fixed": 1.0}


_IDENTITY = mathutils.Matrix.Identity(4)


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
    ``falloff`` choice when given), rewritten for fields (``for_fields``). A term that the
    binding changed is named for the variant (``attenuation_linear (sun)``), so the shared
    group never gives two variants' different values one name."""
    constants = lighting.light_bindings(Light(kind, 1.0))
    mapping = {n: ir.const(constants[n]) for n in KIND_CONSTANTS}
    qualifier = kind.lower()
    if falloff is not None:
        mapping["falloff"] = ir.const(float(model.inputs["falloff"].choices.index(falloff)))
        qualifier += f", {falloff}"
    bound = ir.replace_inputs([radiance] + [e for _, e, _ in terms], mapping)
    exprs = for_fields(bound)
    return exprs[0], [(n if b is old else f"{n} ({qualifier})", e, label)
                      for (n, old, label), b, e in zip(terms, bound[1:], exprs[1:])]


# --------------------------------------------------------------------------------------
# Lowering for fields (pure IR): fewer per-point operations, the same values
# --------------------------------------------------------------------------------------

#: The inputs that vary from point to point in a modifier's tree; everything else (model
#: parameters, the light rigs' outputs, the camera) is a single value, computed once.
VARYING = frozenset({"P", "normal"})


def for_fields(roots) -> list:
    """``roots`` (the first is the radiance, the rest its terms) rewritten so that Blender's
    field evaluator does less per point; the values are the same up to float rounding, and
    a product's sign, so its zeros, exactly. Measured per million points (bpy 5.0.1, CPU):
    a float3 add 0.5 ms, a Scale 0.66, a dot product 1.3, a length 1.9, a scalar operation
    0.15, Vector Math *Normalize* 3.7-4.1. So, from the radiance down (nodes only the terms
    read are rewritten alike):

    - ``normalize(v)`` is ``v * (1 / length(v))`` (about 2.8 ms; both give 0 for a zero
      vector: Math > Divide gives 0 for 1 / 0), the numpy pass's own lowering of it;
    - a product of colours or vectors is regrouped: its single-value factors multiplied
      together once (free), its per-point scalars together (scalar products), and one float3
      product for each (``kd * max(n.l, 0) * (light_color * attenuation)`` was three float3
      products per point, is one); a per-point sum of two such products times the rest is
      distributed (Blinn-Phong's ``(diff + spec) * E``: three float3 operations, not
      five; a sum, not a difference, whose terms cancel less often). Not done: ``dot(a, v * s)`` as ``dot(a, v) * s`` (one float3 product fewer,
      0.66 ms): it reorders a sum that cancels at the terminator, where the numpy pass,
      which does not do it either, would differ by more than the agreement allows
      (``program.REWRITES``' note)."""
    roots = list(roots)
    uses: dict[int, int] = {}
    for node in ir.walk(roots[:1]):
        for a in node.args:
            uses[id(a)] = uses.get(id(a), 0) + 1
    keep = []  # the Exprs made here stay alive, so no id is reused while the memos live
    varying: dict[int, bool] = {}

    def varies(e: ir.Expr) -> bool:
        if id(e) not in varying:
            for node in ir.walk([e]):
                if id(node) not in varying:
                    keep.append(node)
                    varying[id(node)] = (node.value in VARYING if node.op == "input"
                                         else any(varying[id(a)] for a in node.args))
        return varying[id(e)]

    def single_use(e: ir.Expr) -> bool:
        return uses.get(id(e), 0) == 1

    def product(factors):
        result = None
        for f in factors:
            result = f if result is None else ir.make("mul", result, f)
        return result

    memo: dict[int, ir.Expr] = {}

    def rewrite(e: ir.Expr) -> ir.Expr:
        if id(e) in memo:
            return memo[id(e)]
        if e.op == "normalize":
            v = rewrite(e.args[0])
            new = ir.make("mul", v, ir.make("div", ir.const(1.0), ir.make("length", v)))
        elif e.op == "mul" and e.type != ir.SCALAR and varies(e):
            leaves = []

            def leaves_of(node):
                found = []
                for a in node.args:
                    found += leaves_of(a) if a.op == "mul" and single_use(a) else [a]
                return found

            def collect(node):
                leaves.extend(rewrite(a) for a in leaves_of(node))

            collect(e)
            originals = {id(r): o for o, r in zip(leaves_of(e), leaves)}
            wide = [f for f in leaves if f.type != ir.SCALAR]
            scalars = [f for f in leaves if f.type == ir.SCALAR]
            once = [f for f in wide if not varies(f)]
            per_point = [f for f in wide if varies(f)]
            if once:  # single-value scalars go into the single-value colour, for free
                once += [f for f in scalars if not varies(f)]
                scalars = [f for f in scalars if varies(f)]
            else:  # per-point scalars first, the single ones last, then one float3 product
                scalars = [f for f in scalars if varies(f)] + \
                          [f for f in scalars if not varies(f)]
            parts = [_split_product(a, varies) for a in per_point[0].args] \
                if len(per_point) == 1 and per_point[0].op == "add" \
                and single_use(originals[id(per_point[0])]) else [None]
            if None not in parts:  # (a s + b t) u = (a u) s + (b u) t: 3 float3 ops, not 5
                new = ir.make(per_point[0].op, *(
                    ir.make("mul", product([f for f in (product(scalars), s) if f is not None]),
                            product(once + [w])) for s, w in parts))
            else:
                new = product([f for f in (product(scalars), product(once)) if f is not None]
                              + per_point)
        elif e.args:
            args = tuple(rewrite(a) for a in e.args)
            new = e if all(n is o for n, o in zip(args, e.args)) else ir.make(e.op, *args)
        else:
            new = e
        keep.append(new)
        memo[id(e)] = new
        return new

    for node in ir.walk(roots):  # children first: no deep recursion
        rewrite(node)
    return [memo[id(r)] for r in roots]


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


def _split_product(e: ir.Expr, varies):
    """(per-point scalar, single-value colour or vector) when ``e`` is their product, else
    None."""
    if e.op != "mul":
        return None
    a, b = e.args
    if b.type == ir.SCALAR:
        a, b = b, a
    if a.type == ir.SCALAR and b.type != ir.SCALAR and not varies(b):
        return a, b
    return None


def _unit_normal_mapping() -> dict:
    """``N = normalize(normal)`` (as ``for_fields`` writes it) -> ``normal``: for a rigid
    transform the normals are Blender's own, unit length already (the numpy pass skips the
    normalize there too, ``Transform.keeps_unit_normals``)."""
    normal = ir.inp("normal", lighting.PRELUDE_INPUTS["normal"])
    return {for_fields([ir.make("normalize", normal)])[0]: normal}


def shared_plan(model: Model, kinds, view_w: float,
                unit_normals: bool = False) -> nodes.GroupPlan:
    """What every light reads and does not depend on the light (N, V, ...), once per
    point, and the ambient term: outputs ``Ambient`` then the shared values by name.
    ``unit_normals``: the normals are unit length (``_unit_normal_mapping``); the outputs
    keep their names, so the light groups are the same."""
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
    if unit_normals:
        mapping = _unit_normal_mapping()
        names = list(outputs)
        outputs = dict(zip(names, ir.replace_nodes(list(outputs.values()), mapping)))
        term_list = list(terms.values())
        exprs = ir.replace_nodes([e for _, e, _ in term_list], mapping)
        terms = {id(e): (n, e, label) for (n, _, label), e in zip(term_list, exprs)}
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
    return [("INPUT", name, nodes.socket_type(spec)) for name, spec in model.inputs.items()]


_FIELD_SOCKETS = {ir.SCALAR: "NodeSocketFloat", ir.VECTOR: "NodeSocketVector",
                  ir.COLOR: "NodeSocketVector"}


def _plan_group(kind_prop: str, key: str, name: str, model: Model, make_plan):
    """A group emitted from ``make_plan()`` by the shared emitter (``nodes.TreeEmitter``)."""

    def build(group):
        p = make_plan()
        # colours travel as vectors: Vector Math computes them, and a Color socket (four
        # floats) between two of them is a conversion per point, twice (about 1 ms per
        # million points each way); parameters keep their Color sockets (single values)
        wanted = [("OUTPUT", n, _FIELD_SOCKETS[e.type]) for n, e in p.outputs.items()]
        wanted += [("INPUT", n, nodes.socket_type(model.inputs[n]) if n in model.inputs
                    else _FIELD_SOCKETS[t]) for n, t in p.inputs.items()]
        sockets = nodes.sync_interface(group, wanted)
        for in_out, socket_name, _ in wanted:
            item = sockets[(in_out, socket_name)]
            if in_out == "INPUT" and socket_name in model.inputs:
                nodes.configure_input(item, model.inputs[socket_name])
            elif in_out == "INPUT":
                item.description = nodes.PRELUDE_SOCKETS.get(
                    socket_name, "a value every light reads, computed once per point")
        group.nodes.clear()
        nodes.TreeEmitter(group, p).emit()

    return _ensure(kind_prop, key, name, model, build)


def ensure_shared_group(model: Model, kinds, view_w: float, unit_normals: bool = False):
    """``SM GN <model> shared``: per point, what every light reads (N, V, ...) and the
    ambient term; ``(unit normals)``: the same for a rigid transform (``shared_plan``)."""
    kinds = tuple(sorted(set(kinds)))
    key = f"{model.id}|shared|{','.join(kinds)}|{view_w:g}" + ("|unit" if unit_normals else "")
    name = f"SM GN {model.name} shared" + (" (unit normals)" if unit_normals else "")
    return _plan_group(SHARED_KIND, key, name, model,
                       lambda: shared_plan(model, kinds, view_w, unit_normals))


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
    _link(tree, matrix, socket_in(split, "Matrix"))
    columns = []
    for column in range(count):
        combine = _node(tree, "ShaderNodeCombineXYZ", (x + 200, y - 120 * column))
        combine.parent = frame
        for row in range(3):
            _link(tree, socket_out(split, matrix_output(column, row)),
                  socket_in(combine, XYZ[row]))
        columns.append(socket_out(combine, "Vector"))
    return columns


def _times(tree, columns, vector, translate: bool, location, label, frame):
    """The matrix of ``columns`` times ``vector``, plus the translation (the fourth column)
    when ``translate``, in Vector Math: Blender's Transform Point / Direction nodes took
    16 ms per million points here, against 3 ms for this (bpy 5.0.1). Returns the socket."""
    x, y = location
    components = _node(tree, "ShaderNodeSeparateXYZ", (x, y + 150))
    _link(tree, vector, socket_in(components, "Vector"))
    made = [components]
    total = None
    for axis in range(3):
        scaled = _node(tree, "ShaderNodeVectorMath", (x + 200, y - 120 * axis),
                       operation="SCALE")
        _link(tree, columns[axis], socket_in(scaled, "Vector"))
        _link(tree, socket_out(components, XYZ[axis]), socket_in(scaled, "Scale"))
        made.append(scaled)
        product = socket_out(scaled, "Vector")
        total = product if total is None else _add(tree, total, product,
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
            _link(tree, columns[i], socket_in(dot, "Vector"))
            _link(tree, columns[j], socket_in(dot, "Vector_001"))
            near = _node(tree, "ShaderNodeMath", (x + 200, y - 60 * (3 * i + j)),
                         operation="COMPARE")
            _link(tree, socket_out(dot, "Value"), socket_in(near, "Value"))
            socket_in(near, "Value_001").default_value = 1.0 if i == j else 0.0
            socket_in(near, "Value_002").default_value = RIGID_TOLERANCE
            for node in (dot, near):
                node.parent = frame
            if product is None:
                product = socket_out(near, "Value")
            else:
                both = _node(tree, "ShaderNodeMath", (x + 400, y - 60 * (3 * i + j)),
                             operation="MULTIPLY")
                both.parent = frame
                _link(tree, product, socket_in(both, "Value"))
                _link(tree, socket_out(near, "Value"), socket_in(both, "Value_001"))
                product = socket_out(both, "Value")
    product.node.label = "rigid: shade in object space"
    return product


def _switch(tree, rigid, world, local, location, label, input_type="VECTOR"):
    """``local`` when the transform is rigid, else ``world``: a Switch on a single value
    evaluates only the branch it takes."""
    switch = _node(tree, "GeometryNodeSwitch", location, label, input_type=input_type)
    _link(tree, rigid, switch.inputs["Switch"])
    _link(tree, world, switch.inputs["False"])
    _link(tree, local, switch.inputs["True"])
    return socket_out(switch, "Output")


_SWITCH_TYPES = {"VALUE": "FLOAT", "VECTOR": "VECTOR", "RGBA": "RGBA"}


def _add(tree, a, b, location, made):
    node = _node(tree, "ShaderNodeVectorMath", location, operation="ADD")
    _link(tree, a, socket_in(node, "Vector"))
    _link(tree, b, socket_in(node, "Vector_001"))
    made.append(node)
    return socket_out(node, "Vector")


def _normal_source(tree, domain: str):
    """The object-space normal field for ``domain`` (see ``corner_normals_native``)."""
    normal = _node(tree, "GeometryNodeInputNormal", (-1400, -250))
    if hasattr(normal, "legacy_corner_normals"):
        normal.legacy_corner_normals = False
    if domain != "CORNER" or corner_normals_native():
        return socket_out(normal, "Normal")
    # Blender 4.2: a sharp face's corners take its face normal, a smooth face's corners the
    # vertex normal. Exact for meshes whose faces are all flat or all smooth with no sharp
    # edge or custom normal; an approximation where smooth faces meet sharp edges.
    on_points = _node(tree, "GeometryNodeFieldOnDomain", (-1200, -150), "vertex normal",
                      domain="POINT", data_type="FLOAT_VECTOR")
    _link(tree, socket_out(normal, "Normal"), socket_in(on_points, "Value"))
    sharp = _node(tree, "GeometryNodeInputNamedAttribute", (-1400, -450), "sharp_face",
                  data_type="BOOLEAN")
    sharp.inputs["Name"].default_value = "sharp_face"
    switch = _node(tree, "GeometryNodeSwitch", (-1000, -250), "corner normal (4.2)",
                   input_type="VECTOR")
    _link(tree, sharp.outputs["Attribute"], switch.inputs["Switch"])
    _link(tree, socket_out(on_points, "Value"), switch.inputs["False"])
    _link(tree, socket_out(normal, "Normal"), switch.inputs["True"])
    return socket_out(switch, "Output")


# --------------------------------------------------------------------------------------
# Shadows: one Raycast per casting light per caster, the numpy pass's rule
# --------------------------------------------------------------------------------------

#: A sun's shadow ray length in world units (numpy: unbounded): far beyond any scene.
SUN_RAY_LENGTH = 1e30


def _vector(tree, operation, a, b, location, label="", frame=None, output="Vector"):
    """A Vector Math node on ``a`` and ``b`` (a socket, a Scale number, or None)."""
    node = _node(tree, "ShaderNodeVectorMath", location, label, operation=operation)
    _link(tree, a, socket_in(node, "Vector"))
    if b is not None:
        if isinstance(b, (int, float)):
            socket_in(node, "Scale").default_value = b
        else:
            _link(tree, b, socket_in(node, "Scale" if operation == "SCALE" else "Vector_001"))
    node.parent = frame
    return socket_out(node, output)


#: At most this many other objects get a Raycast of their own (per light); the smaller
#: ones beyond are joined into one geometry, whose BVH Blender builds anew on every
#: evaluation (1.4 s against 146 ms at 1M rays, issue 12) but whose node count stays
#: bounded (a Raycast per object would grow each tree with the scene).
SEPARATE_CASTERS = 8


def _split_casters(found):
    """(separate, joined): the SEPARATE_CASTERS casters with the most faces, the rest."""
    if len(found) <= SEPARATE_CASTERS:
        return list(found), []
    size = {o.name: len(o.data.polygons) if o.type == "MESH" else 0 for o, _ in found}
    ranked = sorted(found, key=lambda entry: (-size[entry[0].name], entry[0].name))
    return ranked[:SEPARATE_CASTERS], ranked[SEPARATE_CASTERS:]


def _object_info(tree, occluder, proxy, space, location, frame):
    node = _node(tree, "GeometryNodeObjectInfo", location, occluder.name,
                 transform_space=space)
    node.inputs["Object"].default_value = caster_proxy(occluder) if proxy else occluder
    node.parent = frame
    return node


class _Caster:
    """One shadow caster in the modifier's tree: its geometry in its own object space (the
    BVH Blender keeps between evaluations: Object Info *Original*; transforming the
    geometry into this object's space made Blender rebuild it on every evaluation, 400
    against 180 ms at 1M rays and 260k triangles here) and its world matrix."""

    def __init__(self, geometry, transform):
        self.geometry = geometry
        self.transform = transform


SHADOW_RAY_KIND = "gn_shadow_ray"
CASTER_SIZE_KIND = "gn_caster_size"


def _ensure_static(kind: str, name: str, sockets, build):
    """A group that depends on nothing but this emitter (one per file): the shadow ray
    and caster size groups, instanced per caster (a tree's node count, and so Blender's
    per-link cost, stays small: the same maths inline took a minute to build for four
    lights and three casters)."""
    version = f"{GN_EMITTER_VERSION}:{kind}"
    group = _find(kind, kind)
    if group is not None and group.get(nodes.VERSION_PROP) == version:
        return group
    if group is None:
        group = bpy.data.node_groups.new(name, TREE)
    nodes.sync_interface(group, sockets)
    group.nodes.clear()
    build(group, _node(group, "NodeGroupInput", (-800, 0)).outputs,
          _node(group, "NodeGroupOutput", (3600, 0)).inputs)
    group[nodes.ID_PROP] = kind
    group[nodes.KIND_PROP] = kind
    group[KEY_PROP] = kind
    group[nodes.VERSION_PROP] = version
    return group


def ensure_caster_size_group():
    """``SM GN caster size``: the largest absolute world coordinate of a geometry's points
    (Geometry, Transform -> Size)."""

    def build(tree, given, out):
        world = _times(tree, _columns(tree, given["Transform"], (-600, 0), None),
                       socket_out(_node(tree, "GeometryNodeInputPosition", (-300, 300)),
                                  "Position"),
                       True, (0, 0), "world position", None)
        absolute = _vector(tree, "ABSOLUTE", world, None, (600, 0))
        split = _node(tree, "ShaderNodeSeparateXYZ", (750, 0))
        _link(tree, absolute, socket_in(split, "Vector"))
        most = math_node(tree, "MAXIMUM", socket_out(split, "X"), socket_out(split, "Y"), (900, 0))
        most = math_node(tree, "MAXIMUM", most, socket_out(split, "Z"), (1050, 0))
        statistic = _node(tree, "GeometryNodeAttributeStatistic", (1200, 0),
                          domain="POINT", data_type="FLOAT")
        _link(tree, given["Geometry"], statistic.inputs["Geometry"])
        _link(tree, most, statistic.inputs["Attribute"])
        _link(tree, statistic.outputs["Max"], out["Size"])

    return _ensure_static(CASTER_SIZE_KIND, "SM GN caster size",
                          [("OUTPUT", "Size", "NodeSocketFloat"),
                           ("INPUT", "Geometry", "NodeSocketGeometry"),
                           ("INPUT", "Transform", "NodeSocketMatrix")], build)


def ensure_shadow_ray_group():
    """``SM GN shadow ray``: 1 where a caster (Geometry in its own space, Transform its
    world matrix) blocks the ray from Start along the unit Direction for Reach (world
    units), with the self-hit rule of Min Distance and the own-face rule: Own Face, the
    index of the caster's face the ray starts from (flat), Own Vertex, the vertex it starts
    from, whose faces are its own (Gouraud); -1: none. 0 elsewhere (``_caster_blocks``)."""

    def build(tree, given, out):
        invert = _node(tree, "FunctionNodeInvertMatrix", (-600, -600))
        transpose = _node(tree, "FunctionNodeTransposeMatrix", (-450, -600))
        _link(tree, given["Transform"], socket_in(invert, "Matrix"))
        _link(tree, socket_out(invert, "Matrix"), socket_in(transpose, "Matrix"))
        to_local = _columns(tree, socket_out(invert, "Matrix"), (-300, -600), None)
        normal_out = _columns(tree, socket_out(transpose, "Matrix"), (-300, -1100), None, 3)
        _link(tree, _caster_blocks(tree, given["Geometry"], to_local, normal_out,
                                   given["Start"], given["Direction"], given["Reach"],
                                   given["Min Distance"], (0, 0), None, given["Own Face"],
                                   given["Own Vertex"]),
              out["Blocked"])

    return _ensure_static(SHADOW_RAY_KIND, "SM GN shadow ray",
                          [("OUTPUT", "Blocked", "NodeSocketFloat"),
                           ("INPUT", "Geometry", "NodeSocketGeometry"),
                           ("INPUT", "Transform", "NodeSocketMatrix"),
                           ("INPUT", "Start", "NodeSocketVector"),
                           ("INPUT", "Direction", "NodeSocketVector"),
                           ("INPUT", "Reach", "NodeSocketFloat"),
                           ("INPUT", "Min Distance", "NodeSocketFloat"),
                           ("INPUT", "Own Face", "NodeSocketFloat"),
                           ("INPUT", "Own Vertex", "NodeSocketFloat")], build)


def _group_node(tree, group, location, label, frame, **links):
    node = _node(tree, "GeometryNodeGroup", location, label)
    node.node_tree = group
    node.parent = frame
    for name, source in links.items():
        _link(tree, source, node.inputs[name.replace("_", " ").title()
                                         if name != "min_distance" else "Min Distance"])
    return node


def _scene_scale(tree, casters, location, frame):
    """max(1, the largest absolute world coordinate of the casters' points): the ray
    caster's ``scale``, so the self-hit distance is the numpy pass's."""
    x, y = location
    largest = 1.0
    for number, caster in enumerate(casters):
        size = _group_node(tree, ensure_caster_size_group(), (x, y - 200 * number),
                           "caster size", frame, geometry=caster.geometry,
                           transform=caster.transform)
        largest = math_node(tree, "MAXIMUM", socket_out(size, "Size"), largest, (x + 200, y - 200 * number),
                        frame=frame)
    return largest


#: Raycasts per shadow ray and caster: Blender's Raycast gives the closest hit only, so
#: where it is one the self-hit rule rejects (a face next to the point, met at a grazing
#: angle near a terminator: measured on a torus), the next cast goes on from there.
SHADOW_RAY_CASTS = 2


def _hit_face_index(tree, cast, location, frame):
    """Make ``cast`` (a Raycast) give the index of the face it hits as its Attribute. Its
    'Nearest' sampling takes the field at the hit triangle's nearest corner (measured on
    4.5 and 5.3: an Index field gives corner indices), so the field is each corner's face
    (Face of Corner); a float, exact up to 2^24 faces. Blender 4.x has the sampling as
    the node's ``mapping``, 5.x as its Interpolation menu input."""
    if "Interpolation" in cast.inputs:
        cast.inputs["Interpolation"].default_value = "Nearest"
    else:
        cast.mapping = "NEAREST"
    face = _node(tree, "GeometryNodeFaceOfCorner", location, "hit face")
    face.parent = frame
    _link(tree, face.outputs["Face Index"], cast.inputs["Attribute"])


#: Corners of a hit face compared with the ray's own vertex (Gouraud's own-face rule): a
#: face of more corners is one of the vertex's own only through its first ones (its
#: triangles through the vertex are skipped by the plane rule anyway).
OWN_VERTEX_CORNERS = 4


def _face_has_vertex(tree, face, vertex, location, frame):
    """1 where ``face`` (a face index of the shaded mesh) has a corner at ``vertex``, among
    its first OWN_VERTEX_CORNERS corners; 0 elsewhere (and for vertex -1)."""
    x, y = location
    found = None
    for k in range(OWN_VERTEX_CORNERS):
        corners = _node(tree, "GeometryNodeCornersOfFace", (x, y - 180 * k), "corner of hit face")
        corners.parent = frame
        _link(tree, face, corners.inputs["Face Index"])
        corners.inputs["Sort Index"].default_value = k
        of = _node(tree, "GeometryNodeVertexOfCorner", (x + 180, y - 180 * k))
        of.parent = frame
        _link(tree, corners.outputs["Corner Index"], of.inputs["Corner Index"])
        same = math_node(tree, "COMPARE", of.outputs["Vertex Index"], vertex,
                     (x + 360, y - 180 * k), frame=frame)
        socket_in(same.node, MATH_INPUTS[2]).default_value = 0.5  # integer-valued floats
        exists = math_node(tree, "LESS_THAN", float(k), corners.outputs["Total"],
                       (x + 360, y - 180 * k - 90), frame=frame)
        here = math_node(tree, "MULTIPLY", same, exists, (x + 520, y - 180 * k), frame=frame)
        found = here if found is None else math_node(tree, "MAXIMUM", found, here,
                                                 (x + 680, y - 180 * k), frame=frame)
    return found


def _caster_blocks(tree, geometry, to_local, normal_out, start, direction, reach,
                   min_distance, location, frame, own_face=None, own_vertex=None):
    """1 where ``caster`` blocks the ray from ``start`` (world, ``min_distance`` past the
    point) along the unit ``direction`` for ``reach`` (world), 0 elsewhere. The ray is
    taken into the caster's space (the hit or miss of a segment is kept by an affine map);
    a hit counts only where the point is farther than ``min_distance`` from the hit
    triangle's plane: (distance from the point) |d . n_world| with
    d . n_world = (caster's d) . n / |n_world|; and, the own-face rule (``core.raycast``),
    only where the hit face is not ``own_face`` (a socket: the face the ray starts from,
    -1 for none), so a bent quad does not shadow its own centroid, nor a face with a corner
    at ``own_vertex`` (the vertex the ray starts from, -1 for none)."""
    x, y = location
    source = _times(tree, to_local, start, True, (x, y), "ray start (caster)", frame)
    along = _times(tree, to_local, direction, False, (x, y - 350),
                   "ray direction (caster)", frame)
    stretch = _vector(tree, "LENGTH", along, None, (x + 600, y - 350), frame=frame,
                      output="Value")  # caster units per world unit along the ray
    begin, remaining, going, blocked = min_distance, reach, None, None
    for number in range(SHADOW_RAY_CASTS):
        cx, cy = x + 900 + 1600 * number, y
        length = math_node(tree, "MULTIPLY", stretch, remaining, (cx - 150, cy - 150),
                       frame=frame)
        if going is not None:  # only where the previous hit did not count
            length = math_node(tree, "MULTIPLY", length, going, (cx - 150, cy - 250), frame=frame)
        cast = _node(tree, "GeometryNodeRaycast", (cx, cy), "shadow ray")
        cast.parent = frame
        _link(tree, geometry, cast.inputs["Target Geometry"])
        if own_face is not None:
            _hit_face_index(tree, cast, (cx - 200, cy + 150), frame)
        _link(tree, source, cast.inputs["Source Position"])
        _link(tree, along, cast.inputs["Ray Direction"])
        _link(tree, length, cast.inputs["Ray Length"])
        t = math_node(tree, "DIVIDE", cast.outputs["Hit Distance"], stretch, (cx + 200, cy),
                  frame=frame)
        from_point = math_node(tree, "ADD", t, begin, (cx + 350, cy), frame=frame)
        dot = _node(tree, "ShaderNodeVectorMath", (cx + 200, cy - 150),
                    operation="DOT_PRODUCT")
        dot.parent = frame
        _link(tree, along, socket_in(dot, "Vector"))
        _link(tree, cast.outputs["Hit Normal"], socket_in(dot, "Vector_001"))
        cosine = math_node(tree, "ABSOLUTE", dot.outputs["Value"], None, (cx + 350, cy - 150),
                       frame=frame)
        height = math_node(tree, "MULTIPLY", from_point, cosine, (cx + 500, cy), frame=frame)
        normal = _times(tree, normal_out, cast.outputs["Hit Normal"], False,
                        (cx + 200, cy - 300), "hit normal (world)", frame)
        scale = _vector(tree, "LENGTH", normal, None, (cx + 800, cy - 300), frame=frame,
                        output="Value")
        near = math_node(tree, "MULTIPLY", scale, min_distance, (cx + 950, cy - 300),
                     frame=frame)
        beyond = math_node(tree, "GREATER_THAN", height, near, (cx + 1100, cy),
                       "beyond the self-hit distance", frame)
        if own_face is not None:  # |hit face - own face| > 0.5: another face
            other = math_node(tree, "SUBTRACT", cast.outputs["Attribute"], own_face,
                          (cx + 950, cy + 150), frame=frame)
            other = math_node(tree, "GREATER_THAN", math_node(tree, "ABSOLUTE", other, None,
                                                      (cx + 1100, cy + 150), frame=frame),
                          0.5, (cx + 1250, cy + 150), "not its own face", frame)
            if own_vertex is not None:
                around = _face_has_vertex(tree, cast.outputs["Attribute"], own_vertex,
                                          (cx + 950, cy + 900), frame)
                other = math_node(tree, "MULTIPLY", other, math_node(
                    tree, "SUBTRACT", 1.0, around, (cx + 1650, cy + 900), frame=frame),
                    (cx + 1650, cy + 150), "not a face of its vertex", frame)
            beyond = math_node(tree, "MULTIPLY", beyond, other, (cx + 1250, cy + 50),
                           frame=frame)
        counts = math_node(tree, "MULTIPLY", cast.outputs["Is Hit"], beyond, (cx + 1250, cy),
                       frame=frame)
        blocked = counts if blocked is None else math_node(tree, "MAXIMUM", blocked, counts,
                                                       (cx + 1400, cy), frame=frame)
        if number + 1 == SHADOW_RAY_CASTS:
            break
        going = math_node(tree, "SUBTRACT", cast.outputs["Is Hit"], counts, (cx + 1250, cy - 150),
                      "hit rejected: go on", frame)
        step = _vector(tree, "SCALE", along, min_distance, (cx + 200, cy - 500), frame=frame)
        source = _vector(tree, "ADD", cast.outputs["Hit Position"], step, (cx + 350, cy - 500),
                         frame=frame)
        begin = math_node(tree, "ADD", from_point, min_distance, (cx + 500, cy - 500), frame=frame)
        end = math_node(tree, "ADD", reach, min_distance, (cx + 500, cy - 600), frame=frame)
        remaining = math_node(tree, "MAXIMUM", math_node(tree, "SUBTRACT", end, begin,
                                                 (cx + 650, cy - 600), frame=frame),
                          0.0, (cx + 800, cy - 600), frame=frame)
    return blocked


def _visibility(tree, casters, light_vector, kind, world_p, min_distance, location, frame,
                own_face=None, own_vertex=None):
    """1 where no caster is hit between the point and the light (its centre, or towards
    the sun), 0 where one is: the numpy pass's rule (``core.raycast``). The ray starts
    ``min_distance`` along itself from the point and stops as far before the light (so
    the point's own faces are never hit); a hit counts only where the point is farther
    than ``min_distance`` from the hit triangle's plane (coplanar faces, grazing light),
    and, on the first caster, not on ``own_face`` (a socket: the face index flat points
    start from when the shaded mesh casts) nor on a face with a corner at ``own_vertex``
    (Gouraud's vertex); None: every face may hit.
    Blender's Raycast gives the closest hit only: a rejected grazing hit hides what lies
    beyond it on that ray (docs/geometry-nodes.md)."""
    x, y = location
    if kind == "SUN":
        direction = light_vector  # the unit vector towards the sun
        reach = SUN_RAY_LENGTH
    else:
        offset = _vector(tree, "SUBTRACT", light_vector, world_p, (x, y), frame=frame)
        distance = _vector(tree, "LENGTH", offset, None, (x + 150, y - 60), frame=frame,
                           output="Value")
        direction = _vector(tree, "NORMALIZE", offset, None, (x + 150, y), frame=frame)
        reach = math_node(tree, "MULTIPLY_ADD", min_distance, -2.0, (x + 300, y - 60),
                      frame=frame)
        _link(tree, distance, socket_in(reach.node, "Value_002"))
    step = _vector(tree, "SCALE", direction, min_distance, (x + 300, y), frame=frame)
    start = _vector(tree, "ADD", world_p, step, (x + 450, y), "shadow ray start",
                    frame=frame)
    blocked = None
    for number, caster in enumerate(casters):
        ray = _group_node(tree, ensure_shadow_ray_group(), (x + 600, y - 200 * number),
                          "shadow ray", frame, geometry=caster.geometry,
                          transform=caster.transform, start=start, direction=direction,
                          min_distance=min_distance)
        for name, own in (("Own Face", own_face), ("Own Vertex", own_vertex)):
            if number == 0 and own is not None:
                _link(tree, own, ray.inputs[name])
            else:
                ray.inputs[name].default_value = -1.0
        if isinstance(reach, float):
            ray.inputs["Reach"].default_value = reach
        else:
            _link(tree, reach, ray.inputs["Reach"])
        hit = socket_out(ray, "Blocked")
        blocked = hit if blocked is None else math_node(tree, "MAXIMUM", blocked, hit,
                                                    (x + 800, y - 200 * number), frame=frame)
    visible = math_node(tree, "SUBTRACT", 1.0, blocked, (x + 1000, y), "visible", frame)
    return visible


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
        elif any(o.name in shaded for m in others for o in _objects_read(m)):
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


def _existing_proxy(obj):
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
    proxy = _existing_proxy(obj)
    if proxy is None:
        proxy = bpy.data.objects.new(f"SM caster {obj.name}"[:63], obj.data)
        proxy.parent = obj
        proxy.hide_render = True
        proxy.hide_select = True
    proxy[CASTER_PROP] = obj.name
    if proxy.data != obj.data:
        proxy.data = obj.data
    if proxy.matrix_parent_inverse != _IDENTITY or proxy.matrix_basis != _IDENTITY:
        proxy.matrix_parent_inverse = _IDENTITY
        proxy.matrix_basis = _IDENTITY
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
_UNCOPIED = frozenset({"rna_type", "name", "type", "is_active", "is_override_data",
                       "show_expanded", "persistent_uid", "execution_time"})


def _settings(modifier) -> dict:
    """A modifier's settings as a copy needs them: its writable RNA properties (pointers
    too: an Array's offset object, a Nodes modifier's group) and, for a Nodes modifier,
    its inputs (``versions.modifier_input_values``)."""
    found = {}
    for prop in modifier.bl_rna.properties:
        if prop.identifier in _UNCOPIED or prop.is_readonly or prop.type == "COLLECTION":
            continue
        value = getattr(modifier, prop.identifier)
        found[prop.identifier] = tuple(value) if getattr(prop, "is_array", False) else value
    if modifier.type == "NODES":
        for key, value in versions.modifier_input_values(modifier).items():
            found[INPUT_PREFIX + key] = value
    return found


#: How ``_settings`` names a Nodes modifier's input setting beside its RNA properties.
INPUT_PREFIX = "input:"


def _objects_read(modifier) -> list:
    """The objects a modifier's settings point at (its copy on a proxy depends on them)."""
    return [v for v in _settings(modifier).values() if isinstance(v, bpy.types.Object)]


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
        mine, theirs = _settings(a), _settings(b)
        return a.type == b.type and a.name == b.name and all(
            mine.get(k) == v for k, v in theirs.items() if f"{index}:{k}" not in refused)

    if len(have) == len(wanted) and all(same(a, b, i)
                                        for i, (a, b) in enumerate(zip(have, wanted))):
        return False
    proxy.modifiers.clear()
    refused = []
    for index, source in enumerate(wanted):
        copy = proxy.modifiers.new(source.name, source.type)
        for name, value in _settings(source).items():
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

def modifier_key(model: Model, frequency: str, domain: str, light_objects, view_mode: str,
                 camera_position=(0.0, 0.0, 10.0), shadows: Shadows | None = None) -> str:
    """What a modifier tree is built for: a tree of another key is another tree (the
    shadows part names the casting lights and the casters: toggling a light's Cast Shadow
    or an object's shadow visibility, adding or removing a caster changes it)."""
    uses_view = reads_view(model)
    return (f"{model.id}|{frequency}|{domain}|{_lights_key(light_objects)}|"
            f"{view_mode if uses_view else '-'}|{tuple(camera_position) if uses_view else ''}"
            f"{shadows.key() if shadows is not None else ''}")


def ensure_modifier_tree(model: Model, frequency: str, domain: str, light_objects,
                         view_mode: str, camera_position=(0.0, 0.0, 10.0),
                         shadows: Shadows | None = None):
    """The modifier's tree: world-space geometry, rigs, the shading group, shadow rays,
    the store."""
    light_objects = list(light_objects)
    kinds = [lighting_kind(o) for o in light_objects]
    uses_view = reads_view(model)
    view_w = VIEW_MODES[view_mode] if uses_view else 1.0
    shadows = shadows if shadows is not None and shadows.any else None
    key = modifier_key(model, frequency, domain, light_objects, view_mode, camera_position,
                       shadows)

    def build(tree):
        wanted = [("OUTPUT", "Geometry", "NodeSocketGeometry"),
                  ("INPUT", "Geometry", "NodeSocketGeometry")] + _parameter_sockets(model)
        sockets = nodes.sync_interface(tree, wanted)
        for name, spec in model.inputs.items():
            nodes.configure_input(sockets[("INPUT", name)], spec)
        if tree.animation_data:
            tree.animation_data_clear()
        tree.nodes.clear()
        group_in = _node(tree, "NodeGroupInput", (-1700, 300))
        group_out = _node(tree, "NodeGroupOutput", (900, 300))

        frame = _node(tree, "NodeFrame", (0, 0), "world space: positions and normals as the "
                                                 "numpy pass (inverse transpose for normals)")
        self_object = _node(tree, "GeometryNodeSelfObject", (-1900, -100))
        info = _node(tree, "GeometryNodeObjectInfo", (-1750, -100), transform_space="ORIGINAL")
        _link(tree, socket_out(self_object, "Self Object"), info.inputs["Object"])
        position = _node(tree, "GeometryNodeInputPosition", (-1600, 0))
        invert = _node(tree, "FunctionNodeInvertMatrix", (-1750, -400))
        transpose = _node(tree, "FunctionNodeTransposeMatrix", (-1600, -400))
        _link(tree, info.outputs["Transform"], socket_in(invert, "Matrix"))
        _link(tree, socket_out(invert, "Matrix"), socket_in(transpose, "Matrix"))
        for node in (self_object, info, position, invert, transpose):
            node.parent = frame
        world = _columns(tree, info.outputs["Transform"], (-1600, 300), frame)
        normal_columns = _columns(tree, socket_out(transpose, "Matrix"), (-1600, -600), frame, 3)
        local = _columns(tree, invert.outputs["Matrix"], (-1600, -1000), frame)
        normal = _normal_source(tree, domain)
        rigid = _is_rigid(tree, world, (-1200, 800), frame)
        world_p = _times(tree, world, socket_out(position, "Position"), True, (-1200, 200), "P (world)",
                         frame)
        world_n = _times(tree, normal_columns, normal, False, (-1200, -300), "normal (world)",
                         frame)

        def object_space(socket, translate, label, y):
            """A single value in world space, in object space (for the rigid branch)."""
            return _times(tree, local, socket, translate, (-900, y), label, frame)

        shared = _node(tree, "GeometryNodeGroup", (-500, 200), f"{model.name}: shared")
        shared.node_tree = ensure_shared_group(model, kinds, view_w)
        view_socket = _view_vector(tree, view_mode, camera_position)
        sources = {"P": _switch(tree, rigid, world_p, socket_out(position, "Position"),
                                 (-700, 100), "P"),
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
        # rigid: the normals are unit, N = normalize(normal) is skipped (3.7 ms per million
        # points); only the outputs that differ are switched
        general = shared_plan(model, kinds, view_w).outputs
        unit = shared_plan(model, kinds, view_w, unit_normals=True).outputs
        if any(unit[n] is not general[n] for n in general):
            unit_shared = _node(tree, "GeometryNodeGroup", (-500, 500),
                                f"{model.name}: shared (unit normals)")
            unit_shared.node_tree = ensure_shared_group(model, kinds, view_w, True)
            feed(unit_shared, {})
            for number, name in enumerate(n for n in general if unit[n] is not general[n]):
                shared_out[name] = _switch(tree, rigid, shared_out[name],
                                           unit_shared.outputs[name],
                                           (-300, 500 - 100 * number), name,
                                           _SWITCH_TYPES[shared_out[name].type])
        total = shared_out["Ambient"]
        if shadows is not None:
            shadow_frame = _node(tree, "NodeFrame", (0, 0), "shadows: one Raycast per light "
                                 "per caster, the numpy pass's self-hit rule")
            casters = []
            if shadows.self_casts:  # its own evaluated geometry: no Object Info of itself
                casters.append(_Caster(group_in.outputs["Geometry"], info.outputs["Transform"]))
            separate, joined = _split_casters(shadows.occluders)
            for number, (occluder, proxy) in enumerate(separate):
                other = _object_info(tree, occluder, proxy, "ORIGINAL",
                                     (-1700, -2600 - 600 * number), shadow_frame)
                casters.append(_Caster(other.outputs["Geometry"], other.outputs["Transform"]))
            if joined:  # in this object's space (Relative), so its transform is this one's
                join = _node(tree, "GeometryNodeJoinGeometry", (-1500, -2600 - 600 * len(
                    separate)), f"{len(joined)} small casters, joined")
                join.parent = shadow_frame
                for number, (occluder, proxy) in enumerate(joined):
                    other = _object_info(tree, occluder, proxy, "RELATIVE",
                                         (-1700, -2600 - 600 * len(separate) - 200 * number),
                                         shadow_frame)
                    _link(tree, other.outputs["Geometry"], socket_in(join, "Geometry"))
                casters.append(_Caster(socket_out(join, "Geometry"), info.outputs["Transform"]))
            scale = _scene_scale(tree, casters, (-1500, -1500), shadow_frame)
            # the own-face rule on the shaded mesh itself: flat, a face never shadows its
            # centroid (the Index there is the face's: the colour is evaluated on the face
            # domain, Field on Domain below); Gouraud, no face around a vertex shadows it
            # (the Index is the vertex's, or on the corner domain the corner's, whose
            # vertex Vertex of Corner gives)
            own_face = own_vertex = None
            if shadows.self_casts:
                index = _node(tree, "GeometryNodeInputIndex", (-1500, -1800), "own index")
                index.parent = shadow_frame
                if frequency == "flat":
                    own_face = index.outputs[0]
                elif domain == "POINT":
                    own_vertex = index.outputs[0]
                else:
                    of = _node(tree, "GeometryNodeVertexOfCorner", (-1300, -1800),
                               "own vertex")
                    of.parent = shadow_frame
                    _link(tree, index.outputs[0], of.inputs["Corner Index"])
                    own_vertex = of.outputs["Vertex Index"]
            min_distance = math_node(tree, "MULTIPLY", scale, SELF_HIT_RELATIVE_DISTANCE,
                                 (-100, -1500), "self-hit distance", shadow_frame)
        for index, light in enumerate(light_objects):
            y = -250 - 300 * index
            rig = _node(tree, "GeometryNodeGroup", (-500, y), light.name)
            rig.node_tree = light_rigs.ensure_light_rig(light, rebuild=False, tree_type=TREE)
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
            if shadows is not None and shadows.casting[index]:
                visible = _visibility(tree, casters, rig.outputs["light_vector"],
                                      kinds[index], world_p, min_distance,
                                      (100, -2000 - 1500 * index), shadow_frame, own_face,
                                      own_vertex)
                radiance = _vector(tree, "SCALE", radiance, visible, (-50, y - 100),
                                   f"{light.name} x visibility")
            add = _node(tree, "ShaderNodeVectorMath", (0, y), f"+ {light.name}",
                        operation="ADD")
            _link(tree, total, socket_in(add, "Vector"))
            _link(tree, radiance, socket_in(add, "Vector_001"))
            total = socket_out(add, "Vector")
        clamp = _node(tree, "ShaderNodeVectorMath", (150, 0), "max(colour, 0)",
                      operation="MAXIMUM")
        _link(tree, total, socket_in(clamp, "Vector"))
        socket_in(clamp, "Vector_001").default_value = (0.0, 0.0, 0.0)
        color = _black_where_bad(tree, socket_out(clamp, "Vector"),
                                 socket_out(position, "Position"), normal,
                                 group_in.outputs["Geometry"], frequency, (300, 0))
        if frequency == "flat":
            on_faces = _node(tree, "GeometryNodeFieldOnDomain", (150, 0),
                             "per face: centroid, true normal", domain="FACE",
                             data_type="FLOAT_COLOR")
            _link(tree, color, socket_in(on_faces, "Value"))
            color = socket_out(on_faces, "Value")
        # flat: one colour per face, stored per corner as the numpy pass stores it (a FACE
        # attribute is not a colour attribute: Workbench and the viewport could not show it)
        store = _node(tree, "GeometryNodeStoreNamedAttribute", (450, 300),
                      data_type="FLOAT_COLOR", domain="CORNER" if frequency == "flat" else domain)
        store.inputs["Name"].default_value = ATTRIBUTES[frequency]
        _link(tree, group_in.outputs["Geometry"], store.inputs["Geometry"])
        _link(tree, color, socket_in(store, "Value"))
        _link(tree, socket_out(store, "Geometry"), group_out.inputs["Geometry"])

    names = ", ".join(o.name for o in light_objects) or "no lights"
    name = f"SM GN Modifier {model.name} {FREQUENCY_LABELS[frequency]} ({names})"[:63]
    return _ensure(MODIFIER_KIND, key, name, model, build)


def _black_where_bad(tree, color, position, normal, geometry, frequency, location):
    """``color``, black where the numpy pass makes a point black (``shading.shade_points``):
    a zero normal, a non-finite position, normal or colour (x . 0 is NaN exactly for
    those), and for flat a degenerate face: ``geometry.degenerate_faces``'s bound, twice
    the face's area times its normal's largest component (Newell's |n|_max) at most
    DEGENERATE_FACE_RELATIVE_AREA times the mesh's squared extent (the numpy pass tests
    the face's own extent: a superset, see docs/geometry-nodes.md)."""
    x, y = location
    frame = _node(tree, "NodeFrame", (x, y), "black where the numpy pass is: zero normal, "
                                             "non-finite, degenerate face")
    made = []

    def vector(operation, a, b, dy):
        node = _node(tree, "ShaderNodeVectorMath", (x, y - dy), operation=operation)
        _link(tree, a, socket_in(node, "Vector"))
        if isinstance(b, tuple):
            socket_in(node, "Vector_001").default_value = b
        elif b is not None:
            _link(tree, b, socket_in(node, "Vector_001"))
        made.append(node)
        return socket_out(node, "Value" if operation in ("DOT_PRODUCT", "LENGTH") else "Vector")

    def math(operation, a, b, dy):
        out = math_node(tree, operation, a, b, (x + 200, y - dy), frame=frame)
        return out

    zero = (0.0, 0.0, 0.0)
    # position + normal is finite exactly where both are: the normal (object space,
    # Blender's) is unit or zero, too small to overflow any finite position. A float3 add
    # costs 0.5 ms per million points here, a dot product 1.3, an absolute value 2.
    nan_if_bad = math("ADD", vector("DOT_PRODUCT", color, zero, 0),
                      vector("DOT_PRODUCT", vector("ADD", position, normal, 60), zero, 120), 60)
    good = math("COMPARE", nan_if_bad, 0.0, 120)  # NaN compares false
    socket_in(good.node, "Value_002").default_value = 0.0
    nonzero = _node(tree, "FunctionNodeCompare", (x, y - 180), "normal != 0",
                    data_type="VECTOR", mode="ELEMENT", operation="NOT_EQUAL")
    _link(tree, normal, socket_in(nonzero, "A"))  # the enabled (vector) A and B
    socket_in(nonzero, "B").default_value = zero
    socket_in(nonzero, "Epsilon").default_value = 0.0
    made.append(nonzero)
    good = math("MULTIPLY", good, socket_out(nonzero, "Result"), 240)
    if frequency == "flat":
        area = _node(tree, "GeometryNodeInputMeshFaceArea", (x, y - 300))
        box = _node(tree, "GeometryNodeBoundBox", (x, y - 400))
        made += [area, box]
        _link(tree, geometry, box.inputs["Geometry"])
        extent = _node(tree, "ShaderNodeSeparateXYZ", (x, y - 500))
        made.append(extent)
        _link(tree, vector("SUBTRACT", box.outputs["Max"], box.outputs["Min"], 450),
              socket_in(extent, "Vector"))
        size = math("MAXIMUM", math("MAXIMUM", socket_out(extent, "X"),
                                     socket_out(extent, "Y"), 450),
                    socket_out(extent, "Z"), 500)
        bound = math("MULTIPLY", math("MULTIPLY", size, size, 550),
                     DEGENERATE_FACE_RELATIVE_AREA, 600)
        bound = math("MAXIMUM", bound, 0.0, 620)  # a NaN extent (NaN corners) gives 0
        largest = _node(tree, "ShaderNodeSeparateXYZ", (x, y - 650))
        made.append(largest)
        _link(tree, vector("ABSOLUTE", normal, None, 650), socket_in(largest, "Vector"))
        component = math("MAXIMUM", math("MAXIMUM", socket_out(largest, "X"),
                                         socket_out(largest, "Y"), 650),
                         socket_out(largest, "Z"), 700)
        newell = math("MULTIPLY", math("MULTIPLY", socket_out(area, "Area"), 2.0, 750),
                      component, 800)
        good = math("MULTIPLY", good, math("GREATER_THAN", newell, bound, 850), 850)
    for node in made:
        node.parent = frame
    switch = _node(tree, "GeometryNodeSwitch", (x + 400, y), "black where bad",
                   input_type="VECTOR")
    _link(tree, good, switch.inputs["Switch"])
    switch.inputs["False"].default_value = zero
    _link(tree, color, switch.inputs["True"])
    return socket_out(switch, "Output")


def _falloff_switch(tree, falloff, model, instances, location):
    """The specialized light group's radiance when the falloff input is FAST_FALLOFF, the
    general one's otherwise."""
    x, y = location
    index = model.inputs["falloff"].choices.index(FAST_FALLOFF)
    same = _node(tree, "FunctionNodeCompare", (x - 150, y - 100), f"falloff is {FAST_FALLOFF}",
                 data_type="INT", operation="EQUAL")
    _link(tree, falloff, socket_in(same, "A"))  # the enabled (integer) A and B
    socket_in(same, "B").default_value = index
    switch = _node(tree, "GeometryNodeSwitch", (x, y), "falloff", input_type="VECTOR")
    _link(tree, socket_out(same, "Result"), switch.inputs["Switch"])
    _link(tree, instances[0], switch.inputs["False"])
    _link(tree, instances[1], switch.inputs["True"])
    return socket_out(switch, "Output")


def _view_vector(tree, view_mode, camera_position):
    """view_vector from the Active Camera: its position (perspective) or the unit vector
    towards it (orthographic), as ``scene.view_from_camera``; without a camera the numpy
    pass's fixed viewer, a constant."""
    if view_mode == "fixed":
        fixed = _node(tree, "ShaderNodeCombineXYZ", (-800, 400), "viewer: no camera")
        for axis, value in zip(XYZ, camera_position):
            socket_in(fixed, axis).default_value = value
        return socket_out(fixed, "Vector")
    camera = _node(tree, "GeometryNodeInputActiveCamera", (-1000, 400))
    info = _node(tree, "GeometryNodeObjectInfo", (-800, 400), "viewer",
                 transform_space="ORIGINAL")
    _link(tree, socket_out(camera, "Active Camera"), info.inputs["Object"])
    if view_mode == "perspective":
        return info.outputs["Location"]
    direction = _node(tree, "FunctionNodeTransformDirection", (-600, 400))
    direction.inputs["Direction"].default_value = (0.0, 0.0, 1.0)  # minus the -Z axis
    _link(tree, info.outputs["Transform"], direction.inputs["Transform"])
    unit = _node(tree, "ShaderNodeVectorMath", (-400, 400), "towards the camera",
                 operation="NORMALIZE")
    _link(tree, socket_out(direction, "Direction"), socket_in(unit, "Vector"))
    return socket_out(unit, "Vector")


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
        if _stored(versions.modifier_input(modifier, item.identifier)) != _stored(value):
            versions.set_modifier_input(modifier, item.identifier, value)
            changed = True
    if changed:  # an input set from Python may tag nothing: say the object changed
        modifier.id_data.update_tag()
    return changed


def _domain(obj, frequency: str) -> str:
    return "FACE" if frequency == "flat" else gouraud_domain(obj)


def shaded_names(scene, also=()) -> frozenset:
    """Names of the scene's objects that show (or, ``also``, are getting) our modifier
    (see ``scene_casters``)."""
    return frozenset([o.name for o in scene.objects if o.type == "MESH" and our_modifiers(o)]
                     + [o.name for o in also])


def _shadows(obj, light_objects, shadows, scene, casters) -> Shadows:
    if not any(o.data.use_shadow if shadows is None else shadows for o in light_objects):
        return Shadows()  # no depsgraph needed
    return shadow_setup(obj, light_objects, shadows,
                        casters if casters is not None else scene_casters(scene))


def is_current(obj, model: Model, frequency: str, light_objects, scene, shadows=None,
               casters: Casters | None = None) -> bool:
    """True when ``obj``'s modifier tree is the one ``apply_to_object`` would use now (same
    model version, frequency, normal domain, lights and their kinds, camera kind, casting
    lights and shadow casters)."""
    found = our_modifiers(obj)
    if len(found) != 1 or found[0] != obj.modifiers[-1]:
        return False
    tree = found[0].node_group
    setup = _shadows(obj, light_objects, shadows, scene, casters)
    key = modifier_key(model, frequency, _domain(obj, frequency), light_objects,
                       *view_mode(scene), setup if setup.any else None)
    return tree.get(KEY_PROP) == key and tree.get(nodes.VERSION_PROP) == _version(model, key)


def apply_to_object(obj, model: Model, frequency: str, resolved: dict, light_objects,
                    scene, shadows=None, casters: Casters | None = None):
    """Give ``obj`` our modifier (reusing one it has), last in its stack. shadows: the
    choice (None follows each light's Cast Shadow); casters: ``scene_casters`` (found
    here when not given; a caller doing many objects finds them once). Returns the
    modifier and its ``Shadows``."""
    domain = _domain(obj, frequency)
    mode, position = view_mode(scene)
    setup = _shadows(obj, light_objects, shadows, scene, casters)
    tree = ensure_modifier_tree(model, frequency, domain, light_objects, mode, position,
                                setup)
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
    return modifier, setup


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
