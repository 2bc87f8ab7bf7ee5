"""The path a user takes: build the zip with Blender's own tool, install it, enable it,
disable it, enable it again. Each step runs in a fresh Blender process."""

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import bpy
import pytest

import addon

REPO = Path(__file__).resolve().parents[2]
BLENDER_EXT = (Path(bpy.utils.resource_path("LOCAL")) 
               / "scripts/addons_core/bl_pkg/cli/blender_ext.py")
MODULE = "bl_ext.user_default.shading_models"


def _blender_ext(*args):
    return subprocess.run([sys.executable, str(BLENDER_EXT), *args], capture_output=True,
                          text=True, timeout=120)


def test_manifest_passes_blenders_validator():
    result = _blender_ext("validate", str(REPO))
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Success" in result.stdout


@pytest.fixture(scope="module")
def extension_zip(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    result = _blender_ext("build", "--source-dir", str(REPO), "--output-dir", str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    (zip_path,) = out.glob("shading_models-*.zip")
    return zip_path


def test_zip_holds_the_addon_and_nothing_of_the_workshop(extension_zip):
    import zipfile

    names = zipfile.ZipFile(extension_zip).namelist()
    assert "blender_manifest.toml" in names and "__init__.py" in names
    assert "addon/core/program.py" in names and "nodegroups/blinn_phong.toml" in names
    for excluded in ("tests/", "docs/", ".ci/", ".venv", "sample_blends/", "requirements/"):
        assert not any(n.startswith(excluded) for n in names), excluded


INSTALL_SCRIPT = textwrap.dedent("""
    import json, sys
    import bpy, addon_utils
    zip_path, module = sys.argv[1:3]
    steps = {}
    bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                             enable_on_install=True)
    steps["enabled_after_install"] = module in bpy.context.preferences.addons
    mod = sys.modules[module]
    prefs_class = sys.modules[module + ".addon.blender.ui.preferences"].SM_AddonPreferences
    steps["preferences_class"] = prefs_class.is_registered
    mod.register()  # registering twice must not raise
    steps["registered_twice"] = True
    bpy.ops.preferences.addon_disable(module=module)
    steps["disabled"] = module not in bpy.context.preferences.addons
    steps["classes_gone"] = not prefs_class.is_registered
    mod.unregister()  # and unregistering when nothing is registered
    steps["unregistered_twice"] = True
    bpy.ops.preferences.addon_enable(module=module)
    steps["enabled_again"] = module in bpy.context.preferences.addons
    prefs = bpy.context.preferences.addons[module].preferences
    steps["default_model"] = prefs.default_model
    # the panel's buttons, as a user presses them on the factory cube (selected, active)
    cube = bpy.data.objects["Cube"]
    settings = bpy.context.scene.sm_settings
    for frequency in ("gouraud", "flat", "phong"):
        settings.frequency = frequency
        steps[f"apply_{frequency}"] = bpy.ops.object.sm_apply_model() == {"FINISHED"}
    steps["modifier_after_phong"] = any(m.type == "NODES" for m in cube.modifiers)
    steps["match"] = bpy.ops.object.sm_match_material() == {"FINISHED"}
    steps["revert"] = bpy.ops.object.sm_revert() == {"FINISHED"}
    steps["material_back"] = cube.material_slots[0].material.name == "Material"
    print("RESULT " + json.dumps(steps))
""")


def test_install_enable_disable_enable(extension_zip, tmp_path):
    env = {**os.environ, "BLENDER_USER_RESOURCES": str(tmp_path / "user")}
    script = tmp_path / "install.py"
    script.write_text(INSTALL_SCRIPT)
    result = subprocess.run([sys.executable, str(script), str(extension_zip), MODULE],
                            capture_output=True, text=True, env=env, timeout=300,
                            cwd=tmp_path)  # not the repo, so the installed copy is used
    lines = [l for l in result.stdout.splitlines() if l.startswith("RESULT ")]
    assert result.returncode == 0 and lines, result.stdout[-3000:] + result.stderr[-3000:]
    steps = json.loads(lines[-1][len("RESULT "):])
    assert steps == {"enabled_after_install": True, "preferences_class": True,
                     "registered_twice": True, "disabled": True, "classes_gone": True,
                     "unregistered_twice": True, "enabled_again": True,
                     "default_model": "blinn_phong", "apply_gouraud": True,
                     "apply_flat": True, "apply_phong": True, "modifier_after_phong": False,
                     "match": True, "revert": True, "material_back": True}


def test_register_twice_and_unregister_after_failed_register(monkeypatch):
    addon.register()
    addon.register()
    from addon.blender.ui.preferences import SM_AddonPreferences

    assert SM_AddonPreferences.is_registered
    addon.unregister()
    assert not SM_AddonPreferences.is_registered

    class Failing:  # a glue module whose register() raises, after the others registered
        __name__ = "failing"

        @staticmethod
        def register():
            raise RuntimeError("this module cannot register")

        @staticmethod
        def unregister():
            pass

    modules = addon.glue_modules()
    monkeypatch.setattr(addon, "glue_modules", lambda: (*modules, Failing))
    with pytest.raises(RuntimeError, match="cannot register"):
        addon.register()
    assert not SM_AddonPreferences.is_registered  # the partial register was undone
    addon.unregister()
    addon.unregister()


def test_readme_build_lines_run_as_written_in_a_fresh_copy(tmp_path):
    """README's 'Install in Blender' block, run line by line in a copy of the tracked
    files (a fresh clone: no dist/ folder), with this venv's Python and bpy wheel in place
    of the page's paths; the zip holds exactly what the README says it holds."""
    import re
    import shutil
    import zipfile

    readme = (REPO / "README.md").read_text()
    section = readme.split("## Install in Blender", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```sh\n(.*?)```", section, re.S)[1]
    lines = [line for line in block.splitlines() if line and not line.startswith("#")]
    tracked = subprocess.run(["git", "ls-files", "-z"], cwd=REPO, capture_output=True,
                             check=True).stdout.decode().split("\0")
    copy = tmp_path / "clone"
    for name in filter(None, tracked):
        if (REPO / name).is_file():
            (copy / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / name, copy / name)
    ran = 0
    for line in lines:
        if line.startswith("blender "):
            continue  # needs a Blender install; the next line is the same tool from the wheel
        wheel = re.match(r"(\.venv-bpy[\d.]+/bin/python) (\S+/blender_ext\.py) (.*)", line)
        argv = ([sys.executable, str(BLENDER_EXT), *wheel[3].split()] if wheel
                else line.split())
        result = subprocess.run(argv, cwd=copy, capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, (line, result.stdout + result.stderr)
        ran += 1
    assert ran == 2  # mkdir and the build
    (zip_path,) = (copy / "dist").glob("shading_models-*.zip")
    top = {name.split("/")[0] + ("/" if "/" in name else "")
           for name in zipfile.ZipFile(zip_path).namelist()}
    said = re.search(r"The zip holds (.*?)\s*\(", section, re.S)[1]
    assert top == set(re.findall(r"`([^`]+)`", said))
