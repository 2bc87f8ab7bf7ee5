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
from addon.blender.backends import pixel_shadows
from addon.blender.reading import versions  # noqa: E402
from tests.blender.test_shadows_cycles import (PARAMS, cycles_image, rasterizer_shadows,  # noqa: E402
                                               sphere_over_plane)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--no-eevee", action="store_true", help="Cycles only")
    args = parser.parse_args()
    out = Path(tempfile.mkdtemp())
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    plane, sphere, _, camera, scene = sphere_over_plane("point")
    if not pixel_shadows.uses_raycast():
        scene.cycles.shading_system = True
    sm.apply([plane, sphere], "lambert", "phong", PARAMS)
    frame, dark, lit = rasterizer_shadows(scene, camera, plane, sphere)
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
