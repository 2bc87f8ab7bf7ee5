"""Node-building primitives both node backends use (shader node groups and the Geometry
Nodes modifier): a Math node on sockets or numbers; a colour band's ColorRamp node and a
blend mode's Mix node (the IR's ramp operations, see ``node_plans.for_nodes``). Sockets
are found with ``sockets``."""

from __future__ import annotations

from ...core import operations
from ..reading import colour_bands
from ..reading.sockets import MATH_INPUTS, socket_in, socket_out


def math_node(tree, operation, a, b=None, location=(0, 0), label="", frame=None):
    """A Math node of ``operation`` on ``a`` and ``b`` (sockets, numbers, or None for an
    input left alone), at ``location`` in ``frame``; returns its output socket."""
    node = tree.nodes.new("ShaderNodeMath")
    node.operation = operation
    node.location = location
    if label:
        node.label = label
    for key, value in zip(MATH_INPUTS[:2], (a, b)):
        if value is None:
            continue
        if isinstance(value, (int, float)):
            socket_in(node, key).default_value = float(value)
        else:
            tree.links.new(value, socket_in(node, key))
    node.parent = frame
    return socket_out(node, "Value")


#: 2.79's blend modes (``operations.RAMP_BLEND_MODES``) as the Mix node's blend_type.
BLEND_TYPES = {mode: mode.upper() for mode in operations.RAMP_BLEND_MODES}


def color_ramp(tree, stops, interpolation: str):
    """A ColorRamp node (``ShaderNodeValToRGB``, in shader and Geometry Nodes trees) holding
    the band ``stops`` ((position, r, g, b, a) each, sorted; stops at equal positions in
    their order) and ``interpolation`` (a choice of ``operations.COLORBAND_INTERPOLATIONS``)."""
    node = tree.nodes.new(colour_bands.NODE_IDNAME)
    colour_bands.write(node.color_ramp, [(position, tuple(rgba)) for position, *rgba in stops],
                       interpolation)  # the one writer of a band into a ColorRamp
    return node


def ramp_node(tree, expr, made: dict):
    """The node of an IR ramp operation (``node_plans.for_nodes`` leaves two):
    ``colorband`` / ``colorband_alpha`` (a constant band and interpolation) a ColorRamp
    node, one for both outputs of one band at one place (``made``: its cache); a
    ``ramp_blend`` of a known mode a Mix node (RGBA, ``BLEND_TYPES``, nothing clamped).
    Returns (the new node or None when ``made`` had it, the output socket)."""
    if expr.op == "ramp_blend":
        node = tree.nodes.new("ShaderNodeMix")
        node.data_type = "RGBA"
        node.blend_type = BLEND_TYPES[operations.RAMP_BLEND_MODES[int(expr.args[0].value)]]
        node.clamp_factor = False
        node.clamp_result = False
        return node, socket_out(node, "Result_Color")
    band, interpolation, x = expr.args
    output = "Color" if expr.op == "colorband" else "Alpha"
    key = (id(band), id(interpolation), id(x))
    if key in made:
        return None, socket_out(made[key], output)
    node = made[key] = color_ramp(tree, band.value, operations.COLORBAND_INTERPOLATIONS[
        int(interpolation.value)])
    return node, socket_out(node, output)


def ramp_sockets(node, op: str) -> list:
    """The inputs that take a ramp operation's arguments, in order (None: a property)."""
    if op == "ramp_blend":  # (mode, base, fac, color)
        return [None, socket_in(node, "A_Color"), socket_in(node, "Factor_Float"),
                socket_in(node, "B_Color")]
    return [None, None, socket_in(node, "Fac")]
