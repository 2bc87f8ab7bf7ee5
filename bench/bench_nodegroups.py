"""Benchmark of the model node groups: node count, Cycles render time next to a Principled
BSDF on the same scene, and EEVEE shader compile time.

    .venv-bpy5.3/bin/python bench/bench_nodegroups.py [--no-eevee] [--size 128] [--samples 16]

The scene is the test scene of tests/blender/test_nodes.py (a smooth sphere on a
plane, orthographic camera) under a point light and a sun. Cycles: CPU, denoising off, the
median of 3 renders after a warm-up render. EEVEE: Mesa's shader cache is disabled
(MESA_SHADER_CACHE_DISABLE, set before bpy loads), the engine's own shaders are compiled by a
warm-up render of the Principled material, then per model: compile time = first render
minus the faster of two more renders of the same frame (so below about 1 s it is within the
noise of a llvmpipe render). Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MESA_SHADER_CACHE_DISABLE", "true")

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import bpy  # noqa: E402
from addon.blender.backends import applying  # noqa: E402
from addon.blender.backends import materials, nodes  # noqa: E402
from addon.core import bundled  # noqa: E402

_spec = importlib.util.spec_from_file_location(
    "sm_harness", REPO / "tests" / "blender" / "test_nodes.py")
harness = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(harness)


def _render_seconds(path) -> float:
    scene = bpy.context.scene
    scene.render.filepath = str(path)
    started = time.perf_counter()
    bpy.ops.render.render(write_still=True)
    return time.perf_counter() - started


def _principled(objects):
    material = bpy.data.materials.new("principled")
    material.use_nodes = True
    for obj in objects:
        obj.data.materials.clear()
        obj.data.materials.append(material)


def _scene(size, samples):
    objects = harness.build_scene(size)
    harness.rig("MIXED")
    scene = bpy.context.scene
    scene.cycles.samples = samples
    scene.cycles.max_bounces = 4
    scene.render.image_settings.exr_codec = "ZIP"
    return objects


def cycles_times(objects, tmp, repeats=3):
    _render_seconds(tmp / "warm.exr")
    return statistics.median(_render_seconds(tmp / f"r{i}.exr") for i in range(repeats))


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--no-eevee", action="store_true")
    args = parser.parse_args(argv)
    tmp = Path(tempfile.mkdtemp())
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    objects = _scene(args.size, args.samples)
    _principled(objects)
    base = cycles_times(objects, tmp)
    rows = []
    for model in bundled():
        applying.apply(objects, model.id)
        seconds = cycles_times(objects, tmp)
        group = nodes.ensure_group(model)
        material = objects[0].material_slots[0].material
        rows.append({"model": model.name, "group_nodes": nodes.node_count(group),
                     "material_nodes": len(material.node_tree.nodes), "cycles": seconds,
                     "ratio": seconds / base})
    if not args.no_eevee:
        scene = bpy.context.scene
        scene.render.engine = harness.eevee_engine_id()
        scene.eevee.taa_render_samples = 1
        _principled(objects)
        warm = _render_seconds(tmp / "eevee-warm.exr")
        again = _render_seconds(tmp / "eevee-warm2.exr")
        eevee_base = warm - again
        for row, model in zip(rows, bundled()):
            applying.apply(objects, model.id)
            first = _render_seconds(tmp / f"eevee-{model.id}-1.exr")
            again = min(_render_seconds(tmp / f"eevee-{model.id}-{i}.exr") for i in (2, 3))
            row["eevee_compile"] = max(first - again, 0.0)
        print(f"EEVEE: first render with the Principled material {warm:.1f} s "
              f"(engine shaders + Principled; {eevee_base:.1f} s over a second render)")
    print(f"Blender {bpy.app.version_string}; {args.size}x{args.size} px, Cycles CPU "
          f"{args.samples} samples, Principled BSDF: {base * 1000:.0f} ms")
    print()
    print("| model | nodes in group | nodes in material (2 lights) | Cycles ms | x Principled "
          "| EEVEE compile s |")
    print("|---|---:|---:|---:|---:|---:|")
    for row in rows:
        eevee = f"{row['eevee_compile']:.1f}" if "eevee_compile" in row else "-"
        print(f"| {row['model']} | {row['group_nodes']} | {row['material_nodes']} | "
              f"{row['cycles'] * 1000:.0f} | {row['ratio']:.2f} | {eevee} |")


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:])
