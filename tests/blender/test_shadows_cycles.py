"""Per-pixel shadows of the node groups in Cycles (1 sample, no denoiser; the Raycast node
from Blender 5.1, OSL on the CPU before): a UV sphere above a plane under a point light. Shadowed plane pixels are 0, lit ones equal the
software rasterizer with the same shadows; the file saved and reopened without the
extension and with scripts off renders the same."""

import subprocess
import sys

import bpy
import numpy as np
import pytest

import addon.api as sm
from addon.blender.backends import pixel_shadows
from addon.blender.reading.camera import camera_from_object, meshes_from_scene
from addon.blender.reading.scene import scene_lights
from addon.core import bundled
from addon.core.imageio import read_exr
from addon.core.raster import render
from addon.core.shadows import caster_of

from .test_raster_cycles import exact_cycles
from .test_shadows import scene_with_sphere

pytestmark = pytest.mark.slow
PARAMS = {"diffuse": (0.8, 0.8, 0.8)}


def cycles_image(scene, path):
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    channels = read_exr(path)
    stem = next(n for n in channels if n.endswith(".Combined.R"))[:-2]
    return np.stack([channels[f"{stem}.{c}"] for c in "RGB"], -1)


def neighbours_all(mask):
    """(h, w) bool: the pixel and its 8 neighbours are all True."""
    out = mask.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            out &= np.roll(np.roll(mask, dy, 0), dx, 1)
    out[[0, -1], :] = out[:, [0, -1]] = False
    return out


def sphere_over_plane(kind):
    """The sphere over a plane under one light of ``kind``, seen at 96 x 72 by a camera
    looking down at the plane, Cycles set for exact renders: (plane, sphere, light,
    camera, scene). Shared with bench/bench_pixel_shadows.py."""
    plane, sphere, light = scene_with_sphere(kind)
    scene = bpy.context.scene
    scene.world = None
    camera = bpy.data.objects["Camera"]
    camera.location, camera.rotation_euler = (0.0, -9.0, 7.0), (0.93, 0.0, 0.0)
    scene.render.resolution_x, scene.render.resolution_y = 96, 72
    scene.render.resolution_percentage = 100
    exact_cycles(scene)
    return plane, sphere, light, camera, scene


def rasterizer_shadows(scene, camera, plane, sphere):
    """The software rasterizer's exact per-pixel Lambert with shadows: (frame, dark, lit),
    dark and lit the plane's pixels (away from edges) in the shadow (black with shadows,
    lit without: a spot's cone leaves black of its own) and lit."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    meshes = [m for m in meshes_from_scene(scene, depsgraph) if m.name in (plane.name, sphere.name)]
    lights, _ = scene_lights(scene)
    view = camera_from_object(camera, scene)
    frame = render(meshes, view, bundled()["lambert"], lights,
                   PARAMS, "phong", buffers=True, shadow_caster=caster_of(meshes))
    unshadowed_frame = render(meshes, view, bundled()["lambert"], lights, PARAMS, "phong")
    on_plane = neighbours_all(frame.mesh == [m.name for m in meshes].index(plane.name))
    dark = neighbours_all((frame.image.max(axis=2) == 0)
                          & (unshadowed_frame.max(axis=2) > 1e-3)) & on_plane
    lit = neighbours_all(frame.image.max(axis=2) > 1e-3) & on_plane
    return frame, dark, lit


@pytest.mark.parametrize("kind", ["point", "sun", "spot"])
def test_per_pixel_shadows_match_the_rasterizer_and_survive_a_reopen(tmp_path, kind):
    plane, sphere, light, camera, scene = sphere_over_plane(kind)
    scene.cycles.shading_system = False
    report = sm.apply([plane, sphere], "lambert", "phong", PARAMS)
    assert report["shadowed"] == [light.name]
    raycast = pixel_shadows.uses_raycast()
    if raycast:  # no OSL needed: nothing to warn of
        assert not report["warnings"], report["warnings"]
        assert any(n.bl_idname == "ShaderNodeRaycast"
                   for n in bpy.data.node_groups[pixel_shadows.RAYCAST_GROUP_NAME].nodes)
    else:
        assert report["warnings"] and "Open Shading Language" in report["warnings"][0]
        scene.cycles.shading_system = True
    assert pixel_shadows.warning(scene) == ""
    image = cycles_image(scene, tmp_path / "shadowed.exr")

    frame, dark, lit = rasterizer_shadows(scene, camera, plane, sphere)
    assert dark.sum() > 20 and lit.sum() > 500
    assert np.abs(image[dark]).max() < 1e-6
    np.testing.assert_allclose(image[lit], frame.image[lit], rtol=1e-3)
    # without shadows the same pixels are lit: the shadow came from the shadow node
    sm.apply([plane, sphere], "lambert", "phong", PARAMS, shadows=False)
    unshadowed = cycles_image(scene, tmp_path / "plain.exr")
    assert np.all(unshadowed[dark].max(axis=1) > 1e-3)

    if not raycast:
        # OSL off: the shadow nodes do not run and must leave every light whole (not
        # black, not half: a dropped script link reads its input's own value)
        scene.cycles.shading_system = False
        sm.apply([plane, sphere], "lambert", "phong", PARAMS)
        # (the plain render ran through OSL, this one through SVM: float32 rounding apart)
        np.testing.assert_allclose(cycles_image(scene, tmp_path / "svm.exr"), unshadowed,
                                   rtol=1e-5, atol=1e-6)
        scene.cycles.shading_system = True
    else:
        sm.apply([plane, sphere], "lambert", "phong", PARAMS)
    path = tmp_path / "shadows.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    script = tmp_path / "render.py"
    script.write_text(FRESH_RENDER)
    exr = tmp_path / "fresh.exr"
    result = subprocess.run([sys.executable, str(script), str(path), str(exr)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    channels = read_exr(exr)
    stem = next(n for n in channels if n.endswith(".Combined.R"))[:-2]
    again = np.stack([channels[f"{stem}.{c}"] for c in "RGB"], -1)
    np.testing.assert_array_equal(again, image)


#: A fresh Blender (no extension, no oslquery on the path, scripts off) renders the file.
FRESH_RENDER = """
import sys, bpy
blend, exr = sys.argv[-2:]
bpy.context.preferences.filepaths.use_scripts_auto_execute = False
bpy.ops.wm.open_mainfile(filepath=blend)
assert not any("shading_models" in a.module for a in bpy.context.preferences.addons)
bpy.context.scene.render.filepath = exr
bpy.ops.render.render(write_still=True)
"""
