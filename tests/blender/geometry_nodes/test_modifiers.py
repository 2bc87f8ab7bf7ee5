"""geometry_nodes.modifiers: our modifier on an object, last in its stack, its inputs set
only when they differ, current or not, and removed with what it changed."""

import bpy
import numpy as np
import pytest

from addon.blender.backends import geometry_nodes
from addon.blender.backends.geometry_nodes import modifiers
from addon.blender.reading import versions
from addon.core import bundled

LAMBERT = bundled()["lambert"]


def _apply(obj, frequency="gouraud", **params):
    light = bpy.data.objects["Light"]
    return modifiers.apply_to_object(obj, LAMBERT, frequency, LAMBERT.resolve(params), [light],
                                     bpy.context.scene, shadows=False)[0]


def test_the_domain_follows_the_normals_and_the_view_the_camera(cube):
    cube.data.shade_smooth()
    assert modifiers.gouraud_domain(cube) == "POINT"
    cube.data.shade_flat()
    assert modifiers.gouraud_domain(cube) == "CORNER"
    scene = bpy.context.scene
    assert modifiers.view_mode(scene) == ("perspective", (0.0, 0.0, 10.0))
    scene.camera.data.type = "ORTHO"
    assert modifiers.view_mode(scene)[0] == "orthographic"
    scene.camera = None
    assert modifiers.view_mode(scene) == ("fixed", (0.0, 0.0, 10.0))


def test_stored_value_compares_as_float32():
    assert modifiers.stored_value(0.1) == float(np.float32(0.1)) != 0.1
    assert modifiers.stored_value([0.1, 1]) == (float(np.float32(0.1)), 1.0)
    assert modifiers.stored_value(3) == 3 and modifiers.stored_value("x") == "x"


def test_our_modifier_goes_last_and_is_reused(cube):
    cube.modifiers.new("bevel", "BEVEL")
    modifier = _apply(cube)
    assert list(cube.modifiers) == [cube.modifiers["bevel"], modifier]
    assert modifier.name == "Shading Models (Lambert, Gouraud)"
    cube.modifiers.new("wave", "WAVE")
    again = _apply(cube, "flat")
    assert again == modifier and cube.modifiers[-1] == modifier and len(cube.modifiers) == 3
    assert modifier.name == "Shading Models (Lambert, Flat)"


def test_set_inputs_writes_only_what_differs(cube):
    modifier = _apply(cube)
    resolved = LAMBERT.resolve({"diffuse": (0.25, 0.5, 1.0)})
    assert modifiers.set_inputs(modifier, LAMBERT, resolved)
    assert not modifiers.set_inputs(modifier, LAMBERT, resolved)
    item = modifier.node_group.interface.items_tree["diffuse"]
    assert tuple(versions.modifier_input(modifier, item.identifier))[:3] == (0.25, 0.5, 1.0)


def test_is_current_until_the_camera_kind_or_the_stack_order_changes():
    bpy.ops.mesh.primitive_uv_sphere_add()
    sphere = bpy.context.object
    light, scene = bpy.data.objects["Light"], bpy.context.scene
    phong = bundled()["phong"]  # reads the view: the camera kind is part of its tree
    modifiers.apply_to_object(sphere, phong, "gouraud", phong.resolve({}), [light], scene,
                              shadows=False)
    assert modifiers.is_current(sphere, phong, "gouraud", [light], scene, shadows=False)
    assert not modifiers.is_current(sphere, phong, "flat", [light], scene, shadows=False)
    assert not modifiers.is_current(sphere, LAMBERT, "gouraud", [light], scene, shadows=False)
    scene.camera.data.type = "ORTHO"
    assert not modifiers.is_current(sphere, phong, "gouraud", [light], scene, shadows=False)
    scene.camera.data.type = "PERSP"
    sphere.modifiers.new("wave", "WAVE")  # ours is no longer last
    assert not modifiers.is_current(sphere, phong, "gouraud", [light], scene, shadows=False)


def test_remove_gives_the_mesh_back_its_active_colour_attribute(cube):
    cube.data.color_attributes.new("paint", "BYTE_COLOR", "POINT")
    cube.data.color_attributes.active_color_name = "paint"
    _apply(cube)
    assert cube.data.color_attributes.active_color_name == "sm_gouraud"
    assert modifiers.remove_from_object(cube) == 1
    assert not geometry_nodes.our_modifiers(cube)
    assert cube.data.color_attributes.active_color_name == "paint"
    assert modifiers.ACTIVE_COLOR_PROP not in cube.data
    assert modifiers.remove_from_object(cube) == 0
    assert modifiers.remove_from_object(bpy.data.objects["Light"]) == 0


@pytest.mark.parametrize("frequency, name, domain", [("flat", "sm_flat", "CORNER"),
                                                     ("gouraud", "sm_gouraud", "POINT")])
def test_the_evaluated_mesh_holds_the_colour_attribute(cube, frequency, name, domain):
    cube.data.shade_smooth()
    _apply(cube, frequency)
    mesh = cube.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    attribute = mesh.attributes[name]
    assert (attribute.domain, attribute.data_type) == (domain, "FLOAT_COLOR")
    assert "sm_gouraud" not in cube.data.attributes  # only the evaluated mesh
