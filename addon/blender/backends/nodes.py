"""The shader-node backend of the formula IR: one node group per model.

A model's group (``SM <model name>``) computes *one light's* contribution, exactly the
expression the numpy pass evaluates (``core.shading``), node for node:

    inputs   the model's parameters (same names, defaults and ranges as its file; an enum
             is an Integer socket holding the choice index, a bool a Boolean socket), then
             the prelude's inputs (``lighting.PRELUDE_INPUTS``) under the same names:
             ``P`` and ``normal`` (wire Geometry > Position and Normal or True Normal),
             ``view_vector`` / ``view_w`` (a homogeneous view: Geometry > Incoming with
             w = 0 follows every camera and every ray), and the light's homogeneous
             ``light_vector`` / ``light_w``, ``light_color`` (radiant intensity times color,
             see ``lighting``), ``spot_*`` and ``light_is_*``.
    outputs  ``Radiance`` (this light's contribution, a color) and ``Ambient`` (the model's
             ambient term: a material adds it once, not once per light); for a model
             whose ``result`` formula is more than that sum (Blender Internal with a ramp
             on), also the per-light terms it sums, which ``ensure_result_group``'s group
             turns into the colour.

A look's colour bands are constants of its group (``ensure_group(model, resolved)``,
``node_plans.banded``): the group carries their digest (``sm_bands``) and equal bands share
it; every band off gives the group as it was before bands existed (docs/nodegroups.md).

The falloff: the prelude computes the attenuation from the model's ``falloff`` choice and
its coefficients (model inputs every model has, ``lighting.COMMON_INPUTS``); a sun,
``light_w = 0``, never falls off. The numpy pass folds the same prelude text.

Layout, for an artist who opens the group: every named term of the prelude and of the
model's formula is a labelled frame (``nl = dot(N, L)``); frames flow left to right by
which term reads which, and stack top to bottom when independent; inside a frame, nodes are
in columns by depth. Each frame reads the group inputs it needs from its own small Group
Input node, so no link runs across the tree. One node per interned IR node: common
subexpressions are computed once. Constants are socket values, not nodes.

Identity: ``group["sm_model"]`` is the model id and ``group["sm_version"]`` a hash of the
model's definition and of this emitter. ``ensure_group`` reuses a current group, rebuilds an
older one *in place* (keeping its interface sockets, so materials using it keep their links)
and never touches a group that lacks the property, whatever its name.
"""

from __future__ import annotations

import hashlib
import math

import bpy

from ...core import ir, lighting
from ...core.models import AMBIENT_LIGHT, Model
from ...core.operations import LUMINANCE_WEIGHTS
from ...core.node_plans import (PRELUDE_SOCKETS, GroupPlan, banded, plan,  # noqa: F401
                                result_plan, summed_terms)
from ..reading.sockets import MATH_INPUTS, VECTOR_MATH_INPUTS, XYZ, socket_in, socket_out
from . import node_build

#: Bump when the emitted node structure changes: every group is then rebuilt on next use.
EMITTER_VERSION = 1

ID_PROP = "sm_model"
VERSION_PROP = "sm_version"
KIND_PROP = "sm_kind"  # "model" for model groups, other values for the helper groups
GROUP_PREFIX = "SM "


# Layout, in node-editor units.
COLUMN_WIDTH = 190.0
NODE_WIDTH = 150.0
FRAME_GAP = 80.0
ROW_GAP = 30.0

SOCKET_TYPES = {ir.SCALAR: "NodeSocketFloat", ir.VECTOR: "NodeSocketVector",
                 ir.COLOR: "NodeSocketColor"}

_MATH = {"add": "ADD", "sub": "SUBTRACT", "mul": "MULTIPLY", "div": "DIVIDE",
         "max": "MAXIMUM", "min": "MINIMUM", "abs": "ABSOLUTE", "pow": "POWER",
         "sqrt": "SQRT", "exp": "EXPONENT", "log": "LOGARITHM", "gt": "GREATER_THAN",
         "lt": "LESS_THAN", "eq": "COMPARE", "neg": "MULTIPLY", "floor": "FLOOR",
         "fmod": "MODULO", "acos": "ARCCOSINE", "sin": "SINE", "cos": "COSINE",
         "tan": "TANGENT"}
_VECTOR_MATH = {"add": "ADD", "sub": "SUBTRACT", "mul": "MULTIPLY", "div": "DIVIDE",
                "max": "MAXIMUM", "min": "MINIMUM", "abs": "ABSOLUTE", "neg": "SCALE",
                "dot": "DOT_PRODUCT", "cross": "CROSS_PRODUCT", "length": "LENGTH",
                "normalize": "NORMALIZE", "reflect": "REFLECT",
                "luminance": "DOT_PRODUCT"}  # with the Rec.709 weights (operations)


def model_version(model: Model) -> str:
    """A short hash of everything the group is built from."""
    digest = hashlib.sha256()
    if model.text:
        digest.update(model.text.encode())
    else:  # a Model made in code, not from a file
        digest.update(repr((model.id, model.inputs, model.radiance, model.ambient)).encode())
    for part in (str(EMITTER_VERSION), lighting.PRELUDE_TEXT):
        digest.update(part.encode())
    return digest.hexdigest()[:16]


def group_name(model: Model) -> str:
    return GROUP_PREFIX + model.name


# --------------------------------------------------------------------------------------
# Finding, reusing and rebuilding groups
# --------------------------------------------------------------------------------------

def is_ours(group, kind: str = "model") -> bool:
    return group.get(ID_PROP) is not None and group.get(KIND_PROP, "model") == kind


def find_group(model_id: str, kind: str = "model", tree_type: str = "ShaderNodeTree"):
    """Our group for ``model_id`` (a local one first), or None. A group without our
    identity property is never returned, whatever its name."""
    found = [g for g in bpy.data.node_groups
             if g.bl_idname == tree_type and is_ours(g, kind)
             and g.get(ID_PROP) == model_id]
    found.sort(key=lambda g: g.library is not None)
    return found[0] if found else None


def versioned_group(group_id: str, kind: str, name: str, version: str, build,
                    tree_type: str = "ShaderNodeTree", find=None):
    """Our group ``group_id`` of ``kind`` (``find()`` finds it where the id alone does
    not): reused when it was built at ``version``, else rebuilt in place by
    ``build(group)``, or made (named ``name``; a group linked from a library is never
    changed: a local one is made beside it). The one place that keeps our groups current."""
    group = find() if find is not None else find_group(group_id, kind, tree_type)
    if group is not None and group.get(VERSION_PROP) == version:
        return group
    if group is None or group.library is not None:
        group = bpy.data.node_groups.new(name, tree_type)
    build(group)
    group[ID_PROP] = group_id
    group[KIND_PROP] = kind
    group[VERSION_PROP] = version
    return group


#: On a group built for a look's colour bands: their digest (``node_plans.banded``).
BANDS_PROP = "sm_bands"
RESULT_KIND = "result"  # the group of a model's result formula (``ensure_result_group``)


def find_banded(group_id: str, kind: str, bands: str, tree_type: str = "ShaderNodeTree"):
    """Our group ``group_id`` of ``kind`` built for the bands ``bands`` ("" for none: a
    group with no bands property), a local one first, or None."""
    found = [g for g in bpy.data.node_groups
             if g.bl_idname == tree_type and is_ours(g, kind) and g.get(ID_PROP) == group_id
             and g.get(BANDS_PROP, "") == bands]
    found.sort(key=lambda g: g.library is not None)
    return found[0] if found else None


def banded_version(version: str, bands: str) -> str:
    return version if not bands else hashlib.sha256(f"{version}:{bands}".encode()).hexdigest()[:16]


def ensure_banded(group_id: str, kind: str, name: str, version: str, bands: str, build):
    """``versioned_group`` for a group built for the bands ``bands`` (a digest, or ""),
    found by it and named after it: equal bands share a group, a look with every band off
    has the group it had before bands existed."""
    def built(group):
        build(group)
        if bands:
            group[BANDS_PROP] = bands
        elif BANDS_PROP in group:
            del group[BANDS_PROP]

    label = f"{name} (ramps {bands[:6]})" if bands else name
    return versioned_group(group_id, kind, label, banded_version(version, bands), built,
                           find=lambda: find_banded(group_id, kind, bands))


def ensure_group(model: Model, resolved: dict | None = None):
    """The current node group of ``model`` for a look's parameters ``resolved`` (their
    colour bands are constants of the group, ``node_plans.banded``; None: the defaults):
    reused, rebuilt in place, or made."""
    built, bands = banded(model, resolved)
    return ensure_banded(model.id, "model", group_name(model), model_version(model), bands,
                         lambda group: build_group(group, built))


def ensure_result_group(model: Model, resolved: dict | None = None):
    """``SM <model> Result``: the model's ``result`` formula (how the lights' sums become
    the colour), for a model whose ``summed_terms`` are not empty with these bands; None
    otherwise."""
    built, bands = banded(model, resolved)
    if not summed_terms(built):
        return None

    def build(group):
        p = result_plan(built, "expanded")
        wanted = [("OUTPUT", "Radiance", "NodeSocketColor")]
        wanted += [("INPUT", n, socket_type(built.inputs[n]) if n in built.inputs
                    else SOCKET_TYPES[t]) for n, t in p.inputs.items()]
        sockets = sync_interface(group, wanted)
        for name in p.inputs:
            if name in built.inputs:
                configure_input(sockets[("INPUT", name)], built.inputs[name])
            else:
                sockets[("INPUT", name)].description = PRELUDE_SOCKETS.get(
                    name, "the sum over the lights of the group's output of this name"
                    if name != AMBIENT_LIGHT else "the group's Ambient output")
        group.nodes.clear()
        TreeEmitter(group, p).emit()

    return ensure_banded(model.id, RESULT_KIND, f"{group_name(model)} Result",
                         model_version(model), bands, build)



def sync_interface(tree, wanted: list) -> dict:
    """Make ``tree``'s interface hold exactly ``wanted`` = [(in_out, name, socket_type)],
    in order, keeping matching sockets (so links into group nodes survive a rebuild).
    Returns (in_out, name) -> interface socket."""
    types = {(in_out, name): socket_type for in_out, name, socket_type in wanted}
    existing = {}
    for item in list(tree.interface.items_tree):
        key = (getattr(item, "in_out", None), item.name)
        keep = (item.item_type == "SOCKET" and key not in existing
                and types.get(key) == item.socket_type)
        if keep:
            existing[key] = item
        else:
            tree.interface.remove(item)
    sockets = {}
    for in_out, name, socket_type in wanted:
        item = existing.get((in_out, name))
        if item is None:
            item = tree.interface.new_socket(name, in_out=in_out, socket_type=socket_type)
        sockets[(in_out, name)] = item
    # Order: outputs first then inputs, each in the wanted order (Blender lists outputs first).
    position = 0
    for in_out in ("OUTPUT", "INPUT"):
        for w_in_out, name, _ in wanted:
            if w_in_out == in_out:
                tree.interface.move(sockets[(in_out, name)], position)
                position += 1
    return sockets


def configure_input(item, spec) -> None:
    """Default, range and tooltip of a model parameter's socket."""
    description = spec.description
    if spec.type == "color":
        item.default_value = (*spec.default, 1.0)
    elif spec.type == "bool":
        item.default_value = bool(spec.default)
    elif spec.type == "enum":
        item.default_value = spec.choices.index(spec.default)
        item.min_value, item.max_value = 0, len(spec.choices) - 1
        description = (f"{description} [" +
                       ", ".join(f"{i} = {c}" for i, c in enumerate(spec.choices)) + "]")
    else:
        number = int if spec.type == "int" else float  # an Integer socket takes ints only
        item.default_value = number(spec.default)
        if math.isfinite(spec.min):
            item.min_value = number(spec.min)
        if math.isfinite(spec.max):
            item.max_value = number(spec.max)
        if spec.soft_max is not None:
            description += f" (slider range up to {spec.soft_max:g})"
    if spec.type == "color" and (math.isfinite(spec.max) or spec.soft_max is not None):
        top = spec.max if math.isfinite(spec.max) else spec.soft_max
        description += f" (each channel {spec.min:g} to {top:g})"
    item.description = description[:255]


def socket_type(spec) -> str:
    return {"color": "NodeSocketColor", "float": "NodeSocketFloat", "bool": "NodeSocketBool",
            "enum": "NodeSocketInt", "int": "NodeSocketInt"}[spec.type]


def build_group(group, model: Model) -> None:
    """(Re)build ``group``'s interface and nodes for ``model``."""
    p = plan(model)
    wanted = [("OUTPUT", name, SOCKET_TYPES[expr.type]) for name, expr in p.outputs.items()]
    for name, spec in model.inputs.items():
        wanted.append(("INPUT", name, socket_type(spec)))
    for name in PRELUDE_SOCKETS:
        wanted.append(("INPUT", name, SOCKET_TYPES[lighting.PRELUDE_INPUTS[name]]))
    sockets = sync_interface(group, wanted)
    for name, spec in model.inputs.items():
        configure_input(sockets[("INPUT", name)], spec)
    for name, tip in PRELUDE_SOCKETS.items():
        item = sockets[("INPUT", name)]
        item.description = tip
        if name in ("P", "normal", "view_vector", "light_vector", "spot_direction"):
            item.default_value = (0.0, 0.0, 0.0) if name != "spot_direction" else (0, 0, -1)
        if name in ("P", "normal"):
            item.hide_value = True
    sockets[("INPUT", "view_vector")].default_value = (0.0, 0.0, 1.0)
    sockets[("INPUT", "light_w")].default_value = 1.0
    sockets[("INPUT", "light_color")].default_value = (1.0, 1.0, 1.0, 1.0)
    sockets[("OUTPUT", "Radiance")].description = "This light's contribution (linear radiance)"
    sockets[("OUTPUT", "Ambient")].description = "The ambient term: add it once per material"
    group.nodes.clear()
    TreeEmitter(group, p).emit()
    if hasattr(group, "description"):  # shown as the group's tooltip
        group.description = f"{model.name}: {model.summary}"[:255]


# --------------------------------------------------------------------------------------
# Emitting nodes
# --------------------------------------------------------------------------------------

def _set_locations(tree, locations: dict) -> None:
    """Place the nodes named in ``locations`` (name -> (x, y), absolute) in one
    ``foreach_set``: setting a node's location one by one updates the whole tree each time
    (Blender's cost per call grows with the tree), this does not. 4.4+: ``location`` is
    relative to the parent, so the absolute one is written."""
    if not locations:
        return
    key = "location_absolute" if hasattr(tree.nodes[0], "location_absolute") else "location"
    values = [0.0] * (2 * len(tree.nodes))
    tree.nodes.foreach_get(key, values)
    for index, node in enumerate(tree.nodes):
        if node.name in locations:
            values[2 * index:2 * index + 2] = locations[node.name]
    tree.nodes.foreach_set(key, values)


def _node_height(node) -> float:
    visible = sum(1 for s in node.inputs if s.enabled and not s.hide)
    visible += sum(1 for s in node.outputs if s.enabled and not s.hide)
    return 60.0 + 24.0 * visible


class TreeEmitter:
    """Emit the nodes of a :class:`GroupPlan` into ``tree`` and lay them out."""

    def __init__(self, tree, group_plan: GroupPlan):
        self.tree = tree
        self.plan = group_plan
        self.made: dict[int, object] = {}  # id(Expr) -> output socket
        self.nodes: dict[int, object] = {}  # id(Expr) -> node
        self.owner: dict[int, int] = {}  # id(Expr) -> term index
        self.inputs_per_term: dict[tuple, object] = {}  # (term, input name) -> socket
        self.bands: dict[tuple, object] = {}  # a ColorRamp node's band and Fac -> node
        self.keep = []
        self.locations: dict[str, tuple] = {}  # node name -> where _layout puts it

    # -- ownership and order ---------------------------------------------------------
    def _assign_terms(self):
        roots = list(self.plan.outputs.values())
        needed = {id(n) for n in ir.walk(roots)}
        self.terms = []
        for name, expr, label in self.plan.terms:
            members = [n for n in ir.walk([expr]) if id(n) in needed and id(n) not in self.owner
                       and n.op not in ("const", "input")]
            if not members:
                continue
            index = len(self.terms)
            self.terms.append((name, label, members))
            for n in members:
                self.owner[id(n)] = index
        stray = [n for n in ir.walk(roots) if n.op not in ("const", "input")
                 and id(n) not in self.owner]
        if stray:  # an output that is not a named term (cannot happen with parse_model)
            index = len(self.terms)
            self.terms.append(("result", "result", stray))
            for n in stray:
                self.owner[id(n)] = index

    def emit(self):
        self._assign_terms()
        output = self.tree.nodes.new("NodeGroupOutput")
        frames = []
        for index, (name, label, members) in enumerate(self.terms):
            frame = self.tree.nodes.new("NodeFrame")
            frame.name = frame.label = label
            frame.label_size = 14
            frame.shrink = True
            frames.append(frame)
            for expr in members:  # args first: each node linked while the tree is small
                self._make_node(expr, index, frame)
                self._link_args(expr, index, frame)
        direct = []  # outputs that are a group input as is (Lambert's ambient)
        for socket_name, expr in self.plan.outputs.items():
            frame = None
            if expr.op == "input":
                frame = self.tree.nodes.new("NodeFrame")
                frame.name = frame.label = f"{socket_name.lower()} = {expr.value}"
                direct.append(frame)
            self._connect(expr, output.inputs[socket_name], ("out", socket_name), frame)
        self._layout(frames, output)
        for row, frame in enumerate(direct):
            for (term, _), socket in self.inputs_per_term.items():
                if socket.node.parent == frame:
                    self.locations[socket.node.name] = (self.locations[output.name][0]
                                                        - COLUMN_WIDTH, -200.0 - 120.0 * row)
        _set_locations(self.tree, self.locations)

    # -- nodes -------------------------------------------------------------------------
    def _make_node(self, expr: ir.Expr, term: int, frame):
        nodes, op = self.tree.nodes, expr.op
        wide = expr.type != ir.SCALAR or any(a.type != ir.SCALAR for a in expr.args)
        if op in ("colorband", "colorband_alpha", "ramp_blend"):
            node, out = node_build.ramp_node(self.tree, expr, self.bands)
            if node is None:  # the band's other output: the node made for it
                self.made[id(expr)] = out
                return
        elif op == "select" and self.tree.bl_idname == "GeometryNodeTree":
            # Geometry Nodes' Switch: on a single-value condition (a parameter) it evaluates
            # only the branch it takes, where a Mix would compute both at every point
            node = nodes.new("GeometryNodeSwitch")
            node.input_type = "FLOAT" if expr.type == ir.SCALAR else "VECTOR"
            out = socket_out(node, "Output")
        elif op == "select":
            node = nodes.new("ShaderNodeMix")
            node.data_type = "FLOAT" if expr.type == ir.SCALAR else "VECTOR"
            node.clamp_factor = False
            out = socket_out(node, "Result_Float" if expr.type == ir.SCALAR else "Result_Vector")
        elif op == "combine":
            node = nodes.new("ShaderNodeCombineXYZ")
            out = socket_out(node, "Vector")
        elif wide:
            node = nodes.new("ShaderNodeVectorMath")
            operation = _VECTOR_MATH[op]
            if op == "mul" and any(a.type == ir.SCALAR for a in expr.args):
                operation = "SCALE"
            node.operation = operation
            out = socket_out(node, "Value" if expr.type == ir.SCALAR else "Vector")
        else:
            node = nodes.new("ShaderNodeMath")
            node.operation = _MATH[op]
            out = socket_out(node, "Value")
        node.parent = frame
        node.width = NODE_WIDTH
        self.made[id(expr)] = out
        self.nodes[id(expr)] = node

    def _arg_sockets(self, expr: ir.Expr, node) -> list:
        """The input sockets that take ``expr.args``, in order (and constants to set)."""
        op = expr.op
        if op in ("colorband", "colorband_alpha", "ramp_blend"):
            return node_build.ramp_sockets(node, op)
        if op == "select" and node.bl_idname == "GeometryNodeSwitch":
            return [socket_in(node, key) for key in ("Switch", "True", "False")]
        if op == "select":
            if expr.type == ir.SCALAR:
                # Mix: Factor selects B at 1, A at 0; select(c, a, b) = c ? a : b
                return [socket_in(node, i) for i in ("Factor_Float", "B_Float", "A_Float")]
            return [socket_in(node, i) for i in ("Factor_Float", "B_Vector", "A_Vector")]
        if op == "combine":
            return [socket_in(node, axis) for axis in XYZ]
        if node.bl_idname == "ShaderNodeVectorMath":
            if node.operation == "SCALE":
                vector, scale = socket_in(node, "Vector"), socket_in(node, "Scale")
                if op == "neg":
                    scale.default_value = -1.0
                    return [vector]
                scalar_first = expr.args[0].type == ir.SCALAR
                return [scale, vector] if scalar_first else [vector, scale]
            if op == "luminance":  # the same sum as operations.Components' luminance
                socket_in(node, "Vector_001").default_value = LUMINANCE_WEIGHTS
            return [socket_in(node, key) for key in VECTOR_MATH_INPUTS[:len(expr.args)]]
        first, second, third = (socket_in(node, key) for key in MATH_INPUTS)
        if op == "neg":
            second.default_value = -1.0
            return [first]
        if op == "log":
            second.default_value = math.e
            return [first]
        if op == "eq":
            third.default_value = 0.0  # Compare's epsilon: exactly equal
        return [first, second, third][:len(expr.args)]

    def _link_args(self, expr: ir.Expr, term: int, frame):
        node = self.nodes.get(id(expr))
        if node is None:  # a colour band's second output (``node_build.ramp_node``)
            return
        targets = self._arg_sockets(expr, node)
        for arg, socket in zip(expr.args, targets):
            if socket is not None:  # None: a node property (a band, its mode)
                self._connect(arg, socket, term, frame)
        used = {s.identifier for s in targets if s is not None}
        if expr.op == "eq":
            used.add("Value_002")  # the epsilon set above: shown
        if expr.op == "luminance":
            used.add("Vector_001")  # the weights: shown
        for socket in node.inputs:
            if socket.identifier not in used and socket.enabled and socket.name != "Scale":
                socket.hide = True
        if node.bl_idname == "ShaderNodeVectorMath":
            for socket in node.outputs:
                if socket != self.made[id(expr)]:
                    socket.hide = True
            if node.operation != "SCALE":
                socket_in(node, "Scale").hide = True

    def _connect(self, arg: ir.Expr, socket, term, frame):
        if arg.op == "const":
            value = arg.value
            if socket.type in ("VECTOR", "RGBA"):
                value = (value,) * 3 if isinstance(value, float) else tuple(value)
                if socket.type == "RGBA":
                    value = (*value, 1.0)
            socket.default_value = value
            return
        if arg.op == "input":
            source = self._input_socket(arg.value, term, frame)
        else:
            source = self.made[id(arg)]
        if socket.type == "BOOLEAN" and source.type != "BOOLEAN" \
                and not (arg.op in ("gt", "lt", "eq")):
            source = self._truth(source, socket.node)  # select's condition is "!= 0"
        self.tree.links.new(source, socket)

    def _truth(self, source, beside):
        """``source != 0`` as a boolean (Blender converts a float to a boolean as > 0)."""
        compare = self.tree.nodes.new("FunctionNodeCompare")
        compare.data_type, compare.operation = "FLOAT", "NOT_EQUAL"
        socket_in(compare, "B").default_value = 0.0
        socket_in(compare, "Epsilon").default_value = 0.0
        compare.parent, compare.width, compare.label = beside.parent, NODE_WIDTH, "!= 0"
        self.tree.links.new(source, socket_in(compare, "A"))
        return socket_out(compare, "Result")

    def _input_socket(self, name: str, term, frame):
        key = (term, name)
        if key not in self.inputs_per_term:
            node = self.tree.nodes.new("NodeGroupInput")
            node.parent = frame
            node.label = name
            for socket in node.outputs:
                socket.hide = socket.name != name
            self.inputs_per_term[key] = node.outputs[name]
        return self.inputs_per_term[key]

    # -- layout ------------------------------------------------------------------------
    def _layout(self, frames, output):
        term_depth = []
        for index, (_, _, members) in enumerate(self.terms):
            depth = 0
            for expr in members:
                for a in expr.args:
                    other = self.owner.get(id(a))
                    if other is not None and other != index:
                        depth = max(depth, term_depth[other] + 1)
            term_depth.append(depth)
        blocks = []  # per term: (columns, width, height, placements)
        for index, (_, _, members) in enumerate(self.terms):
            local = {}
            for expr in members:  # walk order: args first
                local[id(expr)] = 1 + max((local[id(a)] for a in expr.args if id(a) in local),
                                          default=0)
            columns: dict[int, list] = {}
            for expr in members:
                if id(expr) in self.nodes:
                    columns.setdefault(local[id(expr)], []).append(self.nodes[id(expr)])
            inputs = [s.node for (t, _), s in self.inputs_per_term.items() if t == index]
            if inputs:
                columns[0] = inputs
            heights = {c: sum(_node_height(n) + ROW_GAP for n in ns) for c, ns in columns.items()}
            width = (max(columns) - min(columns) + 1) * COLUMN_WIDTH
            blocks.append((columns, width, max(heights.values())))
        # Bands of equal term depth, left to right; frames stacked in a band.
        x = 0.0
        for depth in range(max(term_depth, default=-1) + 1):
            members = [i for i, d in enumerate(term_depth) if d == depth]
            band_width = max(blocks[i][1] for i in members)
            y = 0.0
            for i in members:
                columns, width, height = blocks[i]
                first = min(columns)
                for c, nodes in columns.items():
                    row = y
                    for node in nodes:
                        self.locations[node.name] = (x + (c - first) * COLUMN_WIDTH, row)
                        row -= _node_height(node) + ROW_GAP
                y -= height + FRAME_GAP
            x += band_width + FRAME_GAP
        self.locations[output.name] = (x, 0.0)


# --------------------------------------------------------------------------------------
# Inspection helpers (tests, benchmark)
# --------------------------------------------------------------------------------------

def node_count(group) -> int:
    """Nodes that compute something (not frames, group inputs or outputs)."""
    return sum(1 for n in group.nodes
               if n.bl_idname not in ("NodeFrame", "NodeGroupInput", "NodeGroupOutput", "NodeReroute"))


def ensure_all(models) -> dict:
    """Groups for every model: model id -> group."""
    return {model.id: ensure_group(model) for model in models}
