"""The comparison sheet's Blender side in process: the Cycles reference leaves the file as it
was, cells composite objects by depth, the reference is the physics the cells approximate,
the panel's operator, the --max-error pick, and the HTML report in a real browser."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.batch import compare as bc  # noqa: E402
from addon.core import bundled, primitives  # noqa: E402
from addon.core.imageio import read_png  # noqa: E402
from addon.core.sheet import SHEET_HEAD, SHEET_PAD  # noqa: E402
from addon.core.raster import render  # noqa: E402
from tests import browser  # noqa: E402

SAMPLES = Path(__file__).resolve().parents[2] / "sample_blends"


def open_sample(name, resolution=(80, 60)):
    bpy.ops.wm.open_mainfile(filepath=str(SAMPLES / f"{name}.blend"), load_ui=False)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = resolution
    return scene


def snapshot(scene):
    return {"engine": scene.render.engine, "samples": scene.cycles.samples,
            "view": scene.view_settings.view_transform,
            "transparent": scene.render.film_transparent,
            "filepath": scene.render.filepath,
            "format": scene.render.image_settings.file_format,
            "materials": sorted(m.name for m in bpy.data.materials),
            "slots": {o.name: [s.material.name if s.material else None for s in o.material_slots]
                      for o in scene.objects},
            "hidden": {o.name: o.hide_render for o in scene.objects}}


def test_compare_leaves_the_file_as_it_was(tmp_path):
    scene = open_sample("lookdev")
    before = snapshot(scene)
    objects = bc.pick_objects(scene, ["Sphere"])  # the others are hidden for the reference
    report = bc.compare(scene, objects, ["lambert"], ["flat"], tmp_path, samples=1,
                        report=lambda m: None)
    assert snapshot(scene) == before
    assert report["scene"]["objects"] == ["Sphere"]
    assert report["looks"]["Sphere"]["material"] == "Chrome"
    assert report["looks"]["Sphere"]["roughness"] == pytest.approx(0.2)


def test_sheet_under_agx_is_what_blender_shows_and_linear_exr_holds_the_cells(tmp_path):
    """compare(view_transform="AgX", linear_exr=True) on a Standard scene: the JSON and
    the sheet say AgX, each cell's PNG is Blender's AgX display of its linear EXR (which
    Blender reads back), the sheet shows that PNG, heat maps are on by default, and the
    file's own settings are untouched."""
    from addon.blender.reading import colour as bcol
    from addon.core import colour

    scene = open_sample("flat_vs_smooth", (40, 30))
    before = snapshot(scene), bcol.scene_view(scene)
    report = bc.compare(scene, bc.pick_objects(scene, ["Smooth"]), ["lambert"],
                        ["flat", "phong"], tmp_path, samples=1, view_transform="AgX",
                        linear_exr=True, report=lambda m: None)
    assert (snapshot(scene), bcol.scene_view(scene)) == before
    assert before[1].view_transform == "Standard"
    assert report["view"]["view_transform"] == "AgX" and "AgX" in report["view"]["label"]
    assert report["view"]["curve_mapping"] is False  # what Blender also applies, said
    assert report["heat_map_scale"] > 0
    names = sorted(p.name for p in (tmp_path / "cells").iterdir())
    assert names == ["lambert_flat.exr", "lambert_flat.png", "lambert_phong.exr",
                     "lambert_phong.png", "reference.exr", "reference.png"]
    sheet = read_png(tmp_path / "sheet.png")
    agx = colour.ViewSettings("AgX")
    for name in ("lambert_flat", "reference"):
        linear = bcol.read_image(tmp_path / "cells" / f"{name}.exr")
        shown = read_png(tmp_path / "cells" / f"{name}.png")
        assert np.array_equal(shown, bcol.display({"x": linear}, scene, agx)["x"])
        core = colour.to_display(linear, agx, bcol.config_path())
        assert np.abs(core.astype(int) - shown.astype(int)).max() <= 1
        assert set(np.unique(linear[..., 3])) <= {0.0, 1.0} or name == "reference"
    head, pad = SHEET_HEAD, SHEET_PAD  # the first cell's corner on the sheet
    cell = read_png(tmp_path / "cells" / "lambert_flat.png")
    assert np.array_equal(sheet[head:head + 30, pad:pad + 40], cell)
    html = (tmp_path / "report.html").read_text()
    assert 'id="colour"' in html and "AgX" in html and "difference" in html
    # The errors are linear: the same under Standard; only the pictures change.
    standard = bc.compare(scene, bc.pick_objects(scene, ["Smooth"]), ["lambert"],
                          ["flat", "phong"], tmp_path / "standard", samples=1,
                          report=lambda m: None)
    assert standard["view"]["view_transform"] == "Standard"
    assert [(c["rmse"], c["max"]) for c in standard["cells"]] == \
        [(c["rmse"], c["max"]) for c in report["cells"]]
    other = read_png(tmp_path / "standard" / "sheet.png")
    assert other.shape == sheet.shape and np.abs(other.astype(int) - sheet).max() > 30


def test_cells_composite_objects_by_depth():
    scene = open_sample("lookdev", (96, 72))
    data = bc.SceneData(scene, bc.pick_objects(scene))
    model = bundled()["lambert"]
    image, covered, index, seconds, bad = bc.software_render(data, model, "phong")
    joint = render(data.meshes, data.camera, model, data.lights, {}, "phong", buffers=True,
                   shadow_caster=data.caster)
    assert np.array_equal(covered, joint.coverage)
    assert (index != joint.mesh).sum() <= 0.002 * index.size  # ties on touching silhouettes
    for k, (mesh, look) in enumerate(zip(data.meshes, data.looks)):
        alone = render([mesh], data.camera, model, data.lights,
                       bc.cell_params(model, look, None), "phong", shadow_caster=data.caster)
        assert np.array_equal(image[index == k], alone[index == k])
    assert seconds > 0


def test_look_mapping_to_each_model():
    look = {"base_color": (0.5, 0.25, 0.125), "roughness": 0.5, "ior": 1.45}
    registry = bundled()
    assert bc.params_from_look(registry["lambert"], look) == {"diffuse": (0.5, 0.25, 0.125)}
    assert bc.params_from_look(registry["blinn_phong"], look)["shininess"] == pytest.approx(30.0)
    assert bc.params_from_look(registry["phong"], look)["shininess"] == pytest.approx(7.5)
    ct = bc.params_from_look(registry["cook_torrance"], look)
    assert ct["roughness"] == pytest.approx(0.25) and ct["ior"] == pytest.approx(1.45)
    # The user's parameters win, for the models that have them.
    assert bc.cell_params(registry["lambert"], look, {"shininess": 3.0}) == \
        {"diffuse": (0.5, 0.25, 0.125)}
    with pytest.raises(ValueError):
        bc.cell_params(registry["lambert"], look, {"diffuse": (2.0, 0.0, 0.0)})


def test_reference_is_what_lambert_approximates():
    """A rough grey sphere under a point light and a black world: Cycles' Principled BSDF
    (Lambertian diffuse plus a faint dielectric specular) against per-pixel Lambert."""
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("black")
    world.color = (0, 0, 0)
    scene.world = world
    positions, corner_verts, face_offsets, _ = primitives.uv_sphere(48, 24)
    mesh = bpy.data.meshes.new("ball")
    mesh.from_pydata(positions.tolist(), [], [corner_verts[a:b].tolist() for a, b in
                                              zip(face_offsets[:-1], face_offsets[1:])])
    mesh.shade_smooth()
    ball = bpy.data.objects.new("ball", mesh)
    scene.collection.objects.link(ball)
    material = bc.reference_material({"base_color": (0.6, 0.6, 0.6), "roughness": 1.0,
                                      "ior": 1.45}, "grey")
    mesh.materials.append(material)
    light_data = bpy.data.lights.new("key", "POINT")
    light_data.energy, light_data.shadow_soft_size = 500.0, 0.0
    light = bpy.data.objects.new("key", light_data)
    light.location = (0.0, -5.0, 2.0)
    scene.collection.objects.link(light)
    camera = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    camera.location = (0.0, -6.0, 0.0)
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)
    scene.collection.objects.link(camera)
    scene.camera = camera
    scene.render.resolution_x, scene.render.resolution_y = 64, 48
    data = bc.SceneData(scene, [ball])
    reference, alpha, _ = bc.render_reference(data, samples=16)
    image, covered, _, _, _ = bc.software_render(data, bundled()["lambert"], "phong")
    both = covered & (alpha > 0.5) & (image.max(axis=-1) > 0.02)
    assert both.sum() > 500
    ratio = reference[both].sum() / image[both].sum()
    print(f"\nCycles Principled / Lambert on the lit side: {ratio:.4f}")
    assert 0.95 < ratio < 1.25


def test_pick_cheapest_says_why():
    rows = [{"object": "A", "model": "m", "frequency": f, "level": lv, "seconds": t,
             "rmse": e, "pixels": 100}
            for f, lv, t, e in [("flat", 0, 1.0, 0.5), ("gouraud", 0, 2.0, 0.05),
                                ("phong", 0, 3.0, 0.01), ("flat", 3, 2.5, 0.04)]]
    (pick,) = bc.pick_cheapest(rows, 0.045)
    assert (pick["picked"]["frequency"], pick["picked"]["level"]) == ("flat", 3)
    assert "2 settings" in pick["reason"] and "gouraud at level 0" in pick["reason"]
    (none,) = bc.pick_cheapest(rows, 0.001)
    assert none["picked"] is None and "phong at level 0" in none["reason"]


def test_compare_looks_operator_opens_the_sheet_as_an_image(tmp_path, registered):
    scene = open_sample("flat_vs_smooth", (40, 30))
    for obj in scene.objects:
        obj.select_set(obj.type == "MESH")
    bpy.context.view_layer.objects.active = scene.objects["Smooth"]
    assert bpy.ops.object.sm_compare.poll()
    result = bpy.ops.object.sm_compare(samples=1, output=str(tmp_path))
    assert result == {"FINISHED"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["explorer.html", "report.html",
                                                         "report.json", "sheet.png"]
    image = next(i for i in bpy.data.images if i.filepath == str(tmp_path / "sheet.png"))
    assert image.size[0] > 40 * 4
    for obj in scene.objects:
        obj.select_set(False)
    assert not bpy.ops.object.sm_compare.poll()


# ------------------------------------------------------------------ the report in a browser

@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    scene = open_sample("lookdev", (96, 72))
    bc.compare(scene, bc.pick_objects(scene), ["lambert", "blinn_phong", "cook_torrance"],
               ["flat", "gouraud", "phong"], out, samples=2,
               file_label="lookdev.blend", report=lambda m: None)
    return out


@browser.needs_chromium
def test_report_sorts_by_error_in_chromium(small_report):
    html = small_report / "report.html"
    report = json.loads((small_report / "report.json").read_text())
    for key, field in (("rmse", "rmse"), ("time", "seconds")):
        dom, console = browser.dump_dom(f"file://{html}#sort={key}")
        assert console == []
        body = dom[dom.index('<table class="sortable"'):]
        body = body[:body.index("</table>")]
        shown = [(m, f) for m, f in re.findall(
            r'<tr><td class="name" data-value="([a-z_]+)">[^<]*</td><td class="name" '
            r'data-value="([a-z]+)">', body)]
        expected = [(c["model"], c["frequency"])
                    for c in sorted(report["cells"], key=lambda c: c[field])]
        assert shown == expected, key
        assert 'data-order="up"' in body
    # The report links the explorer of the same models, written beside it.
    assert '<a href="explorer.html#models=lambert,blinn_phong,cook_torrance">' in dom
    assert (small_report / "explorer.html").is_file()


@browser.needs_chromium
def test_report_screenshot_in_chromium(small_report, tmp_path):
    shot = tmp_path / "report.png"
    assert browser.screenshot(f"file://{small_report / 'report.html'}", shot, (1200, 1400)) == []
    pixels = read_png(shot)[..., :3]
    assert pixels.shape[:2] == (1400, 1200)
    # The page is drawn: the dark background, light text, and the coloured cell images.
    colors = {tuple(c) for c in pixels[::7, ::7].reshape(-1, 3)}
    assert len(colors) > 200
    assert (pixels.astype(int).max(axis=-1) - pixels.astype(int).min(axis=-1) > 60).mean() > 0.01


@pytest.mark.parametrize("with_addon", [False, True], ids=["file-only", "registered"])
def test_own_settings_reach_the_cells(request, with_addon):
    """The sheet keeps each object's Own Settings for its model: read through the
    registered properties, or from the file's ID properties when the add-on is not
    registered (the bpy CLI)."""
    if with_addon:
        request.getfixturevalue("registered")
    samples = Path(__file__).resolve().parents[2] / "sample_blends"
    bpy.ops.wm.open_mainfile(filepath=str(samples / "blender_internal_row.blend"))
    look = bc.look_of(bpy.data.objects["Toon + Toon"])
    own = look["own"]["blender_internal"]
    assert (own["diffuse_shader"], own["specular_shader"]) == ("toon", "toon")
    assert own["specular_toon_size"] == pytest.approx(0.25)
    params = bc.cell_params(bundled()["blender_internal"], look, {"specular_intensity": 0.3})
    assert params["diffuse_toon_smooth"] == pytest.approx(0.05)
    assert params["specular_intensity"] == 0.3  # the user's --param still wins
    assert bc.look_of(bpy.data.objects["Key"])["own"] == {}
