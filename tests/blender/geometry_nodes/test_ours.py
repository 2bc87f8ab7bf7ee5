"""geometry_nodes.ours: our modifiers are told by their tree's identity, never by name."""

import bpy

from addon.blender.backends import applying, nodes
from addon.blender.backends.geometry_nodes import ours
from addon.core import bundled


def test_the_modifier_name_says_model_and_frequency():
    assert ours.modifier_name(bundled()["blinn_phong"], "gouraud") == \
        "Shading Models (Blinn-Phong, Gouraud)"
    assert ours.modifier_name(bundled()["lambert"], "flat") == "Shading Models (Lambert, Flat)"


def test_a_modifier_is_ours_by_its_trees_identity_not_its_name(cube):
    user = cube.modifiers.new(ours.modifier_name(bundled()["lambert"], "flat"), "NODES")
    user.node_group = bpy.data.node_groups.new("SM GN modifier", "GeometryNodeTree")
    cube.modifiers.new("bevel", "BEVEL")
    cube.modifiers.new("empty", "NODES")  # no tree at all
    assert ours.our_modifiers(cube) == []
    user.node_group[nodes.ID_PROP] = "lambert"
    user.node_group[nodes.KIND_PROP] = ours.MODIFIER_KIND
    assert ours.our_modifiers(cube) == [user] and ours.is_our_modifier(user)
    user.node_group[nodes.KIND_PROP] = "model"  # ours, but a shader model's kind
    assert not ours.is_our_modifier(user)


def test_shaded_names_are_the_meshes_showing_our_modifier_and_those_getting_it(cube):
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_uv_sphere_add()
    sphere = bpy.context.object
    assert ours.shaded_names(scene) == frozenset()
    applying.apply([cube], "lambert", "gouraud")
    assert ours.shaded_names(scene) == {"Cube"}
    assert ours.shaded_names(scene, also=[sphere]) == {"Cube", sphere.name}
