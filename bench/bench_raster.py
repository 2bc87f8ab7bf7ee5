"""Benchmark: the software rasterizer vs Cycles on the Gouraud-highlight scene at 1920x1080.

A low-poly UV sphere (16 x 8) with a close point light, seen from a 50 mm camera. The
rasterizer renders it at each frequency with Blinn-Phong; Cycles renders the same scene
(Principled BSDF, default light paths, denoiser off) at 1 sample per pixel on the CPU.
Times are the best of ``--repeat`` runs (the machine is noisy); the ratio is Cycles'
time over the rasterizer's. Prints a table and one JSON line.

    .venv-bpy5.3/bin/python bench/bench_raster.py [--repeat 5] [--no-cycles]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from addon.core import Light, bundled, primitives  # noqa: E402
from addon.core.camera import Camera  # noqa: E402
from addon.core.meshes import Mesh  # noqa: E402
from addon.core.raster import render  # noqa: E402
from addon.core.zbuffer import rasterize  # noqa: E402

WIDTH, HEIGHT = 1920, 1080
SEGMENTS, RINGS = 16, 8
LIGHT_POSITION = (1.2, -2.2, 1.6)   # close to the unit sphere: a tight highlight
LIGHT_POWER = 200.0
CAMERA_POSITION = (0.0, -4.0, 0.6)


def best_of(repeat, run):
    """(best, median, first extra) seconds: the first call is timed apart (it compiles the
    model's program, kept for the rest, and warms the caches), so what it took more than
    the best ('first +s', JSON compile_s) is printed on its own and best and median are the
    render alone."""
    start = time.perf_counter()
    run()
    first = time.perf_counter() - start
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    best = min(times)
    return best, float(np.median(times)), max(first - best, 0.0)


def scene_arrays():
    positions, corner_verts, face_offsets, normals = primitives.uv_sphere(SEGMENTS, RINGS)
    return positions, corner_verts, face_offsets, normals


def bench_rasterizer(repeat):
    positions, corner_verts, face_offsets, normals = scene_arrays()
    mesh = Mesh(positions, corner_verts, face_offsets, vertex_normals=normals)
    camera = Camera.look_at(CAMERA_POSITION, (0, 0, 0), resolution_x=WIDTH, resolution_y=HEIGHT)
    model = bundled()["blinn_phong"]
    lights = [Light("POINT", LIGHT_POWER, position=LIGHT_POSITION)]
    results = {}
    surface = rasterize([mesh], camera)
    results["covered_pixels"] = surface.count
    results["fragments"] = surface.fragments
    results["rasterize_only"] = best_of(repeat, lambda: rasterize([mesh], camera))
    for frequency in ("flat", "gouraud", "phong"):
        results[frequency] = best_of(
            repeat, lambda: render([mesh], camera, model, lights, frequency=frequency))
    return results


def bench_cycles(repeat):
    import bpy

    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    positions, corner_verts, face_offsets, _ = scene_arrays()
    mesh = bpy.data.meshes.new("sphere")
    mesh.vertices.add(len(positions))
    mesh.vertices.foreach_set("co", positions.ravel())
    mesh.loops.add(len(corner_verts))
    mesh.loops.foreach_set("vertex_index", corner_verts)
    mesh.polygons.add(len(face_offsets) - 1)
    mesh.polygons.foreach_set("loop_start", face_offsets[:-1])
    mesh.update()
    mesh.polygons.foreach_set("use_smooth", np.ones(len(face_offsets) - 1, bool))
    mesh.update()
    sphere = bpy.data.objects.new("sphere", mesh)
    scene.collection.objects.link(sphere)
    material = bpy.data.materials.new("principled")
    material.use_nodes = True
    sphere.data.materials.append(material)

    light = bpy.data.objects.new("light", bpy.data.lights.new("light", "POINT"))
    light.data.energy = LIGHT_POWER
    light.data.shadow_soft_size = 0.0
    light.location = LIGHT_POSITION
    scene.collection.objects.link(light)

    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(camera)
    camera.location = CAMERA_POSITION
    direction = -np.asarray(CAMERA_POSITION)
    camera.rotation_euler = (np.arctan2(np.hypot(direction[0], direction[1]), -direction[2]),
                             0.0, np.arctan2(-direction[0], direction[1]))
    scene.camera = camera
    # the same camera read back through the add-on must see the sphere as the bench does
    from addon.blender.reading.camera import camera_from_object, meshes_from_scene
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    bpy.context.view_layer.update()
    seen = rasterize(meshes_from_scene(scene, bpy.context.evaluated_depsgraph_get()),
                     camera_from_object(camera, scene)).count

    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.render.resolution_x, scene.render.resolution_y = WIDTH, HEIGHT
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = "AUTO"
    bpy.ops.render.render()  # warm up: kernels loaded, first sync
    return {"cycles_1spp": best_of(repeat, lambda: bpy.ops.render.render()),
            "bpy": bpy.app.version_string, "pixels_seen_by_blender_camera": seen}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-cycles", action="store_true")
    args = parser.parse_args(argv)

    raster = bench_rasterizer(args.repeat)
    cycles = None if args.no_cycles else bench_cycles(args.repeat)
    print(f"Gouraud-highlight scene: UV sphere {SEGMENTS}x{RINGS}, {WIDTH}x{HEIGHT}, "
          f"{raster['covered_pixels']} covered pixels, {raster['fragments']} fragments")
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"numpy {np.__version__}" + (f", bpy {cycles['bpy']}" if cycles else ""))
    print(f"{'':<22}{'best s':>9}{'median s':>10}{'first +s':>11}{'Cycles / this':>15}")
    rows = [("rasterize only", raster["rasterize_only"])] + \
        [(f"render {f}", raster[f]) for f in ("flat", "gouraud", "phong")]
    if cycles:
        rows.append(("Cycles 1 spp", cycles["cycles_1spp"]))
    out = {"width": WIDTH, "height": HEIGHT, "sphere": [SEGMENTS, RINGS],
           "covered_pixels": raster["covered_pixels"], "cpus": os.cpu_count(),
           "numpy": np.__version__, "date": time.strftime("%Y-%m-%d")}
    for name, (best, median, compile_s) in rows:
        ratio = cycles["cycles_1spp"][0] / best if cycles else float("nan")
        print(f"{name:<22}{best:>9.3f}{median:>10.3f}{compile_s:>11.3f}{ratio:>15.2f}")
        out[name.replace(" ", "_")] = {"best_s": round(best, 4), "median_s": round(median, 4),
                                       "compile_s": round(compile_s, 4)}
        if cycles:
            out[name.replace(" ", "_")]["cycles_over_this"] = round(ratio, 2)
    if cycles:
        out["bpy"] = cycles["bpy"]
        out["pixels_seen_by_blender_camera"] = cycles["pixels_seen_by_blender_camera"]
        print(f"the Blender camera, read back, sees {cycles['pixels_seen_by_blender_camera']} "
              "pixels of the sphere")
        print(f"Gouraud: the rasterizer is {cycles['cycles_1spp'][0] / raster['gouraud'][0]:.2f}x "
              "faster than Cycles at 1 spp")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
