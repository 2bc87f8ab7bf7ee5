"""What the README and docs show still works: every documented command runs, every Python
snippet runs, and the panel sketch is what the panel draws today."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import bpy
import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
VENV_PREFIX = ".venv-bpy5.3/bin/python "


def documented_commands():
    """The `python -m addon` lines of the README's headless section and of the docs pages
    whose figures they make."""
    blocks = [re.search(r"## Headless.*?```sh\n(.*?)```", README, re.S)[1]]
    for page in ("frequencies.md", "models.md"):
        blocks += re.findall(r"```sh\n(.*?)```", (ROOT / "docs" / page).read_text(), re.S)
    return [line for block in blocks for line in block.splitlines()
            if line.startswith(VENV_PREFIX + "-m addon")]


@pytest.mark.parametrize("command", documented_commands())
def test_documented_command_runs(command, tmp_path):
    argv = shlex.split(command[len(VENV_PREFIX):])
    # outputs go to a temporary folder, so the work tree and docs/images stay as they are
    argv = [re.sub(r"^(out|docs/images)/", f"{tmp_path}/", a) for a in argv]
    result = subprocess.run([sys.executable, *argv], cwd=ROOT, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]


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
    return re.findall(r"^\.venv-bpy5\.3/bin/python (bench/\S+\.py)", text, re.M)


@pytest.mark.parametrize("script", benchmark_commands())
def test_documented_benchmark_starts(script):
    """Each benchmark of docs/benchmarks.md still exists and parses its options (running
    them all takes minutes; they are run by hand, see that page)."""
    result = subprocess.run([sys.executable, script, "--help"], cwd=ROOT, capture_output=True,
                            text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "usage" in result.stdout.lower()
