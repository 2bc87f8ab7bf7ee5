"""Issue 28: nothing of the user's is deleted or overwritten by surprise, and every bad input
is one clear line. Each test asserts the exit code, the message and what is left on disk.

Run in this process (``cli.main``, what ``python -m addon`` calls); ``capfd`` sees what
Blender's C code writes to the file descriptors too. Generated cases (hypothesis) check the
command line's numbers and names against an oracle written here from docs/limits.md."""

import hashlib
import math
import re
import resource
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

bpy = pytest.importorskip("bpy")

from addon import cli, jobs  # noqa: E402
from tests.blender.test_cli_bounds import call, one_line  # noqa: E402  (run; one line of ours)

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "sample_blends" / "gouraud_highlight.blend"
COMMANDS = ("compare", "render", "shade", "bench", "fit", "models", "explore",
            "shade-sphere", "demo")
GENERATED = settings(max_examples=40, deadline=None, derandomize=True,
                     suppress_health_check=[HealthCheck.function_scoped_fixture])



def digest(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def tree(folder) -> list:
    return sorted(str(p.relative_to(folder)) for p in Path(folder).rglob("*"))


def _mesh(name, faces=True):
    data = bpy.data.meshes.new(name)
    if faces:
        data.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def saved_scene(path, build) -> Path:
    """SMALL with ``build()`` applied, saved to ``path``."""
    bpy.ops.wm.open_mainfile(filepath=str(SMALL), load_ui=False)
    build()
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


# ------------------------------------------------------------------ --help (case 4)

@pytest.mark.parametrize("command", COMMANDS)
def test_every_subcommand_has_help(capfd, command):
    code, out, err = call(capfd, command, "--help")
    assert code == 0 and err == "", err
    assert out.startswith(f"usage: shading_models {command}")
    if command in ("compare", "render", "shade", "bench", "fit"):
        words = " ".join(out.split())  # argparse wraps the help text
        assert "50% of the memory available" in words and "--object NAME" in words


def test_top_level_help_and_a_missing_command(capfd):
    code, out, _ = call(capfd, "--help")
    assert code == 0 and "shade-sphere" in out
    line = one_line(capfd, 2, "--models-dir", REPO / "nodegroups")
    assert "give a command" in line


# ------------------------------------------------------------------ numbers (case 7, 11)

@pytest.mark.parametrize("args, fragment", [
    (["render", SMALL, "--samples", "99999999999999999999"],
     "--samples '99999999999999999999': expected a whole number from 1 to 16777216"),
    (["compare", SMALL, "--samples", "3000000000"],
     "--samples '3000000000': expected a whole number from 1 to 16777216"),
    (["render", SMALL, "--max-memory", "1e308"], "--max-memory '1e308': expected a finite"),
    (["render", SMALL, "--max-memory", "nan"], "--max-memory 'nan': expected a finite"),
    (["render", SMALL, "--max-memory", "0"], "--max-memory '0': expected a finite"),
    (["render", SMALL, "--frames", "99999999999"], "Blender's frames go from -1048574 to"),
    (["render", SMALL, "--frames", "1048574-1048575"], "Blender's frames go from"),
    (["render", SMALL, "--frames", "1" * 5000], "--frames '1111"),
    (["render", SMALL, "--resolution", "9" * 5000 + "x2"], "--resolution '999"),
    (["bench", "--time-vs-error", SMALL, "--repeats", "10**9"], "--repeats '10**9'"),
    (["bench", "--time-vs-error", SMALL, "--max-error", "inf"], "--max-error 'inf'"),
    (["render", SMALL, "--workers", "0"], "--workers '0': expected a whole number from 1"),
])
def test_numbers_from_outside_are_one_line_and_exit_2(capfd, tmp_path, args, fragment):
    line = one_line(capfd, 2, *args, "--output", tmp_path / "out" / "x_#.png")
    assert fragment in line, line
    assert not (tmp_path / "out").exists()


def test_a_frame_list_is_counted_not_built(capfd, tmp_path):
    """A million frames of seven models is refused without --yes before any list of them
    exists; with --yes the job is made (seven million files) without building their
    names or frames: the process grows by well under 100 MB."""
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    line = one_line(capfd, 2, "render", SMALL, "--models", "all", "--frames", "1-1000000",
                    "--output", tmp_path / "{model}_#######.png")
    assert "would write 7000000 files" in line and "--yes" in line
    args = cli.parser().parse_args([
        "render", str(SMALL), "--models", "all", "--frames=-1048574-1048574", "--yes",
        "--quiet", "--output", str(tmp_path / "{model}_{frequency}_#######.png")])
    job = jobs.render_job(args)
    assert isinstance(job.frames, range) and len(job.frames) == 2 * 1048574 + 1
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - before < 100
    assert tree(tmp_path) == []


def test_a_pattern_without_the_frame_is_refused_for_many_frames(capfd, tmp_path):
    line = one_line(capfd, 2, "render", SMALL, "--frames", "1-200000", "--yes",
                    "--output", tmp_path / "{model}.png")
    assert "several renders would share a file name" in line
    assert tree(tmp_path) == []


def _whole_ok(text, low, high) -> bool:
    return bool(re.fullmatch(r"[+-]?\d{1,20}", text.strip())) and low <= int(text) <= high


@GENERATED
@given(st.one_of(st.integers(-2**70, 2**70).map(str), st.text(max_size=12)))
def test_generated_samples(capfd, tmp_path, text):
    """Any --samples: a whole number in [1, 2^24] gets past the check (the job then stops
    at the output name, so nothing is rendered), anything else is one line naming it."""
    code, out, err = call(capfd, "render", SMALL, f"--samples={text}", "--output",
                          tmp_path / "x.txt")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    if _whole_ok(text, 1, jobs.MAX_SAMPLES):
        assert "must end in .png or .exr" in lines[0], lines[0]
    else:
        assert "--samples" in lines[0], lines[0]
    assert not (tmp_path / "x.txt").exists()


@GENERATED
@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr),
                 st.integers(-10, 2**64).map(str), st.text(max_size=10)))
def test_generated_memory_budgets(capfd, tmp_path, text):
    code, out, err = call(capfd, "render", SMALL, f"--max-memory={text}", "--output",
                          tmp_path / "x.txt")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if 0 < value <= jobs.MAX_MEMORY_GB:  # accepted: the job stops at its budget or name
        assert "--max-memory '" not in lines[0], lines[0]
        assert "must end in .png or .exr" in lines[0] or "more than the budget" in lines[0]
    else:
        assert f"--max-memory {text[:40]!r}" in lines[0], lines[0]


@GENERATED
@given(st.integers(-2**40, 2**40), st.integers(-2**40, 2**40))
def test_generated_frame_ranges(a, b):
    text = f"{a}-{b}" if b >= 0 else f"{a}:{b}"
    inside = jobs.FRAME_MIN <= a <= jobs.FRAME_MAX and jobs.FRAME_MIN <= b <= jobs.FRAME_MAX
    if inside and a <= b:
        assert jobs.parse_frames(text) == range(a, b + 1)
    else:
        with pytest.raises(jobs.CliError) as refused:
            jobs.parse_frames(text)
        assert str(refused.value).startswith("--frames") and "\n" not in str(refused.value)


@GENERATED
@given(st.text(min_size=1, max_size=12).filter(lambda t: t.strip()))
def test_generated_resolutions(text):
    match = re.fullmatch(r"\s*(\d{1,20})\s*[xX]\s*(\d{1,20})\s*", text)
    good = match and all(0 < int(g) <= jobs.MAX_SIDE for g in match.groups())
    if good:
        assert jobs.parse_resolution(text) == tuple(int(g) for g in match.groups())
    else:
        with pytest.raises(jobs.CliError, match="--resolution"):
            jobs.parse_resolution(text)


# ------------------------------------------------------------------ names (case 14)

@GENERATED
@given(st.text(st.characters(blacklist_categories=("Cs", "Cc")), min_size=1, max_size=20))
def test_generated_object_names_can_be_picked_with_object(name):
    """Any name Blender keeps (commas, spaces at the ends, any script) is picked exactly by
    --object NAME."""
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    obj = _mesh(name)
    args = cli.parser().parse_args(["render", "--object", obj.name, "--quiet"])
    objects, _ = jobs.scene_parts(args, bpy.context.scene)
    assert objects == [obj]


def test_a_name_with_a_comma_renders(capfd, tmp_path):
    path = saved_scene(tmp_path / "named.blend", lambda: _mesh("Kugel, groß ☃"))
    code, out, err = call(capfd, "render", path, "--object", "Kugel, groß ☃", "--object",
                          "LowPolySphere", "--resolution", "16x12", "--quiet", "--output",
                          tmp_path / "k.png")
    assert code == 0 and (tmp_path / "k.png").is_file(), err
    line = one_line(capfd, 2, "render", path, "--objects", "Kugel, groß ☃", "--output",
                    tmp_path / "no.png")
    assert "no mesh named 'Kugel', 'groß ☃'" in line  # --objects splits, as documented
    line = one_line(capfd, 2, "render", path, "--object", "LowPolySphere", "--objects",
                    "LowPolySphere", "--output", tmp_path / "no.png")
    assert "'LowPolySphere' given more than once" in line
    assert not (tmp_path / "no.png").exists()


# ------------------------------------------------------------------ empty and degenerate (6, 12)

def _awkward():
    _mesh("NoVertices", faces=False)
    _mesh("Huge").scale = (1e30, 1e30, 1e30)
    _mesh("Flat").scale = (1.0, 0.0, 1.0)


@pytest.mark.parametrize("command", [
    ["render", "--resolution", "16x12"],
    ["compare", "--models", "lambert", "--frequencies", "flat", "--samples", "1",
     "--resolution", "16x12", "--no-heatmaps"],
    ["bench", "--time-vs-error", "--models", "lambert", "--frequencies", "flat", "--levels",
     "0", "--reference-level", "1", "--repeats", "1", "--resolution", "16x12"],
])
def test_empty_and_degenerate_objects_are_skipped_with_a_line(capfd, tmp_path, command):
    path = saved_scene(tmp_path / "awkward.blend", _awkward)
    name, *options = command
    output = tmp_path / ("r.png" if name == "render" else "out")
    code, out, err = call(capfd, name, path, *options, "--output", output)
    assert code == 0, err
    assert "Traceback" not in err and "KeyError" not in err
    assert "warning: NoVertices: skipped: its mesh has no vertices" in err
    assert "warning: Huge: skipped: its transform is too large for single precision" in err
    assert "warning: Flat: skipped: its transform has zero scale on some axis" in err
    assert output.exists()


def test_an_empty_mesh_not_chosen_does_not_break_the_job(capfd, tmp_path):
    path = saved_scene(tmp_path / "awkward.blend", _awkward)
    code, out, err = call(capfd, "render", path, "--object", "LowPolySphere", "--resolution",
                          "16x12", "--output", tmp_path / "r.png")
    assert code == 0 and (tmp_path / "r.png").is_file(), err
    assert "skipped" not in err  # not chosen: not mentioned


def test_only_empty_objects_is_one_line_naming_each(capfd, tmp_path):
    path = saved_scene(tmp_path / "awkward.blend", _awkward)
    line = one_line(capfd, 2, "render", path, "--objects", "NoVertices,Huge", "--output",
                    tmp_path / "r.png")
    assert "nothing to render: NoVertices: its mesh has no vertices" in line
    assert "Huge: its transform is too large" in line
    assert not (tmp_path / "r.png").exists()


def test_the_api_skips_them_with_the_same_reasons():
    from addon import api

    _awkward()
    report = api.shade([bpy.data.objects[n] for n in ("NoVertices", "Huge", "Flat", "Cube")],
                       "lambert", "flat")
    reasons = {o.name: (o.status, o.reason) for o in report.objects}
    assert reasons["Cube"][0] == "done"
    assert reasons["Huge"] == ("skipped", "its transform is too large for single precision "
                                          "(scale 1e+30; Blender's float32 maths overflows)")
    assert reasons["Flat"][1].startswith("its transform has zero scale on some axis")
    assert reasons["NoVertices"][0] == "skipped"


def _nan_roughness():
    material = bpy.data.materials.new("Bad")
    if bpy.app.version < (5, 0, 0):
        material.use_nodes = True
    material.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = math.nan
    bpy.data.objects["LowPolySphere"].data.materials.clear()
    bpy.data.objects["LowPolySphere"].data.materials.append(material)


@pytest.mark.parametrize("command", [
    ["render"], ["render", "--engine", "cycles", "--samples", "1"],
    ["compare", "--samples", "1"], ["fit", "--model", "phong"],
    ["bench", "--time-vs-error", "--levels", "0", "--repeats", "1"]])
def test_a_nan_roughness_names_object_material_and_input(capfd, tmp_path, command):
    path = saved_scene(tmp_path / "nan.blend", _nan_roughness)
    output = [] if command[0] == "fit" else ["--output", tmp_path / "out" / "r.png"]
    line = one_line(capfd, 2, command[0], path, *command[1:], "--resolution", "16x12",
                    *output) if command[0] != "fit" else one_line(capfd, 2, "fit", path,
                                                                  *command[1:])
    assert "LowPolySphere, material Bad: its Principled BSDF's Roughness is not finite" \
        in line, line
    assert "nothing was rendered" in line
    assert not (tmp_path / "out").exists()


def test_fit_takes_a_param(capfd, tmp_path):
    """--param reached the model's parameters (not TypeError: unhashable 'Model'): here it
    is checked, then the unknown object ends the job before any render."""
    line = one_line(capfd, 2, "fit", SMALL, "--model", "lambert", "--param",
                    "diffuse=0.5,0.5,0.5", "--object", "NoSuch")
    assert "no mesh named 'NoSuch'" in line
    line = one_line(capfd, 2, "fit", SMALL, "--model", "lambert", "--param", "diffuse=2,2,2")
    assert "--param diffuse=2,2,2" in line


# ------------------------------------------------------------------ memory (case 10)

def test_the_scenes_meshes_count_in_the_memory_estimate(capfd, tmp_path):
    def grid():  # 250k quads: a million face corners, about 0.5 GB as measured
        bpy.ops.mesh.primitive_grid_add(x_subdivisions=501, y_subdivisions=501)
    path = saved_scene(tmp_path / "big.blend", grid)
    for command in (["render"], ["compare", "--models", "lambert", "--frequencies", "flat"]):
        line = one_line(capfd, 2, *command, path, "--max-memory", "0.5", "--resolution",
                        "16x12", "--output", tmp_path / "out" / "r.png")
        assert "needs about 0.8 GB of memory, more than the budget of 0.5 GB" in line, line
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------ files (case 3, 8)

def test_shade_checks_every_file_before_it_writes_any(capfd, tmp_path):
    good = tmp_path / "a.blend"
    good.write_bytes(SMALL.read_bytes())
    before = digest(good)
    not_blend = tmp_path / "b.blend"
    not_blend.write_text("not a blend file")
    line = one_line(capfd, 1, "shade", good, not_blend)
    assert "b.blend: cannot open" in line and "no file was shaded" in line
    no_mesh = saved_scene(tmp_path / "c.blend", lambda: [
        bpy.data.objects.remove(o) for o in list(bpy.data.objects) if o.type == "MESH"])
    line = one_line(capfd, 2, "shade", good, no_mesh)
    assert "c.blend: the scene has no mesh to render; no file was shaded" in line
    only_empty = saved_scene(tmp_path / "d.blend", lambda: [
        bpy.data.objects.remove(o) for o in list(bpy.data.objects) if o.type == "MESH"]
        and _mesh("NoVertices", faces=False))
    line = one_line(capfd, 2, "shade", good, only_empty)
    assert "d.blend: nothing to render: NoVertices: its mesh has no vertices" in line
    assert digest(good) == before
    assert tree(tmp_path) == ["a.blend", "b.blend", "c.blend", "d.blend"]


@pytest.mark.parametrize("length", [242, 250, 255])
def test_the_longest_legal_output_names_are_written(capfd, tmp_path, length):
    name = "n" * (length - 4) + ".png"
    code, out, err = call(capfd, "render", SMALL, "--resolution", "8x6", "--quiet",
                          "--output", tmp_path / name)
    assert code == 0, err
    assert tree(tmp_path) == [name]


def test_a_name_over_the_limit_is_one_line(capfd, tmp_path):
    line = one_line(capfd, 2, "render", SMALL, "--output", tmp_path / ("n" * 300 + ".png"))
    assert "longer than 255 bytes" in line
    assert tree(tmp_path) == []


def test_the_probe_never_touches_a_users_file(capfd, tmp_path):
    import os

    keep = tmp_path / f".sm_probe_{os.getpid()}"  # the name the probe once had
    keep.write_text("mine")
    code, out, err = call(capfd, "explore", "--models", "lambert", "--out", tmp_path)
    assert code == 0, err
    assert keep.read_text() == "mine"


def test_api_fit_refuses_a_nan_roughness_before_any_render(monkeypatch):
    from addon import api
    from addon.blender.batch import fitting

    bpy.ops.wm.open_mainfile(filepath=str(SMALL), load_ui=False)
    _nan_roughness()
    monkeypatch.setattr(fitting, "measure", lambda *a, **k: pytest.fail("rendered"))
    with pytest.raises(ValueError, match="material Bad: its Principled BSDF's Roughness is "
                                         r"not finite \(nan\); nothing was rendered"):
        api.fit([bpy.data.objects["LowPolySphere"]], "phong")


def test_api_apply_names_object_material_and_input_and_changes_nothing():
    from addon import api

    bpy.ops.wm.open_mainfile(filepath=str(SMALL), load_ui=False)
    _nan_roughness()
    sphere = bpy.data.objects["LowPolySphere"]
    with pytest.raises(ValueError, match="LowPolySphere, material Bad: its Principled "
                                         r"BSDF's Roughness is not finite \(nan\); nothing"):
        api.apply([sphere], "blinn_phong")
    assert sphere.material_slots[0].material.name == "Bad"


# ------------------------------------------------------------------ Ctrl+C (case 13)

@pytest.mark.slow
def test_ctrl_c_during_a_cycles_render_is_one_line(tmp_path):
    """A real SIGINT while the comparison's Cycles reference renders: exit 1, one line on
    stderr, nothing from inside Cycles, no output folder. The bpy module cannot stop the
    render (docs/limits.md), so the command stops when it ends: a small one here."""
    import os
    import signal
    import subprocess
    import sys

    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-m", "addon", "compare", str(REPO / "sample_blends" / "lookdev.blend"),
         "--models", "lambert", "--frequencies", "flat", "--samples", "256", "--resolution",
         "96x72", "--output", str(out)],
        cwd=REPO, env={**os.environ, "PYTHONPATH": str(REPO)}, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for line in process.stderr:
        if line.startswith("reference: Cycles"):  # the render starts right after this line
            process.send_signal(signal.SIGINT)
            break
    rest = process.stderr.read()
    process.wait(timeout=300)
    assert process.returncode == 1, rest
    assert [line for line in rest.splitlines() if line.strip()] == \
        ["shading_models: interrupted"], rest
    assert not out.exists()
