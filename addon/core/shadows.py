"""Hard shadows for the numpy backends: one shadow ray per point and light, exact.

    caster = RayCaster(vertices, triangles)               # the scene's shadow casters
    vis = visibility(caster, model, points, normals, lights, view)
    result = shade_points(model, points, normals, lights, view, visibility=vis)

Semantics (Blender's, see docs/shadows.md): a light casts when ``Light.casts_shadow`` is
set (the glue sets it from the light's ``use_shadow`` or the caller's choice); the ray goes
from the shaded point to the light's centre (point, spot, area) or towards the sun, and
the light's term is multiplied by 0 where any caster is hit before the light, by 1
elsewhere. Ambient is untouched. Only the points where the light's term is not already 0
get a ray (a surface facing away, a point outside a spot's cone: see
``shading.light_term_nonzero``).

Shapes: points, normals (n, 3) float32; visibility values (n,) float32 of 0 and 1.
"""

from __future__ import annotations

import numpy as np

from . import shading
from .lighting import Light, View
from .looks import bind
from .raycast import RayCaster, triangulate


def light_visibility(caster: RayCaster, points, light: Light, rows=None) -> np.ndarray:
    """(n,) float32: 1 where the light's centre is visible from the point, 0 where a
    triangle of ``caster`` is in between (``RayCaster.occluded_toward``: the triangles
    binned by direction around this light, kept by the caster for the next call). rows:
    only these points get a ray (the others are 1)."""
    points = np.asarray(points, np.float32)
    out = np.ones(len(points), np.float32)
    traced = points if rows is None else points[rows]
    if light.kind == "SUN":
        blocked = caster.occluded_toward(traced, direction=-np.asarray(light.direction,
                                                                     np.float64)
                                         / np.linalg.norm(light.direction))
    else:
        blocked = caster.occluded_toward(traced, position=light.position)
    index = np.flatnonzero(blocked) if rows is None else np.asarray(rows)[blocked]
    out[index] = 0
    return out


def visibility(caster: RayCaster | None, look, points, normals, lights, view: View = View(),
               params: dict | None = None, *, unit_normals: bool = False,
               stats: dict | None = None, view_directions=None) -> dict:
    """{index into lights: (n,) float32 visibility} for every light that casts shadows
    and contributes, for ``shading.shade_points(visibility=...)``. No caster (or no
    triangles): {} (nothing can block anything).

    look: a Look, or a model with its ``params``. stats, if given, gets 'rays' (shadow
    rays traced) and 'points' (points x casting lights).
    """
    out = {}
    if caster is None or caster.count == 0:
        return out
    look = bind(look, params)
    for index, light in enumerate(lights):
        if not light.casts_shadow or not light.contributes:
            continue
        needed = shading.light_term_nonzero(look, points, normals, light, view,
                                            unit_normals=unit_normals,
                                            view_directions=view_directions)
        rows = np.flatnonzero(needed)
        out[index] = light_visibility(caster, points, light, rows)
        if stats is not None:
            stats["rays"] = stats.get("rays", 0) + len(rows)
            stats["points"] = stats.get("points", 0) + len(points)
    return out


def caster_of(meshes) -> RayCaster:
    """One RayCaster of world-space meshes (anything with positions, corner_verts and
    face_offsets, e.g. ``raster.Mesh``), each face a fan from its first corner."""
    vertices, triangles, offset = [], [], 0
    for mesh in meshes:
        vertices.append(np.asarray(mesh.positions, np.float64))
        triangles.append(triangulate(mesh.corner_verts, mesh.face_offsets) + offset)
        offset += len(mesh.positions)
    if not vertices:
        return RayCaster(np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    return RayCaster(np.concatenate(vertices), np.concatenate(triangles))


def shade(caster: RayCaster | None, look, points, normals, lights, view: View = View(),
          params: dict | None = None, **options):
    """``shading.shade_points`` with each casting light's shadow rays against ``caster``;
    no caster: shade_points itself, bit for bit. look: a Look, or a model with ``params``."""
    look = bind(look, params)
    vis = visibility(caster, look, np.asarray(points, np.float32),
                     np.asarray(normals, np.float32), lights, view,
                     unit_normals=options.get("unit_normals", False),
                     view_directions=options.get("view_directions"))
    return shading.shade_points(look, points, normals, lights, view, visibility=vis,
                                **options)
