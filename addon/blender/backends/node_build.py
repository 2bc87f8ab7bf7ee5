"""Node-building primitives both node backends use (shader node groups and the Geometry
Nodes modifier): a Math node on sockets or numbers. Sockets are found with ``sockets``."""

from __future__ import annotations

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
