"""The panel's side of shadows: Apply per pixel in an engine without them says so (never
switching silently), the panel names the shadows the engine gives and offers Enable
Shadows, which switches to Cycles (before Blender 5.1: on the CPU with OSL)."""

import bpy

from addon.blender.backends import pixel_shadows
from addon.blender.reading import versions

from .test_operators import info_lines, scene, select  # noqa: F401  (the fixture)


def test_apply_says_when_per_pixel_shadows_need_osl_and_the_switch_is_offered(scene, capfd):
    cube = scene.objects["Cube"]
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.sm_settings.frequency = "phong"
    select(cube)
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    raycast = pixel_shadows.uses_raycast()
    needs = "Cycles or EEVEE" if raycast else "Open Shading Language"
    lines = info_lines(capfd)
    assert any(needs in line for line in lines), lines
    assert scene.render.engine == "BLENDER_WORKBENCH"  # nothing switched behind the user
    kind, text = pixel_shadows.shadow_support(scene, "phong")
    assert kind == "none" and ("Cycles or EEVEE" if raycast else "Cycles with OSL") in text
    assert pixel_shadows.shadow_support(scene, "gouraud")[0] == "exact"
    scene.cycles.shading_system = False
    assert bpy.ops.scene.sm_enable_osl() == {"FINISHED"}
    assert scene.render.engine == "CYCLES"
    if not raycast:  # OSL runs on the CPU only
        assert scene.cycles.shading_system and scene.cycles.device == "CPU"
    kind, text = pixel_shadows.shadow_support(scene, "phong")
    assert kind == "exact" and ("Raycast" if raycast else "OSL") in text
    assert any("per-pixel shadows on" in line for line in info_lines(capfd))
    if raycast:  # EEVEE: screen-space rays, said so
        scene.render.engine = versions.eevee_engine()
        assert pixel_shadows.shadow_support(scene, "phong")[0] == "screen-space"
        assert "screen-space" in pixel_shadows.warning(scene)
        scene.render.engine = "CYCLES"
    # shadows off: nothing to say
    scene.sm_settings.shadows = "OFF"
    scene.render.engine = "BLENDER_WORKBENCH"
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    assert not any(needs in line for line in info_lines(capfd))
