"""Benchmark the Geometry Nodes backend against the numpy pass and its floor, after a light moves.

    .venv-bpy5.3/bin/python bench/bench_geometry_nodes.py [--sizes 10000 100000 1000000]
        [--repeat 5] [--objects 2000] [--object-vertices 500]
        [--shadow-sizes 100000 1000000] [--occluder-triangles 50000] [--stages 1000000]
        [--json out.json]

Side by side in one run, for a smooth UV sphere of each size (the software pass benchmark's
mesh), Lambert with 1 point light and Blinn-Phong with 4, Gouraud:
  gn         move one light, then what a viewport redraw or a farm needs: the depsgraph
             update (the modifier recomputes sm_gouraud) plus reading the attribute back
             from the evaluated mesh into numpy (foreach_get), as the floor reads
  numpy      move one light, then ``software_pass.shade`` (cache off): the live handler's work
  floor      the numpy pass's floor: read positions and vertex normals, write the colours
             (buffers allocated once, ``bench_software_pass.floor_reused``); "fresh": the
             same into new buffers, as a pass allocates them (``floor_gouraud``)
  threads    process CPU time / wall time during the GN updates (Blender's own pool; 1.0
             means one core); the machine's cores are printed too
and a scene of --objects spheres of --object-vertices vertices each (Lambert, 1 light): one
depsgraph update after moving the light (every modifier recomputes) plus reading every
object's attribute back, against the numpy pass over all objects. These run with
shadows=False in both backends (the classic formula: what the tables measured before
shadows).
Shadows (--shadow-sizes): a flat grid of about that many vertices (Gouraud, Lambert, one
point light) under a UV sphere of --occluder-triangles triangles, shadows=True: move the
light, then the GN update and read-back against ``software_pass.shade`` (its light bins
are rebuilt for the moved light, as in live mode); also the GN update without shadows.
Stages (--stages N): where one update's time goes, at N vertices, Lambert 1 light and
Blinn-Phong 4 lights: the same modifier with its store fed by each stage in turn (a
constant colour: the update, the store and the read-back alone; the position; N; the sum
of the lights; the clamp; the whole colour with its bad-point check), then no modifier:
the light's move alone, and the mesh re-evaluated with a colour attribute read back.
Times are the minimum of --repeat runs (the machine is shared). Prints a table, then JSON.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import bpy  # noqa: E402

from addon import api  # noqa: E402
from addon.blender.backends import software_pass  # noqa: E402
from addon.blender.reading.sockets import socket_out  # noqa: E402

_spec = importlib.util.spec_from_file_location("bench_software_pass",
                                               Path(__file__).with_name("bench_software_pass.py"))
software_bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(software_bench)

CASES = (("lambert", 1), ("blinn_phong", 4))


CPU = {}  # label -> min process CPU seconds of the last timed() with that label


def timed(function, repeat, label=None):
    """(min wall seconds, CPU/wall over all runs) of ``function``; the min CPU seconds
    (all threads) go to CPU[label]. On a shared machine the CPU time is the steadier one:
    wall time counts the other processes' turns too."""
    walls, cpus, cpu, wall_total = [], [], 0.0, 0.0
    for _ in range(repeat):
        c, t = time.process_time(), time.perf_counter()
        function()
        wall = time.perf_counter() - t
        used = time.process_time() - c
        walls.append(wall)
        cpus.append(used)
        cpu += used
        wall_total += wall
    if label:
        CPU[label] = min(cpus)
    return min(walls), cpu / wall_total if wall_total else 0.0


def nudge(light):
    """Move the light a little, back and forth, so every run sees a real change."""
    light.location.x += 1e-3 if light.location.x < 4.0 else -1e-3


def evaluated_attribute(obj, buffer):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    obj.evaluated_get(depsgraph).data.attributes["sm_gouraud"].data.foreach_get("color",
                                                                                buffer)


def run_size(vertices, model, lights, repeat):
    software_bench.reset(lights)
    obj = software_bench.sphere(vertices)
    light = bpy.data.objects["light0"]
    view_layer = bpy.context.view_layer
    mesh = obj.data
    n = len(mesh.vertices)
    buffers = (np.empty(n * 3, np.float32), np.empty(n * 3, np.float32),
               np.ones(n * 4, np.float32),
               mesh.color_attributes.new("floor", "FLOAT_COLOR", "POINT"))
    floor, _ = timed(lambda: software_bench.floor_reused(mesh, buffers), repeat, "floor")
    fresh, _ = timed(lambda: software_bench.floor_gouraud(mesh), repeat, "fresh")

    def numpy_pass():
        nudge(light)
        report = software_pass.shade(obj, model, "gouraud", use_cache=False, shadows=False)
        assert report.ok and report.done, str(report)

    numpy_seconds, _ = timed(numpy_pass, repeat, "numpy")
    mesh.attributes.remove(mesh.attributes["sm_gouraud"])

    t = time.perf_counter()
    api.apply(obj, model, "gouraud", shadows=False)
    view_layer.update()
    build = time.perf_counter() - t
    colors = np.empty(n * 4, np.float32)

    def gn_update():
        nudge(light)
        view_layer.update()
        evaluated_attribute(obj, colors)

    gn_seconds, threads = timed(gn_update, repeat, "gn")
    return {**{f"{k}_cpu_ms": v * 1e3 for k, v in CPU.items()},"vertices": n, "model": model, "lights": lights, "floor_ms": floor * 1e3,
            "floor_fresh_ms": fresh * 1e3, "gn_over_fresh_floor": gn_seconds / fresh,
            "numpy_ms": numpy_seconds * 1e3, "gn_ms": gn_seconds * 1e3,
            "gn_over_floor": gn_seconds / floor, "numpy_over_floor": numpy_seconds / floor,
            "gn_threads": threads, "first_apply_s": build}


def run_objects(count, vertices, repeat):
    software_bench.reset(1)
    base = software_bench.sphere(vertices)
    objects = [base]
    for i in range(1, count):
        copy = base.copy()
        copy.data = base.data.copy()
        copy.location = ((i % 50) * 2.5, (i // 50) * 2.5, 0.0)
        bpy.context.scene.collection.objects.link(copy)
        objects.append(copy)
    light = bpy.data.objects["light0"]
    view_layer = bpy.context.view_layer
    view_layer.update()

    def numpy_pass():
        nudge(light)
        report = software_pass.shade(objects, "lambert", "gouraud", use_cache=False,
                                     shadows=False)
        assert report.ok and len(report.done) == count

    numpy_seconds, _ = timed(numpy_pass, max(1, repeat // 2))
    t = time.perf_counter()
    api.apply(objects, "lambert", "gouraud", shadows=False)
    view_layer.update()
    build = time.perf_counter() - t
    buffers = [np.empty(len(o.data.vertices) * 4, np.float32) for o in objects]

    def update_only():
        nudge(light)
        view_layer.update()

    def update_and_read():
        update_only()
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for obj, buffer in zip(objects, buffers):
            obj.evaluated_get(depsgraph).data.attributes["sm_gouraud"].data.foreach_get(
                "color", buffer)

    update_seconds, threads = timed(update_only, repeat)
    read_seconds, _ = timed(update_and_read, repeat)
    return {"objects": count, "vertices_each": len(base.data.vertices),
            "numpy_ms": numpy_seconds * 1e3, "gn_update_ms": update_seconds * 1e3,
            "gn_update_and_read_ms": read_seconds * 1e3, "gn_threads": threads,
            "first_apply_s": build}


def run_shadows(vertices, occluder_triangles, repeat):
    """The grid under a sphere, one point light, Lambert, Gouraud, shadows on (module doc)."""
    CPU.clear()  # (run_size's rows report every label CPU holds)
    software_bench.reset(1)
    light = bpy.data.objects["light0"]
    light.location = (0.3, 0.2, 3.0)
    side = max(2, int(round(np.sqrt(vertices))))
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=side, y_subdivisions=side, size=4.0)
    grid = bpy.context.object
    grid.data.shade_smooth()
    occluder = software_bench.sphere(occluder_triangles // 2)
    occluder.scale, occluder.location = (0.5, 0.5, 0.5), (0.0, 0.0, 1.0)
    view_layer = bpy.context.view_layer
    view_layer.update()
    n = len(grid.data.vertices)
    triangles = sum(len(p.vertices) - 2 for p in occluder.data.polygons)

    def numpy_pass():
        nudge(light)
        report = software_pass.shade(grid, "lambert", "gouraud", use_cache=False,
                                     shadows=True)
        assert report.ok and report.done, str(report)

    numpy_seconds, _ = timed(numpy_pass, repeat, "numpy shadows")
    numpy_colors = np.empty(n * 4, np.float32)
    grid.data.attributes["sm_gouraud"].data.foreach_get("color", numpy_colors)
    grid.data.attributes.remove(grid.data.attributes["sm_gouraud"])
    colors = np.empty(n * 4, np.float32)

    def gn_update():
        nudge(light)
        view_layer.update()
        evaluated_attribute(grid, colors)

    results = {}
    for shadows in (False, True):
        t = time.perf_counter()
        api.apply(grid, "lambert", "gouraud", shadows=shadows)
        view_layer.update()
        results[f"first_apply_s{'_shadows' if shadows else ''}"] = time.perf_counter() - t
        seconds, threads = timed(gn_update, repeat, f"gn{' shadows' if shadows else ''}")
        results[f"gn{'_shadows' if shadows else ''}_ms"] = seconds * 1e3
        results[f"gn{'_shadows' if shadows else ''}_threads"] = threads
    # the same light position in both: the last GN run against one more numpy pass
    numpy_pass()
    grid.data.attributes["sm_gouraud"].data.foreach_get("color", numpy_colors)
    evaluated_attribute(grid, colors)
    shadowed = float(np.mean(numpy_colors.reshape(-1, 4)[:, 0] == 0))
    agree = float(np.max(np.abs(colors - numpy_colors)))
    cpu = dict(CPU)
    CPU.clear()
    return {"vertices": n, "occluder_triangles": triangles, "numpy_shadows_ms":
            numpy_seconds * 1e3, **results,
            **{f"{k.replace(' ', '_')}_cpu_ms": cpu[k] * 1e3
               for k in ("numpy shadows", "gn", "gn shadows")},
            "black_fraction": shadowed, "max_abs_difference": agree}


def run_stages(vertices, model, lights, repeat):
    """{stage: (wall ms, CPU ms)}: the store fed by each stage of the tree (module doc)."""
    software_bench.reset(lights)
    obj = software_bench.sphere(vertices)
    light = bpy.data.objects["light0"]
    view_layer = bpy.context.view_layer
    api.apply(obj, model, "gouraud", shadows=False)
    view_layer.update()
    tree = obj.modifiers[-1].node_group
    store = next(n for n in tree.nodes if n.bl_idname == "GeometryNodeStoreNamedAttribute")
    value = next(s for s in store.inputs if s.name == "Value" and s.enabled)
    whole = value.links[0].from_socket
    by_label = {n.label: n for n in tree.nodes if n.label}
    shared = next(n for n in tree.nodes if n.bl_idname == "GeometryNodeGroup"
                  and n.label.endswith(": shared"))
    adds = [n for n in tree.nodes if n.label.startswith("+ ")]
    stages = {"constant colour": None,
              "position": socket_out(by_label["P"], "Output"),
              "N (rigid: the normal)": socket_out(by_label["N"], "Output") if "N" in by_label
              else shared.outputs["N"],
              "ambient + the lights": socket_out(max(adds, key=lambda n: n.location.y * -1),
                                                 "Vector"),
              "max(colour, 0)": socket_out(by_label["max(colour, 0)"], "Vector"),
              "whole (bad points black)": whole}
    colors = np.empty(len(obj.data.vertices) * 4, np.float32)

    def gn_update():
        nudge(light)
        view_layer.update()
        evaluated_attribute(obj, colors)

    found = {}
    for name, socket in stages.items():
        for link in list(value.links):
            tree.links.remove(link)
        if socket is None:
            value.default_value = (0.5, 0.5, 0.5, 1.0)
        else:
            tree.links.new(socket, value)
        gn_update()
        seconds, _ = timed(gn_update, repeat, "stage")
        found[name] = (seconds * 1e3, CPU.pop("stage") * 1e3)
    # no modifier: the light's move alone, then the mesh re-evaluated (tagged) and a colour
    # attribute of the same size read back: what any modifier's update costs at least
    obj.modifiers.remove(obj.modifiers[-1])
    obj.data.color_attributes.new("sm_gouraud", "FLOAT_COLOR", "POINT")
    for name, tag in (("no modifier, light moved", False),
                      ("no modifier, mesh re-evaluated", True)):
        def update():
            nudge(light)
            if tag:
                obj.update_tag()
            view_layer.update()
            if tag:
                evaluated_attribute(obj, colors)

        update()
        seconds, _ = timed(update, repeat, "stage")
        found[name] = (seconds * 1e3, CPU.pop("stage") * 1e3)
    return found


def shadow_table(rows):
    lines = [f"{'vertices':>9} {'occluder tris':>13} {'numpy ms (CPU)':>16} "
             f"{'GN ms (CPU)':>16} {'GN no shadows ms':>16} {'GN threads':>10} "
             f"{'black':>6} {'max |diff|':>10}"]
    for r in rows:
        lines.append(f"{r['vertices']:>9} {r['occluder_triangles']:>13} "
                     f"{r['numpy_shadows_ms']:>8.1f} ({r['numpy_shadows_cpu_ms']:>6.1f}) "
                     f"{r['gn_shadows_ms']:>8.1f} ({r['gn_shadows_cpu_ms']:>6.1f}) "
                     f"{r['gn_ms']:>16.1f} {r['gn_shadows_threads']:>10.2f} "
                     f"{r['black_fraction']:>6.2f} {r['max_abs_difference']:>10.2g}")
    return "\n".join(lines)


def table(rows, scene_row):
    lines = [f"{'vertices':>9} {'model':<12} {'lights':>6} {'floor ms':>9} {'fresh ms':>9} "
             f"{'numpy ms':>9} "
             f"{'GN ms':>8} {'GN/floor':>8} {'numpy/floor':>11} {'GN threads':>10} "
             f"{'apply s':>7}"]
    for r in rows:
        lines.append(f"{r['vertices']:>9} {r['model']:<12} {r['lights']:>6} "
                     f"{r['floor_ms']:>9.2f} {r['floor_fresh_ms']:>9.2f} "
                     f"{r['numpy_ms']:>9.2f} {r['gn_ms']:>8.2f} "
                     f"{r['gn_over_floor']:>8.2f} {r['numpy_over_floor']:>11.2f} "
                     f"{r['gn_threads']:>10.2f} {r['first_apply_s']:>7.2f}")
    lines.append("CPU ms (all threads; steadier on a shared machine):")
    for r in rows:
        lines.append(f"{r['vertices']:>9} {r['model']:<12} {r['lights']:>6} "
                     f"{r['floor_cpu_ms']:>9.2f} {r['fresh_cpu_ms']:>9.2f} "
                     f"{r['numpy_cpu_ms']:>9.2f} {r['gn_cpu_ms']:>8.2f} "
                     f"{r['gn_cpu_ms'] / r['fresh_cpu_ms']:>8.2f} "
                     f"{r['numpy_cpu_ms'] / r['fresh_cpu_ms']:>11.2f}  (ratios to fresh)")
    if scene_row:
        s = scene_row
        lines.append(f"{s['objects']} objects x {s['vertices_each']} vertices, Lambert 1 light: "
                     f"numpy pass {s['numpy_ms']:.1f} ms; GN update {s['gn_update_ms']:.1f} ms, "
                     f"update + read back {s['gn_update_and_read_ms']:.1f} ms "
                     f"(threads {s['gn_threads']:.2f}); apply {s['first_apply_s']:.1f} s")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="*", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--objects", type=int, default=2000, help="0 skips the scene")
    parser.add_argument("--object-vertices", type=int, default=500)
    parser.add_argument("--shadow-sizes", type=int, nargs="*", default=[100_000, 1_000_000])
    parser.add_argument("--occluder-triangles", type=int, default=50_000)
    parser.add_argument("--stages", type=int, default=0, metavar="N",
                        help="where the time goes at N vertices (0: skip)")
    parser.add_argument("--json", help="also write the JSON here")
    args = parser.parse_args(argv)
    stages = {f"{model} {lights}": run_stages(args.stages, model, lights, args.repeat)
              for model, lights in CASES} if args.stages else {}
    shadow_rows = [run_shadows(size, args.occluder_triangles, args.repeat)
                   for size in args.shadow_sizes]
    rows = [run_size(size, model, lights, args.repeat)
            for size in args.sizes for model, lights in CASES]
    scene_row = run_objects(args.objects, args.object_vertices, args.repeat) \
        if args.objects else None
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"Blender {bpy.app.version_string}, Python {platform.python_version()}, "
          f"{cores} cores, render threads {bpy.context.scene.render.threads}")
    print(table(rows, scene_row))
    if shadow_rows:
        print("Shadows: a grid under a sphere, Lambert, 1 point light moved, Gouraud:")
        print(shadow_table(shadow_rows))
    for case, found in stages.items():
        print(f"Stages, {case} light(s), {args.stages} vertices: the store fed by each "
              "(wall ms, CPU ms):")
        for name, (wall, cpu) in found.items():
            print(f"  {name:<31} {wall:8.2f} {cpu:8.2f}")
    result = {"blender": bpy.app.version_string, "cores": cores, "rows": rows,
              "scene": scene_row, "shadows": shadow_rows, "stages": stages}
    print(json.dumps(result))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
