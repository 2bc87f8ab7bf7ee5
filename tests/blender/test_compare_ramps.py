"""The comparison sheet with Blender Internal's ramps (issue 27): compare takes the full
models, so a ramp look's cells are the numpy pass's with its bands (each object's own, from
sample_blends/ramps.blend), the lobes and the explorer page have the bands too; --param
bands reach compare as they reach render (JSON or @MATERIAL:NODE), a bad one is one line,
exit 2, nothing written; a fit takes no band."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon import cli  # noqa: E402
from addon.blender.batch import compare as bc  # noqa: E402
from addon.core import models  # noqa: E402
from addon.core.looks import Look  # noqa: E402
from addon.core.raster import render  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / "sample_blends" / "ramps.blend"
MODEL = "blender_internal"
FREQUENCIES = ["flat", "gouraud", "phong"]
RAMPS_OFF = {"use_diffuse_ramp": False, "use_specular_ramp": False}
#: a band node of the sample (the Cel sphere's diffuse band, in its settings' node group)
CEL_NODE = "@.SM Band Cel diffuse_ramp:diffuse_ramp"
ASSEMBLE = bc.assemble  # (compared() wraps it, once per call)

sys.path.insert(0, str(ROOT / "sample_blends"))
from make_samples import RAMP_LOOKS  # noqa: E402


def open_ramps(resolution=(64, 48)):
    bpy.ops.wm.open_mainfile(filepath=str(SAMPLE), load_ui=False)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = resolution
    return scene


def compared(monkeypatch, scene, names, out, **options):
    """compare() of ``names`` under blender_internal: (report, {frequency: cell image})."""
    cells = {}

    def keep(data, models_, frequencies, parts, *args, **kwargs):
        cells.update({f: c["image"] for (m, f), c in parts.items()})
        return ASSEMBLE(data, models_, frequencies, parts, *args, **kwargs)

    monkeypatch.setattr(bc, "assemble", keep)
    report = bc.compare(scene, bc.pick_objects(scene, names), [MODEL], FREQUENCIES, out,
                        samples=1, report=lambda m: None, **options)
    return report, cells


def test_a_ramp_look_compares_with_its_own_bands(monkeypatch, tmp_path):
    """Cel and Toon (a specular band too): each cell is what the numpy pass renders with
    the full model and the object's own settings (bit for bit), and differs from the same
    model with its ramps off; the report, the lobes and the explorer carry the bands."""
    scene = open_ramps()
    names = ["Cel", "Toon"]
    report, cells = compared(monkeypatch, scene, names, tmp_path / "on")
    full = models.registry(colorbands=True)[MODEL]
    data = bc.SceneData(scene, bc.pick_objects(scene, names))
    sample = {name: look for name, _, look in RAMP_LOOKS}
    for look in data.looks:  # the file's own bands are the sample's (float32 in the node)
        own = look["own"][MODEL]
        for band in ("diffuse_ramp", "specular_ramp"):
            if band in sample[look["material"]]:
                want = full.inputs[band].validate(sample[look["material"]][band])
                assert np.allclose(np.array([[p, *c] for p, c in own[band]]),
                                   np.array([[p, *c] for p, c in want]), atol=1e-7)
    looks = [Look(full, {**bc.params_from_look(full, look), **look["own"][MODEL]})
             for look in data.looks]
    _, off = compared(monkeypatch, scene, names, tmp_path / "off", params=RAMPS_OFF)
    for frequency in FREQUENCIES:
        expected = np.zeros_like(cells[frequency])
        depth = np.full(expected.shape[:2], np.inf, np.float32)
        for mesh, look in zip(data.meshes, looks):
            frame = render([mesh], data.camera, look, data.lights, None, frequency,
                           buffers=True, shadow_caster=data.caster)
            nearer = frame.coverage & (frame.depth < depth)
            expected[nearer], depth[nearer] = frame.image[nearer], frame.depth[nearer]
        assert np.array_equal(cells[frequency], expected), frequency
        assert np.abs(cells[frequency] - off[frequency]).max() > 0.1, frequency
    written = json.loads((tmp_path / "on" / "report.json").read_text())
    assert written["looks"]["Cel"]["own"][MODEL]["use_diffuse_ramp"] is True
    assert written["looks"]["Toon"]["own"][MODEL]["use_specular_ramp"] is True
    explorer = (tmp_path / "on" / "explorer.html").read_text(encoding="utf-8")
    assert '"name":"diffuse_ramp","type":"colorband"' in explorer
    on_lobe = report["lobes"]["values"][MODEL]
    off_report = json.loads((tmp_path / "off" / "report.json").read_text())
    assert on_lobe != off_report["lobes"]["values"][MODEL]  # the lobes follow the band


def call(capfd, *args):
    code = cli.main([str(a) for a in args])
    out, err = capfd.readouterr()
    return code, out, err


def cell_exr(folder, frequency="phong"):
    from addon.blender.reading import colour

    return colour.read_image(Path(folder) / "cells" / f"{MODEL}_{frequency}.exr")


def test_a_band_param_reaches_compare_as_json_or_from_a_node(tmp_path, capfd):
    """--param diffuse_ramp given as the Cel sphere's own band, as JSON and as its node:
    the same cells as the file's own band; another band changes them."""
    common = ["compare", SAMPLE, "--models", MODEL, "--frequencies", "phong", "--object",
              "Cel", "--resolution", "48x36", "--samples", "1", "--linear-exr", "--quiet"]
    code, _, err = call(capfd, *common, "--output", tmp_path / "own")
    assert code == 0, err
    code, _, err = call(capfd, *common, "--param", f"diffuse_ramp={CEL_NODE}",
                        "--output", tmp_path / "node")
    assert code == 0, err
    band = '[[0,[0,0,0,1]],[0.5,[1,1,1,1]]]'
    code, _, err = call(capfd, *common, "--param", f"diffuse_ramp={band}",
                        "--output", tmp_path / "json")
    assert code == 0, err
    assert np.array_equal(cell_exr(tmp_path / "node"), cell_exr(tmp_path / "own"))
    assert np.abs(cell_exr(tmp_path / "json") - cell_exr(tmp_path / "own")).max() > 0.1
    report = json.loads((tmp_path / "json" / "report.json").read_text())
    assert [c["model"] for c in report["cells"]] == [MODEL]


@pytest.mark.parametrize("value, fragment", [
    ("[[0,[0,0,0,1]],[0.5,[1,1,1]]]", "1 to 32 stops"),
    ("@Cel:No Such Node", "no ColorRamp node 'No Such Node'"),
    ("@Nothing:diffuse_ramp", "no material or node group 'Nothing'"),
])
def test_a_bad_band_for_compare_is_one_line_and_nothing_is_written(tmp_path, capfd,
                                                                  value, fragment):
    out = tmp_path / "out"
    code, _, err = call(capfd, "compare", SAMPLE, "--models", MODEL, "--param",
                        f"diffuse_ramp={value}", "--output", out)
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, (code, err)
    assert lines[0].startswith("shading_models: ") and fragment in lines[0], lines[0]
    assert not out.exists()


def test_a_fit_in_compare_takes_no_band():
    full = models.registry(colorbands=True)[MODEL]
    look = {"base_color": (0.5, 0.5, 0.5), "roughness": 0.5, "ior": 1.45}
    with pytest.raises(ValueError, match="ramps off: leave out use_diffuse_ramp"):
        bc.cell_params(full, look, {"use_diffuse_ramp": True}, fit=True)


def test_bench_carries_bands_too(tmp_path, capfd):
    """bench --time-vs-error takes the full models as compare does: a band --param is
    accepted, and the object's own bands give other errors than its ramps off."""
    common = ["bench", "--time-vs-error", SAMPLE, "--models", MODEL, "--levels", "0",
              "--repeats", "1", "--resolution", "48x36", "--object", "Cel", "--quiet"]
    runs = {}
    for name, params in (("own", []), ("node", ["--param", f"diffuse_ramp={CEL_NODE}"]),
                         ("off", ["--param", "use_diffuse_ramp=false"])):
        code, _, err = call(capfd, *common, *params, "--output", tmp_path / name)
        assert code == 0, err
        report = json.loads((tmp_path / name / "time_vs_error.json").read_text())
        runs[name] = [row["rmse"] for row in report["rows"]]
    assert runs["node"] == runs["own"] != runs["off"]


def test_the_compare_looks_operator_carries_the_bands(registered, tmp_path):
    """The panel's Compare Looks (every model, the selection): the ramp sphere's
    blender_internal cells are compare's with the sphere's own bands, not with ramps off."""
    scene = open_ramps((40, 30))
    for obj in scene.objects:
        obj.select_set(obj.name == "Cel")
    bpy.context.view_layer.objects.active = scene.objects["Cel"]
    assert bpy.ops.object.sm_compare(samples=1, heat_maps=False,
                                     output=str(tmp_path / "op")) == {"FINISHED"}

    def rmse(folder):
        cells = json.loads((folder / "report.json").read_text())["cells"]
        return {c["frequency"]: c["rmse"] for c in cells if c["model"] == MODEL}

    objects = bc.pick_objects(scene, ["Cel"])
    for name, params in (("on", None), ("off", RAMPS_OFF)):
        bc.compare(scene, objects, [MODEL], FREQUENCIES, tmp_path / name, samples=1,
                   params=params, heat_maps=False, report=lambda m: None)
    assert rmse(tmp_path / "op") == rmse(tmp_path / "on") != rmse(tmp_path / "off")
