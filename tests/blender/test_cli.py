"""Every subcommand of the command line, end to end on the sample scenes, run as a user runs
it (``python -m addon ...`` in a fresh process with the bpy module), plus the same entry
registered for ``blender -c shading_models``."""

import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.core import bundled  # noqa: E402
from addon.core.colour import to_display  # noqa: E402
from addon.core.imageio import exr_rgba, read_exr, read_png  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
SAMPLES = REPO / "sample_blends"
ALL_MODELS = [m.id for m in bundled()]


def run(*args, cwd=REPO, timeout=300):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    return subprocess.run([sys.executable, "-m", "addon", *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)


def one_line_error(result, code, *fragments):
    assert result.returncode == code, (result.returncode, result.stdout, result.stderr)
    lines = [line for line in result.stderr.splitlines() if line.startswith("shading_models:")]
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], lines[0]
    assert "Traceback" not in result.stderr
    return lines[0]


def files_in(folder):
    return sorted(p.name for p in Path(folder).rglob("*"))


# ------------------------------------------------------------------ the main command

def test_main_command_writes_the_comparison_sheet_of_lookdev(tmp_path):
    start = time.perf_counter()
    result = run(cwd=tmp_path)
    seconds = time.perf_counter() - start
    print(f"\nmain command: {seconds:.1f} s (bpy {bpy.app.version_string})")
    assert result.returncode == 0, result.stderr
    out = tmp_path / "out"
    assert files_in(out) == ["explorer.html", "report.html", "report.json", "sheet.png"]
    assert "out/sheet.png" in result.stdout and "report.html" in result.stdout
    report = json.loads((out / "report.json").read_text())
    assert report["scene"]["file"] == "lookdev.blend"
    assert set(report["scene"]["objects"]) == {"Suzanne", "Sphere", "Ground"}
    assert set(report["scene"]["lights"]) == {"Key", "Sun", "Rim"}
    cells = {(c["model"], c["frequency"]) for c in report["cells"]}
    assert cells == {(m, f) for m in ALL_MODELS for f in ("flat", "gouraud", "phong")}
    for cell in report["cells"]:
        assert cell["seconds"] > 0 and cell["pixels"] > 10000
        assert 0 < cell["rmse"] <= cell["max"] and math.isfinite(cell["max"])
    assert report["reference"]["engine"] == "CYCLES" and report["reference"]["samples"] >= 16
    sheet = read_png(out / "sheet.png")
    assert sheet.shape[0] > 240 * len(ALL_MODELS) and sheet.shape[1] > 320 * 4
    assert "[1/" in result.stderr  # progress on stderr


# ------------------------------------------------------------------ compare

def test_compare_with_options_and_json(tmp_path):
    out = tmp_path / "sheet"
    result = run("compare", SAMPLES / "flat_vs_smooth.blend", "--models", "lambert,blinn_phong",
                 "--frequencies", "flat", "--frequencies", "phong", "--samples", "4",
                 "--resolution", "96x72", "--heatmaps", "--incidence", "30", "--objects",
                 "Smooth", "--output", out, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)  # stdout is the report alone
    assert report["scene"]["objects"] == ["Smooth"]
    assert report["scene"]["resolution"] == [96, 72]
    assert len(report["cells"]) == 4 and report["heat_map_scale"] > 0
    assert report["lobes"]["incidence_degrees"] == 30
    assert set(report["lobes"]["values"]) == {"lambert", "blinn_phong"}
    assert report["reference"]["kind"] == "direct" and report["shadows"] == "scene"
    by = {(c["model"], c["frequency"]): c for c in report["cells"]}
    # On the smooth sphere, per-pixel shading is closer to the path-traced reference than flat.
    assert by[("lambert", "phong")]["rmse"] < by[("lambert", "flat")]["rmse"]
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 1 + 1 + 4 + 4  # sheet, reference, cells, heat
    assert files_in(out) == ["explorer.html", "report.html", "report.json", "sheet.png"]


def test_view_transform_is_checked_before_rendering(tmp_path):
    result = run("compare", SAMPLES / "flat_vs_smooth.blend", "--view-transform", "Nope",
                 "--output", tmp_path)
    assert result.returncode == 2
    assert "--view-transform: view transform 'Nope' is not one of" in result.stderr
    assert "AgX" in result.stderr and "Filmic" in result.stderr
    assert list(tmp_path.iterdir()) == []


def test_compare_direct_reference_measures_the_model_and_whitted_traces(tmp_path):
    """--reference direct and full: each report (JSON, HTML) says which it used and they
    differ; Whitted's cell is no longer Blinn-Phong's (its rays are traced)."""
    reports = {}
    for kind in ("direct", "full"):
        out = tmp_path / kind
        result = run("compare", SAMPLES / "lookdev.blend", "--models", "blinn_phong,whitted",
                     "--frequencies", "phong", "--samples", "4", "--resolution", "64x48",
                     "--reference", kind, "--output", out, "--json")
        assert result.returncode == 0, result.stderr
        reports[kind] = json.loads(result.stdout)
        assert reports[kind]["reference"]["kind"] == kind
        assert kind in (out / "report.html").read_text()
    by = {c["model"]: c for c in reports["direct"]["cells"]}
    assert by["whitted"]["rmse"] != by["blinn_phong"]["rmse"]
    assert reports["direct"]["cells"][0]["rmse"] != reports["full"]["cells"][0]["rmse"]


def test_blender_command_compares_the_open_file(tmp_path, registered):
    """``blender -b FILE -c shading_models compare ...``: the registered command runs the same
    entry on the file Blender has open."""
    from addon import command as blender_cli

    assert blender_cli._handle is not None
    bpy.ops.wm.open_mainfile(filepath=str(SAMPLES / "gouraud_highlight.blend"), load_ui=False)
    code = blender_cli._run(["compare", "--models", "lambert", "--frequencies", "gouraud",
                             "--samples", "1", "--resolution", "48x36", "--output",
                             str(tmp_path), "--quiet"])
    assert code == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["scene"]["file"] == "gouraud_highlight.blend"
    assert blender_cli._run(["models", "--json"]) == 0


# ------------------------------------------------------------------ render

def test_render_software_exr_is_linear_and_png_is_standard(tmp_path):
    pattern = tmp_path / "frames" / "{model}_{frequency}_##"
    args = ["render", SAMPLES / "gouraud_highlight.blend", "--models", "lambert,blinn_phong",
            "--frequencies", "flat,gouraud", "--frames", "1-2", "--resolution", "80x60"]
    exr = run(*args, "--output", f"{pattern}.exr", "--json")
    png = run(*args, "--output", f"{pattern}.png")
    assert exr.returncode == 0 and png.returncode == 0, exr.stderr + png.stderr
    rows = json.loads(exr.stdout)["renders"]
    assert len(rows) == 8 and {r["view"] for r in rows} == {"linear"}
    names = files_in(tmp_path / "frames")
    assert len(names) == 16 and "blinn_phong_gouraud_02.exr" in names  # nothing else left
    rgb, alpha = exr_rgba(read_exr(tmp_path / "frames" / "blinn_phong_gouraud_01.exr"))
    assert rgb.shape == (60, 80, 3) and rgb.dtype == np.float32
    assert rgb.max() > 1.0  # linear: the highlight is not clipped
    assert 0.05 < alpha.mean() < 0.9
    shown = read_png(tmp_path / "frames" / "blinn_phong_gouraud_01.png")
    assert np.abs(shown.astype(int) - to_display(rgb).astype(int)).max() <= 1
    raw = run(*args[:2], "--output", tmp_path / "raw.png", "--view-transform", "Raw",
              "--resolution", "80x60")
    assert raw.returncode == 0, raw.stderr
    # Any view transform of this Blender: the PNG is the EXR's linear values through it.
    from addon.core import colour

    one = run(*args[:2], "--output", tmp_path / "one.exr", "--resolution", "80x60")
    agx = run(*args[:2], "--output", tmp_path / "agx.png", "--view-transform", "AgX",
              "--resolution", "80x60", "--json")
    assert one.returncode == 0 and agx.returncode == 0, one.stderr + agx.stderr
    assert json.loads(agx.stdout)["renders"][0]["view"] == "AgX, sRGB display"
    rgb, _ = exr_rgba(read_exr(tmp_path / "one.exr"))
    expected = colour.to_display(rgb, colour.ViewSettings("AgX"), colour.blender_config())
    assert np.abs(read_png(tmp_path / "agx.png").astype(int) - expected).max() <= 1


def test_render_software_shadows_on_and_off(tmp_path):
    """--shadows: off is the classic formula; on (and the sample's lights, which cast)
    darkens the ground under the objects and nowhere brightens."""
    images = {}
    for choice in ("off", "on", "scene"):
        result = run("render", SAMPLES / "lookdev.blend", "--models", "lambert",
                     "--frequencies", "phong", "--resolution", "96x64", "--shadows", choice,
                     "--output", tmp_path / f"{choice}_{{model}}_{{frequency}}_#.exr")
        assert result.returncode == 0, result.stderr
        (path,) = tmp_path.glob(f"{choice}_*.exr")
        images[choice], _ = exr_rgba(read_exr(path))
    off, on = images["off"], images["on"]
    assert np.all(on <= off)
    assert np.count_nonzero(on.max(axis=2) < off.max(axis=2) - 1e-3) > 50
    bad = run("render", SAMPLES / "lookdev.blend", "--shadows", "maybe")
    assert bad.returncode == 2 and "--shadows" in bad.stderr and "Traceback" not in bad.stderr


def test_render_cycles_exr_linear_png_standard(tmp_path):
    args = ["render", SAMPLES / "gouraud_highlight.blend", "--engine", "cycles", "--models",
            "lambert", "--frequencies", "phong,gouraud", "--samples", "1", "--resolution",
            "64x48"]
    exr = run(*args, "--output", tmp_path / "c_{frequency}.exr")
    png = run(*args, "--output", tmp_path / "c_{frequency}.png")
    assert exr.returncode == 0 and png.returncode == 0, exr.stderr + png.stderr
    assert files_in(tmp_path) == ["c_gouraud.exr", "c_gouraud.png", "c_phong.exr", "c_phong.png"]
    for frequency in ("phong", "gouraud"):
        rgb, _ = exr_rgba(read_exr(tmp_path / f"c_{frequency}.exr"))
        assert rgb.shape == (48, 64, 3) and rgb.max() > 0
        shown = read_png(tmp_path / f"c_{frequency}.png")[..., :3]
        assert np.abs(shown.astype(int) - to_display(rgb).astype(int)).max() <= 2
    # --view-transform on a Blender engine: its PNG is the same render through AgX (up to
    # Blender's dither of written renders, 2 levels) and the file keeps its own settings.
    from addon.core import colour

    agx = run(*args[:7], "phong", *args[8:], "--view-transform", "AgX", "--output",
              tmp_path / "agx.png")
    assert agx.returncode == 0, agx.stderr
    rgb, _ = exr_rgba(read_exr(tmp_path / "c_phong.exr"))
    expected = colour.to_display(rgb, colour.ViewSettings("AgX"), colour.blender_config())
    shown = read_png(tmp_path / "agx.png")[..., :3].astype(int)
    assert np.abs(shown - expected).max() <= 2
    assert np.abs(shown - read_png(tmp_path / "c_phong.png")[..., :3]).max() > 20


def test_render_workbench(tmp_path):
    result = run("render", SAMPLES / "flat_vs_smooth.blend", "--engine", "workbench",
                 "--resolution", "48x36", "--output", tmp_path / "w.png")
    assert result.returncode == 0, result.stderr
    assert read_png(tmp_path / "w.png").shape[:2] == (36, 48)


def test_render_job_is_made_once_and_frozen(tmp_path):
    """cli.render_job checks the input and binds the job (what the run in one process and
    every farm task render): its files in render order, named by the pattern, unchangeable."""
    from dataclasses import FrozenInstanceError

    from addon import cli

    args = cli.parser().parse_args([
        "render", str(SAMPLES / "gouraud_highlight.blend"), "--models", "lambert,phong",
        "--frequencies", "flat,phong", "--frames", "1-2", "--quiet",
        "--output", str(tmp_path / "{model}_{frequency}_#.png")])
    job = cli.render_job(args)
    assert job.cells() == [(t, m, f) for t in (1, 2) for m in ("lambert", "phong")
                           for f in ("flat", "phong")]
    assert job.path("phong", "flat", 2) == tmp_path / "phong_flat_2.png"
    assert job.suffix == ".png" and job.label == "gouraud_highlight.blend"
    assert [o.name for o in job.objects] == ["LowPolySphere"]
    with pytest.raises(FrozenInstanceError):
        job.engine = "cycles"
    with pytest.raises(TypeError):
        job.params["shininess"] = 1.0
    assert list(tmp_path.iterdir()) == []  # made, nothing rendered


def test_eevee_id_is_the_right_one_for_this_blender():
    from addon.blender.reading import versions
    from addon.blender.batch.compare import engine_id

    scene = bpy.context.scene
    scene.render.engine = engine_id("eevee")  # raises TypeError for a wrong id
    assert scene.render.engine == versions.eevee_engine()


# ------------------------------------------------------------------ shade

def test_shade_runs_the_software_pass_and_saves(tmp_path):
    target = tmp_path / "shaded.blend"
    result = run("shade", SAMPLES / "flat_vs_smooth.blend", "--model", "lambert",
                 "--frequency", "flat", "--output", target, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert {o["object"]: o["status"] for o in report["objects"]} == {"Flat": "done",
                                                                    "Smooth": "done"}
    assert files_in(tmp_path) == ["shaded.blend"]
    bpy.ops.wm.open_mainfile(filepath=str(target), load_ui=False)
    attribute = bpy.data.objects["Smooth"].data.attributes.get("sm_flat")
    assert attribute is not None and attribute.data_type == "FLOAT_COLOR"


# ------------------------------------------------------------------ bench

def test_bench_time_vs_error_and_max_error(tmp_path):
    result = run("bench", "--time-vs-error", SAMPLES / "gouraud_highlight.blend", "--models",
                 "blinn_phong", "--levels", "0-2", "--reference-level", "3", "--repeats", "1",
                 "--resolution", "96x72", "--max-error", "0.01", "--output", tmp_path, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert files_in(tmp_path) == ["time_vs_error.json", "time_vs_error.md", "time_vs_error.png"]
    rows = {(r["frequency"], r["level"]): r for r in report["rows"]}
    assert set(rows) == {(f, lv) for f in ("flat", "gouraud", "phong") for lv in range(3)}
    assert rows[("phong", 2)]["rmse"] < rows[("phong", 0)]["rmse"]
    assert rows[("phong", 2)]["rmse"] < rows[("gouraud", 2)]["rmse"] < rows[("flat", 0)]["rmse"]
    assert rows[("flat", 2)]["faces"] == 16 * rows[("flat", 0)]["faces"] - 16 * 8  # quads x16, tris x12
    (pick,) = report["picks"]
    assert pick["object"] == "LowPolySphere" and pick["picked"]["rmse"] < 0.01
    assert "fastest" in pick["reason"]
    text = run("bench", "--time-vs-error", SAMPLES / "gouraud_highlight.blend", "--models",
               "lambert", "--frequencies", "flat", "--levels", "0-1", "--repeats", "1",
               "--resolution", "48x36", "--max-error", "1e-9", "--output", tmp_path / "b")
    assert text.returncode == 0, text.stderr
    assert "LowPolySphere (lambert): no pick; nothing measured is under 1e-09" in text.stdout
    assert "| lambert | flat | 0 |" in text.stdout


# ------------------------------------------------------------------ errors, one line each

def test_missing_file(tmp_path):
    one_line_error(run("compare", tmp_path / "nope.blend", "--output", tmp_path / "o"), 2,
                   "no such file", "nope.blend")
    one_line_error(run("render", tmp_path / "nope.blend", "--output", tmp_path / "x.png"), 2,
                   "no such file")
    assert files_in(tmp_path) == []  # nothing is created before the inputs are known good


def test_unknown_model_lists_the_valid_ones(tmp_path):
    line = one_line_error(run("compare", "--models", "lambert,gourand", "--output", tmp_path),
                          2, "unknown model 'gourand'")
    assert all(m in line for m in ALL_MODELS)
    one_line_error(run("render", SAMPLES / "lookdev.blend", "--frequencies", "smooth"), 2,
                   "unknown frequency 'smooth'", "flat, gouraud, phong")


def test_bad_parameter_values(tmp_path):
    blend = SAMPLES / "gouraud_highlight.blend"
    one_line_error(run("render", blend, "--param", "shininess=shiny", "--output",
                       tmp_path / "a.png"), 2, "--param shininess=shiny")
    one_line_error(run("render", blend, "--models", "lambert", "--param", "diffuse=2,0,0",
                       "--output", tmp_path / "a.png"), 2, "--param diffuse=2,0,0")
    one_line_error(run("render", blend, "--models", "lambert", "--param", "shininess=8",
                       "--output", tmp_path / "a.png"), 2, "has a parameter 'shininess'")
    one_line_error(run("render", blend, "--resolution", "big", "--output", tmp_path / "a.png"),
                   2, "--resolution 'big'")
    one_line_error(run("render", blend, "--output", tmp_path / "a.jpg"), 2, ".png or .exr")
    one_line_error(run("render", blend, "--models", "lambert,phong", "--output",
                       tmp_path / "same.png"), 2, "share a file name")
    one_line_error(run("bench", "--time-vs-error", blend, "--levels", "9", "--output", tmp_path),
                   2, "--levels")
    one_line_error(run("compare", "--samples", "0"), 2,
                   "--samples '0': expected a whole number from 1 to 16777216")
    assert files_in(tmp_path) == []


def test_unwritable_output(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    one_line_error(run("compare", "--output", blocker / "out"), 1, "cannot write to")
    one_line_error(run("render", SAMPLES / "gouraud_highlight.blend", "--output",
                       blocker / "x.png"), 1, "cannot write to")
    one_line_error(run("shade", SAMPLES / "flat_vs_smooth.blend", "--output",
                       blocker / "x.blend"), 1, "cannot write to")
    assert files_in(tmp_path) == ["a_file"]


def test_unknown_object_and_camera(tmp_path):
    one_line_error(run("compare", SAMPLES / "lookdev.blend", "--objects", "Teapot",
                       "--output", tmp_path), 2, "no mesh named 'Teapot'", "Suzanne")
    one_line_error(run("render", SAMPLES / "lookdev.blend", "--camera", "Nope", "--output",
                       tmp_path / "a.png"), 2, "no camera named 'Nope'", "Camera")


def test_models_and_shade_sphere_still_work():
    models = run("models", "--json")
    assert models.returncode == 0 and "cook_torrance" in json.loads(models.stdout)
    sphere = run("shade-sphere", "--json")
    assert sphere.returncode == 0 and json.loads(sphere.stdout)["results"]
