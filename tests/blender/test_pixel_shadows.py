"""pixel_shadows: which per-pixel shadows a scene gets (Raycast node from 5.1, OSL before),
the switch to them, and a light's term times its visibility."""

import bpy
import pytest

from addon.blender.backends import osl_shadows, pixel_shadows
from addon.blender.reading import versions
from addon.blender.reading.sockets import socket_in


def test_cycles_gives_exact_shadows_once_enabled_and_software_frequencies_always():
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    assert pixel_shadows.support(scene)[0] == "none" and pixel_shadows.warning(scene)
    assert pixel_shadows.shadow_support(scene, "gouraud") == \
        ("exact", "Shadows: exact (software pass, any engine)")
    said = pixel_shadows.enable(scene)
    assert scene.render.engine == "CYCLES"
    assert pixel_shadows.support(scene)[0] == "exact" and pixel_shadows.warning(scene) == ""
    assert ("Raycast" in said) == pixel_shadows.uses_raycast()


@pytest.mark.skipif(not pixel_shadows.uses_raycast(), reason="before 5.1: OSL only")
def test_with_the_raycast_node_any_device_is_exact_and_eevee_screen_space():
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device, scene.cycles.shading_system = "GPU", False
    assert pixel_shadows.support(scene)[0] == "exact"
    scene.render.engine = versions.eevee_engine()
    assert pixel_shadows.support(scene)[0] == "screen-space"
    assert "screen-space" in pixel_shadows.warning(scene)


@pytest.mark.skipif(pixel_shadows.uses_raycast(), reason="from 5.1 the Raycast node needs no OSL")
def test_without_the_raycast_node_cycles_needs_osl_on_the_cpu():
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device, scene.cycles.shading_system = "CPU", False
    assert pixel_shadows.support(scene) == ("none", "Shadows: none (needs OSL on the CPU)")
    assert pixel_shadows.warning(scene) == osl_shadows.warning(scene)


def _material_tree():
    tree = bpy.data.node_groups.new("sm test material", "ShaderNodeTree")
    rig = tree.nodes.new("ShaderNodeGroup")
    rig.node_tree = bpy.data.node_groups.new("rig", "ShaderNodeTree")
    for name, kind in (("light_vector", "NodeSocketVector"), ("light_w", "NodeSocketFloat")):
        rig.node_tree.interface.new_socket(name, in_out="OUTPUT", socket_type=kind)
    rig.label = "Light"
    radiance = tree.nodes.new("ShaderNodeCombineXYZ").outputs["Vector"]
    return tree, rig, radiance


def test_times_visibility_scales_the_term_by_one_shared_visibility_group():
    tree, rig, radiance = _material_tree()
    first, ok = pixel_shadows.times_visibility(tree, rig, radiance, (0, 0))
    second, _ = pixel_shadows.times_visibility(tree, rig, radiance, (0, -200))
    assert ok and first.node.bl_idname == "ShaderNodeVectorMath" and first.node.operation == "SCALE"
    assert socket_in(first.node, "Vector").links[0].from_socket == radiance
    groups = [n for n in tree.nodes if n.bl_idname == "ShaderNodeGroup" and n != rig]
    assert len(groups) == 2 and groups[0].node_tree == groups[1].node_tree
    assert groups[0].inputs["light_w"].links[0].from_node == rig
    expected = (pixel_shadows.RAYCAST_GROUP_NAME if pixel_shadows.uses_raycast()
                else osl_shadows.GROUP_NAME)
    assert groups[0].node_tree.name == expected and second != first


def test_a_visibility_group_that_cannot_be_made_leaves_the_term_and_is_reported(monkeypatch):
    monkeypatch.setattr(pixel_shadows, "uses_raycast", lambda: False)
    monkeypatch.setattr(osl_shadows, "ensure_group", lambda: None)
    monkeypatch.setattr(pixel_shadows, "failures", [])
    tree, rig, radiance = _material_tree()
    count = len(tree.nodes)
    assert pixel_shadows.times_visibility(tree, rig, radiance, (0, 0)) == (radiance, False)
    assert pixel_shadows.failures == ["Light"] and len(tree.nodes) == count


@pytest.mark.skipif(not pixel_shadows.uses_raycast(), reason="the Raycast node is 5.1+")
def test_the_raycast_group_starts_past_min_distance_and_is_built_once():
    group = pixel_shadows.ensure_raycast_group()
    rays = [n for n in group.nodes if n.bl_idname == "ShaderNodeRaycast"]
    assert len(rays) == 1
    start = rays[0].inputs["Position"].links[0].from_node  # start = point + step
    step = socket_in(start, "Vector_001").links[0].from_node
    assert step.inputs["Scale"].default_value == pytest.approx(pixel_shadows.MIN_DISTANCE)
    assert pixel_shadows.ensure_raycast_group() == group
