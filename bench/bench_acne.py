"""Shadow acne on a non-planar mesh: how many of Suzanne's faces (flat) and vertices
(Gouraud) the software pass makes black towards a light although no other face stands
between their sample point and the light, and how many it lights although one does (run with the bpy module):

    .venv-bpy5.3/bin/python bench/bench_acne.py [--backend numpy|geometry_nodes]

numpy: the software pass (``api.shade``); geometry_nodes: the live modifier
(``api.apply(..., backend="geometry_nodes")``), its evaluated attribute read back.

The scene is sample_blends/lookdev.blend with its Key point light alone. "Wrongly black":
the point faces the light, the pass gives it no light, and an independent float64 test
(every triangle of every other face, Moller-Trumbore, no tolerance) finds nothing in the
way. For a vertex, "other" means the faces that do not meet at the vertex (the rule,
docs/shadows.md). Prints the counts; the numbers go in docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import bpy  # noqa: E402

import addon  # noqa: E402
from addon import api  # noqa: E402


def segment_blocked(origin, target, corners, skip):
    """True when the segment origin -> target crosses a triangle not in skip (float64)."""
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    d = target - origin
    e1, e2 = b - a, c - a
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    with np.errstate(all="ignore"):
        inv = 1.0 / det
        s = origin - a
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = np.einsum("j,ij->i", d, q) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
    hit = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9) & (t < 1 - 1e-9)
    hit[list(skip)] = False
    return bool(hit.any())


def world_triangles():
    """(corners (t, 3, 3) float64, owner [(object name, face)] per triangle)."""
    corners, owners = [], []
    for obj in bpy.context.scene.objects:
        if obj.type != "MESH":
            continue
        m = np.array(obj.matrix_world)
        mesh = obj.data
        for poly in mesh.polygons:
            verts = [m[:3, :3] @ np.array(mesh.vertices[i].co) + m[:3, 3] for i in poly.vertices]
            for k in range(1, len(verts) - 1):
                corners.append([verts[0], verts[k], verts[k + 1]])
                owners.append((obj.name, poly.index))
    return np.array(corners, np.float64), owners


def colours(obj, frequency, backend):
    """(values per element of the attribute's domain: the sum of RGB, domain)."""
    name = f"sm_{frequency}"
    if backend == "numpy":
        report = api.shade(obj, "lambert", frequency, shadows=True)
        assert not report.errors, report.errors
        mesh = obj.data
    else:
        api.apply(obj, "lambert", frequency, shadows=True, backend="geometry_nodes")
        bpy.context.view_layer.update()
        mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    data = mesh.attributes[name].data
    values = np.empty(len(data) * 4, np.float32)
    data.foreach_get("color", values)
    return values.reshape(-1, 4)[:, :3].sum(axis=1), mesh.attributes[name].domain


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--backend", choices=("numpy", "geometry_nodes"), default="numpy")
    args = parser.parse_args(argv)
    addon.register()
    bpy.ops.wm.open_mainfile(filepath=str(ROOT / "sample_blends" / "lookdev.blend"))
    for name in ("Sun", "Rim"):
        bpy.data.objects.remove(bpy.data.objects[name])
    key = bpy.data.objects["Key"]
    light = np.array(key.matrix_world.translation)
    obj = bpy.data.objects["Suzanne"]
    mesh = obj.data
    m = np.array(obj.matrix_world)
    corners, owners = world_triangles()
    own = {}
    for index, owner in enumerate(owners):
        own.setdefault(owner, []).append(index)
    faces_of_vertex = {}
    for poly in mesh.polygons:
        for v in poly.vertices:
            faces_of_vertex.setdefault(v, set()).add(poly.index)

    for frequency in ("flat", "gouraud"):
        values, domain = colours(obj, frequency, args.backend)
        if args.backend != "numpy":
            api.revert(obj)
        facing = wrong = missed = 0
        if frequency == "flat":
            for poly in mesh.polygons:
                centre = m[:3, :3] @ np.array(poly.center) + m[:3, 3]
                normal = m[:3, :3] @ np.array(poly.normal)
                if np.dot(normal, light - centre) <= 0:
                    continue
                facing += 1
                black = values[poly.loop_start if domain == "CORNER" else poly.index] <= 0
                skip = own[(obj.name, poly.index)]
                blocked = segment_blocked(centre, light, corners, skip)
                wrong += black and not blocked
                missed += blocked and not black
        else:
            corner_of = {}
            for loop in mesh.loops:
                corner_of.setdefault(loop.vertex_index, loop.index)
            for vertex in mesh.vertices:
                point = m[:3, :3] @ np.array(vertex.co) + m[:3, 3]
                normal = m[:3, :3] @ np.array(vertex.normal)
                if np.dot(normal, light - point) <= 0:
                    continue
                facing += 1
                value = values[vertex.index if domain == "POINT" else corner_of[vertex.index]]
                skip = [t for f in faces_of_vertex[vertex.index] for t in own[(obj.name, f)]]
                blocked = segment_blocked(point, light, corners, skip)
                wrong += value <= 0 and not blocked
                missed += blocked and not value <= 0
        unit = "faces" if frequency == "flat" else "vertices"
        print(f"{args.backend} {frequency}: {wrong} of the {facing} {unit} facing the light are black "
              f"with nothing else in the way ({100 * wrong / max(facing, 1):.0f} %); "
              f"{missed} lit although another face is in the way")


if __name__ == "__main__":
    main()
