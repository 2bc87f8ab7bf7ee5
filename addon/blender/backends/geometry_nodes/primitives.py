"""Node primitives of the modifier trees: links, nodes, matrix columns and products in
Vector Math, the rigid-transform test and its Switch, the normal source."""

from __future__ import annotations

from ...reading.sockets import XYZ, matrix_output, socket_in, socket_out

TREE = "GeometryNodeTree"

def link(tree, a, b):
    tree.links.new(a, b)

def new_node(tree, idname, location, label="", **props):
    node = tree.nodes.new(idname)
    node.location = location
    if label:
        node.label = label
    for name, value in props.items():
        setattr(node, name, value)
    return node

def matrix_columns(tree, matrix, location, frame, count=4):
    """The first three rows of ``matrix``'s first ``count`` columns, as vectors."""
    x, y = location
    split = new_node(tree, "FunctionNodeSeparateMatrix", (x, y))
    split.parent = frame
    link(tree, matrix, socket_in(split, "Matrix"))
    columns = []
    for column in range(count):
        combine = new_node(tree, "ShaderNodeCombineXYZ", (x + 200, y - 120 * column))
        combine.parent = frame
        for row in range(3):
            link(tree, socket_out(split, matrix_output(column, row)),
                  socket_in(combine, XYZ[row]))
        columns.append(socket_out(combine, "Vector"))
    return columns

def matrix_times(tree, columns, vector, translate: bool, location, label, frame):
    """The matrix of ``columns`` times ``vector``, plus the translation (the fourth column)
    when ``translate``, in Vector Math: Blender's Transform Point / Direction nodes took
    16 ms per million points here, against 3 ms for this (bpy 5.0.1). Returns the socket."""
    x, y = location
    components = new_node(tree, "ShaderNodeSeparateXYZ", (x, y + 150))
    link(tree, vector, socket_in(components, "Vector"))
    made = [components]
    total = None
    for axis in range(3):
        scaled = new_node(tree, "ShaderNodeVectorMath", (x + 200, y - 120 * axis),
                       operation="SCALE")
        link(tree, columns[axis], socket_in(scaled, "Vector"))
        link(tree, socket_out(components, XYZ[axis]), socket_in(scaled, "Scale"))
        made.append(scaled)
        product = socket_out(scaled, "Vector")
        total = product if total is None else add_vectors(tree, total, product,
                                                   (x + 400, y - 120 * axis), made)
    if translate:
        total = add_vectors(tree, total, columns[3], (x + 400, y - 400), made)
    total.node.label = label
    for node in made:
        node.parent = frame
    return total

#: How far from orthonormal a world matrix may be and still count as a rotation (plus
#: translation, mirroring allowed): lengths and angles are then the same in object space.
RIGID_TOLERANCE = 1e-6

def is_rigid(tree, columns, location, frame):
    """A single boolean: the matrix's 3x3 part is orthonormal (within RIGID_TOLERANCE)."""
    x, y = location
    product = None
    for i in range(3):
        for j in range(i, 3):
            dot = new_node(tree, "ShaderNodeVectorMath", (x, y - 60 * (3 * i + j)),
                        operation="DOT_PRODUCT")
            link(tree, columns[i], socket_in(dot, "Vector"))
            link(tree, columns[j], socket_in(dot, "Vector_001"))
            near = new_node(tree, "ShaderNodeMath", (x + 200, y - 60 * (3 * i + j)),
                         operation="COMPARE")
            link(tree, socket_out(dot, "Value"), socket_in(near, "Value"))
            socket_in(near, "Value_001").default_value = 1.0 if i == j else 0.0
            socket_in(near, "Value_002").default_value = RIGID_TOLERANCE
            for node in (dot, near):
                node.parent = frame
            if product is None:
                product = socket_out(near, "Value")
            else:
                both = new_node(tree, "ShaderNodeMath", (x + 400, y - 60 * (3 * i + j)),
                             operation="MULTIPLY")
                both.parent = frame
                link(tree, product, socket_in(both, "Value"))
                link(tree, socket_out(near, "Value"), socket_in(both, "Value_001"))
                product = socket_out(both, "Value")
    product.node.label = "rigid: shade in object space"
    return product

def rigid_switch(tree, rigid, world, local, location, label, input_type="VECTOR"):
    """``local`` when the transform is rigid, else ``world``: a Switch on a single value
    evaluates only the branch it takes."""
    switch = new_node(tree, "GeometryNodeSwitch", location, label, input_type=input_type)
    link(tree, rigid, switch.inputs["Switch"])
    link(tree, world, switch.inputs["False"])
    link(tree, local, switch.inputs["True"])
    return socket_out(switch, "Output")

SWITCH_TYPES = {"VALUE": "FLOAT", "VECTOR": "VECTOR", "RGBA": "RGBA"}

def add_vectors(tree, a, b, location, made):
    node = new_node(tree, "ShaderNodeVectorMath", location, operation="ADD")
    link(tree, a, socket_in(node, "Vector"))
    link(tree, b, socket_in(node, "Vector_001"))
    made.append(node)
    return socket_out(node, "Vector")

def normal_source(tree):
    """The object-space normal field: on the CORNER domain Blender's corner normals (the
    Normal node's ``legacy_corner_normals`` off, as from 4.3 on it is by default), as the
    numpy pass reads them."""
    normal = new_node(tree, "GeometryNodeInputNormal", (-1400, -250))
    normal.legacy_corner_normals = False
    return socket_out(normal, "Normal")


def vector_math(tree, operation, a, b, location, label="", frame=None, output="Vector"):
    """A Vector Math node on ``a`` and ``b`` (a socket, a Scale number, or None)."""
    node = new_node(tree, "ShaderNodeVectorMath", location, label, operation=operation)
    link(tree, a, socket_in(node, "Vector"))
    if b is not None:
        if isinstance(b, (int, float)):
            socket_in(node, "Scale").default_value = b
        else:
            link(tree, b, socket_in(node, "Scale" if operation == "SCALE" else "Vector_001"))
    node.parent = frame
    return socket_out(node, output)
