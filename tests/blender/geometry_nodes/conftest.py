"""Fixtures for the Geometry Nodes backend's modules (tests/blender/conftest.py's apply too)."""

import bpy
import numpy as np
import pytest

from addon.blender.reading.sockets import socket_in, socket_out

#: Store Named Attribute's data type -> the attribute's value property and its width.
_VALUES = {"FLOAT": ("value", 1), "FLOAT_VECTOR": ("vector", 3)}


@pytest.fixture
def evaluate():
    """``evaluate(obj, build, data_type, domain)``: the values of the field that
    ``build(tree)`` returns (a socket of a fresh Geometry Nodes tree), stored on ``obj``'s
    evaluated mesh by a modifier of its own, as a (n,) or (n, 3) float array."""
    def run(obj, build, data_type="FLOAT_VECTOR", domain="POINT"):
        tree = bpy.data.node_groups.new("sm probe", "GeometryNodeTree")
        for in_out in ("INPUT", "OUTPUT"):
            tree.interface.new_socket("Geometry", in_out=in_out, socket_type="NodeSocketGeometry")
        given, out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
        store = tree.nodes.new("GeometryNodeStoreNamedAttribute")
        store.data_type, store.domain = data_type, domain
        socket_in(store, "Name").default_value = "probe"
        tree.links.new(socket_out(given, "Geometry"), socket_in(store, "Geometry"))
        tree.links.new(build(tree), socket_in(store, "Value"))
        tree.links.new(socket_out(store, "Geometry"), socket_in(out, "Geometry"))
        modifier = obj.modifiers.new("probe", "NODES")
        modifier.node_group = tree
        mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        prop, width = _VALUES[data_type]
        data = mesh.attributes["probe"].data
        values = np.empty(len(data) * width, np.float32)
        data.foreach_get(prop, values)
        obj.modifiers.remove(modifier)
        return values.reshape(-1, width) if width > 1 else values
    return run


@pytest.fixture
def cube():
    return bpy.data.objects["Cube"]
