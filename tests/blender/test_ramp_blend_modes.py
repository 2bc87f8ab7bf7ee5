"""Which of 2.79's ramp blend modes Blender's Mix node still computes, and whether its
ColorRamp node is 2.79's do_colorband: both evaluated by Geometry Nodes on the CPU (no
render), on the cases of tests/core/test_ramps.py, against the C restatement. What this
measures is what a node backend for the ramps could use as it is (docs/models.md)."""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.core import operations  # noqa: E402
from tests.core import bi_reference as bi  # noqa: E402
from tests.core.test_ramps import BANDS, BLEND_CASES, XS  # noqa: E402

#: 2.79's mode -> the Mix node's blend_type
BLEND_TYPES = {"mix": "MIX", "add": "ADD", "multiply": "MULTIPLY", "subtract": "SUBTRACT",
               "screen": "SCREEN", "divide": "DIVIDE", "difference": "DIFFERENCE",
               "darken": "DARKEN", "lighten": "LIGHTEN", "overlay": "OVERLAY", "dodge": "DODGE",
               "burn": "BURN", "hue": "HUE", "saturation": "SATURATION", "value": "VALUE",
               "color": "COLOR", "soft_light": "SOFT_LIGHT", "linear_light": "LINEAR_LIGHT"}
#: Measured in Blender 5.3.1 and 4.5.18 (this test pins it): the modes whose formula is no
#: longer 2.79's.
CHANGED_SINCE_2_79 = {"lighten"}


def _evaluate(count, build):
    """Run a Geometry Nodes tree over ``count`` points: build(tree, group_in) returns the
    colour socket to store; the stored colours, (count, 3)."""
    mesh = bpy.data.meshes.new("cases")
    mesh.vertices.add(count)
    obj = bpy.data.objects.new("cases", mesh)
    bpy.context.scene.collection.objects.link(obj)
    tree = bpy.data.node_groups.new("cases", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group_in = tree.nodes.new("NodeGroupInput")
    group_out = tree.nodes.new("NodeGroupOutput")
    store = tree.nodes.new("GeometryNodeStoreNamedAttribute")
    store.data_type = "FLOAT_COLOR"
    store.domain = "POINT"
    store.inputs["Name"].default_value = "result"
    tree.links.new(group_in.outputs["Geometry"], store.inputs["Geometry"])
    tree.links.new(build(tree, mesh), store.inputs["Value"])
    tree.links.new(store.outputs["Geometry"], group_out.inputs["Geometry"])
    modifier = obj.modifiers.new("cases", "NODES")
    modifier.node_group = tree
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    values = np.zeros(count * 4, np.float32)
    evaluated.data.attributes["result"].data.foreach_get("color", values)
    return values.reshape(count, 4)[:, :3].astype(np.float64)


def _attribute(tree, mesh, name, values, data_type):
    """A point attribute holding ``values`` and the Named Attribute node that reads it."""
    kind = {"FLOAT": ("value", 1), "FLOAT_COLOR": ("color", 4)}[data_type]
    attribute = mesh.attributes.new(name, data_type, "POINT")
    flat = np.asarray(values, np.float32).reshape(len(mesh.vertices), -1)
    if kind[1] == 4:
        flat = np.column_stack([flat, np.ones(len(flat), np.float32)])
    attribute.data.foreach_set(kind[0], flat.ravel())
    node = tree.nodes.new("GeometryNodeInputNamedAttribute")
    node.data_type = data_type
    node.inputs["Name"].default_value = name
    return node.outputs["Attribute"]


def _by_id(sockets, identifier):
    """A socket by its identifier (the Mix node lists its sockets per data type, and names
    repeat: 'A' is the float's, the vector's and the colour's)."""
    return next(s for s in sockets if s.identifier == identifier)


def _mix_errors():
    bases = [b for b, _, _ in BLEND_CASES]
    facs = [f for _, f, _ in BLEND_CASES]
    colours = [c for _, _, c in BLEND_CASES]
    errors = {}
    for mode, blend_type in BLEND_TYPES.items():
        def build(tree, mesh, blend_type=blend_type):
            mix = tree.nodes.new("ShaderNodeMix")
            mix.data_type = "RGBA"
            mix.blend_type = blend_type
            mix.clamp_result = False
            for name, values, kind, identifier in (("fac", facs, "FLOAT", "Factor_Float"),
                                                   ("a", bases, "FLOAT_COLOR", "A_Color"),
                                                   ("b", colours, "FLOAT_COLOR", "B_Color")):
                tree.links.new(_attribute(tree, mesh, name, values, kind),
                               _by_id(mix.inputs, identifier))
            return _by_id(mix.outputs, "Result_Color")

        got = _evaluate(len(BLEND_CASES), build)
        want = np.array([bi.ramp_blend(mode, b, f, c) for b, f, c in BLEND_CASES])
        errors[mode] = float((np.abs(got - want) / np.maximum(1.0, np.abs(want))).max())
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
    return errors


def test_the_mix_node_is_2_79s_ramp_blend_but_for_the_modes_that_changed():
    errors = _mix_errors()
    print("Mix node vs 2.79 ramp_blend, max error:", errors)
    changed = {mode for mode, error in errors.items() if error > 1e-5}
    assert changed == CHANGED_SINCE_2_79, errors


@pytest.mark.parametrize("interpolation", operations.COLORBAND_INTERPOLATIONS)
def test_the_color_ramp_node_in_geometry_nodes_is_2_79s_do_colorband(interpolation):
    band = BANDS["equal positions"]

    def build(tree, mesh):
        ramp = tree.nodes.new("ShaderNodeValToRGB")
        elements = ramp.color_ramp.elements
        elements[0].position, elements[0].color = band[0][0], band[0][1]
        elements[1].position, elements[1].color = band[1][0], band[1][1]
        for position, rgba in band[2:]:
            elements.new(position).color = rgba
        ramp.color_ramp.interpolation = interpolation.upper()
        tree.links.new(_attribute(tree, mesh, "x", XS, "FLOAT"), ramp.inputs["Fac"])
        return ramp.outputs["Color"]

    got = _evaluate(len(XS), build)
    want = np.array([bi.do_colorband(band, interpolation, x)[:3] for x in XS])
    error = float(np.abs(got - want).max())
    print("ColorRamp in Geometry Nodes vs 2.79 do_colorband:", interpolation, error)
    assert error <= 1e-6
