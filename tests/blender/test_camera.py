"""camera: a Blender camera and the scene's meshes as the rasterizer's Camera and Meshes."""

import bpy
import numpy as np
import pytest

from addon.blender.reading import camera


def test_the_camera_loses_its_scale_and_the_resolution_its_percentage():
    scene = bpy.context.scene
    obj = scene.camera
    unscaled = np.array(obj.matrix_world)
    obj.scale = (2.0, 3.0, 0.5)
    scene.render.resolution_x, scene.render.resolution_y = 1000, 500
    scene.render.resolution_percentage = 50
    obj.data.lens, obj.data.shift_x = 35.0, 0.25
    bpy.context.view_layer.update()
    cam = camera.camera_from_object(obj, scene)
    np.testing.assert_allclose(cam.world_from_camera, unscaled, atol=1e-6)
    assert (cam.resolution_x, cam.resolution_y) == (500, 250)
    assert (cam.lens, cam.shift_x, cam.orthographic) == (35.0, 0.25, False)


def test_orthographic_is_kept_and_a_tiny_percentage_gives_one_pixel():
    scene = bpy.context.scene
    scene.camera.data.type = "ORTHO"
    scene.camera.data.ortho_scale = 4.0
    scene.render.resolution_x, scene.render.resolution_percentage = 50, 1
    cam = camera.camera_from_object(scene.camera, scene)
    assert cam.orthographic and cam.ortho_scale == 4.0 and cam.resolution_x == 1


@pytest.mark.parametrize("breakage, message", [("panoramic", "is PANO"),
                                               ("zero scale", "zero scale")])
def test_a_camera_that_cannot_be_rasterized_is_a_clear_error(breakage, message):
    scene = bpy.context.scene
    if breakage == "panoramic":
        scene.camera.data.type = "PANO"
    else:
        scene.camera.scale = (1.0, 0.0, 1.0)
        bpy.context.view_layer.update()
    with pytest.raises(ValueError, match=message):
        camera.camera_from_object(scene.camera, scene)


def test_meshes_are_evaluated_in_world_space_and_hidden_or_empty_ones_left_out():
    scene = bpy.context.scene
    cube = scene.objects["Cube"]
    cube.location = (10.0, 0.0, 0.0)
    cube.modifiers.new("array", "ARRAY").count = 2  # evaluated geometry: 16 vertices
    hidden = cube.copy()
    hidden.name = "Hidden"
    hidden.hide_render = True
    scene.collection.objects.link(hidden)
    empty = bpy.data.objects.new("Empty Mesh", bpy.data.meshes.new("Empty Mesh"))
    scene.collection.objects.link(empty)
    text = bpy.data.objects.new("Text", bpy.data.curves.new("Text", "FONT"))
    text.data.body = "T"
    scene.collection.objects.link(text)
    meshes = camera.meshes_from_scene(scene, bpy.context.evaluated_depsgraph_get())
    by_name = {m.name: m for m in meshes}
    assert set(by_name) == {"Cube", "Text"}
    assert len(by_name["Cube"].positions) == 16
    assert by_name["Cube"].positions[:, 0].min() == pytest.approx(9.0)
    assert by_name["Cube"].positions[:, 0].max() == pytest.approx(13.0)
    assert len(by_name["Cube"].face_offsets) == 13
