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

A ``VisibilityCache`` keeps each light's visibility between calls: when one light moves,
only that light's rays are traced again (the others' points, normals, model, parameters,
view and casters are checked unchanged first, by content).
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict

import numpy as np

from . import shading
from .lighting import Light, View
from .looks import bind
from .raycast import OwnFaces, RayCaster, triangulate


def own_faces(caster: RayCaster | None, part, face_offsets, corner_verts=None,
              samples=None, sample_offset: int = 0) -> OwnFaces | None:
    """The own-face rule's input (``raycast.OwnFaces``) for points shaded on one mesh of
    ``caster``, found by its key ``part`` in ``caster.parts``. None (no rule, only the
    self-hit distance) when the caster does not hold that mesh with this many faces.

    Flat (samples None): one point per face, its centroid; its own face is that face.
    Vertices (samples (n,) the vertex index of each point: every vertex, or each corner's
    vertex): a vertex's own faces are every face with a corner at it. The point touches
    each of them, so none of them stands between it and a light; per pixel, Cycles skips
    only the triangle the pixel is on, and at a vertex that is any of these
    (docs/shadows.md, "The own-face rule"). sample_offset: added to every vertex's
    sample id, so that several meshes' points can share one query (their vertices apart).
    A flat point's sample id is its face's id in the caster, unique already."""
    if caster is None:
        return None
    found = caster.parts.get(part)
    face_offsets = np.asarray(face_offsets, np.int64)
    count = len(face_offsets) - 1
    if found is None or found[1] != count:
        return None
    first, stride = found[0], caster.face_count
    if samples is None:
        faces = first + np.arange(count, dtype=np.int64)
        return OwnFaces(faces, faces * stride + faces, stride)
    face_of_corner = first + np.repeat(np.arange(count, dtype=np.int64),
                                       np.diff(face_offsets))
    keys = np.unique((sample_offset + np.asarray(corner_verts, np.int64)) * stride
                     + face_of_corner)
    return OwnFaces(sample_offset + np.asarray(samples, np.int64), keys, stride)


def light_visibility(caster: RayCaster, points, light: Light, rows=None,
                     own: OwnFaces | None = None) -> np.ndarray:
    """(n,) float32: 1 where the light's centre is visible from the point, 0 where a
    triangle of ``caster`` is in between (``RayCaster.occluded_toward``: the triangles
    binned by direction around this light, kept by the caster for the next call). rows:
    only these points get a ray (the others are 1). own: the points' own faces, never in
    between (``own_faces``)."""
    points = np.asarray(points, np.float32)
    out = np.ones(len(points), np.float32)
    traced = points if rows is None else points[rows]
    if own is not None and rows is not None:
        own = own.rows(rows)
    if light.kind == "SUN":
        blocked = caster.occluded_toward(traced, direction=-np.asarray(light.direction,
                                                                     np.float64)
                                         / np.linalg.norm(light.direction), own=own)
    else:
        blocked = caster.occluded_toward(traced, position=light.position, own=own)
    index = np.flatnonzero(blocked) if rows is None else np.asarray(rows)[blocked]
    out[index] = 0
    return out


class VisibilityCache:
    """Visibility arrays of earlier calls, least recently used first out, at most
    ``max_bytes`` of them. A hit needs the same caster object, the same light, and points,
    normals, model and view equal to the earlier call's (the arrays are compared by a
    digest of their bytes: about 1 ms per 100k points, against about 0.3 s of shadow rays
    for them). Not the parameters: an entry keeps which points were traced (those where
    the light's term was not zero) and serves other parameters whose term needs no other
    point (see ``visibility``), so a dragged slider keeps one entry per light instead of
    one per value (which grew memory by the visibility's size on every value)."""

    def __init__(self, max_bytes: int = 256 << 20):
        self.max_bytes = max_bytes
        self._entries: OrderedDict = OrderedDict()  # key -> (caster, visibility)
        self._bytes = 0
        self.hits = self.misses = 0

    def get(self, key, caster):
        entry = self._entries.get(key)
        if entry is None or entry[0] is not caster:
            self.misses += 1
            return None
        self._entries.move_to_end(key)
        self.hits += 1
        return entry[1]

    def put(self, key, caster, values) -> None:
        """values: an array, or a tuple whose arrays count towards the budget."""
        size = _nbytes(values)
        if size > self.max_bytes:
            return
        old = self._entries.pop(key, None)
        if old is not None:
            self._bytes -= _nbytes(old[1])
        self._entries[key] = (caster, values)
        self._bytes += size
        while self._bytes > self.max_bytes:
            _, (_, dropped) = self._entries.popitem(last=False)
            self._bytes -= _nbytes(dropped)

    def clear(self) -> None:
        self._entries.clear()
        self._bytes = 0


def _nbytes(values) -> int:
    if isinstance(values, tuple):
        return sum(v.nbytes for v in values if isinstance(v, np.ndarray))
    return values.nbytes


def _digest(*arrays) -> bytes:
    digest = hashlib.blake2b(digest_size=16)
    for array in arrays:
        if array is None:
            digest.update(b"none")
            continue
        array = np.ascontiguousarray(array)
        digest.update(f"{array.dtype}{array.shape}".encode())
        digest.update(memoryview(array).cast("B"))
    return digest.digest()


def visibility(caster: RayCaster | None, look, points, normals, lights, view: View = View(),
               params: dict | None = None, *, unit_normals: bool = False,
               stats: dict | None = None, view_directions=None,
               cache: VisibilityCache | None = None, own: OwnFaces | None = None) -> dict:
    """{index into lights: (n,) float32 visibility} for every light that casts shadows
    and contributes, for ``shading.shade_points(visibility=...)``. No caster (or no
    triangles): {} (nothing can block anything). cache: reuse (and keep) each light's
    visibility, so only lights that changed are traced again (see VisibilityCache). own:
    the points' own faces, which never shadow them (``own_faces``).

    look: a Look, or a model with its ``params``. stats, if given, gets 'rays' (shadow
    rays traced), 'points' (points x casting lights) and 'reused' (points x lights taken
    from the cache).
    """
    out = {}
    if caster is None or caster.count == 0:
        return out
    look = bind(look, params)
    common = None
    for index, light in enumerate(lights):
        if not light.casts_shadow or not light.contributes:
            continue
        key = needed = None
        if cache is not None:
            if common is None:  # what every light's visibility depends on besides the light
                model = look.model
                common = (_digest(points, normals, view_directions,
                                  *((own.owner, own.keys) if own is not None else (None,))),
                          (model.id, model.path, model.radiance, model.ambient), view,
                          unit_normals)
            key = (common, light)
            found = cache.get(key, caster)
            if found is not None:
                values, traced, traced_for = found
                if traced_for != look:  # other parameters: do they need a point not traced?
                    needed = shading.light_term_nonzero(look, points, normals, light, view,
                                                        unit_normals=unit_normals,
                                                        view_directions=view_directions)
                if needed is None or not np.any(needed > traced):
                    # where a term is exactly 0 its visibility multiplies nothing: the
                    # colours are those of a fresh trace, bit for bit
                    out[index] = values
                    if stats is not None:
                        stats["reused"] = stats.get("reused", 0) + len(points)
                        stats["points"] = stats.get("points", 0) + len(points)
                    continue
        if needed is None:
            needed = shading.light_term_nonzero(look, points, normals, light, view,
                                                unit_normals=unit_normals,
                                                view_directions=view_directions)
        rows = np.flatnonzero(needed)
        out[index] = light_visibility(caster, points, light, rows, own)
        if key is not None:
            out[index].flags.writeable = False  # shared with the cache
            cache.put(key, caster, (out[index], needed, look))
        if stats is not None:
            stats["rays"] = stats.get("rays", 0) + len(rows)
            stats["points"] = stats.get("points", 0) + len(points)
    return out


def caster_of(meshes) -> RayCaster:
    """One RayCaster of world-space meshes (anything with positions, corner_verts and
    face_offsets, e.g. ``meshes.Mesh``), each face a fan from its first corner, each
    triangle labelled with its face; ``parts`` keyed by each mesh's ``name`` (a name
    that repeats is left out: ``own_faces`` could not tell its meshes apart)."""
    vertices, triangles, faces, parts, offset, first = [], [], [], {}, 0, 0
    names = [getattr(mesh, "name", "") for mesh in meshes]
    for mesh, name in zip(meshes, names):
        face_offsets = np.asarray(mesh.face_offsets, np.int64)
        count = len(face_offsets) - 1
        vertices.append(np.asarray(mesh.positions, np.float64))
        triangles.append(triangulate(mesh.corner_verts, face_offsets) + offset)
        faces.append(first + np.repeat(np.arange(count, dtype=np.int64),
                                       np.diff(face_offsets) - 2))
        if names.count(name) == 1:
            parts[name] = (first, count)
        offset += len(mesh.positions)
        first += count
    if not vertices:
        return RayCaster(np.zeros((0, 3)), np.zeros((0, 3), np.int64))
    return RayCaster(np.concatenate(vertices), np.concatenate(triangles),
                     faces=np.concatenate(faces), parts=parts)


def shade(caster: RayCaster | None, look, points, normals, lights, view: View = View(),
          params: dict | None = None, own: OwnFaces | None = None, **options):
    """``shading.shade_points`` with each casting light's shadow rays against ``caster``;
    no caster: shade_points itself, bit for bit. look: a Look, or a model with ``params``.
    own: the points' own faces (``own_faces``), never their occluders."""
    look = bind(look, params)
    vis = visibility(caster, look, np.asarray(points, np.float32),
                     np.asarray(normals, np.float32), lights, view,
                     unit_normals=options.get("unit_normals", False),
                     view_directions=options.get("view_directions"), own=own)
    return shading.shade_points(look, points, normals, lights, view, visibility=vis,
                                **options)
