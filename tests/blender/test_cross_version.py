"""A file saved in the oldest tested Blender, with looks applied, opens in this one: the
live flat colours and the per-pixel material render as they did there, and revert gives
back the user's own materials. The oldest Blender runs in its own venv (make test builds
every venv before it runs a suite)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import bpy
import numpy as np
import pytest

import addon.api as sm
from addon.blender.backends import geometry_nodes as gn
from addon.core.imageio import read_exr

from .test_raster_cycles import exact_cycles
from .test_shadows_cycles import cycles_image

REPO = Path(__file__).resolve().parents[2]
OLDEST = re.search(r"^BLENDERS := (\S+)", (REPO / "Makefile").read_text(), re.M).group(1)
OLDEST_PYTHON = REPO / f".venv-bpy{OLDEST}" / "bin" / "python"

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(bpy.app.version[:2] <= tuple(map(int, OLDEST.split("."))),
                       reason=f"this is the oldest tested Blender ({OLDEST})"),
]

#: Run by the oldest Blender: the looks applied to a user's scene, their colours and a
#: render recorded beside the saved file.
SAVE_IN_OLDEST = """
import sys
import bpy
import numpy as np
sys.path.insert(0, sys.argv[-2])
import addon.api as sm
from tests.blender.test_raster_cycles import exact_cycles
out = sys.argv[-1]
bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
scene = bpy.context.scene
cube = bpy.data.objects["Cube"]
cube.data.materials[0].name = "Mine"
bpy.ops.mesh.primitive_uv_sphere_add(location=(2.5, 0.0, 0.0))
sphere = bpy.context.object
bpy.ops.object.shade_smooth()
sphere.data.materials.append(bpy.data.materials.new("Skin"))
assert sm.apply([cube], "blinn_phong", "flat")["materials"]
assert sm.apply([sphere], "lambert", "phong", shadows=False)["materials"]
bpy.context.view_layer.update()
mesh = cube.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
colors = np.empty(len(mesh.attributes["sm_flat"].data) * 4, np.float32)
mesh.attributes["sm_flat"].data.foreach_get("color", colors)
np.save(out + ".npy", colors)
exact_cycles(scene)
scene.render.resolution_x, scene.render.resolution_y = 64, 48
scene.render.resolution_percentage = 100
scene.render.filepath = out + ".exr"
bpy.ops.render.render(write_still=True)
bpy.ops.wm.save_as_mainfile(filepath=out)
print("saved in", bpy.app.version_string)
"""


def test_looks_saved_in_the_oldest_blender_show_here_and_revert(tmp_path):
    if not OLDEST_PYTHON.exists():
        pytest.fail(f"{OLDEST_PYTHON} is missing: make test builds it (make .venv-bpy{OLDEST}/installed)")
    script = tmp_path / "save.py"
    script.write_text(SAVE_IN_OLDEST)
    saved = tmp_path / "looks.blend"
    result = subprocess.run([str(OLDEST_PYTHON), str(script), str(REPO), str(saved)],
                            capture_output=True, text=True, timeout=300, cwd=REPO)
    assert result.returncode == 0, result.stderr[-2000:]
    assert f"saved in {OLDEST}" in result.stdout

    bpy.ops.wm.open_mainfile(filepath=str(saved))
    scene = bpy.context.scene
    cube, sphere = bpy.data.objects["Cube"], bpy.data.objects["Sphere"]
    assert gn.our_modifiers(cube) and not gn.our_modifiers(sphere)
    bpy.context.view_layer.update()
    mesh = cube.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    colors = np.empty(len(mesh.attributes["sm_flat"].data) * 4, np.float32)
    mesh.attributes["sm_flat"].data.foreach_get("color", colors)
    then = np.load(str(saved) + ".npy")
    assert colors.max() > 0.01  # lit, not a black or missing attribute
    np.testing.assert_allclose(colors, then, rtol=1e-6, atol=1e-7)
    exact_cycles(scene)
    image = cycles_image(scene, tmp_path / "here.exr")
    channels = read_exr(str(saved) + ".exr")
    stem = next(n for n in channels if n.endswith(".Combined.R"))[:-2]
    old = np.stack([channels[f"{stem}.{c}"] for c in "RGB"], -1)
    assert old.max() > 0.01
    # Cycles itself moved a little between them: on the smooth sphere (per pixel) 5.3 is
    # within 1.4e-3 of 4.5 (99 % of the pixels within 4.7e-4, the median 7e-8); the flat
    # cube's colours render equal (docs/blender-notes.md)
    np.testing.assert_allclose(image, old, rtol=2e-3, atol=1e-6)
    lit = old.max(axis=2) > 0
    assert np.median(np.abs(image[lit] - old[lit]) / old[lit].clip(1e-6)) < 1e-6

    sm.revert([cube, sphere])
    assert [s.material.name for s in cube.material_slots] == ["Mine"]
    assert [s.material.name for s in sphere.material_slots] == ["Skin"]
    assert not gn.our_modifiers(cube)
