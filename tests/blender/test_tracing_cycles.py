"""Whitted's traced terms: the rasterizer's Whitted cell against Cycles rendering the
Whitted node group on the same frame (1 sample at each pixel centre, filter width 0.01,
no denoiser, roughness-0 BSDFs, 2 glossy bounces): a mirror floor reflecting a matte wall
and the world, within 1e-3 relative away from silhouettes and reflected edges."""

import bpy
import numpy as np
import pytest

import addon.api as sm
from addon.blender.reading.camera import camera_from_object, meshes_from_scene
from addon.blender.batch.compare import world_color
from addon.blender.reading.scene import scene_lights
from addon.core import bundled
from addon.core.raster import render
from addon.core.tracing import TracedScene

from .test_raster_cycles import exact_cycles
from .test_shadows_cycles import cycles_image, neighbours_all

pytestmark = pytest.mark.slow

FLOOR = {"diffuse": (0.2, 0.25, 0.3), "highlight": (0.0, 0.0, 0.0),
         "reflectivity": (0.6, 0.5, 0.4)}
WALL = {"diffuse": (0.8, 0.5, 0.3), "highlight": (0.3, 0.3, 0.3), "shininess": 16.0,
        "reflectivity": (0.2, 0.2, 0.2)}
WORLD = (0.05, 0.1, 0.2)


def build():
    for obj in list(bpy.data.objects):
        if obj.type != "CAMERA":
            bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_plane_add(size=8.0)
    floor = bpy.context.object
    bpy.ops.mesh.primitive_plane_add(size=4.0, location=(0.0, 2.5, 2.0),
                                     rotation=(1.5707963267948966, 0.0, 0.0))
    wall = bpy.context.object  # faces -y, towards the camera
    data = bpy.data.lights.new("key", "POINT")
    data.energy, data.shadow_soft_size, data.use_shadow = 800.0, 0.0, False
    light = bpy.data.objects.new("key", data)
    bpy.context.scene.collection.objects.link(light)
    light.location = (1.5, -2.0, 4.0)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("sm_world")
    world.color = WORLD
    if world.node_tree is not None:
        for node in world.node_tree.nodes:
            if node.type == "BACKGROUND":
                node.inputs["Color"].default_value = (*WORLD, 1.0)
                node.inputs["Strength"].default_value = 1.0
    scene.world = world
    camera = bpy.data.objects["Camera"]
    camera.location, camera.rotation_euler = (0.0, -7.0, 2.5), (1.35, 0.0, 0.0)
    scene.render.resolution_x, scene.render.resolution_y = 80, 60
    scene.render.resolution_percentage = 100
    return floor, wall, camera


def test_whitted_cell_agrees_with_cycles(tmp_path):
    floor, wall, camera = build()
    scene = bpy.context.scene
    exact_cycles(scene)
    cycles = scene.cycles
    cycles.max_bounces = cycles.glossy_bounces = 2
    cycles.diffuse_bounces = cycles.transmission_bounces = cycles.transparent_max_bounces = 0
    cycles.blur_glossy = 0.0
    scene.render.film_transparent = False
    sm.apply([floor], "whitted", "phong", FLOOR, shadows=False)
    sm.apply([wall], "whitted", "phong", WALL, shadows=False)
    image = cycles_image(scene, tmp_path / "whitted.exr")

    depsgraph = bpy.context.evaluated_depsgraph_get()
    by_name = {m.name: m for m in meshes_from_scene(scene, depsgraph)}
    meshes, params = [by_name[floor.name], by_name[wall.name]], [FLOOR, WALL]
    model = bundled()["whitted"]
    lights, _ = scene_lights(scene)
    assert world_color(scene) == pytest.approx(WORLD)
    traced = TracedScene(meshes, model, lights, params, world=world_color(scene), depth=2)
    cam = camera_from_object(camera, scene)
    ours = np.zeros_like(image)
    depth = np.full(image.shape[:2], np.inf)
    which = np.full(image.shape[:2], -1)
    for k, mesh in enumerate(meshes):
        frame = render([mesh], cam, model, lights, params[k], "phong", buffers=True,
                       traced=traced)
        nearer = frame.coverage & (frame.depth < depth)
        ours[nearer], depth[nearer], which[nearer] = frame.image[nearer], frame.depth[nearer], k
    # away from silhouettes and from the edges the mirror shows: a smooth 3 x 3 neighbourhood
    smooth = np.ones(which.shape, bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            shifted = np.roll(np.roll(ours, dy, 0), dx, 1)
            smooth &= np.abs(shifted - ours).max(axis=2) <= 0.05 * ours.max(axis=2) + 1e-6
    keep = smooth & neighbours_all(which == 0) | smooth & neighbours_all(which == 1)
    # the compared floor pixels show the wall in the mirror, not the floor's local color
    local = render([meshes[0]], cam, model, lights, FLOOR, "phong")
    reflecting = keep & (which == 0) & (np.abs(ours - local).max(axis=2) > 1e-2)
    assert keep.sum() > 1000 and reflecting.sum() > 200
    np.testing.assert_allclose(ours[keep], image[keep], rtol=1e-3, atol=1e-6)
    worst = np.abs(ours[keep] - image[keep]) / np.maximum(np.abs(image[keep]), 1e-6)
    print(f"\nWhitted vs Cycles: {keep.sum()} pixels ({reflecting.sum()} reflecting), "
          f"max relative difference {worst.max():.2e}")
