"""Finding a node's socket: the one place, by identifier or name, never by index.

Blender moves sockets between versions: from 5.2 on, a node built from a dynamic
declaration (the Geometry Nodes Compare node among them) lists only the sockets its mode
uses, so a socket taken by its position points at another socket or raises; and the identifiers of the
sockets it keeps can change with it (Compare's integer A is ``A_INT`` in 4.5, ``A`` in 5.3).
A key is therefore looked up in this order:

1. an enabled socket whose identifier is ``key``;
2. the one enabled socket named ``key`` (Compare's "A" in whichever data type is set);
3. any socket whose identifier is ``key`` (a hidden one, to hide or preset it).

A miss raises ``LookupError`` naming the node, its type, the key and what the node has.
"""

from __future__ import annotations


def _find(node, sockets, key: str, side: str):
    listed = list(sockets)
    for socket in listed:
        if socket.enabled and socket.identifier == key:
            return socket
    named = [s for s in listed if s.enabled and s.name == key]
    if len(named) == 1:
        return named[0]
    for socket in listed:
        if socket.identifier == key:
            return socket
    have = ", ".join(f"{s.identifier!r}" + ("" if s.enabled else " (off)") for s in listed)
    why = f"{len(named)} enabled sockets are named {key!r}" if named else "none matches"
    raise LookupError(f"node {node.name!r} ({node.bl_idname}) has no {side} socket {key!r} "
                      f"({why}); it has {have or 'none'}")


def socket_in(node, key: str):
    """``node``'s input socket ``key`` (an identifier, or the name of one enabled input)."""
    return _find(node, node.inputs, key, "input")


def socket_out(node, key: str):
    """``node``'s output socket ``key`` (an identifier, or the name of one enabled output)."""
    return _find(node, node.outputs, key, "output")


#: The identifiers of the inputs and outputs the glue uses, per node type, where a node
#: has several sockets of one name (Math's three "Value" inputs).
MATH_INPUTS = ("Value", "Value_001", "Value_002")
VECTOR_MATH_INPUTS = ("Vector", "Vector_001", "Vector_002")
XYZ = ("X", "Y", "Z")


def matrix_output(column: int, row: int) -> str:
    """The Separate Matrix output of ``column`` and ``row`` (0-based)."""
    return f"Column {column + 1} Row {row + 1}"
