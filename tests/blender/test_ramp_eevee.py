"""Ramp looks in EEVEE: the shader node groups that bake a look's bands, rendered by EEVEE
against the numpy pass (the cases and the comparison of test_ramp_nodes, six of them: each
input kind, the rebuilt Lighten, B-spline). EEVEE's GPU math is not Cycles': measured on
llvmpipe, 5.3.1, max relative error 1.0e-3 (the Result input), 5.3e-4 to 8.1e-4 the rest;
the bound is EEVEE's for the base shaders (test_nodes.EEVEE_RELATIVE_TOLERANCE)."""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.backends import materials  # noqa: E402
from addon.blender.reading import scene as sm_scene  # noqa: E402
from addon.core.models import bundled  # noqa: E402
from tests.blender import test_ramp_nodes as ramps  # noqa: E402
from tests.blender.test_nodes import EEVEE_RELATIVE_TOLERANCE, eevee_engine_id  # noqa: E402

LABELS = ("input shader", "input energy", "input normal", "input result", "blend lighten",
          "interpolation b_spline")


@pytest.fixture(scope="module")
def eevee_agreement(tmp_path_factory):
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    model = bundled(colorbands=True)["blender_internal"]
    spheres = ramps._grid(len(LABELS), 6)
    lights = ramps._lights()
    light_objects = [o for o in bpy.context.scene.objects if o.type == "LIGHT"]
    for obj, label in zip(spheres, LABELS):
        material = materials.build_material(model, "phong", model.resolve(ramps.CASES[label]),
                                            light_objects, f"ramp {label}")
        obj.data.materials.clear()
        obj.data.materials.append(material)
    scene = bpy.context.scene
    scene.render.engine = eevee_engine_id()
    scene.eevee.taa_render_samples = 1
    if hasattr(scene.render, "filter_size"):
        scene.render.filter_size = 0.0
    image = ramps.harness.render(tmp_path_factory.mktemp("eevee") / "ramps.exr")
    view = sm_scene.view_from_camera(scene.camera)
    owner = ramps._owners(image["P"], spheres)
    return {label: ramps.agreement(model, image["P"][owner == i], image["N"][owner == i],
                                   image["rgb"][owner == i].astype(np.float64), lights, view,
                                   ramps.CASES[label])
            for i, label in enumerate(LABELS)}


@pytest.mark.slow
@pytest.mark.eevee
@pytest.mark.parametrize("label", LABELS)
def test_eevee_renders_ramp_looks_as_the_numpy_pass(eevee_agreement, label):
    result = eevee_agreement[label]
    assert result["pixels"] > 250, result
    assert result["max_error"] <= EEVEE_RELATIVE_TOLERANCE, result
