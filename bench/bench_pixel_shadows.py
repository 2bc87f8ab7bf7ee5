"""Per-pixel shadows of the node groups in each engine against the software rasterizer's
exact shadows: the sphere-over-plane scene of tests/blender/test_shadows_cycles.py (96 x 72,
a point light, Lambert per pixel). Prints, per engine, the shadow path, the render time and
how the plane's pixels agree: shadowed where the rasterizer is shadowed, lit where it is
lit, and the largest relative error of the lit ones. Not a test (EEVEE compiles its
shaders for about 30 s here).

    .venv-bpy5.3/bin/python bench/bench_pixel_shadows.py [--no-eevee]
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import addon.api as sm  # noqa: E402
from addon.blender import pixel_shadows, versions  # noqa: E402
from addon.blender.camera import camera_from_object, meshes_from_scene  # noqa: E402
from addon.blender.scene import scene_lights  # noqa: E402
from addon.core import bundled  # noqa: E402
from addon.core.raster import render  # noqa: E402
from addon.core.shadows import caster_of  # noqa: E402
from tests.blender.test_raster_cycles import exact_cycles  # noqa: E402
from tests.blender.test_shadows import scene_with_sphere  # noqa: E402
from tests.blender.test_shadows_cycles import PARAMS, cycles_image, neighbours_all  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--no-eevee", action="store_true", help="Cycles only")
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp())
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    plane, sphere, _ = scene_with_sphere("point")
    scene = bpy.context.scene
    scene.world = None
    camera = bpy.data.objects["Camera"]
    camera.location, camera.rotation_euler = (0.0, -9.0, 7.0), (0.93, 0.0, 0.0)
    scene.render.resolution_x, scene.render.resolution_y = 96, 72
    scene.render.resolution_percentage = 100
    exact_cycles(scene)
    if not pixel_shadows.uses_raycast():
        scene.cycles.shading_system = True
    sm.apply([plane, sphere], "lambert", "phong", PARAMS)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    meshes = [m for m in meshes_from_scene(scene, depsgraph) if m.name in (plane.name, sphere.name)]
    lights, _ = scene_lights(scene)
    frame = render(meshes, camera_from_object(camera, scene), bundled()["lambert"], lights,
                   PARAMS, "phong", buffers=True, shadow_caster=caster_of(meshes))
    on_plane = neighbours_all(frame.mesh == [m.name for m in meshes].index(plane.name))
    dark = neighbours_all(frame.image.max(axis=2) == 0) & on_plane
    lit = neighbours_all(frame.image.max(axis=2) > 1e-3) & on_plane
    print(f"Blender {bpy.app.version_string}; plane pixels away from edges: "
          f"{dark.sum()} shadowed, {lit.sum()} lit (rasterizer)")
    engines = ["CYCLES"] + ([] if args.no_eevee else [versions.eevee_engine()])
    for engine in engines:
        scene.render.engine = engine
        if engine != "CYCLES":
            scene.eevee.taa_render_samples = 1
        kind, text = pixel_shadows.support(scene)
        start = time.perf_counter()
        image = cycles_image(scene, out / f"{engine}.exr")
        seconds = time.perf_counter() - start
        shadowed = image.max(axis=2) < 1e-6
        wrong_dark = int((shadowed & lit).sum())
        wrong_lit = int((~shadowed & dark).sum())
        both = lit & ~shadowed
        rel = np.abs(image[both] - frame.image[both]) / frame.image[both]
        print(f"{engine:20s} {kind:12s} {seconds:6.1f} s  shadowed pixels lit: {wrong_lit}/"
              f"{dark.sum()}  lit pixels shadowed: {wrong_dark}/{lit.sum()}  lit max rel "
              f"{rel.max():.2e}  ({text})")


if __name__ == "__main__":
    main()
