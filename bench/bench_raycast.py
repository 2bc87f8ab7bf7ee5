"""Benchmark the core's ray caster and what shadows add to the software pass (no Blender).

    .venv-bpy5.3/bin/python bench/bench_raycast.py [--points 1000000] [--repeat 3]
        [--sizes 10000 100000 1000000] [--json out.json]

Side by side in one run:
  build      RayCaster construction (Morton sort, boxes) for casters of --sizes triangles
             (a UV sphere of about that many triangles above a ground plane of as many)
  any-hit    time per 1M shadow rays (points on the ground towards a point light above)
             walking the tree (RayCaster.occluded)
  bins       the same rays through the light's direction bins (RayCaster.occluded_toward,
             what the shadows use): build time of the bins for this light, time per 1M
             rays, and the ratio tree / bins (the answers are identical, ray for ray)
  closest    time per 1M closest-hit rays (the same rays, tree)
  target     the issue's target: --points points on a plane, 1 point light, a scene of
             100k triangles (a 50k-triangle sphere over a 50k-triangle ground): Lambert
             Gouraud shading with and without shadows, and what shadows add (target:
             <= 1.5 s); the caster and the light's bins are built once and reused
             (outside the timing, as the pass does while geometry and light are unchanged)
Times are the minimum of --repeat runs (the machine is shared and noisy). Prints a table
and then one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from addon.core import Light, View, bundled, primitives, shade_points  # noqa: E402
from addon.core.raycast import LEAF_SIZE, LightBins, RayCaster, triangulate  # noqa: E402
from addon.core.shadows import VisibilityCache, visibility  # noqa: E402

LIGHT = Light("POINT", 1000.0, position=(1.0, 2.0, 6.0), name="light")


def best(function, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - t)
    return min(times), result


def scene(triangles: int):
    """(vertices, triangles): a sphere of about half the triangles at (0, 0, 1.5) over a
    ground plane z = 0 of the other half."""
    side = max(int(math.sqrt(triangles / 2 / 2)), 2)  # a quad is 2 triangles
    ground, ground_corners, ground_offsets = primitives.grid(side, 8.0)
    segments = max(int(math.sqrt(triangles / 2 / 2) * 1.4), 8)
    sphere, corners, offsets, _ = primitives.uv_sphere(segments, max(segments // 2, 4))
    sphere = sphere + np.float32([0.0, 0.0, 1.5])
    vertices = np.concatenate([ground, sphere])
    tris = np.concatenate([triangulate(ground_corners, ground_offsets),
                           triangulate(corners, offsets) + len(ground)])
    return vertices, tris


def receiver(points: int):
    side = int(math.sqrt(points)) - 1
    positions, _, _ = primitives.grid(side, 8.0)
    return positions


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--moved-points", type=int, default=250_000,
                        help="points of the one-light-moved case")
    parser.add_argument("--json")
    args = parser.parse_args(argv)

    out = {"machine": platform.machine(), "python": platform.python_version(),
           "load_average": os.getloadavg()[0],
           "numpy": np.__version__, "leaf_size": LEAF_SIZE, "casters": [], "target": {}}
    points = receiver(args.points)
    rays = points[::4][:250_000]
    directions = np.float32(LIGHT.position) - rays
    distance = np.linalg.norm(directions, axis=1)
    print(f"load average {out['load_average']:.1f} on {os.cpu_count()} cores")
    print(f"{'triangles':>10} {'build s':>8} {'tree s/1M':>10} {'bins build':>11} "
          f"{'bins s/1M':>10} {'tree/bins':>10} {'closest s/1M':>13} {'blocked':>8}")
    for size in args.sizes:
        vertices, tris = scene(size)
        build, caster = best(lambda: RayCaster(vertices, tris), args.repeat)
        any_hit, blocked = best(lambda: caster.occluded(rays, directions, distance), args.repeat)
        bins_build, _ = best(lambda: LightBins(caster, position=LIGHT.position), 1)
        caster.occluded_toward(rays[:1], position=LIGHT.position, method="bins")  # kept
        binned, same = best(lambda: caster.occluded_toward(rays, position=LIGHT.position,
                                                          method="bins"),
                            args.repeat)
        assert np.array_equal(same, blocked)
        closest, _ = best(lambda: caster.intersect(rays, directions, distance), args.repeat)
        row = {"triangles": int(caster.count), "build_s": build,
               "any_hit_s_per_1M_rays": any_hit / len(rays) * 1e6,
               "bins_build_s": bins_build, "bins_s_per_1M_rays": binned / len(rays) * 1e6,
               "tree_over_bins": any_hit / binned,
               "closest_s_per_1M_rays": closest / len(rays) * 1e6,
               "blocked_fraction": float(blocked.mean()), "rays": len(rays)}
        out["casters"].append(row)
        print(f"{row['triangles']:>10} {build:>8.3f} {row['any_hit_s_per_1M_rays']:>10.3f} "
              f"{bins_build:>11.3f} {row['bins_s_per_1M_rays']:>10.3f} "
              f"{row['tree_over_bins']:>10.2f} {row['closest_s_per_1M_rays']:>13.3f} "
              f"{row['blocked_fraction']:>8.3f}")

    model = bundled()["lambert"]
    vertices, tris = scene(100_000)
    build, caster = best(lambda: RayCaster(vertices, tris), 1)
    bins_build, _ = best(lambda: caster.occluded_toward(points[:1], position=LIGHT.position,
                                                       method="bins"), 1)
    normals = np.broadcast_to(np.float32([0, 0, 1]), points.shape)
    view = View()
    plain, _ = best(lambda: shade_points(model, points, normals, [LIGHT], view,
                                         unit_normals=True), args.repeat)
    stats = {}

    def shadowed():
        stats.clear()
        vis = visibility(caster, model, points, normals, [LIGHT], view, unit_normals=True,
                         stats=stats)
        return shade_points(model, points, normals, [LIGHT], view, unit_normals=True,
                            visibility=vis)

    with_shadows, _ = best(shadowed, args.repeat)
    out["target"] = {"points": len(points), "triangles": int(caster.count), "build_s": build,
                     "bins_build_s": bins_build,
                     "shade_s": plain, "shade_with_shadows_s": with_shadows,
                     "shadows_add_s": with_shadows - plain, "rays": stats["rays"],
                     "target_s": 1.5}
    t = out["target"]
    print(f"\ntarget: {t['points']} points, 1 point light, {t['triangles']} triangles "
          f"(built once: tree {build:.3f} s, this light's bins {bins_build:.3f} s)")
    print(f"  Lambert Gouraud {plain:.3f} s; with shadows {with_shadows:.3f} s "
          f"({t['rays']} rays): shadows add {t['shadows_add_s']:.3f} s (target <= 1.5 s: "
          f"{'met' if t['shadows_add_s'] <= 1.5 else 'NOT met'})")
    # Four casting lights, one moves: traced again without the cache, and with it.
    few = points[:args.moved_points]
    few_normals = normals[:len(few)]
    lights = [Light("POINT", 1000.0, position=(x, y, 6.0), name=f"l{i}")
              for i, (x, y) in enumerate([(0.5, 0.5), (-0.5, 0.5), (0.5, -0.5), (-0.5, -0.5)])]
    cache = VisibilityCache()
    visibility(caster, model, few, few_normals, lights, view, unit_normals=True, cache=cache)
    step = [0]

    def moved(use_cache):
        step[0] += 1  # a new position each call, so the moved light never hits the cache
        now = [Light("POINT", 1000.0, position=(0.5 + 1e-3 * step[0], 0.5, 6.0), name="l0"),
               *lights[1:]]
        return visibility(caster, model, few, few_normals, now, view, unit_normals=True,
                          cache=cache if use_cache else None)

    all_again, _ = best(lambda: moved(False), args.repeat)
    one_again, _ = best(lambda: moved(True), args.repeat)
    out["moved_light"] = {"points": len(few), "lights": 4, "all_traced_s": all_again,
                          "moved_traced_s": one_again, "ratio": all_again / one_again}
    print(f"\n4 lights, one moved, {len(few)} points: all traced again {all_again:.3f} s, "
          f"only the moved one (VisibilityCache) {one_again:.3f} s: "
          f"{all_again / one_again:.2f}x")
    print(json.dumps(out))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
