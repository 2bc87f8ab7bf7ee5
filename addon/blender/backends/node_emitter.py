"""Emitting a :class:`node_plans.GroupPlan` as nodes into a shader or Geometry Nodes tree
(``TreeEmitter``): one node per interned IR node, each named term a labelled frame, laid
out left to right (docs/nodegroups.md, *Layout*). ``nodes.TreeEmitter`` adds the ramp
operations' sub-groups; the rest of the glue emits through that one."""

from __future__ import annotations

import math

from ...core import ir
from ...core.node_plans import BLEND_INPUTS, GroupPlan
from ...core.operations import LUMINANCE_WEIGHTS
from ..reading.sockets import MATH_INPUTS, VECTOR_MATH_INPUTS, XYZ, socket_in, socket_out
from . import node_build

# Layout, in node-editor units.
COLUMN_WIDTH = 190.0
NODE_WIDTH = 150.0
FRAME_GAP = 80.0
ROW_GAP = 30.0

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
        self.pending: list = []  # links from group inputs, made last (_link_inputs)
        self.boolean_inputs = None  # the interface's Boolean inputs, read once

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
        self._link_inputs()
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
            group = self.subgroup(expr)
            node, out = (self._group_node(expr, group) if group is not None
                         else node_build.ramp_node(self.tree, expr, self.bands))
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

    def subgroup(self, expr: ir.Expr):
        """The node group that computes the ramp operation ``expr`` (a group node of it is
        made), or None: the operation's own node (``node_build.ramp_node``)."""
        return None

    def _group_node(self, expr: ir.Expr, group):
        """(a group node of ``group`` for ``expr``, or None when the band's other output
        made it, the output socket): a blend's group outputs ``Color``, a band's ``Color``
        and ``Alpha``, one node for both at one place."""
        output = "Alpha" if expr.op == "colorband_alpha" else "Color"
        key = None if expr.op == "ramp_blend" else ("group", *map(id, expr.args))
        if key in self.bands:
            return None, socket_out(self.bands[key], output)
        node = self.tree.nodes.new("GeometryNodeGroup" if self.tree.bl_idname ==
                                   "GeometryNodeTree" else "ShaderNodeGroup")
        node.node_tree = group
        if key is not None:
            self.bands[key] = node
        return node, socket_out(node, output)

    def _arg_sockets(self, expr: ir.Expr, node) -> list:
        """The input sockets that take ``expr.args``, in order (and constants to set)."""
        op = expr.op
        if op in ("colorband", "colorband_alpha", "ramp_blend") and hasattr(node, "node_tree"):
            return [socket_in(node, n) for n in BLEND_INPUTS] if op == "ramp_blend" else [
                None, None, socket_in(node, "Fac")]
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
            if socket.type == "BOOLEAN" and not self._boolean_input(arg.value):
                compare = self._truth(socket.node)
                self.tree.links.new(socket_out(compare, "Result"), socket)
                socket = socket_in(compare, "A")
            self.pending.append((arg.value, term, frame, socket))  # see _link_inputs
            return
        source = self.made[id(arg)]
        if socket.type == "BOOLEAN" and source.type != "BOOLEAN" \
                and not (arg.op in ("gt", "lt", "eq")):
            compare = self._truth(socket.node)
            self.tree.links.new(source, socket_in(compare, "A"))
            source = socket_out(compare, "Result")
        self.tree.links.new(source, socket)

    def _boolean_input(self, name: str) -> bool:
        if self.boolean_inputs is None:
            self.boolean_inputs = {item.name for item in self.tree.interface.items_tree
                                   if item.item_type == "SOCKET" and item.in_out == "INPUT"
                                   and item.socket_type == "NodeSocketBool"}
        return name in self.boolean_inputs

    def _truth(self, beside):
        """A Compare node ``A != 0`` beside ``beside`` (a select's condition is "!= 0";
        Blender converts a float to a boolean as > 0)."""
        compare = self.tree.nodes.new("FunctionNodeCompare")
        compare.data_type, compare.operation = "FLOAT", "NOT_EQUAL"
        socket_in(compare, "B").default_value = 0.0
        socket_in(compare, "Epsilon").default_value = 0.0
        compare.parent, compare.width, compare.label = beside.parent, NODE_WIDTH, "!= 0"
        return compare

    def _link_inputs(self):
        """The links from the group's inputs, last: each frame's Group Input node lists
        every socket of the interface, and Blender's cost of each later node or link grows
        with the sockets in the tree (100 such nodes made a link 25 times slower), so they
        are made when nothing else is left to make, in the order they were asked for."""
        for name, term, frame, socket in self.pending:
            self.tree.links.new(self._input_socket(name, term, frame), socket)
        self.pending = []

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
