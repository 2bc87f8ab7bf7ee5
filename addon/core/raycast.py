"""One ray caster for the numpy backends: exact ray-triangle tests, a BVH built once.

    caster = RayCaster(vertices, triangles)         # (v, 3) float, (t, 3) int
    blocked = caster.occluded(origins, directions, max_distance)          # (n,) bool
    hits = caster.intersect(origins, directions)    # Hits: t, triangle, u, v  (n,) each

Shapes and dtypes: origins and directions (n, 3) float (directions need not be unit: they
are normalized here, so every distance is in scene units); max_distance (n,) or a scalar.

The acceleration structure is a bounding volume hierarchy over the triangles sorted along
a Morton (Z-order) curve of their centroids: ``LEAF_SIZE`` consecutive triangles per leaf,
and above the leaves a complete binary tree whose boxes are the unions of their two
children. Building it is one sort and a few reductions (no per-node Python); it depends
only on the geometry, so one caster serves every light, frequency and call until the
geometry changes. Rays walk the tree breadth first, all rays of a batch at once: the
(ray, node) pairs whose box the ray segment enters expand into their two children, level by
level, and at the leaves every (ray, triangle) pair gets the exact Moller-Trumbore test.
Edges and vertices count as inside a triangle, with ``BARYCENTRIC_TOLERANCE`` to spare, so
a ray through a shared edge or vertex cannot slip between the triangles there (float32
Moller-Trumbore is not watertight: measured, 14 of 2401 rays aimed at the vertices of a
flat grid were lost without the tolerance).

The self-hit rule: a triangle is hit only if the ray's origin (the shaded point itself,
never moved) is farther than ``min_distance`` from the triangle's plane. So the point's own
faces and every face coplanar with them (a flat plane of many triangles) are never hits,
at any angle, even grazing, where a minimum distance *along the ray* fails (measured: a
face lit at 0.04 degrees hit itself at t = 1.8e-5, since rounding puts its centre 1e-8 off
its plane). Every hit is also farther than min_distance along the ray (the plane distance
is at most t). ``min_distance`` defaults to ``SELF_HIT_RELATIVE_DISTANCE`` times the scene's
size (the largest absolute coordinate of the triangles, at least 1). What it gives up: a
point closer than min_distance to an occluder's plane is not shadowed by it. Known limit:
the terminator of a faceted smooth mesh (docs/shadows.md).

The own-face rule: a face never shadows its own sample point. Each triangle carries the id
of the face it was cut from (``faces``); a query may name, per ray, the sample it starts
from and which faces that sample belongs to (``OwnFaces``), and those faces' triangles are
never hits for that ray. It is what keeps a bent quad (Suzanne's are not planar: the
centroid lies off both of its triangles) from shadowing its own centroid, which no
distance rule can do without also losing real occluders that close.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .numerics import BARYCENTRIC_TOLERANCE, BOX_PAD_RELATIVE, SELF_HIT_RELATIVE_DISTANCE

#: Triangles per leaf of the tree (measured in bench/bench_raycast.py: 4 was fastest here).
LEAF_SIZE = 4

#: Rays walked through the tree together: bounds the (ray, node) pairs held in memory.
RAY_BATCH = 32768

#: occluded_toward builds a light's bins only for at least this many rays per triangle
#: (measured side by side, bench_raycast.py: bins build ~15-23 us a triangle, and save
#: ~10-17 us a ray against the tree, at 100k and 1M triangles).
BINS_MIN_RAYS_PER_TRIANGLE = 1.5

#: Light positions (or sun directions) whose direction bins a caster keeps.
LIGHT_BINS_KEPT = 8

#: Light bins: at most this many cells along a side, and this many (cell, triangle)
#: entries (the cells are made coarser until the entries fit).
LIGHT_BINS_MAX_SIDE = 2048
LIGHT_BINS_MAX_ENTRIES = 1 << 24

#: The cell size is this percentile of the triangles' projected sizes: the small ones
#: decide (a fine sphere over a coarse floor), the big ones are listed in several cells.
LIGHT_BINS_SIZE_PERCENTILE = 3

#: A triangle's projection is widened by this (in a cube face's units, where the face is 2
#: wide; for a sun in scene units) before its cells are listed: more than the rounding of
#: the projections, so a ray's cell always lists the triangle it hits.
BIN_PAD = 1e-5
#: A triangle counts as inside one cube face's pyramid when each corner's major coordinate
#: exceeds the next by this fraction (far above float64 rounding of the comparison).
FACE_MARGIN = 1e-6

#: (ray, triangle) pairs tested at once by the light bins' query.
PAIR_BATCH = 1 << 21

#: A ray direction component this small is replaced by this, keeping its sign, so the slab
#: test's 1 / d is finite and 0 * inf never appears.
_TINY_DIRECTION = 1e-30


@dataclass
class Hits:
    """The closest hit of each ray: t (n,) float32 distance (inf: no hit), triangle (n,)
    int64 index into the caster's triangles (-1: no hit), u, v (n,) float32 barycentrics of
    the hit point p = (1 - u - v) a + u b + v c for the triangle's corners a, b, c."""

    t: np.ndarray
    triangle: np.ndarray
    u: np.ndarray
    v: np.ndarray

    @property
    def hit(self) -> np.ndarray:
        return self.triangle >= 0


@dataclass(frozen=True)
class OwnFaces:
    """Which faces each ray's sample point belongs to (the own-face rule, module doc).

    owner (n,) int64: the sample each ray starts from (-1: none, every face may hit);
    keys (m,) int64 sorted: ``sample * face_count + face`` for every (sample, face) pair
    whose face's triangles are not hits for rays from that sample; face_count: the
    caster's ``face_count``. Made by ``shadows.own_faces``; ``rows`` takes some rays."""

    owner: np.ndarray
    keys: np.ndarray
    face_count: int

    def rows(self, rows) -> "OwnFaces":
        return OwnFaces(self.owner[rows], self.keys, self.face_count)

    def excludes(self, ray, face) -> np.ndarray:
        """(k,) bool: face[i] is one of ray[i]'s own faces."""
        if not len(self.keys):
            return np.zeros(len(ray), bool)
        key = self.owner[ray] * self.face_count + face
        found = np.minimum(np.searchsorted(self.keys, key), len(self.keys) - 1)
        return (self.keys[found] == key) & (self.owner[ray] >= 0) & (face >= 0)


def triangulate(corner_verts, face_offsets) -> np.ndarray:
    """(t, 3) int64 triangles of a mesh in Blender's layout, each face as a fan from its
    first corner (exact for triangles and for convex quads and n-gons, which is what the
    tests and primitives here use; Blender's own triangulation may split a concave n-gon
    differently)."""
    corner_verts = np.asarray(corner_verts, np.int64)
    face_offsets = np.asarray(face_offsets, np.int64)
    sizes = np.diff(face_offsets)
    fans = sizes - 2
    first = np.repeat(face_offsets[:-1], fans)
    step = np.arange(int(fans.sum())) - np.repeat(np.cumsum(fans) - fans, fans)
    return np.stack([corner_verts[first], corner_verts[first + step + 1],
                     corner_verts[first + step + 2]], axis=1)


def _morton_order(centroids: np.ndarray) -> np.ndarray:
    """The order of points along a 3D Morton curve (10 bits per axis) of their bounds."""
    lo = centroids.min(axis=0)
    extent = np.maximum(centroids.max(axis=0) - lo, 1e-30)
    cells = np.clip(((centroids - lo) / extent * 1023.0).astype(np.int64), 0, 1023)
    code = np.zeros(len(centroids), np.int64)
    for bit in range(10):
        for axis in range(3):
            code |= ((cells[:, axis] >> bit) & 1) << (3 * bit + axis)
    return np.argsort(code, kind="stable")


class RayCaster:
    """Exact ray casting against a fixed set of triangles (see the module docstring).

    vertices (v, 3) float, triangles (t, 3) int: the scene in world space. Degenerate
    triangles (zero area) are kept and never hit. faces (t,) int: the face each triangle
    was cut from (default: each triangle its own face), for the own-face rule (module doc).
    parts {key: (first face id, face count)}: where each mesh the caster was built from
    starts among the face ids (``shadows.own_faces`` looks a shaded mesh up by its key). ``build_seconds`` is not measured here;
    the benchmark times the constructor.
    """

    def __init__(self, vertices, triangles, *, faces=None, parts=None,
                 leaf_size: int = LEAF_SIZE):
        vertices = np.asarray(vertices, np.float64)
        triangles = np.asarray(triangles, np.int64).reshape(-1, 3)
        faces = (np.arange(len(triangles), dtype=np.int64) if faces is None
                 else np.asarray(faces, np.int64).reshape(-1))
        if len(faces) != len(triangles):
            raise ValueError(f"{len(triangles)} triangles but {len(faces)} face ids")
        #: one more than the largest face id: the stride of ``OwnFaces.keys``
        self.face_count = int(faces.max()) + 1 if len(faces) else 0
        self.parts = dict(parts or {})
        if vertices.ndim != 2 or vertices.shape[1] != 3:
            raise ValueError(f"vertices must be (v, 3); got {vertices.shape}")
        if triangles.size and (triangles.min() < 0 or triangles.max() >= len(vertices)):
            raise ValueError("triangles has indices outside vertices")
        corners = vertices[triangles]  # (t, 3 corners, 3)
        finite = np.isfinite(corners).all(axis=(1, 2))
        corners = corners[finite]
        self.count = len(corners)
        self.leaf_size = leaf_size
        bound = np.abs(corners).max() if self.count else 0.0
        self.scale = float(max(bound, 1.0))
        self.min_distance = SELF_HIT_RELATIVE_DISTANCE * self.scale
        self._bins: dict = {}  # light key -> LightBins, see occluded_toward
        if self.count == 0:
            self.depth = 0
            return
        order = _morton_order(corners.mean(axis=1))
        leaves = -(-self.count // leaf_size)
        self.depth = max(int(np.ceil(np.log2(leaves))), 0)
        padded = (1 << self.depth) * leaf_size
        #: index into the caller's triangles of each slot (-1: padding)
        self.original = np.full(padded, -1, np.int64)
        self.original[:self.count] = np.flatnonzero(finite)[order]
        #: the face id of each slot (-1: padding)
        self._face = np.full(padded, -1, np.int64)
        self._face[:self.count] = faces[finite][order]
        ordered = np.zeros((padded, 3, 3), np.float64)
        ordered[:self.count] = corners[order]
        a, b, c = ordered[:, 0], ordered[:, 1], ordered[:, 2]
        # structure of arrays, float32: a, edge1 = b - a, edge2 = c - a, per component
        self._a = [np.ascontiguousarray(a[:, k], np.float32) for k in range(3)]
        self._e1 = [np.ascontiguousarray((b - a)[:, k], np.float32) for k in range(3)]
        self._e2 = [np.ascontiguousarray((c - a)[:, k], np.float32) for k in range(3)]
        with np.errstate(all="ignore"):  # unit plane normals (0 for padding, zero area)
            normal = np.cross(b - a, c - a)
            twice_area = np.linalg.norm(normal, axis=1)
            normal = np.where(twice_area[:, None] > 0, normal / twice_area[:, None], 0.0)
        self._normal = [np.ascontiguousarray(normal[:, k], np.float32) for k in range(3)]
        self._offset = np.einsum("ij,ij->i", normal, a).astype(np.float32)  # n . a
        # leaf boxes, then each level up as the union of two children
        lo = ordered.min(axis=1).reshape(-1, leaf_size, 3).min(axis=1)
        hi = ordered.max(axis=1).reshape(-1, leaf_size, 3).max(axis=1)
        empty = np.ones(len(lo), bool)
        empty[:leaves] = False
        lo[empty], hi[empty] = np.nan, np.nan  # NaN fails every slab test: never entered
        levels = [(lo, hi)]
        while len(lo) > 1:
            lo = np.fmin(lo[0::2], lo[1::2])  # fmin: an empty (NaN) child adds nothing
            hi = np.fmax(hi[0::2], hi[1::2])
            levels.append((lo, hi))
        # root first; boxes widened outward so that the rounding of the slab test's
        # distances never loses a hit (a flat plane's boxes have zero thickness, and a ray
        # through a vertex meets several boxes exactly at their faces)
        pad = BOX_PAD_RELATIVE * self.scale
        self._levels = [([(l[:, k] - pad).astype(np.float32) for k in range(3)],
                         [(h[:, k] + pad).astype(np.float32) for k in range(3)])
                        for l, h in reversed(levels)]

    # -- queries -----------------------------------------------------------------------
    def occluded(self, origins, directions, max_distance=np.inf, *, min_distance=None,
                 own: OwnFaces | None = None) -> np.ndarray:
        """(n,) bool: the segment from each origin along its direction, up to
        max_distance, hits a triangle (any hit; the self-hit and own-face rules in the
        module doc; own: the rays' own faces, None: none)."""
        return self._cast(origins, directions, max_distance, min_distance, closest=False,
                          own=own)

    def intersect(self, origins, directions, max_distance=np.inf, *, min_distance=None,
                  own: OwnFaces | None = None) -> Hits:
        """The closest hit of each ray before max_distance (self-hit and own-face rules:
        module doc)."""
        return self._cast(origins, directions, max_distance, min_distance, closest=True,
                          own=own)

    def _rays(self, origins, directions, max_distance, min_distance):
        """(origins (n, 3) float32, unit directions (n, 3) float32, near, far (n,)
        float32): the rays as every query takes them; far is -inf for an unusable ray."""
        origins = np.ascontiguousarray(origins, np.float32).reshape(-1, 3)
        directions = np.asarray(directions, np.float64).reshape(-1, 3)
        n = len(origins)
        if len(directions) != n:
            raise ValueError(f"{n} origins but {len(directions)} directions")
        length = np.sqrt(np.einsum("ij,ij->i", directions, directions))
        with np.errstate(all="ignore"):
            unit = (directions / length[:, None]).astype(np.float32)
        far = np.broadcast_to(np.asarray(max_distance, np.float32), (n,)).copy()
        near = np.float32(self.min_distance if min_distance is None else min_distance)
        usable = (length > 0) & np.isfinite(unit).all(axis=1) & np.isfinite(origins).all(axis=1)
        far[~usable] = -np.inf  # a ray with no direction hits nothing
        return origins, unit, near, far

    def _cast(self, origins, directions, max_distance, min_distance, closest, own=None):
        origins, unit, near, far = self._rays(origins, directions, max_distance, min_distance)
        n = len(origins)
        if closest:
            result = Hits(np.full(n, np.inf, np.float32), np.full(n, -1, np.int64),
                          np.zeros(n, np.float32), np.zeros(n, np.float32))
        else:
            result = np.zeros(n, bool)
        if self.count == 0 or n == 0:
            return result
        for start in range(0, n, RAY_BATCH):
            stop = min(start + RAY_BATCH, n)
            self._batch(origins[start:stop], unit[start:stop], near, far[start:stop],
                        result, start, closest,
                        None if own is None else own.rows(slice(start, stop)))
        return result

    def occluded_toward(self, points, *, position=None, direction=None,
                        method: str = "auto", own: OwnFaces | None = None) -> np.ndarray:
        """(n,) bool: the shadow ray from each point to a light at ``position`` (3,), or
        towards a sun along ``direction`` (3,), the way to the sun, hits a triangle.

        The same exact test as ``occluded`` (so the same answer, ray for ray), but the
        triangles are first binned by the direction in which the light sees them
        (``LightBins``, built once per light position and kept), so each ray is tested
        only against the few triangles in its direction instead of walking the tree.

        method: 'bins', 'tree', or 'auto': the bins when this light's are already built or
        there are at least ``BINS_MIN_RAYS_PER_TRIANGLE`` rays per triangle (building them
        costs about what tracing that many rays through the tree saves; bench_raycast).
        own: the points' own faces (the own-face rule, module doc)."""
        points = np.ascontiguousarray(points, np.float32).reshape(-1, 3)
        if (position is None) == (direction is None):
            raise ValueError("give the light's position or the sun's direction, not both")
        if self.count == 0 or len(points) == 0:
            return np.zeros(len(points), bool)
        if method not in ("auto", "bins", "tree"):
            raise ValueError(f"method must be auto, bins or tree; got {method!r}")
        key = (("point", tuple(map(float, position))) if position is not None
               else ("sun", tuple(map(float, direction))))
        if method == "tree" or (method == "auto" and key not in self._bins
                                and len(points) < BINS_MIN_RAYS_PER_TRIANGLE * self.count):
            if position is not None:
                directions = np.asarray(position, np.float32) - points
                far = np.sqrt(np.einsum("ij,ij->i", directions, directions))
                return self.occluded(points, directions, far, own=own)
            return self.occluded(points, np.broadcast_to(np.asarray(direction, np.float32),
                                                         points.shape), own=own)
        bins = self._bins.pop(key, None) or LightBins(self, position=position,
                                                      direction=direction)
        self._bins[key] = bins  # the most recently used last
        while len(self._bins) > LIGHT_BINS_KEPT:
            self._bins.pop(next(iter(self._bins)))
        if position is not None:
            directions = np.asarray(position, np.float32) - points
            far = np.sqrt(np.einsum("ij,ij->i", directions, directions))
        else:
            directions = np.broadcast_to(np.asarray(direction, np.float32), points.shape)
            far = np.inf
        origins, unit, near, far = self._rays(points, directions, far, None)
        return bins.occluded(origins, unit, near, far, own)

    def _batch(self, origins, unit, near, far, result, offset, closest, own=None):
        with np.errstate(all="ignore"):
            safe = np.where(np.abs(unit) < _TINY_DIRECTION,
                            np.copysign(np.float32(_TINY_DIRECTION), unit), unit)
            inverse = [np.ascontiguousarray(1.0 / safe[:, k], np.float32) for k in range(3)]
            o = [np.ascontiguousarray(origins[:, k]) for k in range(3)]
            d = [np.ascontiguousarray(unit[:, k]) for k in range(3)]
            ray = np.flatnonzero(far >= near)
            node = np.zeros(len(ray), np.int64)
            for level, (lo, hi) in enumerate(self._levels):
                # each surviving (ray, parent) pair is tested against both children, the
                # ray's data gathered once for the two
                inv = [c[ray] for c in inverse]
                org = [c[ray] for c in o]
                limit = far[ray]
                rays, nodes = [], []
                for child in ((node,) if level == 0 else (2 * node, 2 * node + 1)):
                    enter = np.full(len(ray), near, np.float32)
                    leave = limit.copy()
                    for k in range(3):
                        t0 = lo[k][child] - org[k]
                        t0 *= inv[k]
                        t1 = hi[k][child] - org[k]
                        t1 *= inv[k]
                        np.maximum(enter, np.minimum(t0, t1), out=enter)
                        np.minimum(leave, np.maximum(t0, t1), out=leave)
                    keep = np.flatnonzero(enter <= leave)
                    rays.append(ray[keep])
                    nodes.append(child[keep])
                ray = np.concatenate(rays) if len(rays) > 1 else rays[0]
                node = np.concatenate(nodes) if len(nodes) > 1 else nodes[0]
                if not len(ray):
                    return
            # leaves -> their triangles, then the exact test
            size = self.leaf_size
            ray = np.repeat(ray, size)
            tri = (np.repeat(node * size, size)
                   + np.tile(np.arange(size), len(node)))
            ray, tri, t, u, v = self._triangle_test(o, d, ray, tri, near, far, own)
            if not closest:
                result[offset + ray] = True
                return
            # closest per ray: sort the hits by (ray, t) and take each ray's first
            order = np.lexsort((t, ray))
            ray, tri, t, u, v = ray[order], tri[order], t[order], u[order], v[order]
            first = np.ones(len(ray), bool)
            first[1:] = ray[1:] != ray[:-1]
            ray = ray[first] + offset
            result.t[ray] = t[first]
            result.triangle[ray] = self.original[tri[first]]
            result.u[ray] = u[first]
            result.v[ray] = v[first]

    def _triangle_test(self, o, d, ray, tri, near, far, own=None):
        """The hits among (ray, triangle) pairs: (ray, tri, t, u, v) of those that hit.

        First the plane: the origin's signed distance to the triangle's plane and the
        distance t along the ray to it; only pairs that cross the plane beyond the self-hit
        distance and before far go on (most do not: a ray's own surface, the far side of a
        mesh). Then the own-face rule (own: ``OwnFaces``, ray indices as here), then
        Moller-Trumbore's barycentrics on the rest."""
        nx, ny, nz = (c[tri] for c in self._normal)
        ox, oy, oz = (c[ray] for c in o)
        dx, dy, dz = (c[ray] for c in d)
        height = self._offset[tri] - (ox * nx + oy * ny + oz * nz)  # origin to plane, along n
        t = height / (dx * nx + dy * ny + dz * nz)
        # the self-hit rule: the origin is farther than near from the plane (and t > near)
        keep = (np.abs(height) > near) & (t > near) & (t < far[ray])
        if own is not None:
            crossing = np.flatnonzero(keep)
            keep[crossing[own.excludes(ray[crossing], self._face[tri[crossing]])]] = False
        keep = np.flatnonzero(keep)
        ray, tri, t = ray[keep], tri[keep], t[keep]
        ox, oy, oz, dx, dy, dz = ox[keep], oy[keep], oz[keep], dx[keep], dy[keep], dz[keep]
        ax, ay, az = (c[tri] for c in self._a)
        e1x, e1y, e1z = (c[tri] for c in self._e1)
        e2x, e2y, e2z = (c[tri] for c in self._e2)
        px = dy * e2z - dz * e2y  # p = d x e2
        py = dz * e2x - dx * e2z
        pz = dx * e2y - dy * e2x
        det = e1x * px + e1y * py + e1z * pz
        inv_det = 1.0 / det
        sx, sy, sz = ox - ax, oy - ay, oz - az  # s = o - a
        u = (sx * px + sy * py + sz * pz) * inv_det
        qx = sy * e1z - sz * e1y  # q = s x e1
        qy = sz * e1x - sx * e1z
        qz = sx * e1y - sy * e1x
        v = (dx * qx + dy * qy + dz * qz) * inv_det
        edge = -BARYCENTRIC_TOLERANCE
        hit = np.flatnonzero((det != 0) & (u >= edge) & (v >= edge) & (u + v <= 1 - edge))
        return ray[hit], tri[hit], t[hit], u[hit], v[hit]


class LightBins:
    """A caster's triangles binned by direction as one light sees them: for a point light
    (or spot, or area light's centre) the six faces of a cube around it, each a grid of
    cells; for a sun a grid on the plane across its direction. A triangle is listed in
    every cell its projection's bounding box touches (``BIN_PAD`` wider, against rounding),
    so the triangle a shadow ray hits is always in the ray's own cell: the ray's hit point
    lies on the segment from the point to the light, so it projects where the point does.
    Occluders closer to a point light than the caster's min_distance are not binned.
    """

    def __init__(self, caster: RayCaster, *, position=None, direction=None):
        self.caster = caster
        slots = np.flatnonzero(caster.original >= 0)
        a = np.stack([c[slots] for c in caster._a], 1).astype(np.float64)
        corners = np.stack([a, a + np.stack([c[slots] for c in caster._e1], 1),
                            a + np.stack([c[slots] for c in caster._e2], 1)], 1)
        self.sun = position is None
        if self.sun:
            axis = -np.asarray(direction, np.float64)  # from the sun along its rays
            self.axis = axis / np.linalg.norm(axis)
            self.basis = _across(self.axis)
            uv = corners @ self.basis.T  # (t, 3, 2)
            lo, hi = uv.min(axis=1), uv.max(axis=1)
            self.origin = lo.min(axis=0)
            width = float(max((hi.max(axis=0) - self.origin).max(), 1e-30))
            rects = [(np.zeros(len(slots), np.int64), lo, hi, slots)]
        else:
            self.position = np.asarray(position, np.float64)
            relative = corners - self.position
            width = 2.0  # a cube face spans [-1, 1] in both directions
            rects = self._point_light_rects(relative, slots, caster.min_distance)
        # cells about the size of a typical triangle as the light sees it, so that a ray
        # meets a few triangles per layer of geometry in its direction
        sizes = np.concatenate([(r[2] - r[1]).max(axis=1) for r in rects])
        typical = float(np.percentile(sizes, LIGHT_BINS_SIZE_PERCENTILE)) if len(sizes) else width
        side = int(np.clip(width / max(typical, 1e-30), 1, LIGHT_BINS_MAX_SIDE))
        faces = 1 if self.sun else 6
        while True:
            self.shape = (faces, side, side)
            self.scale = side / width
            cells = [self._cells(r[1] - BIN_PAD) for r in rects], \
                [self._cells(r[2] + BIN_PAD) for r in rects]
            entries = sum(int(np.prod(h - l + 1, axis=1).sum()) for l, h in zip(*cells))
            if entries <= LIGHT_BINS_MAX_ENTRIES or side == 1:
                break
            side = max(side // 2, 1)
        self._index(rects, cells)

    # -- building ------------------------------------------------------------------------
    def _point_light_rects(self, relative, slots, near) -> list:
        """The rects of every cube face. A shadow ray's segment lies in the pyramid of its
        own direction (the cube face ``ray_cells`` picks), so a triangle strictly inside one
        face's pyramid (every corner's major axis the same, by a margin against rounding,
        and in front of ``near``) can only be hit by that face's rays: it is projected on
        that face alone, and only the triangles that straddle faces on all six. The lists
        are the same as projecting every triangle on every face (whose other projections
        fall outside the face), at about a sixth of the work."""
        size = np.abs(relative)  # (t, 3 corners, 3 axes)
        axis = size.argmax(axis=2)
        major = np.take_along_axis(relative, axis[..., None], 2)[..., 0]
        face = 2 * axis + (major < 0)
        second = np.sort(size, axis=2)[..., 1]
        clear = (np.abs(major) > second * (1.0 + FACE_MARGIN)) & (np.abs(major) > near)
        single = (face == face[:, :1]).all(axis=1) & clear.all(axis=1)
        rects = []
        for f in range(6):
            pick = ~single | (face[:, 0] == f)
            rects.append(self._cube_face_rects(relative[pick], f, slots[pick], near))
        return rects

    def _cube_face_rects(self, relative, face, slots, near):
        """(face ids, lo (m, 2), hi (m, 2), slots) of the triangles seen on one cube face:
        each triangle clipped to depth >= near along the face's axis, then projected."""
        axis, sign = face // 2, (1.0 if face % 2 == 0 else -1.0)
        others = [k for k in range(3) if k != axis]
        depth = sign * relative[:, :, axis]  # (t, 3)
        keep = (depth > near).any(axis=1)
        relative, depth, slots = relative[keep], depth[keep], slots[keep]
        points, valid = [], []
        for i in range(3):  # the corners in front, and where each edge crosses depth near
            j = (i + 1) % 3
            points.append(relative[:, i])
            valid.append(depth[:, i] > near)
            with np.errstate(all="ignore"):
                s = (near - depth[:, i]) / (depth[:, j] - depth[:, i])
                points.append(relative[:, i] + s[:, None] * (relative[:, j] - relative[:, i]))
            valid.append((depth[:, i] > near) != (depth[:, j] > near))
        points, valid = np.stack(points, 1), np.stack(valid, 1)  # (t, 6, 3), (t, 6)
        with np.errstate(all="ignore"):
            d = np.maximum(sign * points[:, :, axis], near)
            uv = points[:, :, others] / d[:, :, None]
        lo = np.where(valid[:, :, None], uv, np.inf).min(axis=1)
        hi = np.where(valid[:, :, None], uv, -np.inf).max(axis=1)
        inside = (hi >= -1).all(axis=1) & (lo <= 1).all(axis=1)
        return (np.full(inside.sum(), face, np.int64), lo[inside], hi[inside], slots[inside])

    def _cells(self, uv):
        """(n, 2) int64 cell coordinates of projected points (clamped into the grid)."""
        side = self.shape[1]
        start = self.origin if self.sun else -1.0
        cells = np.floor((uv - start) * self.scale)
        return np.clip(np.nan_to_num(cells), 0, side - 1).astype(np.int64)

    def _index(self, rects, cells):
        faces = np.concatenate([r[0] for r in rects])
        lo, hi = np.concatenate(cells[0]), np.concatenate(cells[1])
        slots = np.concatenate([r[3] for r in rects])
        side = self.shape[1]
        width, height = hi[:, 0] - lo[:, 0] + 1, hi[:, 1] - lo[:, 1] + 1
        counts = width * height
        entry = np.repeat(np.arange(len(slots)), counts)
        k = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
        u = lo[entry, 0] + k % width[entry]
        v = lo[entry, 1] + k // width[entry]
        cell = (faces[entry] * side + u) * side + v
        order = np.argsort(cell, kind="stable")
        self.triangles = slots[entry[order]]
        self.starts = np.zeros(int(np.prod(self.shape)) + 1, np.int64)
        np.cumsum(np.bincount(cell, minlength=len(self.starts) - 1), out=self.starts[1:])
        self.entries = len(self.triangles)

    # -- querying ------------------------------------------------------------------------
    def ray_cells(self, origins):
        """(n,) int64 the cell of each point's shadow ray."""
        if self.sun:
            cells = self._cells(origins.astype(np.float64) @ self.basis.T)
            return cells[:, 0] * self.shape[1] + cells[:, 1]
        r = origins.astype(np.float64) - self.position
        axis = np.argmax(np.abs(r), axis=1)
        rows = np.arange(len(r))
        major = r[rows, axis]
        face = 2 * axis + (major < 0)
        others = np.array([[1, 2], [0, 2], [0, 1]])[axis]
        with np.errstate(all="ignore"):
            uv = np.stack([r[rows, others[:, 0]], r[rows, others[:, 1]]], 1) / np.abs(major)[:, None]
        cells = self._cells(np.nan_to_num(uv))
        side = self.shape[1]
        return (face * side + cells[:, 0]) * side + cells[:, 1]

    def occluded(self, origins, unit, near, far, own=None) -> np.ndarray:
        caster = self.caster
        n = len(origins)
        blocked = np.zeros(n, bool)
        cell = self.ray_cells(origins)
        counts = self.starts[cell + 1] - self.starts[cell]
        counts[~(far >= near)] = 0
        o = [np.ascontiguousarray(origins[:, k]) for k in range(3)]
        d = [np.ascontiguousarray(unit[:, k]) for k in range(3)]
        total = np.cumsum(counts)
        start = 0
        with np.errstate(all="ignore"):
            while start < n:  # rays in batches of about PAIR_BATCH pairs
                before = total[start - 1] if start else 0
                stop = int(np.searchsorted(total, before + PAIR_BATCH, side="right"))
                stop = min(max(stop, start + 1), n)
                rays = np.arange(start, stop)
                c = counts[start:stop]
                ray = np.repeat(rays, c)
                k = np.arange(len(ray)) - np.repeat(np.cumsum(c) - c, c)
                tri = self.triangles[self.starts[cell[ray]] + k]
                blocked[caster._triangle_test(o, d, ray, tri, near, far, own)[0]] = True
                start = stop
        return blocked


def _across(axis) -> np.ndarray:
    """(2, 3) two unit vectors perpendicular to ``axis`` and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    first = np.cross(axis, helper)
    first /= np.linalg.norm(first)
    return np.stack([first, np.cross(axis, first)])
