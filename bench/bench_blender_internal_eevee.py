"""Blender Internal in EEVEE: the Toon and Oren-Nayar rows of the Cycles agreement test
(five spheres, one per specular shader, two point lights) rendered by EEVEE and compared
with the software pass per pixel. Not a test (about 35 s of shader compilation here).

    .venv-bpy5.3/bin/python bench/bench_blender_internal_eevee.py [OUT_DIR]
"""

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

from addon.blender.reading import scene as sm_scene  # noqa: E402
from addon.core import bundled, shade_points  # noqa: E402
from tests.blender import test_nodes as t  # noqa: E402

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp())
bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
model = bundled()["blender_internal"]
worst_all = {}
for diffuse in ("toon", "oren_nayar"):
    spheres = t._row_of_spheres(5)
    t.add_light("POINT", 900.0, location=(-3.0, -6.0, 4.0), color=(1.0, 0.95, 0.9))
    t.add_light("POINT", 500.0, location=(4.0, -5.0, -2.0), color=(0.6, 0.8, 1.0))
    lights = t.lights_of_scene()
    params = []
    for i, (obj, spec) in enumerate(zip(spheres, t.BI_SPECULAR)):
        p = {"diffuse_shader": diffuse, "specular_shader": spec, **(t.BI_VARIANT if i % 2 else {})}
        params.append(p)
        t.assign([obj], t.constant_material(model, lights, p, name=f"bi_{diffuse}_{spec}"))
    scene = bpy.context.scene
    scene.render.engine = t.eevee_engine_id()
    scene.eevee.taa_render_samples = 1
    if hasattr(scene.render, "filter_size"):
        scene.render.filter_size = 0.0
    start = time.perf_counter()
    image = t.render(OUT / f"{diffuse}.exr")
    seconds = time.perf_counter() - start
    view = sm_scene.view_from_camera(scene.camera)
    centres = np.array([o.location.x for o in spheres])
    owner = np.argmin(np.abs(image["P"][:, :1] - centres[None, :]), axis=1)
    for i, spec in enumerate(t.BI_SPECULAR):
        m = owner == i
        ref = shade_points(model, image["P"][m], image["N"][m], lights, view, params[i]).colors
        above = ref > t.FLOOR
        rel = np.abs(image["rgb"][m] - ref)[above] / ref[above]
        worst_all[(diffuse, spec)] = (float(rel.max()), float(np.percentile(rel, 99)), int(above.sum()))
    print(diffuse, f"{seconds:.1f} s", flush=True)
for k, v in worst_all.items():
    print(k, "max %.2e p99 %.2e n %d" % v)
