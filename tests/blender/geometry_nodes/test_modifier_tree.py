"""geometry_nodes.modifier_tree: the key a tree is built for, one tree per key, and its
pieces evaluated by Blender: the viewer and the black where the numpy pass is black."""

import math

import bpy
import numpy as np
import pytest

from addon.blender.backends.geometry_nodes import modifier_tree
from addon.blender.backends.geometry_nodes.casters import Shadows
from addon.blender.backends.geometry_nodes.primitives import new_node, vector_math
from addon.blender.reading.sockets import XYZ, socket_in, socket_out
from addon.core import bundled


def test_the_key_names_the_view_only_for_a_model_that_reads_it():
    light = bpy.data.objects["Light"]
    lambert, phong = bundled()["lambert"], bundled()["phong"]
    key = modifier_tree.modifier_key(lambert, "flat", "CORNER", [light], "orthographic")
    assert key == "lambert|flat|CORNER|Light:POINT|-|"
    assert modifier_tree.modifier_key(phong, "gouraud", "POINT", [light], "perspective") == \
        "phong|gouraud|POINT|Light:POINT|perspective|(0.0, 0.0, 10.0)"
    shadows = Shadows([True], True, [])
    assert modifier_tree.modifier_key(lambert, "flat", "CORNER", [light], "fixed",
                                      shadows=shadows) == key + "|shadows 1 self 1 "


def test_one_tree_per_key_named_after_model_frequency_and_lights():
    light = bpy.data.objects["Light"]
    lambert, phong = bundled()["lambert"], bundled()["phong"]
    tree = modifier_tree.ensure_modifier_tree(lambert, "gouraud", "POINT", [light], "perspective")
    assert tree.name == "SM GN Modifier Lambert Gouraud (Light)"
    assert modifier_tree.ensure_modifier_tree(lambert, "gouraud", "POINT", [light],
                                              "orthographic") == tree  # Lambert ignores V
    view = modifier_tree.ensure_modifier_tree(phong, "gouraud", "POINT", [light], "perspective")
    assert view != modifier_tree.ensure_modifier_tree(phong, "gouraud", "POINT", [light],
                                                      "orthographic")
    stores = [n for n in tree.nodes if n.bl_idname == "GeometryNodeStoreNamedAttribute"]
    assert [(s.inputs["Name"].default_value, s.domain) for s in stores] == [("sm_gouraud", "POINT")]
    flat = modifier_tree.ensure_modifier_tree(lambert, "flat", "POINT", [], "perspective")
    assert flat.name == "SM GN Modifier Lambert Flat (no lights)"
    assert [s.domain for s in flat.nodes if s.bl_idname == "GeometryNodeStoreNamedAttribute"] \
        == ["CORNER"]


def _vector(tree, value, y=0):
    """A constant vector; an infinite component as 3e38 doubled (a socket clamps inf)."""
    node = new_node(tree, "ShaderNodeCombineXYZ", (-600, y))
    for axis, v in zip(XYZ, value):
        socket_in(node, axis).default_value = 3e38 if math.isinf(v) else v
    out = socket_out(node, "Vector")
    if any(math.isinf(v) for v in value):
        out = vector_math(tree, "SCALE", out, 2.0, (-400, y))
    return out


@pytest.mark.parametrize("position, normal, black", [
    ((1.0, 2.0, 3.0), (0.0, 0.0, 1.0), False), ((1.0, 2.0, 3.0), (0.0, 0.0, 0.0), True),
    ((math.inf, 0.0, 0.0), (0.0, 0.0, 1.0), True), ((0.0, math.nan, 0.0), (1.0, 0.0, 0.0), True)])
def test_black_where_the_numpy_pass_is_black(evaluate, cube, position, normal, black):
    def build(tree):
        return modifier_tree.black_where_bad(tree, _vector(tree, (0.5, 0.25, 1.0)),
                                             _vector(tree, position, 200),
                                             _vector(tree, normal, 400), None, "gouraud",
                                             (0, 0))
    got = evaluate(cube, build)
    expected = (0.0, 0.0, 0.0) if black else (0.5, 0.25, 1.0)
    np.testing.assert_array_equal(got, np.tile(expected, (8, 1)))


def test_the_viewer_is_the_camera_or_the_unit_vector_towards_it_or_fixed(evaluate, cube):
    camera = bpy.context.scene.camera
    at = lambda mode: evaluate(cube, lambda tree: modifier_tree.view_vector_socket(  # noqa: E731
        tree, mode, (1.0, 2.0, 3.0)))[0]
    np.testing.assert_allclose(at("perspective"), camera.matrix_world.translation, rtol=1e-6)
    back = np.array(camera.matrix_world.col[2][:3])
    np.testing.assert_allclose(at("orthographic"), back / np.linalg.norm(back), rtol=1e-5)
    assert at("fixed").tolist() == [1.0, 2.0, 3.0]


def test_lighting_kind_is_the_cores_light_kind():
    light = bpy.data.objects["Light"]
    for kind in ("POINT", "SUN", "SPOT", "AREA"):
        light.data.type = kind
        assert modifier_tree.lighting_kind(light) == kind
