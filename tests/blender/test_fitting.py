"""Match my material: the fit against what Cycles renders of a Principled BSDF (the known
answers of docs/fitting.md), the API, the CLI, the panel's operator and compare --fit."""

import json

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon import api  # noqa: E402
from addon.blender.batch import compare as bc  # noqa: E402
from addon.blender.batch import fitting as bfit  # noqa: E402
from addon.blender.reading import versions  # noqa: E402
from addon.core import fitting, models  # noqa: E402

SPECULAR = "Specular IOR Level"
#: How far a Principled BSDF at Specular IOR Level 0 is from Lambert's formula (absolute,
#: radiance; peak about 0.07 here): 8.6e-7 measured on 4.5; from 5.2 on Cycles renders it
#: up to 1.03e-5 brighter (1.5e-4 of the peak, the same at every phase: docs/blender-notes.md).
PRINCIPLED_AS_LAMBERT = 1e-5 if bpy.app.version < (5, 2, 0) else 2e-5
BASE = (0.6, 0.3, 0.1)


def principled(name, **inputs):
    material = bpy.data.materials.new(name)
    if not versions.has("nodes_always"):
        material.use_nodes = True
    bsdf = bfit.principled_of(material)
    for key, value in inputs.items():
        bsdf.inputs[key].default_value = value
    return material


def diffuse_only():
    return principled("diffuse only", **{"Base Color": (*BASE, 1.0), SPECULAR: 0.0})


def test_specular_level_zero_renders_as_lambert_and_the_fit_returns_base_color():
    samples, linked = bfit.measure(diffuse_only())
    assert not linked and len(samples) > 5000
    lambert = models.registry()["lambert"]
    exact = fitting.evaluate(lambert, lambert.resolve({"diffuse": BASE}), samples)
    assert np.abs(exact - samples.target).max() < PRINCIPLED_AS_LAMBERT  # 1 sample
    scenes, objects = len(bpy.data.scenes), len(bpy.data.objects)
    result = bfit.fit_material(diffuse_only(), "lambert")
    assert (len(bpy.data.scenes), len(bpy.data.objects)) == (scenes, objects)
    assert np.allclose(result.params["diffuse"], BASE, rtol=0.01)
    assert result.error_after < PRINCIPLED_AS_LAMBERT and result.matched


@pytest.mark.slow
def test_blinn_phong_recovers_a_diffuse_material_and_walters_shininess():
    plain = bfit.fit_material(diffuse_only(), "blinn_phong")
    assert np.allclose(plain.params["diffuse"], BASE, rtol=0.01)
    assert max(plain.params["specular"]) < 1e-3 and plain.error_after < 1e-4
    glossy = principled("glossy", **{"Base Color": (*BASE, 1.0), "Roughness": 0.3})
    result = bfit.fit_material(glossy, "blinn_phong")
    rule = result.start["shininess"]  # Walter et al.: 2 / alpha^2 - 2 = 245 for r = 0.3
    assert rule == pytest.approx(2 / 0.09 ** 2 - 2)
    assert rule / 2 < result.params["shininess"] < rule * 2
    assert result.error_after < result.error_before
    # the diffuse part: the base color under the specular layer's energy loss
    assert np.allclose(result.params["diffuse"], BASE, rtol=0.3)


@pytest.mark.slow
def test_a_mirror_is_flagged_and_no_fit_ends_worse_than_its_rule():
    mirror = principled("mirror", **{"Base Color": (0.9, 0.9, 0.9, 1.0), "Roughness": 0.05,
                                     "Metallic": 1.0})
    result = bfit.fit_material(mirror, "lambert")
    assert not result.matched and result.error_after > 0.5
    assert "cannot match" in result.message
    for model in ("phong",):
        result = bfit.fit_material(mirror, model)
        assert result.error_after <= result.error_before


def test_api_fit_takes_objects_and_fills_params(registered):
    cube = bpy.data.objects["Cube"]
    cube.data.materials.clear()
    cube.data.materials.append(diffuse_only())
    report = api.fit(cube, "lambert")
    assert np.allclose(report.params["diffuse"], BASE, rtol=0.01)
    assert report.error_after <= report.error_before and report["diffuse only"].matched
    api.apply(cube, "lambert", params=report.params)
    refit = api.fit([cube], "lambert")  # a generated material stands for its original
    assert list(refit.fits) == ["diffuse only"]
    emission = bpy.data.materials.new("no principled")
    cube.data.materials.append(emission)
    if not versions.has("nodes_always"):
        emission.use_nodes = True
    tree = emission.node_tree
    tree.nodes.remove(next(n for n in tree.nodes if n.type == "BSDF_PRINCIPLED"))
    mixed = api.fit(cube, "lambert")
    assert mixed.skipped == [("no principled", "has no Principled BSDF")]
    with pytest.raises(ValueError):
        api.fit(cube, "no_such_model")
    with pytest.raises(ValueError):
        api.fit(cube, "lambert", frequency="sideways")
    with pytest.raises(ValueError):
        api.fit(cube, "lambert", params_fixed={"diffuse": (2, 0, 0)})


def test_match_selected_material_fills_the_panel(registered):
    cube = bpy.data.objects["Cube"]
    cube.data.materials.clear()
    cube.data.materials.append(diffuse_only())
    bpy.context.view_layer.objects.active = cube
    scene = bpy.context.scene
    scene.sm_settings.model = "lambert"
    assert bpy.ops.object.sm_match_material() == {"FINISHED"}
    assert np.allclose(tuple(scene.sm_settings.params_lambert.diffuse), BASE, rtol=0.01)
    assert "Lambert matches" in scene["sm_fit_message"]


@pytest.mark.slow
def test_compare_fit_uses_fitted_parameters():
    look = {"base_color": BASE, "roughness": 0.4, "ior": 1.45}
    model = models.registry()["cook_torrance"]
    rule = bc.cell_params(model, look, None)
    fitted = bc.cell_params(model, look, {"ior": 1.45}, fit=True)
    assert fitted["ior"] == 1.45 and fitted != model.resolve(rule)
    assert not any(m.name.startswith("sm_fit") for m in bpy.data.materials)


@pytest.mark.slow
def test_cli_fit_json(tmp_path):
    from tests.blender.test_cli import SAMPLES, run

    result = run("fit", SAMPLES / "lookdev.blend", "--model", "lambert", "--objects", "Ground",
                 "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    ground = report["materials"]["Ground"]
    assert ground["error_after"] <= ground["error_before"] and "diffuse" in ground["params"]
    bad = run("fit", SAMPLES / "lookdev.blend", "--model", "nope")
    assert bad.returncode == 2 and "unknown model" in bad.stderr
