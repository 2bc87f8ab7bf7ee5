"""The command line with careless and hostile input: every size-like input is bounded
before work starts (refused with the estimate, exit 2, before it allocates), parameters and
angles are finite and in range, output patterns allow only the documented tokens, nothing
is created before the inputs are known good, and each problem is one line.

Run in this process (``cli.main``), which is what ``python -m addon`` calls; ``capfd``
sees what Blender's C code writes to the file descriptors too."""

import resource
from pathlib import Path

import pytest

from addon import cli

REPO = Path(__file__).resolve().parents[2]
SAMPLES = REPO / "sample_blends"
SMALL = SAMPLES / "gouraud_highlight.blend"


def call(capfd, *args):
    code = cli.main([str(a) for a in args])
    out, err = capfd.readouterr()
    return code, out, err


def one_line(capfd, code, *args):
    got, out, err = call(capfd, *args)
    lines = [line for line in err.splitlines() if line.strip()]
    assert got == code and len(lines) == 1, (got, out, err)
    assert lines[0].startswith("shading_models: ") and "Traceback" not in err
    return lines[0]


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def test_a_huge_render_is_refused_with_its_estimate_before_it_allocates(capfd, tmp_path):
    before = peak_rss_mb()
    line = one_line(capfd, 2, "render", SMALL, "--resolution", "16384x16384",
                    "--output", tmp_path / "out" / "{model}_#.png")
    assert "needs about 62.8 GB of memory, more than the budget" in line, line
    assert "--max-memory" in line
    assert peak_rss_mb() - before < 500  # refused, not attempted
    assert not (tmp_path / "out").exists()


def test_max_memory_lowers_the_budget_and_compare_creates_nothing(capfd, tmp_path):
    line = one_line(capfd, 2, "compare", SMALL, "--max-memory", "0.01", "--resolution",
                    "64x48", "--output", tmp_path / "sheet")
    from addon.core import bundled

    cells = 3 * len(list(bundled()))  # every bundled model at its three frequencies
    assert f"comparison of {cells} cells needs about" in line and "budget of 0.0 GB" in line
    assert not (tmp_path / "sheet").exists()


@pytest.mark.parametrize("level, message", [
    ("99", "--reference-level '99': expected a whole number from 0 to 10"),
    ("-5", "--reference-level '-5': expected a whole number from 0 to 10"),
    ("10", "subdividing 128 faces 10 times needs about"),
])
def test_bench_reference_level_is_bounded(capfd, tmp_path, level, message):
    line = one_line(capfd, 2, "bench", "--time-vs-error", SMALL, "--models", "lambert",
                    "--reference-level", level, "--output", tmp_path / "b")
    assert message in line, line
    assert not (tmp_path / "b").exists()


def test_a_million_frame_job_needs_yes(capfd, tmp_path):
    line = one_line(capfd, 2, "render", SMALL, "--frames", "1-1000000",
                    "--output", tmp_path / "{model}_#######.png")
    assert "would write 1000000 files" in line and "--yes" in line


def test_render_says_how_many_files_it_writes_and_quiet_says_nothing(capfd, tmp_path):
    pattern = tmp_path / "{model}_{frequency}_#.png"
    code, out, err = call(capfd, "render", SMALL, "--models", "lambert,phong", "--frames",
                          "1-2", "--resolution", "32x24", "--output", pattern)
    assert code == 0, err
    assert "render: 4 file(s): 2 model(s) x 1 frequency(ies) x 2 frame(s)" in err
    assert "Read blend" not in out + err  # Blender's own lines are held back
    code, out, err = call(capfd, "render", SMALL, "--resolution", "32x24", "--quiet",
                          "--output", tmp_path / "q_#.png")
    assert code == 0 and err == "", err


def test_infinite_or_huge_parameters_are_exit_2_and_write_nothing(capfd, tmp_path):
    target = tmp_path / "x.blend"
    line = one_line(capfd, 2, "shade", SMALL, "--param", "shininess=inf", "--output", target)
    assert "--param shininess=inf" in line and "within [0.0, 1000000.0]" in line
    for param in ("ior=1e30", "ambient=1e300,0,0", "specular=1e300,1e300,1e300"):
        one_line(capfd, 2, "shade", SMALL, "--model", "cook_torrance", "--param", param,
                 "--output", target)
    assert not target.exists()


@pytest.mark.parametrize("angle", ["inf", "nan", "-1", "91"])
def test_compare_incidence_must_be_an_angle(capfd, tmp_path, angle):
    line = one_line(capfd, 2, "compare", SMALL, "--incidence", angle, "--output",
                    tmp_path / "c")
    assert f"--incidence '{angle}': expected a finite number within [0, 90]" in line, line
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("pattern, shown", [
    ("{model.__class__.__name__}_#.png", "{model.__class__.__name__}"),
    ("{model:>100000000}_#.png", "{model:>100000000}"),
    ("{model[0]}_#.png", "{model[0]}"),
    ("{model!r}_#.png", "{model!r}"),
    ("{secret}_#.png", "{secret}"),
])
def test_output_patterns_allow_only_the_documented_tokens(capfd, tmp_path, pattern, shown):
    line = one_line(capfd, 2, "render", SMALL, "--output", tmp_path / pattern)
    assert f"{shown} is not allowed" in line


def test_plain_format_specs_still_work(capfd, tmp_path):
    code, _, err = call(capfd, "render", SMALL, "--resolution", "16x12", "--quiet",
                        "--output", tmp_path / "{model:>12}_{frame:04d}.png")
    assert code == 0, err
    assert [p.name for p in tmp_path.iterdir()] == [f"{'blinn_phong':>12}_0001.png"]


def test_one_clear_line_each(capfd, tmp_path):
    corrupt = tmp_path / "corrupt.blend"
    corrupt.write_bytes(b"BLENDER-v300 this is not a blend file" * 10)
    line = one_line(capfd, 1, "shade", corrupt)
    assert "cannot open" in line and "corrupt.blend" in line
    line = one_line(capfd, 2, "shade", tmp_path)
    assert "is a folder: give a .blend file" in line
    line = one_line(capfd, 2, "render", SMALL, "--models", "lambert,lambert")
    assert "'lambert' given more than once" in line
    code, out, err = call(capfd, "shade", SMALL, "--output", tmp_path / "shaded.blend")
    assert code == 0 and (tmp_path / "shaded.blend").is_file()
    assert "Saved" in out and "Read blend" not in out + err and "Saved:" not in err


def test_ctrl_c_swallowed_inside_a_render_keeps_nothing(tmp_path, monkeypatch):
    """Ctrl+C during a Cycles render lands in Cycles' Python callback, which Blender prints
    and swallows: the render returns early as if done, with a partial image (seen with a
    real SIGINT; the bpy module cannot stop the render itself). render_still must then
    raise and keep nothing. Simulated here exactly so, without depending on timing."""
    import signal
    from types import SimpleNamespace

    import bpy

    from addon.blender.batch import still_render as bc
    from addon.core import interrupts

    scene = bpy.context.scene

    def render_hit_by_ctrl_c(**_kwargs):
        Path(scene.render.filepath).write_bytes(b"a partial image")  # what Blender saved
        try:
            interrupts._handler(signal.SIGINT, None)  # the signal, inside the callback...
        except KeyboardInterrupt:
            pass  # ...which Blender prints and swallows
        return {"FINISHED"}

    fake = SimpleNamespace(ops=SimpleNamespace(render=SimpleNamespace(render=render_hit_by_ctrl_c)))
    monkeypatch.setattr(bc, "bpy", fake)
    with interrupts.handled():
        with pytest.raises(KeyboardInterrupt):
            bc.render_still(scene, tmp_path / "frame.png")
    assert list(tmp_path.iterdir()) == []  # neither the file nor the staging folder


@pytest.mark.parametrize("option", [["--shadows", "off"], ["--reference", "full"], ["--fit"]])
def test_options_the_farm_does_not_carry_are_refused_there(capfd, tmp_path, option):
    line = one_line(capfd, 2, "compare", SMALL, *option, "--workers", "2",
                    "--output", tmp_path / "c")
    assert f"{option[0]} run in this process only" in line
    assert not (tmp_path / "c").exists()
