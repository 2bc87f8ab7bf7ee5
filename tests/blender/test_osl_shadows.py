"""osl_shadows: per-pixel shadows before 5.1, an OSL script node per light in one shared
group; what a scene needs for it (Cycles, CPU, OSL) and the switch to it."""

import bpy
import pytest

from addon.blender.backends import osl_shadows, pixel_shadows


def test_the_scene_needs_cycles_on_the_cpu_with_osl_and_enable_switches_to_that():
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.shading_system = False
    assert not osl_shadows.uses_osl(scene) and "Open Shading Language" in osl_shadows.warning(scene)
    scene.cycles.shading_system, scene.cycles.device = True, "GPU"
    assert not osl_shadows.uses_osl(scene)
    scene.render.engine = "BLENDER_WORKBENCH"
    osl_shadows.enable(scene)
    assert (scene.render.engine, scene.cycles.device, scene.cycles.shading_system) == \
        ("CYCLES", "CPU", True)
    assert osl_shadows.uses_osl(scene) and osl_shadows.warning(scene) == ""


def test_the_script_text_is_written_once_and_an_edited_one_is_put_back():
    text = osl_shadows.ensure_script()
    assert text.name == osl_shadows.TEXT_NAME and "trace(P" in text.as_string()
    assert f"MinDistance = {osl_shadows.MIN_DISTANCE}" in text.as_string()
    text.clear()
    text.write("shader broken() {}")
    assert osl_shadows.ensure_script() == text and text.as_string().strip() == \
        osl_shadows.OSL_TEXT.strip()
    assert len([t for t in bpy.data.texts if t.name.startswith("SM shadow")]) == 1


@pytest.mark.skipif(pixel_shadows.uses_raycast(),
                    reason="this Blender traces per-pixel shadows with the Raycast node, not OSL")
def test_the_visibility_group_holds_the_compiled_script_once_per_file():
    engine = bpy.context.scene.render.engine = "BLENDER_WORKBENCH"
    group = osl_shadows.ensure_group()
    assert group is not None, "Cycles gave the script no sockets (is oslquery importable?)"
    assert bpy.context.scene.render.engine == engine  # switched to Cycles and back
    script = next(n for n in group.nodes if n.bl_idname == "ShaderNodeScript")
    assert script.inputs["MinDistance"].default_value == pytest.approx(osl_shadows.MIN_DISTANCE)
    assert {"light_vector", "light_w"} <= set(group.nodes["Group Input"].outputs.keys())
    assert osl_shadows.ensure_group() == group
    assert len([g for g in bpy.data.node_groups if g.name.startswith(osl_shadows.GROUP_NAME)]) == 1
