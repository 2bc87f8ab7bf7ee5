"""Benchmark the software pass inside Blender against the floor, a Python loop and Cycles.

    .venv-bpy5.3/bin/python bench/bench_software_pass.py [--sizes 10000 100000 1000000]
        [--repeat 5] [--bake-max 1000000] [--json out.json]
        [--scenes 1x1000000 100x10000 2000x500 1x10000] [--only-scenes]

Scenes of many objects (--scenes COUNTxVERTICES, each object its own smooth UV sphere,
moved and rotated; Lambert with 1 point light, Blinn-Phong with 4), all measured
interleaved, minimum of --repeat rounds, side by side in one run:
  floor      the floor that writes the attribute for the same objects after the same
             depsgraph update: view_layer.update(), then per object read positions and
             vertex normals and write sm_gouraud (fresh RGBA buffer), then the
             view_layer.update() that flushes the writes, as the pass does
  b2b        the back-to-back recompute floor: the same reads and write into buffers and
             an attribute that already exist, no depsgraph update
  pass       shade() with the cache off; pass / floor and pass / b2b
  threads    the same with shade(threads=2); pass / threads
  moved      one light moved a little, then shade() with the cache on: every object is
             shaded again (live mode's case; the lights' placement is a run-time uniform
             of the compiled program, so nothing compiles again)
  changed    shade() with the cache on and new parameters every call (a dragged slider, a
             fit: the diffuse colour, and Blinn-Phong's shininess, fractional), changed /
             floor beside pass / floor (the parameters unchanged)
  cached     shade() of the unchanged objects; pass / cached
and a stage profile of the last round's pass and changed pass (ms summed over the objects:
read, transform, compile, formula, store and checks, write, and Blender's evaluate,
depsgraph and sync), and the operations per point of every bundled model (1 and 4 point
lights, unit normals).

--memory N: resident memory (RSS) of N shade() calls of one 8k-vertex sphere, Blinn-Phong
Gouraud, 4 point lights casting shadows (the scene's default), each call with a new
shininess and diffuse colour, after 100, then every N/4 calls.

Single meshes (--sizes):

For each mesh size (a smooth UV sphere), side by side in one run:
  floor      reading positions and normals and writing the colors, nothing computed
             (gouraud: positions + vertex normals -> POINT colors; flat: positions, corner
             verts, face offsets, face normals -> CORNER colors)
  pass       api shade() with the cache off, for Lambert (1 light) and Blinn-Phong
             (4 lights), flat and Gouraud; the ratio pass / floor
  cached     shade() again on the unchanged object; the ratio full / cached
  python     a plain per-vertex Python loop of Lambert's formula (smallest mesh only)
  bake       Cycles baking DIFFUSE direct (no color pass) to VERTEX_COLORS, its time,
             the ratio bake / pass, and the agreement with Lambert (albedo 1) on vertices
             with n.l > 0.2
  memory     peak extra memory of one Blinn-Phong Gouraud pass (tracemalloc: numpy and
             Python allocations; Blender's own attribute storage is not traced)
Times are the minimum of --repeat runs (the machine is shared and noisy). Prints a table
and then one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import bpy  # noqa: E402

from addon.blender.reading import mesh_io, versions
from addon.blender.backends import software_pass  # noqa: E402
from addon.core.primitives import uv_sphere  # noqa: E402
from tests.blender.bake_util import configure_direct_bake  # noqa: E402

LIGHT_POSITIONS = [(4.0, 1.0, 6.0), (-4.0, 3.0, 2.0), (1.0, -5.0, 3.0), (0.0, 4.0, -4.0)]
#: The pass's speed is measured without shadow rays (the scene's lights cast by default
#: since shadows landed; bench/bench_raycast.py measures the rays): the issue's targets are
#: the classic pass against its floor.
SHADOWS = False


def best(function, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        function()
        times.append(time.perf_counter() - t)
    return min(times)


def reset(lights: int):
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    scene = bpy.context.scene
    scene.world = None
    for obj in [o for o in bpy.data.objects if o.type in ("MESH", "LIGHT")]:
        bpy.data.objects.remove(obj)
    for k in range(lights):
        data = bpy.data.lights.new(f"light{k}", "POINT")
        data.energy = 1000.0
        data.shadow_soft_size = 0.0
        obj = bpy.data.objects.new(data.name, data)
        scene.collection.objects.link(obj)
        obj.location = LIGHT_POSITIONS[k]


def sphere(vertices: int):
    """A smooth UV sphere (quads, triangle fans at the poles) built in bulk: Blender's
    primitive operator extrudes ring by ring and takes minutes at 1M vertices."""
    rings = max(3, int(round(math.sqrt(vertices / 2))))
    segments = max(3, int(round(vertices / rings)))
    positions, corner_verts, face_offsets, _ = uv_sphere(segments, rings)
    mesh = bpy.data.meshes.new("sphere")
    mesh.vertices.add(len(positions))
    mesh.loops.add(len(corner_verts))
    mesh.polygons.add(len(face_offsets) - 1)
    mesh.attributes["position"].data.foreach_set("vector", positions.ravel())
    mesh.attributes[".corner_vert"].data.foreach_set("value", corner_verts)
    mesh.polygons.foreach_set("loop_start", face_offsets[:-1])
    mesh.update(calc_edges=True)
    mesh.validate()
    mesh.shade_smooth()
    obj = bpy.data.objects.new("sphere", mesh)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def floor_gouraud(mesh):
    """Read positions and vertex normals, write one RGBA color per vertex: fresh buffers,
    as a pass allocates them (the colors are left as allocated, only alpha is set)."""
    positions = mesh_io.read_positions(mesh)
    normals = mesh_io.read_vertex_normals(mesh)
    colors = np.empty((len(positions), 4), np.float32)
    colors[:, 3] = 1
    mesh_io.write_color_attribute(mesh, "floor", "POINT", colors)
    return positions, normals


def floor_reused(mesh, buffers):
    """The same round trip into buffers allocated once (the least it can cost)."""
    positions, normals, colors, attribute = buffers
    mesh.attributes["position"].data.foreach_get("vector", positions)
    mesh.vertex_normals.foreach_get("vector", normals)
    attribute.data.foreach_set("color", colors)


def floor_flat(mesh):
    """Read what flat shading needs (positions, corner verts, face offsets, face normals)
    and write one RGBA color per corner."""
    positions = mesh_io.read_positions(mesh)
    corner_verts = mesh_io.read_corner_verts(mesh)
    offsets = mesh_io.read_face_offsets(mesh)
    normals = mesh_io.read_face_normals(mesh)
    colors = np.empty((len(corner_verts), 4), np.float32)
    colors[:, 3] = 1
    mesh_io.write_color_attribute(mesh, "floor_flat", "CORNER", colors)
    return positions, offsets, normals


def python_lambert(positions, normals, light, albedo=0.8, power=1000.0):
    """Lambert's formula one vertex at a time in plain Python (the seed's approach)."""
    intensity = power / (4 * math.pi)
    kd = albedo / math.pi
    lx, ly, lz = light
    out = []
    for (px, py, pz), (nx, ny, nz) in zip(positions, normals):
        dx, dy, dz = lx - px, ly - py, lz - pz
        r2 = dx * dx + dy * dy + dz * dz
        r = math.sqrt(r2)
        nl = (nx * dx + ny * dy + nz * dz) / (r * math.sqrt(nx * nx + ny * ny + nz * nz))
        value = kd * intensity / r2 * max(nl, 0.0)
        out.append((value, value, value))
    return out


def read_colors(mesh, name):
    attribute = mesh.attributes[name]
    out = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", out)
    return out.reshape(-1, 4)[:, :3]


def bake_agreement(obj, light_obj):
    """(seconds, max relative, median relative, lit vertices) of a Cycles bake vs Lambert."""
    scene = bpy.context.scene
    configure_direct_bake(scene)
    if not obj.data.materials:
        material = bpy.data.materials.new("bake")
        if not versions.has("nodes_always"):
            material.use_nodes = True
        obj.data.materials.append(material)
    target = obj.data.color_attributes.new("cycles_bake", "FLOAT_COLOR", "POINT")
    obj.data.color_attributes.active_color = target
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    t = time.perf_counter()
    bpy.ops.object.bake(type="DIFFUSE")
    seconds = time.perf_counter() - t
    baked = read_colors(obj.data, "cycles_bake")
    software_pass.shade(obj, "lambert", "gouraud", params={"diffuse": (1.0, 1.0, 1.0)},
                        use_cache=False, shadows=SHADOWS)
    ours = read_colors(obj.data, "sm_gouraud")
    positions = mesh_io.read_positions(obj.data)
    normals = mesh_io.read_vertex_normals(obj.data)
    to_light = np.asarray(light_obj.location, np.float32) - positions
    to_light /= np.linalg.norm(to_light, axis=1, keepdims=True)
    lit = np.einsum("ij,ij->i", normals, to_light) > 0.2
    relative = np.abs(baked[lit, 0] - ours[lit, 0]) / ours[lit, 0]
    return seconds, float(relative.max()), float(np.median(relative)), int(lit.sum())


def sources(mesh, repeat):
    """Milliseconds per array source on this mesh (mesh_io's choices and the slow paths)."""
    v, c, f = len(mesh.vertices), len(mesh.loops), len(mesh.polygons)
    vec, cor, fac = np.empty(v * 3, np.float32), np.empty(c, np.int32), np.empty(f, np.int32)
    cases = {
        "positions attributes['position']": lambda: mesh_io.read_positions(mesh),
        "positions vertices.co (slow)": lambda: mesh.vertices.foreach_get("co", vec),
        "vertex_normals": lambda: mesh_io.read_vertex_normals(mesh),
        "vertices.normal (slow)": lambda: mesh.vertices.foreach_get("normal", vec),
        "corner_normals": lambda: mesh_io.read_corner_normals(mesh),
        "polygon_normals": lambda: mesh_io.read_face_normals(mesh),
        "corner verts attributes['.corner_vert']": lambda: mesh_io.read_corner_verts(mesh),
        "loops.vertex_index (slow)": lambda: mesh.loops.foreach_get("vertex_index", cor),
        "face offsets via loop_triangle_polygons": lambda: mesh_io.read_face_offsets(mesh),
        "polygons.loop_start (slow)": lambda: mesh.polygons.foreach_get("loop_start", fac),
        "loop_triangles.vertices (slow)": lambda: mesh.loop_triangles.foreach_get(
            "vertices", np.empty(len(mesh.loop_triangles) * 3, np.int32)),
    }
    return {name: round(best(function, repeat) * 1e3, 3) for name, function in cases.items()}


def run_size(vertices, args):
    row = {"target_vertices": vertices}
    for model, lights in (("lambert", 1), ("blinn_phong", 4)):
        reset(lights)
        obj = sphere(vertices)
        mesh = obj.data
        row.update(vertices=len(mesh.vertices), corners=len(mesh.loops), faces=len(mesh.polygons))
        if model == "lambert" and vertices == max(args.sizes):
            row["sources_ms"] = sources(mesh, args.repeat)
        if model == "lambert":
            row["floor_gouraud"] = best(lambda: floor_gouraud(mesh), args.repeat)
            buffers = (np.empty(len(mesh.vertices) * 3, np.float32),
                       np.empty(len(mesh.vertices) * 3, np.float32),
                       np.ones(len(mesh.vertices) * 4, np.float32), mesh.attributes["floor"])
            row["floor_gouraud_reused"] = best(lambda: floor_reused(mesh, buffers), args.repeat)
            row["floor_flat"] = best(lambda: floor_flat(mesh), args.repeat)
        for frequency in ("gouraud", "flat"):
            name = f"{model}_{frequency}"
            # the first call compiles the program (kept for the rest): timed apart, so the
            # compile is reported on its own and the best is the pass alone
            t = time.perf_counter()
            software_pass.shade(obj, model, frequency, use_cache=False, shadows=SHADOWS)
            first = time.perf_counter() - t
            reports = []
            row[name] = best(lambda: reports.append(software_pass.shade(
                obj, model, frequency, use_cache=False, shadows=SHADOWS)), args.repeat)
            row[f"{name}_compile"] = max(first - row[name], 0.0)
            entry = reports[-1].objects[0]
            row[f"{name}_steps"] = {k: round(v * 1e3, 3) for k, v in
                                    {**reports[-1].timings, **entry.timings}.items()}
            row[f"{name}_operations"] = entry.operations
            floor = row["floor_gouraud" if frequency == "gouraud" else "floor_flat"]
            row[f"{name}_ratio"] = row[name] / floor
            if frequency == "gouraud":
                row[f"{name}_ratio_reused"] = row[name] / row["floor_gouraud_reused"]
            software_pass.shade(obj, model, frequency, shadows=SHADOWS)  # fills the cache
            row[f"{name}_cached"] = best(lambda: software_pass.shade(obj, model, frequency,
                                                                     shadows=SHADOWS),
                                         args.repeat)
            row[f"{name}_cache_speedup"] = row[name] / row[f"{name}_cached"]
        if model == "blinn_phong":
            tracemalloc.start()
            software_pass.shade(obj, model, "gouraud", use_cache=False, shadows=SHADOWS)
            row["peak_extra_mib"] = tracemalloc.get_traced_memory()[1] / 2 ** 20
            tracemalloc.stop()
        if model == "lambert":
            if vertices == min(args.sizes):
                positions = mesh_io.read_positions(mesh).tolist()
                normals = mesh_io.read_vertex_normals(mesh).tolist()
                t = time.perf_counter()
                python_lambert(positions, normals, LIGHT_POSITIONS[0])
                row["python_loop"] = time.perf_counter() - t
                row["python_loop_per_vertex_us"] = row["python_loop"] / len(positions) * 1e6
                row["pass_per_vertex_us"] = row["lambert_gouraud"] / len(positions) * 1e6
                row["python_loop_vs_pass"] = row["python_loop"] / row["lambert_gouraud"]
            if vertices <= args.bake_max:
                light_obj = next(o for o in bpy.data.objects if o.type == "LIGHT")
                seconds, worst, median, lit = bake_agreement(obj, light_obj)
                row.update(bake=seconds, bake_max_relative=worst, bake_median_relative=median,
                           bake_lit_vertices=lit, bake_vs_pass=seconds / row["lambert_gouraud"])
    return row


def table(rows):
    ms = lambda s: f"{s * 1e3:9.2f}"  # noqa: E731
    lines = []
    header = ["vertices", "floor G", "reused", "floor F", "Lam G", "xfloor", "Lam F", "xfloor",
              "BP4 G", "xfloor", "BP4 F", "xfloor", "cached", "xfaster", "bake", "xpass",
              "bake err", "peak MiB"]
    lines.append(" | ".join(f"{h:>9}" for h in header))
    for r in rows:
        cells = [f"{r['vertices']:9d}", ms(r["floor_gouraud"]), ms(r["floor_gouraud_reused"]),
                 ms(r["floor_flat"]),
                 ms(r["lambert_gouraud"]), f"{r['lambert_gouraud_ratio']:9.1f}",
                 ms(r["lambert_flat"]), f"{r['lambert_flat_ratio']:9.1f}",
                 ms(r["blinn_phong_gouraud"]), f"{r['blinn_phong_gouraud_ratio']:9.1f}",
                 ms(r["blinn_phong_flat"]), f"{r['blinn_phong_flat_ratio']:9.1f}",
                 ms(r["lambert_gouraud_cached"]), f"{r['lambert_gouraud_cache_speedup']:9.0f}",
                 ms(r["bake"]) if "bake" in r else f"{'-':>9}",
                 f"{r['bake_vs_pass']:9.0f}" if "bake" in r else f"{'-':>9}",
                 f"{r['bake_max_relative']:9.1e}" if "bake" in r else f"{'-':>9}",
                 f"{r.get('peak_extra_mib', 0):9.1f}"]
        lines.append(" | ".join(cells))
    lines.append("(times in ms, minimum of the runs; G = Gouraud, F = flat, BP4 = Blinn-Phong "
                 "with 4 lights; xfloor = pass / floor (fresh buffers; 'reused' is the Gouraud "
                 "floor into buffers allocated once); cached = Lambert G re-shade of the "
                 "unchanged object, xfaster = full / cached; bake err = largest relative "
                 "difference on lit vertices)")
    for r in rows:
        compiles = ", ".join(f"{k[:-len('_compile')]} {v * 1e3:.1f}" for k, v in r.items()
                             if k.endswith("_compile"))
        lines.append(f"compile (first call - best), {r['vertices']} vertices, ms: {compiles}")
    for r in rows:
        if "python_loop" in r:
            lines.append(f"python loop, {r['vertices']} vertices: {r['python_loop'] * 1e3:.1f} ms "
                         f"= {r['python_loop_per_vertex_us']:.2f} us/vertex; the pass: "
                         f"{r['pass_per_vertex_us']:.3f} us/vertex "
                         f"({r['python_loop_vs_pass']:.0f}x faster)")
        if "sources_ms" in r:
            lines.append(f"array sources on {r['vertices']} vertices ({r['corners']} corners, "
                         f"{r['faces']} faces), ms:")
            lines += [f"  {name:42s} {ms:9.3f}" for name, ms in r["sources_ms"].items()]
    return "\n".join(lines)


def scene_objects(count, vertices, rng):
    """``count`` objects, each with its own copy of one smooth UV sphere mesh, on a grid,
    rotated at random (rotations keep Blender's unit normals unit, as in most scenes)."""
    first = sphere(vertices)
    objects = [first]
    side = int(math.ceil(count ** (1 / 3)))
    for i in range(1, count):
        obj = bpy.data.objects.new(f"sphere{i}", first.data.copy())
        bpy.context.scene.collection.objects.link(obj)
        objects.append(obj)
    for i, obj in enumerate(objects):
        obj.location = (3.0 * (i % side), 3.0 * (i // side % side), 3.0 * (i // side ** 2))
        obj.rotation_euler = tuple(rng.uniform(0, 2 * math.pi, 3))
    bpy.context.view_layer.update()
    return objects


def floor_scene(objects):
    """The floor that writes the attribute for the same objects after the same depsgraph
    update (see the module docstring)."""
    view_layer = bpy.context.view_layer
    view_layer.update()
    for obj in objects:
        mesh = obj.data
        mesh_io.read_positions(mesh)
        mesh_io.read_vertex_normals(mesh)
        colors = np.empty((len(mesh.vertices), 4), np.float32)
        colors[:, 3] = 1
        mesh_io.write_color_attribute(mesh, "sm_gouraud", "POINT", colors)
    view_layer.update()


#: The parameters a dragged slider gives on call i (a new value every call; Blinn-Phong's
#: shininess fractional, as a slider's values are)
def changed_params(model: str, i: int) -> dict:
    diffuse = (0.5, 0.4 + 1e-5 * i, 0.3)
    if model == "blinn_phong":
        return {"diffuse": diffuse, "shininess": 20.0 + 0.0071 * i + 0.0031}
    return {"diffuse": diffuse}


STAGES = ("read", "transform", "compile", "formula", "store", "write", "evaluate",
          "depsgraph", "sync")


def stage_profile(reports) -> dict:
    """ms per stage (see STAGES) of a pass, summed over its objects, the median over the
    rounds' reports."""
    rounds = []
    for report in reports:
        steps = dict(report.timings)
        for entry in report.objects:
            for key, value in entry.timings.items():
                steps[key] = steps.get(key, 0.0) + value
        rounds.append(steps)
    return {k: round(float(np.median([steps.get(k, 0.0) for steps in rounds])) * 1e3, 3)
            for k in STAGES}


def memory_run(calls: int) -> dict:
    """RSS (MB) after 100 calls and then every calls/4 of shade() with new parameters."""
    def rss_mb():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * 4096 / 2 ** 20
    reset(4)
    obj = sphere(8000)
    marks, rows = {100, *range(calls // 4, calls + 1, calls // 4)}, {}
    started = time.perf_counter()
    for i in range(1, calls + 1):
        # shadows as the scene has them (each light casts): the shadow rays' cache is the
        # one that grew with every value
        software_pass.shade(obj, "blinn_phong", "gouraud", params=changed_params("blinn_phong", i))
        if i in marks:
            rows[i] = rss_mb()
    seconds = (time.perf_counter() - started) / calls
    base = rows[100]
    print(f"memory: {calls} shade() calls, one {len(obj.data.vertices)}-vertex sphere, "
          f"Blinn-Phong Gouraud, 4 lights casting shadows, new parameters each call, "
          f"{seconds * 1e3:.2f} ms a call")
    for i, mb in sorted(rows.items()):
        print(f"  after {i:5d}: RSS {mb:8.1f} MB ({mb - base:+.1f} MB against after 100)")
    return {"calls": calls, "ms_per_call": seconds * 1e3, "rss_mb": rows}


def run_scene(count, vertices, args):
    row = {"objects": count, "target_vertices": vertices}
    for model, lights in (("lambert", 1), ("blinn_phong", 4)):
        reset(lights)
        objects = scene_objects(count, vertices, np.random.default_rng(14))
        row["vertices"] = len(objects[0].data.vertices)
        # compile, warm up
        software_pass.shade(objects, model, "gouraud", use_cache=False, shadows=SHADOWS)
        buffers = [(np.empty(len(o.data.vertices) * 3, np.float32),
                    np.empty(len(o.data.vertices) * 3, np.float32),
                    np.ones(len(o.data.vertices) * 4, np.float32),
                    o.data.attributes["sm_gouraud"]) for o in objects]

        def back_to_back():
            for obj, buffer in zip(objects, buffers):
                floor_reused(obj.data, buffer)

        reports, changed_reports = [], []
        moved = [o for o in bpy.context.scene.objects if o.type == "LIGHT"][0]
        step = [0.01]
        calls = [0]

        def change_and_shade():
            calls[0] += 1
            changed_reports.append(software_pass.shade(
                objects, model, "gouraud", params=changed_params(model, calls[0]),
                shadows=SHADOWS))

        change_and_shade()  # the changed parameters' shape compiles once, here

        def move_and_shade():
            step[0] = -step[0]  # back and forth, so the scene stays the same
            moved.location.x += step[0]
            software_pass.shade(objects, model, "gouraud", shadows=SHADOWS)

        cases = {
            "floor": lambda: floor_scene(objects),
            "b2b": back_to_back,
            "pass": lambda: reports.append(software_pass.shade(objects, model, "gouraud",
                                                               use_cache=False, shadows=SHADOWS)),
            "threads": lambda: software_pass.shade(objects, model, "gouraud", use_cache=False,
                                                   shadows=SHADOWS, threads=2),
            "moved": move_and_shade,
            "changed": change_and_shade,
            "cached": lambda: software_pass.shade(objects, model, "gouraud", shadows=SHADOWS),
        }
        times = {name: [] for name in cases}
        for _ in range(args.repeat):  # interleaved: the machine's load hits every case
            for name, function in cases.items():
                if name == "cached":
                    # fills the cache
                    software_pass.shade(objects, model, "gouraud", shadows=SHADOWS)
                t = time.perf_counter()
                function()
                times[name].append(time.perf_counter() - t)
                # the back-to-back floor's writes are pending depsgraph updates: evaluate
                # them here, untimed, or the next case would pay for them
                bpy.context.view_layer.update()
        best_of = {name: min(values) for name, values in times.items()}
        report = reports[-1]
        steps = dict(report.timings)
        for entry in report.objects:
            for key, value in entry.timings.items():
                steps[key] = steps.get(key, 0.0) + value
        row[model] = {**best_of, "over_floor": best_of["pass"] / best_of["floor"],
                      "changed_over_floor": best_of["changed"] / best_of["floor"],
                      "cached_vs_changed": best_of["changed"] / best_of["cached"],
                      "stages_pass": stage_profile(reports),
                      "stages_changed": stage_profile(changed_reports[1:]),
                      "over_b2b": best_of["pass"] / best_of["b2b"],
                      "threads_speedup": best_of["pass"] / best_of["threads"],
                      "cache_speedup": best_of["pass"] / best_of["cached"],
                      "operations": report.objects[0].operations,
                      "steps_ms": {k: round(v * 1e3, 3) for k, v in steps.items()}}
    return row


def scenes_table(rows):
    lines = [" | ".join(f"{h:>11}" for h in (
        "scene", "model", "floor ms", "b2b ms", "pass ms", "x floor", "changed ms",
        "x floor", "x b2b", "2 thr ms", "x thr", "moved ms", "cached ms", "x faster",
        "ops/point"))]
    for r in rows:
        for model, label in (("lambert", "Lambert 1"), ("blinn_phong", "B-Phong 4")):
            m = r[model]
            lines.append(" | ".join(f"{c:>11}" for c in (
                f"{r['objects']}x{r['vertices']}", label, f"{m['floor'] * 1e3:.2f}",
                f"{m['b2b'] * 1e3:.2f}", f"{m['pass'] * 1e3:.2f}", f"{m['over_floor']:.2f}",
                f"{m['changed'] * 1e3:.2f}", f"{m['changed_over_floor']:.2f}",
                f"{m['over_b2b']:.2f}", f"{m['threads'] * 1e3:.2f}",
                f"{m['threads_speedup']:.2f}", f"{m['moved'] * 1e3:.2f}",
                f"{m['cached'] * 1e3:.3f}",
                f"{m['cache_speedup']:.0f}", m["operations"])))
    lines.append("(minimum of the rounds; x floor = pass / floor that writes the attribute "
                 "after the same depsgraph update; changed = the pass with new parameters "
                 "every call; x b2b = pass / back-to-back recompute "
                 "floor; x thr = pass / the pass on 2 threads; moved = one light moved, "
                 "then the pass; x faster = full pass / re-shade of the unchanged objects)")
    lines.append("stage profile, ms summed over objects, median of the rounds: "
                 + ", ".join(STAGES))
    for r in rows:
        for model in ("lambert", "blinn_phong"):
            for case in ("pass", "changed"):
                stages = r[model][f"stages_{case}"]
                lines.append(f"  {r['objects']}x{r['vertices']} {model:11s} {case:8s} "
                             + " ".join(f"{stages[k]:8.3f}" for k in STAGES))
    return "\n".join(lines)


def operations_table():
    """Operations per point of every bundled model's program (unit normals, the pass's
    zero-normal check included)."""
    from addon.core import Light, View, bundled, shading
    from addon.core.looks import Look

    lights = [Light("POINT", 1000.0, position=p, name=f"l{i}")
              for i, p in enumerate(LIGHT_POSITIONS)]
    view = View(position=(7.0, -7.0, 5.0))
    counts = {}
    for model in bundled():
        counts[model.id] = [len(shading._cached_program(
            Look(model), tuple(lights[:n]), view, with_normal_length=True,
            unit_normals=True).steps) for n in (1, 4)]
    lines = ["operations per point (unit normals): model, 1 light, 4 lights"]
    lines += [f"  {name:14s} {one:5d} {four:5d}" for name, (one, four) in counts.items()]
    return counts, "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--bake-max", type=int, default=1_000_000,
                        help="bake only meshes up to this many vertices")
    parser.add_argument("--json", help="also write the JSON here")
    parser.add_argument("--scenes", nargs="+",
                        default=["1x1000000", "100x10000", "2000x500", "1x10000"],
                        help="COUNTxVERTICES scenes of many objects")
    parser.add_argument("--only-scenes", action="store_true",
                        help="only the scenes of many objects and the operation counts")
    parser.add_argument("--memory", type=int, default=0,
                        help="only the resident memory of this many shade() calls with "
                             "new parameters each")
    args = parser.parse_args(argv)
    if args.memory:
        print(f"bpy {bpy.app.version_string}, numpy {np.__version__}")
        result = memory_run(args.memory)
        if args.json:
            Path(args.json).write_text(json.dumps(result, indent=1))
        return
    scenes = [run_scene(*map(int, text.split("x")), args) for text in args.scenes]
    operations, operations_text = operations_table()
    rows = [] if args.only_scenes else [run_size(n, args) for n in args.sizes]
    result = {"blender": bpy.app.version_string, "numpy": np.__version__,
              "python": platform.python_version(), "machine": platform.machine(),
              "processor": platform.processor(), "date": time.strftime("%Y-%m-%d %H:%M UTC",
                                                                       time.gmtime()),
              "scenes": scenes, "operations": operations, "rows": rows}
    print(f"bpy {bpy.app.version_string}, numpy {np.__version__}")
    print(scenes_table(scenes))
    print(operations_text)
    if rows:
        print(table(rows))
    print(json.dumps(result, indent=1))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
