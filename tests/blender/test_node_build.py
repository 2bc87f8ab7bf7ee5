"""node_build: the node primitives both node backends use."""

import bpy
import pytest

from addon.blender.backends import node_build
from addon.blender.reading import colour_bands
from addon.blender.reading.sockets import MATH_INPUTS, socket_in, socket_out


@pytest.fixture(params=["ShaderNodeTree", "GeometryNodeTree"])
def tree(request):
    group = bpy.data.node_groups.new("BuildProbe", request.param)
    yield group
    bpy.data.node_groups.remove(group)


def test_a_math_node_takes_numbers_and_sockets(tree):
    value = tree.nodes.new("ShaderNodeValue")
    out = node_build.math_node(tree, "MULTIPLY", socket_out(value, "Value"), 2.5, label="twice")
    node = out.node
    assert (node.operation, node.label) == ("MULTIPLY", "twice")
    linked = [link for link in tree.links if link.to_node == node]
    assert len(linked) == 1 and linked[0].from_node == value
    assert socket_in(node, MATH_INPUTS[1]).default_value == 2.5


def test_a_color_ramp_holds_the_band_as_colour_bands_reads_it(tree):
    stops = ((0.0, 0.0, 0.0, 0.25, 1.0), (0.5, 1.0, 0.5, 0.0, 0.5), (0.5, 0.0, 1.0, 0.0, 1.0))
    node = node_build.color_ramp(tree, stops, "constant")
    band, interpolation = colour_bands.read(node.color_ramp)
    assert interpolation == "constant"
    assert band == tuple((p, tuple(rgba)) for p, *rgba in stops)


def test_every_blend_mode_is_a_mix_node_blend_type():
    mix = bpy.data.node_groups.new("MixProbe", "ShaderNodeTree").nodes.new("ShaderNodeMix")
    allowed = {item.identifier for item in mix.bl_rna.properties["blend_type"].enum_items}
    assert set(node_build.BLEND_TYPES.values()) <= allowed
    assert len(node_build.BLEND_TYPES) == 18
