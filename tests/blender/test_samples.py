"""The bundled sample scenes open in this Blender and hold what the docs say they hold."""

from pathlib import Path

import bpy
import pytest

SAMPLES = Path(__file__).resolve().parents[2] / "sample_blends"
EXPECTED = {
    "lookdev": {"Suzanne", "Sphere", "Ground", "Key", "Sun", "Rim", "Camera"},
    "gouraud_highlight": {"LowPolySphere", "Close", "Camera"},
    "flat_vs_smooth": {"Flat", "Smooth", "Key", "Camera"},
    "cook_torrance_roughness": {"Roughness 0.05", "Roughness 0.1", "Roughness 0.2",
                                "Roughness 0.4", "Roughness 0.8", "Key", "Camera"},
    "stress": {"Awkward", "Huge", "Tiny", "Mirrored", "Key", "Sun", "Camera"},
    "blender_internal_row": {"Lambert + CookTorr", "Toon + Toon", "Oren-Nayar + WardIso",
                             "Minnaert + Blinn", "Fresnel + Phong", "Key", "Fill", "Camera"},
    "ramps": {"Cel", "Toon", "Rim", "Energy Gradient", "Key", "Fill", "Camera"},
}


def open_sample(name):
    bpy.ops.wm.open_mainfile(filepath=str(SAMPLES / f"{name}.blend"), load_ui=False)
    return bpy.context.scene


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_sample_opens_with_its_objects(name):
    scene = open_sample(name)
    assert {o.name for o in scene.objects} == EXPECTED[name]
    assert scene.camera is not None
    assert any(o.type == "LIGHT" for o in scene.objects)


def test_roughness_row_keeps_its_per_object_settings(registered):
    open_sample("cook_torrance_roughness")
    for obj in bpy.context.scene.objects:
        if obj.name.startswith("Roughness "):
            settings = obj.sm_settings
            assert settings.override and settings.model == "cook_torrance"
            assert settings.params_cook_torrance.roughness == pytest.approx(
                float(obj.name.split()[1]), rel=1e-6)


def test_blender_internal_row_keeps_each_spheres_shader_pair(registered):
    open_sample("blender_internal_row")
    for obj in bpy.context.scene.objects:
        if " + " in obj.name:
            settings = obj.sm_settings
            assert settings.override and settings.model == "blender_internal"
            params = settings.params_blender_internal
            pair = {"Oren-Nayar": "oren_nayar", "CookTorr": "cooktorr", "WardIso": "wardiso"}
            diffuse, specular = (pair.get(n, n.lower()) for n in obj.name.split(" + "))
            assert (params.diffuse_shader, params.specular_shader) == (diffuse, specular)


def test_the_ramps_sample_keeps_its_bands_and_shows_them(registered):
    """Each sphere's band is in its settings' ColorRamp node, and the colours the file
    was saved with (written by 4.5) are what the software pass gives for those settings."""
    import numpy as np

    from addon.blender.backends import software_pass
    from addon.blender.ui import properties
    from addon.core import models

    scene = open_sample("ramps")
    model = models.registry(colorbands=True)["blender_internal"]
    looks = set()
    for obj in (o for o in scene.objects if o.type == "MESH"):
        settings = obj.sm_settings
        assert settings.override and settings.model == "blender_internal"
        group = settings.params_blender_internal
        assert group.use_diffuse_ramp and properties.band_node(group, "diffuse_ramp")
        assert obj.material_slots[0].material.name.startswith("SM Blender Internal")
        saved = np.empty(len(obj.data.vertices) * 4, np.float32)
        obj.data.attributes["sm_gouraud"].data.foreach_get("color", saved)
        params = properties.params_of(settings, model)
        looks.add((params["diffuse_ramp_input"], params["use_specular_ramp"]))
        report = software_pass.shade([obj], model, "gouraud", params=params, use_cache=False)
        assert report.ok, str(report)
        shaded = np.empty_like(saved)
        obj.data.attributes["sm_gouraud"].data.foreach_get("color", shaded)
        error = float(np.abs(shaded - saved).max())
        print(f"{obj.name}: saved vs shaded now, max {error:g}")
        assert error <= 1e-6
    assert looks == {("shader", False), ("shader", True), ("normal", False), ("energy", False)}


def test_stress_scene_has_the_awkward_cases():
    scene = open_sample("stress")
    awkward = scene.objects["Awkward"].data
    sizes = sorted(len(p.vertices) for p in awkward.polygons)
    assert sizes == [3, 3, 6, 9]
    used = {v for p in awkward.polygons for v in p.vertices}
    assert len(awkward.vertices) - len(used) == 1  # the loose vertex
    assert scene.objects["Mirrored"].scale[0] < 0
    assert scene.objects["Huge"].scale[0] == pytest.approx(1e4)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_light_of_a_sample_lights_something(name):
    """The panel lists a scene's lights: each must reach the centre of some face (a spot
    aimed away from everything was reported 'outside its cone at 500 of 500 points' on
    every shade; only a far corner of the ground was inside its cone)."""
    import addon.api as sm

    scene = open_sample(name)
    meshes = [o for o in scene.objects if o.type == "MESH"]
    lights = {o.name for o in scene.objects if o.type == "LIGHT"}
    report = sm.shade(meshes, "lambert", "flat", shadows=False)
    assert not report.errors
    reaches = set()
    for obj in meshes:
        entry = report[obj.name]
        if entry.status != "done":
            continue
        missed = {light for light, why in entry.lights_skipped
                  if why.startswith("outside its cone at") and
                  why.split()[4] == why.split()[6]}  # 'at N of N points'
        reaches |= set(entry.lights_used) - missed
    assert reaches == lights
