"""What the panel's work costs: a live-mode update on a 100k-vertex mesh, and Apply / Revert
on many objects, through the operators a user presses.

    .venv-bpy5.3/bin/python bench/bench_panel.py [--vertices 100000] [--objects 100] [--json]

Prints a table and, with --json, one JSON object. Best of --repeat runs for each number.
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import bpy  # noqa: E402

import addon  # noqa: E402
from addon.blender.ui import live  # noqa: E402


def grid_mesh(name, side):
    """A side x side grid of quads, built in bulk (from_pydata is slow at this size)."""
    mesh = bpy.data.meshes.new(name)
    n = side + 1
    x, y = np.meshgrid(np.linspace(-2, 2, n), np.linspace(-2, 2, n), indexing="ij")
    z = 0.2 * np.sin(3 * x) * np.cos(3 * y)
    positions = np.stack([x, y, z], -1).reshape(-1, 3).astype(np.float32)
    i, j = np.meshgrid(np.arange(side), np.arange(side), indexing="ij")
    v = (i * n + j).ravel()
    corners = np.stack([v, v + n, v + n + 1, v + 1], -1).ravel().astype(np.int32)
    mesh.vertices.add(len(positions))
    mesh.vertices.foreach_set("co", positions.ravel())
    mesh.loops.add(len(corners))
    mesh.loops.foreach_set("vertex_index", corners)
    mesh.polygons.add(side * side)
    mesh.polygons.foreach_set("loop_start", np.arange(0, len(corners), 4, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(side * side, 4, np.int32))
    mesh.polygons.foreach_set("use_smooth", np.ones(side * side, bool))
    mesh.update()
    return mesh


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def live_costs(vertices, repeat):
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    scene = bpy.context.scene
    for obj in list(scene.objects):
        if obj.type == "MESH":
            bpy.data.objects.remove(obj)
    side = int(round(vertices ** 0.5)) - 1
    obj = bpy.data.objects.new("Grid", grid_mesh("Grid", side))
    scene.collection.objects.link(obj)
    light = scene.objects["Light"]
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    scene.sm_settings.frequency = "gouraud"
    bpy.ops.object.sm_bake(frequency="gouraud")
    scene.sm_settings.live = True
    bpy.context.view_layer.update()
    live.flush()

    def light_moves():
        light.location.x += 0.01
        bpy.context.view_layer.update()  # the depsgraph handler collects what changed
        (report,) = live.flush()  # what the throttled timer runs
        assert [o.name for o in report.done] == ["Grid"]

    def nothing_changes():
        scene.frame_current = scene.frame_current  # an update with nothing of ours in it
        bpy.context.view_layer.update()
        for report in live.flush():
            assert not report.done

    return {"vertices": len(obj.data.vertices),
            "light_moved_ms": best(light_moves, repeat) * 1e3,
            "unrelated_update_ms": best(nothing_changes, repeat) * 1e3}


def apply_revert_costs(count, repeat):
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    scene = bpy.context.scene
    cube = scene.objects["Cube"]
    objects = [cube]
    for i in range(count - 1):
        copy = cube.copy()
        copy.data = cube.data.copy()
        copy.data.materials[0] = cube.data.materials[0].copy()
        copy.location = (3 * (i % 10), 3 * (i // 10), 0)
        scene.collection.objects.link(copy)
        objects.append(copy)
    for obj in scene.objects:
        obj.select_set(obj in objects)
    bpy.context.view_layer.objects.active = cube
    scene.sm_settings.frequency = "phong"
    timings = {"objects": count}
    for model in ("lambert", "cook_torrance"):
        scene.sm_settings.model = model
        apply_s = revert_s = float("inf")
        for _ in range(repeat):
            start = time.perf_counter()
            assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
            mid = time.perf_counter()
            assert bpy.ops.object.sm_revert() == {"FINISHED"}
            end = time.perf_counter()
            apply_s, revert_s = min(apply_s, mid - start), min(revert_s, end - mid)
        timings[f"apply_{model}_s"] = apply_s
        timings[f"revert_{model}_s"] = revert_s
    return timings


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vertices", type=int, default=100_000)
    parser.add_argument("--objects", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    addon.register()
    try:
        result = {"blender": bpy.app.version_string, "numpy": np.__version__,
                  "live": live_costs(args.vertices, args.repeat),
                  "apply_revert": apply_revert_costs(args.objects, max(1, args.repeat // 2))}
    finally:
        addon.unregister()
    if args.json:
        print(json.dumps(result, indent=2))
        return
    lv, ar = result["live"], result["apply_revert"]
    print(f"Blender {result['blender']}, numpy {result['numpy']}")
    print(f"live mode, {lv['vertices']} vertices: light moved -> re-shade "
          f"{lv['light_moved_ms']:.1f} ms per update; unrelated update {lv['unrelated_update_ms']:.2f} ms")
    for model in ("lambert", "cook_torrance"):
        a, r = ar[f"apply_{model}_s"], ar[f"revert_{model}_s"]
        print(f"{model:<14} apply to {ar['objects']} objects {a * 1e3:8.1f} ms "
              f"({a / ar['objects'] * 1e3:.2f} ms each), revert {r * 1e3:7.1f} ms "
              f"({r / ar['objects'] * 1e3:.2f} ms each)")


if __name__ == "__main__":
    main()
