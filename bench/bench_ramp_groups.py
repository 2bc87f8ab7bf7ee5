"""Benchmark: building a ramp look's node groups (Blender Internal's colour bands, issue 27).

    .venv-bpy5.3/bin/python bench/bench_ramp_groups.py [--repeat 1] [--backend shader gn]

For bands of 1, 5 (equal positions) and 32 stops on both ramps (the looks of
tests/blender/test_ramp_nodes.py), in a fresh file each time: the time to build the shader
groups (``nodes.ensure_group`` + ``ensure_result_group``, what a material of the look
needs) and the Geometry Nodes trees (``geometry_nodes.apply_to_object``, Gouraud, two
point lights), and the computing nodes of every group that build made (``nodes.node_count``;
total, and the largest tree). Run it from a checkout (it imports that checkout's addon):
``cd <tree> && python bench/bench_ramp_groups.py`` side by side for before and after.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import bpy  # noqa: E402
from addon.blender.backends import geometry_nodes as gn  # noqa: E402
from addon.blender.backends import nodes  # noqa: E402
from addon.core import bundled  # noqa: E402
from tests.blender.test_ramp_nodes import RAMPS_ON, _grid, _lights  # noqa: E402
from tests.core.test_ramps import BANDS  # noqa: E402

SIZES = {1: "one stop", 5: "equal positions", 32: "32 stops"}


def look(stops: int) -> dict:
    band = [[p, list(rgba)] for p, rgba in BANDS[SIZES[stops]]]
    return {**RAMPS_ON, "diffuse_ramp": band, "specular_ramp": band}


def _fresh():
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    return set(bpy.data.node_groups)


def _made(before) -> dict:
    counts = {g.name: nodes.node_count(g) for g in bpy.data.node_groups if g not in before}
    return {"groups": len(counts), "nodes": sum(counts.values()),
            "largest": max(counts.values(), default=0)}


def shader(model, resolved):
    before = _fresh()
    started = time.perf_counter()
    nodes.ensure_group(model, resolved)
    nodes.ensure_result_group(model, resolved)
    return time.perf_counter() - started, _made(before)


def geometry_nodes(model, resolved):
    _fresh()
    sphere = _grid(1, 1)[0]
    _lights()
    scene = bpy.context.scene
    before = set(bpy.data.node_groups)
    lights = [o for o in scene.objects if o.type == "LIGHT"]
    started = time.perf_counter()
    gn.apply_to_object(sphere, model, "gouraud", resolved, lights, scene, shadows=False)
    return time.perf_counter() - started, _made(before)


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--backend", nargs="+", default=["shader", "gn"])
    parser.add_argument("--stops", type=int, nargs="+", default=list(SIZES))
    args = parser.parse_args(argv)
    model = bundled(colorbands=True)["blender_internal"]
    print(f"Blender {bpy.app.version_string}, {REPO}")
    print("| backend | stops | build s (median) | groups made | computing nodes | largest tree |")
    print("|---|---:|---:|---:|---:|---:|")
    for backend in args.backend:
        build = shader if backend == "shader" else geometry_nodes
        for stops in args.stops:
            resolved = model.resolve(look(stops))
            runs = [build(model, resolved) for _ in range(args.repeat)]
            seconds = statistics.median(t for t, _ in runs)
            made = runs[-1][1]
            print(f"| {backend} | {stops} | {seconds:.2f} | {made['groups']} | {made['nodes']} "
                  f"| {made['largest']} |", flush=True)


if __name__ == "__main__":
    main(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:])
