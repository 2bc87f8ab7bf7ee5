"""What the README and docs show still works: every documented command runs, the commands
that make the docs' images make those images (pixel for pixel on the Blender they were made
with), every Python snippet runs, and the panel sketch is what the panel draws today."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import bpy
import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
VENV_PREFIX = re.compile(r"\.venv-bpy[\d.]+/bin/python ")

sys.path.insert(0, str(ROOT / "docs" / "tools"))
import make_docs  # noqa: E402


def documented_commands():
    """The `python -m addon` lines of the README's headless section (the pages' commands
    that make images: test_documented_images_are_what_their_commands_make)."""
    block = re.search(r"## Headless.*?```sh\n(.*?)```", README, re.S)[1]
    return [line for line in block.splitlines() if VENV_PREFIX.match(line)
            and line[VENV_PREFIX.match(line).end():].startswith("-m addon")]


@pytest.mark.parametrize("command", documented_commands())
def test_documented_command_runs(command, tmp_path):
    argv = shlex.split(command[VENV_PREFIX.match(command).end():])
    # outputs go to a temporary folder, so the work tree and docs/images stay as they are
    argv = [re.sub(r"^(out|docs/images)/", f"{tmp_path}/", a) for a in argv]
    result = subprocess.run([sys.executable, *argv], cwd=ROOT, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]


def made_with_this_blender() -> bool:
    """The docs' images were made with this Blender and numpy (docs/images/MADE_WITH.txt)."""
    import numpy

    made = (ROOT / "docs" / "images" / "MADE_WITH.txt").read_text()
    return made.startswith(f"bpy {bpy.app.version_string}, numpy {numpy.__version__},")


@pytest.mark.parametrize("page, block", make_docs.image_blocks(),
                         ids=lambda v: v.name if isinstance(v, Path) else v.split()[3])
def test_documented_images_are_what_their_commands_make(page, block, tmp_path):
    """Each page block that writes into docs/images/ (what make docs runs), run as shown
    with its outputs in a temporary folder: every image it makes is the page's, pixel for
    pixel, on the Blender the images were made with (elsewhere: the same size). A
    comparison sheet's labels print each cell's and the reference's run time, which no two
    runs share: the pixels of those labels' text are left out."""
    from addon.core.imageio import read_png

    images = tmp_path / "images"
    images.mkdir()
    text = block.replace("docs/images/", f"{images}/").replace("out/", f"{tmp_path}/out/")
    make_docs.run_block(text)
    made = sorted(images.glob("*.png"))
    assert made, "the block wrote no image"
    for path in made:
        documented = ROOT / "docs" / "images" / path.name
        assert documented.exists(), f"{page.name} makes {path.name}, which docs/images lacks"
        got, want = read_png(path), read_png(documented)
        assert got.shape == want.shape, path.name
        if made_with_this_blender():
            differ = (sheet_pixels_differ(got, want) if path.name.endswith("sheet.png")
                      else int((got != want).any(axis=-1).sum()))
            assert differ == 0, f"{path.name}: {differ} pixels differ from docs/images"


def sheet_pixels_differ(got, want) -> int:
    """Pixels that differ between two comparison sheets, the run-time labels' text aside."""
    from addon.core.sheet import LABEL_TEXT, REFERENCE_TEXT

    if got.shape != want.shape:
        return got.size
    differ = (got != want).any(axis=-1)
    for colour in (LABEL_TEXT, REFERENCE_TEXT):
        differ &= ~((got == colour).all(axis=-1) | (want == colour).all(axis=-1))
    return int(differ.sum())


def test_the_readme_picture_is_what_make_demo_makes(tmp_path):
    """README's headline image, docs/images/lookdev_sheet.png, is the sheet make demo writes
    (the main command is `compare` into out/: here into a temporary folder), labels aside."""
    from addon.core.imageio import read_png

    result = subprocess.run([sys.executable, "-m", "addon", "compare", "--output",
                             str(tmp_path), "--quiet"], cwd=ROOT, capture_output=True,
                            text=True, timeout=900)
    assert result.returncode == 0, result.stderr[-2000:]
    got = read_png(tmp_path / "sheet.png")
    want = read_png(ROOT / "docs" / "images" / "lookdev_sheet.png")
    assert got.shape == want.shape
    if made_with_this_blender():
        assert sheet_pixels_differ(got, want) == 0


def test_readme_script_example_runs(registered, monkeypatch):
    monkeypatch.chdir(ROOT)
    (block,) = [b for b in re.findall(r"```python\n(.*?)```", README, re.S) if "import bpy" in b]
    namespace = {}
    exec(compile(block, "README.md", "exec"), namespace)
    report = namespace["report"]
    assert report.ok and len(report.done) == 3
    for obj in namespace["meshes"]:  # revert gave back the sample's own materials
        assert all(not s.material.name.startswith("SM ") for s in obj.material_slots)


def test_readme_panel_sketch_is_what_the_panel_draws():
    sys.path.insert(0, str(ROOT / "docs" / "tools"))
    import panel_sketch

    drawn = panel_sketch.sketch()
    assert drawn in README, "README's panel sketch is stale: run docs/tools/panel_sketch.py"
    assert drawn == (ROOT / "docs" / "panel.txt").read_text()


def benchmark_commands():
    text = (ROOT / "docs" / "benchmarks.md").read_text()
    return re.findall(r"^\.venv-bpy[\d.]+/bin/python (bench/\S+\.py)", text, re.M)


@pytest.mark.parametrize("script", benchmark_commands())
def test_documented_benchmark_starts(script):
    """Each benchmark of docs/benchmarks.md still exists and parses its options (running
    them all takes minutes; they are run by hand, see that page)."""
    result = subprocess.run([sys.executable, script, "--help"], cwd=ROOT, capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "usage" in result.stdout.lower()
