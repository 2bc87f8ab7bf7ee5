"""The command line, run as a user runs it, and the promise that the core needs no Blender."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def run(*args, **kw):
    return subprocess.run([sys.executable, *args], cwd=REPO, capture_output=True, text=True,
                          timeout=120, **kw)


def test_shade_sphere_runs_the_software_pass_on_the_built_in_scene():
    result = run("-m", "addon", "shade-sphere")
    assert result.returncode == 0, result.stderr
    for model in ("lambert", "phong", "blinn_phong", "cook_torrance"):
        assert f"{model} " in result.stdout
    assert "UV sphere with 1986 vertices" in result.stdout


def test_shade_sphere_json_report():
    result = run("-m", "addon", "shade-sphere", "--json")
    report = json.loads(result.stdout)
    assert {r["frequency"] for r in report["results"]} == {"flat", "gouraud"}
    assert all(r["bad"] == 0 and r["max_radiance"] > 0 for r in report["results"])


def test_shade_sphere_reports_compile_time_apart_and_keeps_its_columns():
    """The first call of a model compiles its program: printed as its own column, so the
    shade column compares frequencies; every row's model id fits its column."""
    report = json.loads(run("-m", "addon", "shade-sphere", "--json").stdout)["results"]
    assert all(r["compile_seconds"] >= 0 and r["seconds"] > 0 for r in report)
    lines = run("-m", "addon", "shade-sphere").stdout.splitlines()
    header = next(line for line in lines if line.startswith("model"))
    assert "shade ms" in header and "compile ms" in header
    column = header.index("frequency")
    rows = [line for line in lines if line.split()[:1] and line.split()[0] in
            {r["model"] for r in report}]
    assert len(rows) == len(report)
    assert all(line[column - 1] == " " and line[column:].split()[0] in ("flat", "gouraud")
               for line in rows)


def test_bench_help_gives_the_levels_it_accepts():
    """--levels' help says the range parse_levels accepts (it said 0-5 where 7 is the
    limit)."""
    from addon import jobs

    text = run("-m", "addon", "bench", "--help").stdout
    assert f"from 0 to {jobs.HIGHEST_LEVEL}" in " ".join(text.split())
    assert jobs.parse_levels(f"0-{jobs.HIGHEST_LEVEL}")[-1] == jobs.HIGHEST_LEVEL
    with pytest.raises(jobs.CliError):
        jobs.parse_levels(f"0-{jobs.HIGHEST_LEVEL + 1}")


def test_models_lists_parameters():
    result = run("-m", "addon", "models", "--json")
    models = json.loads(result.stdout)
    assert models["cook_torrance"]["inputs"]["normalization"]["default"] == "original_1982"


def test_models_give_each_parameter_its_description_range_and_choices():
    """From the model files: every bundled parameter has a one-line description, and the
    listing (text and --json) carries it with its range or its choices."""
    from addon.core import models as model_files

    listing = json.loads(run("-m", "addon", "models", "--json").stdout)
    text = run("-m", "addon", "models").stdout
    for model in model_files.registry():
        for name, spec in model.inputs.items():
            entry = listing[model.id]["inputs"][name]
            assert spec.description and entry["description"] == spec.description, name
            assert entry["choices"] == list(spec.choices)
            assert spec.description in text
    shaders = listing["blender_internal"]["inputs"]["diffuse_shader"]
    assert "oren_nayar" in shaders["choices"]
    assert "one of " + ", ".join(shaders["choices"]) in text
    hardness = listing["blender_internal"]["inputs"]["specular_hardness"]
    assert hardness["min"] is not None and hardness["max"] is not None
    assert f"range {hardness['min']:g} to {hardness['max']:g}" in text


@pytest.mark.parametrize("argv", [[], ["demo"]])
def test_main_command_without_bpy_says_it_needs_blender(tmp_path, argv):
    """With no arguments, or ``demo`` (what ``make demo`` runs), the main command renders the
    comparison sheet of the lookdev sample (tests/blender/test_cli.py runs it); without the
    bpy module it says so in one line."""
    code = ("import sys; sys.modules['bpy'] = None\n"
            "from addon.cli import main\n"
            "sys.exit(main(sys.argv[1:]))")
    result = subprocess.run([sys.executable, "-c", code, *argv], cwd=tmp_path,
                            capture_output=True, text=True, timeout=120,
                            env={**os.environ, "PYTHONPATH": str(REPO)})
    assert result.returncode == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "needs Blender's bpy module" in lines[0], result.stderr
    assert "the main command (the comparison sheet of sample_blends/lookdev.blend)" in lines[0]
    assert list(tmp_path.iterdir()) == []  # nothing written, not even out/


def test_bad_usage_exits_2():
    result = run("-m", "addon", "no-such-command")
    assert result.returncode == 2 and "invalid choice" in result.stderr


def test_core_imports_and_shades_without_bpy():
    code = ("import sys; sys.modules['bpy'] = None; sys.modules['mathutils'] = None\n"
            "import addon, addon.core as c, numpy as np\n"
            "r = c.shade_points(c.bundled()['lambert'], np.zeros((1, 3)), [[0, 0, 1]],"
            " [c.Light('SUN', 1.0)])\n"
            "print(r.colors[0, 0])")
    result = run("-c", code)
    assert result.returncode == 0, result.stderr
    assert abs(float(result.stdout) - 0.8 / 3.141592653589793) < 1e-6


def test_explore_writes_the_page_without_blender_and_refuses_unknown_models(tmp_path):
    code = ("import sys; sys.modules['bpy'] = None\n"
            "from addon.cli import main\n"
            "sys.exit(main(sys.argv[1:]))")
    good = subprocess.run([sys.executable, "-c", code, "explore", "--models", "lambert,phong",
                           "--out", str(tmp_path / "ok"), "--json"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert good.returncode == 0, good.stderr
    report = json.loads(good.stdout)
    assert report["models"] == ["lambert", "phong"]
    assert Path(report["explorer"]).read_text().startswith("<!DOCTYPE html>")
    bad = run("-m", "addon", "explore", "--models", "lambert,nope", "--out", str(tmp_path / "no"))
    assert bad.returncode == 2 and "unknown model 'nope'" in bad.stderr
    assert not (tmp_path / "no").exists()  # nothing created before the input is good
