"""Every entry of the version table (addon/blender/reading/versions.py) against the running Blender:
its probe asks Blender directly, and must agree with the release the entry names, so a
wrong "since" fails on one of the tested versions."""

from __future__ import annotations

import bpy
import pytest

from addon.blender.reading import sockets, versions


@pytest.mark.parametrize("name", sorted(versions.DIFFERENCES))
def test_each_difference_starts_in_the_version_the_table_names(name):
    entry = versions.DIFFERENCES[name]
    assert entry.probe() == versions.has(name), \
        f"{name} ({entry.what}): Blender {bpy.app.version_string} " \
        f"{'has' if entry.probe() else 'lacks'} it; the table says since {entry.since}"


def test_eevee_id_is_one_this_blender_accepts():
    scene = bpy.context.scene
    scene.render.engine = versions.eevee_engine()  # a wrong id raises TypeError
    assert scene.render.engine == versions.eevee_engine()


def test_modifier_inputs_are_read_and_written_on_this_blender():
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    tree = bpy.data.node_groups.new("inputs", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    made = {kind: tree.interface.new_socket(kind, in_out="INPUT", socket_type=kind).identifier
            for kind in ("NodeSocketFloat", "NodeSocketColor", "NodeSocketInt",
                         "NodeSocketBool", "NodeSocketObject")}
    modifier = obj.modifiers.new("inputs", "NODES")
    modifier.node_group = tree
    values = {"NodeSocketFloat": 0.25, "NodeSocketColor": (0.5, 0.25, 0.125, 1.0),
              "NodeSocketInt": 3, "NodeSocketBool": True, "NodeSocketObject": obj}
    for kind, identifier in made.items():
        versions.set_modifier_input(modifier, identifier, values[kind])
    for kind, identifier in made.items():
        got = versions.modifier_input(modifier, identifier)
        if kind == "NodeSocketColor":
            got = tuple(got)
        assert got == values[kind], kind
    assert versions.modifier_input(modifier, "Socket_999") is None
    # a copy given every setting reads back the same
    copy = obj.modifiers.new("copy", "NODES")
    copy.node_group = tree
    settings = versions.modifier_input_values(modifier)
    for key, value in settings.items():
        versions.set_modifier_input(copy, key, value)
    assert versions.modifier_input_values(copy) == settings
    assert set(made.values()) <= set(settings)


def test_sockets_are_found_by_identifier_or_name_whatever_this_blender_lists():
    tree = bpy.data.node_groups.new("sockets", "GeometryNodeTree")
    compare = tree.nodes.new("FunctionNodeCompare")
    compare.data_type = "INT"
    a = sockets.socket_in(compare, "A")
    assert a.enabled and a.type == "INT"
    compare.data_type = "VECTOR"
    assert sockets.socket_in(compare, "B").type == "VECTOR"
    math = tree.nodes.new("ShaderNodeMath")
    math.operation = "MULTIPLY"
    assert [sockets.socket_in(math, k).identifier for k in sockets.MATH_INPUTS] == \
        list(sockets.MATH_INPUTS)  # the third is off but can still be found (to hide it)
    scale = tree.nodes.new("ShaderNodeVectorMath")
    scale.operation = "SCALE"
    assert sockets.socket_in(scale, "Scale").enabled
    with pytest.raises(LookupError, match=r"'Compare' \(FunctionNodeCompare\) has no input "
                                          r"socket 'Nope'.*it has 'A'"):
        sockets.socket_in(compare, "Nope")
    with pytest.raises(LookupError, match="no output socket"):
        sockets.socket_out(math, "Vector")
