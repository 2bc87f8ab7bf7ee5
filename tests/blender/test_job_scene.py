"""batch.job_scene: a command line job's objects, camera, resolution and view transform,
checked against the open scene; bad input is one ValueError line."""

import bpy
import pytest

from addon.blender.batch import job_scene


def _empty_mesh(name="Empty Mesh"):
    obj = bpy.data.objects.new(name, bpy.data.meshes.new(name))
    bpy.context.scene.collection.objects.link(obj)
    return obj


def test_skip_reason_says_why_a_mesh_has_nothing_to_render():
    depsgraph = bpy.context.evaluated_depsgraph_get()
    cube = bpy.data.objects["Cube"]
    assert job_scene.skip_reason(cube, depsgraph) == ""
    empty = _empty_mesh()
    assert job_scene.skip_reason(empty, depsgraph) == "its mesh has no vertices: nothing to render"
    cube.scale = (1, 0, 1)
    bpy.context.view_layer.update()
    assert job_scene.skip_reason(cube, depsgraph)  # the software pass's wording


def test_scene_parts_leaves_out_what_cannot_render_unless_kept():
    cube, empty = bpy.data.objects["Cube"], _empty_mesh()
    objects, camera, skipped = job_scene.scene_parts(bpy.context.scene, resolution=(64, 48))
    assert objects == [cube] and camera is None
    assert skipped == [("Empty Mesh", "its mesh has no vertices: nothing to render")]
    render = bpy.context.scene.render
    assert (render.resolution_x, render.resolution_y, render.resolution_percentage) == (64, 48, 100)
    objects, _, _ = job_scene.scene_parts(bpy.context.scene, keep_skipped=True)
    assert set(objects) == {cube, empty}
    with pytest.raises(ValueError, match="^nothing to render: Empty Mesh: its mesh has no"):
        job_scene.scene_parts(bpy.context.scene, ["Empty Mesh"])


def test_the_camera_must_exist_and_be_a_camera():
    scene = bpy.context.scene
    with pytest.raises(ValueError, match=r"no camera named 'Light' \(cameras: Camera\)"):
        job_scene.scene_parts(scene, camera_name="Light")
    assert job_scene.scene_parts(scene, camera_name="Camera")[1] == scene.objects["Camera"]
    bpy.data.objects.remove(scene.objects["Camera"])
    with pytest.raises(ValueError, match="the scene has no camera: give --camera NAME"):
        job_scene.scene_parts(scene)


def test_sizes_count_the_evaluated_scene():
    scene = bpy.context.scene
    cube = scene.objects["Cube"]
    assert job_scene.scene_corners(scene) == 24 and job_scene.face_count([cube]) == 6
    cube.modifiers.new("array", "ARRAY").count = 3
    assert job_scene.scene_corners(scene) == 72 and job_scene.face_count([cube]) == 6
    cube.hide_render = True
    assert job_scene.scene_corners(scene) == 0
    scene.render.resolution_x, scene.render.resolution_y = 1001, 11
    scene.render.resolution_percentage = 50
    assert job_scene.resolution(scene) == (500, 5)


def test_an_unknown_view_transform_names_the_option():
    job_scene.check_view_transform(bpy.context.scene, "Standard")
    job_scene.check_view_transform(bpy.context.scene, "")
    with pytest.raises(ValueError, match="^--view-transform: "):
        job_scene.check_view_transform(bpy.context.scene, "Sideways")
