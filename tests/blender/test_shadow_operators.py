"""The panel's side of shadows: Apply per pixel in a scene without OSL says so (never
switching silently), the panel names the shadows the engine gives and offers Enable OSL
Shadows, which switches to Cycles on the CPU with OSL."""

import bpy

from addon.blender import scene as scene_io

from .test_operators import info_lines, scene, select  # noqa: F401  (the fixture)


def test_apply_says_when_per_pixel_shadows_need_osl_and_the_switch_is_offered(scene, capfd):
    cube = scene.objects["Cube"]
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.sm_settings.frequency = "phong"
    select(cube)
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    lines = info_lines(capfd)
    assert any("Open Shading Language" in line for line in lines), lines
    assert scene.render.engine == "BLENDER_WORKBENCH"  # nothing switched behind the user
    kind, text = scene_io.shadow_support(scene, "phong")
    assert kind == "none" and "Cycles with OSL" in text
    assert scene_io.shadow_support(scene, "gouraud")[0] == "exact"
    assert bpy.ops.scene.sm_enable_osl() == {"FINISHED"}
    assert scene.render.engine == "CYCLES" and scene.cycles.shading_system
    assert scene.cycles.device == "CPU"
    assert scene_io.shadow_support(scene, "phong")[0] == "exact"
    assert any("per-pixel shadows on" in line for line in info_lines(capfd))
    # shadows off: nothing to say
    scene.sm_settings.shadows = "OFF"
    scene.cycles.shading_system = False
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    assert not any("Open Shading Language" in line for line in info_lines(capfd))
