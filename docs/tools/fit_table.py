"""Remake the table of docs/fitting.md: every material of a mesh in the bundled samples,
every model, the starting rule's error and the fit's (relative RMSE over the direction
set), the time each fit takes (the Cycles measurement, once per material, apart), and the
comparison sheet's RMSE over its pixels (lookdev.blend, per pixel) with the rule and with
the fit.

    .venv-bpy5.3/bin/python docs/tools/fit_table.py [--samples 32] > table.md
"""

import argparse
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO))

import bpy  # noqa: E402

from addon.blender.batch import compare as bc  # noqa: E402
from addon.blender.batch import fitting as bfit  # noqa: E402
from addon.core import models  # noqa: E402
from addon.core.console import captured_output  # noqa: E402


def quiet(message):
    pass


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--samples", type=int, default=32,
                        help="Cycles samples of the comparison sheet's reference")
    args = parser.parse_args()
    registry = models.registry()
    ids = [m.id for m in registry]
    rows = []
    for path in sorted((REPO / "sample_blends").glob("*.blend")):
        with captured_output():  # Blender's "Read blend:" line
            bpy.ops.wm.open_mainfile(filepath=str(path))
        used = {}
        for obj in bpy.data.objects:
            if obj.type == "MESH":
                for slot in obj.material_slots:
                    if slot.material is not None and bfit.principled_of(slot.material):
                        used.setdefault(slot.material.name, slot.material)
        for material in used.values():
            start = time.perf_counter()
            bfit.measure(material)
            measured = time.perf_counter() - start
            for model_id in ids:
                start = time.perf_counter()
                result = bfit.fit_material(material, model_id)
                rows.append((path.name, material.name, model_id, result.error_before,
                             result.error_after, time.perf_counter() - start, result.matched,
                             measured))
    print("| file | material | model | rule | fit | fit (s) | within 10 % | measuring (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for file, material, model_id, before, after, seconds, matched, measured in rows:
        print(f"| {file} | {material} | {model_id} | {before:.1%} | {after:.1%} | "
              f"{seconds:.2f} | {'yes' if matched else 'no'} | {measured:.2f} |")
    # The comparison sheet's pixels: lookdev.blend, per pixel, rule against fit.
    with captured_output():
        bpy.ops.wm.open_mainfile(filepath=str(REPO / "sample_blends" / "lookdev.blend"))
    scene = bpy.context.scene
    sheets = {}
    with tempfile.TemporaryDirectory() as folder:
        for fit in (False, True):
            report = bc.compare(scene, bc.pick_objects(scene), ids, ["phong"],
                                Path(folder) / str(fit), samples=args.samples, fit=fit,
                                report=quiet)
            sheets[fit] = {c["model"]: c["rmse"] for c in report["cells"]}
    print()
    print(f"lookdev.blend comparison sheet, per pixel, reference Cycles {args.samples} spp "
          "(RMSE of linear radiance over the covered pixels):")
    print()
    print("| model | rule | fit |")
    print("|---|---|---|")
    for model_id in ids:
        print(f"| {model_id} | {sheets[False][model_id]:.4f} | {sheets[True][model_id]:.4f} |")


if __name__ == "__main__":
    main()
