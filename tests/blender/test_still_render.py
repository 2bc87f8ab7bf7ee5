"""batch.still_render: the exact Cycles settings table, the Principled material a look
stands for, and one still written atomically with the scene's settings put back."""

import bpy
import pytest

from addon.blender.batch import still_render
from addon.core import imageio


def test_every_exact_cycles_setting_is_a_cycles_setting_of_that_type():
    cycles = bpy.context.scene.cycles
    for name, value in still_render.EXACT_CYCLES:
        assert type(getattr(cycles, name)) is type(value), name
        setattr(cycles, name, value)
        assert getattr(cycles, name) == pytest.approx(value)


def test_the_reference_material_is_a_non_metallic_principled_of_the_look():
    material = still_render.reference_material(
        {"base_color": (0.2, 0.4, 0.6), "roughness": 0.3, "ior": 1.33}, "reference")
    bsdf = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    assert tuple(bsdf.inputs["Base Color"].default_value) == pytest.approx((0.2, 0.4, 0.6, 1.0))
    assert (bsdf.inputs["Roughness"].default_value, bsdf.inputs["IOR"].default_value,
            bsdf.inputs["Metallic"].default_value) == pytest.approx((0.3, 1.33, 0.0))
    assert material.name == "reference"


def test_a_still_is_written_to_the_path_and_the_render_settings_come_back(tmp_path):
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x, scene.render.resolution_y = 16, 8
    scene.render.filepath, scene.render.use_file_extension = "//mine_", True
    target = tmp_path / "still.png"
    still_render.render_still(scene, target)
    assert imageio.read_png(target).shape[:2] == (8, 16)
    assert (scene.render.filepath, scene.render.use_file_extension) == ("//mine_", True)
    assert [p.name for p in tmp_path.iterdir()] == ["still.png"]
