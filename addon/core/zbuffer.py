"""Steps 1-9 of the software rasterizer (``raster``): which triangle each pixel shows, and
where on it (perspective-correct weights of its corners), for meshes seen from a camera.

Each step is commented once where it happens:

    1. triangulate   every face becomes a fan from its first corner: (0, 1, 2), (0, 2, 3), ...
                     For triangles and quads this is what Blender's own tessellation does
                     (a quad splits along its 0-2 diagonal); n-gons of 5+ corners Blender
                     ear-clips instead, so a concave n-gon can differ.
    2. to camera     world -> camera space (Blender's: the camera looks down its -Z, +Y up)
    3. clip          Sutherland-Hodgman against the near plane (depth = clip_start) only;
                     a triangle crossing it becomes one or two triangles whose corners are
                     stored as weights of the original three corners, so every attribute
                     interpolates exactly as it would have on the unclipped triangle.
    4. project       camera -> pixel coordinates through Blender's view plane (lens, sensor,
                     sensor fit, shift, ortho scale, pixel aspect)
    5. cull          back faces (clockwise on screen) and degenerate triangles are dropped
    6. rows, spans   each triangle's pixel rows, and on each row the span its edges bound;
                     spans are expanded into fragments in batches (no loop per pixel or
                     per triangle, one Python loop per batch)
    7. edge test     exact coverage: three edge functions with the top-left rule, computed
                     from each edge's endpoints in a canonical order, so two triangles that
                     share an edge never both own, nor both miss, a pixel on it
    8. barycentrics  screen-space barycentrics, then perspective-correct ones (divided by
                     depth and renormalised); an orthographic camera needs no correction
    9. z-test        the nearest fragment per pixel wins (ties go to the earlier triangle
                     across batches); depth beyond clip_end is discarded

Pixels follow ``raster``'s conventions (row 0 at the top, centres at i + 0.5, j + 0.5).
Geometry is float64 inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .camera import Camera

#: Fragments (candidate pixels) expanded at once: about 100 bytes each while in flight.
FRAGMENT_BATCH = 1 << 19

#: Triangle rows expanded at once before their spans are cut into fragment batches.
ROW_BATCH = 1 << 18


def _fan_triangles(face_offsets):
    """(t, 3) corner indices and (t,) face of each fan triangle (step 1)."""
    face_offsets = np.asarray(face_offsets, dtype=np.int64)
    per_face = np.diff(face_offsets) - 2
    face = np.repeat(np.arange(per_face.size), per_face)
    k = np.arange(face.size) - np.repeat(np.cumsum(per_face) - per_face, per_face)
    first = face_offsets[:-1][face]
    return np.stack([first, first + k + 1, first + k + 2], axis=1), face


@dataclass
class _Scene:
    """All meshes as one list of corners and fan triangles (global indices)."""

    corner_positions: np.ndarray  # (C, 3) float64 world
    triangles: np.ndarray         # (T, 3) global corner indices
    triangle_face: np.ndarray     # (T,) global face index
    face_base: np.ndarray         # (meshes + 1,) first global face of each mesh
    corner_base: np.ndarray       # (meshes + 1,) first global corner of each mesh

    @classmethod
    def of(cls, meshes):
        positions, triangles, faces = [], [], []
        corner_base, face_base = [0], [0]
        for mesh in meshes:
            tris, face = _fan_triangles(mesh.face_offsets)
            positions.append(np.asarray(mesh.positions, np.float64)[mesh.corner_verts])
            triangles.append(tris + corner_base[-1])
            faces.append(face + face_base[-1])
            corner_base.append(corner_base[-1] + len(mesh.corner_verts))
            face_base.append(face_base[-1] + mesh.face_count)
        cat = (lambda parts, shape: np.concatenate(parts) if parts else np.zeros(shape))
        return cls(cat(positions, (0, 3)), cat(triangles, (0, 3)).astype(np.int64),
                   cat(faces, (0,)).astype(np.int64), np.array(face_base), np.array(corner_base))


# --------------------------------------------------------------------------- surface

@dataclass
class Surface:
    """What the z-buffer kept: for each of the n covered pixels, which triangle and where.

    pixels : (n,) int64 flat pixel index, row * width + column (row 0 at the top)
    depth : (n,) float64 distance along the view axis
    corners : (n, 3) int64 global corner indices of the original (unclipped) triangle
    weights : (n, 3) float64 perspective-correct barycentric weights of those corners
    face : (n,) int64 global face index (``face_base`` maps meshes to ranges)
    backfacing : (n,) bool (only ever True when culling is off)
    """

    width: int
    height: int
    pixels: np.ndarray
    depth: np.ndarray
    corners: np.ndarray
    weights: np.ndarray
    face: np.ndarray
    backfacing: np.ndarray
    scene: _Scene
    triangles_drawn: int = 0
    fragments: int = 0

    @property
    def count(self) -> int:
        return int(self.pixels.size)

    @property
    def coverage(self) -> np.ndarray:
        """(h, w) bool: which pixels some triangle covers."""
        mask = np.zeros(self.width * self.height, bool)
        mask[self.pixels] = True
        return mask.reshape(self.height, self.width)

    @property
    def mesh(self) -> np.ndarray:
        """(n,) int64: which mesh (index into the list given to rasterize) each pixel shows."""
        return np.searchsorted(self.scene.face_base, self.face, side="right") - 1

    def interpolate(self, corner_values) -> np.ndarray:
        """(n, k) float64: per-corner values (C, k) blended with the pixels' weights."""
        values = np.asarray(corner_values, dtype=np.float64)
        total = self.weights[:, 0, None] * values[self.corners[:, 0]]
        for j in (1, 2):
            total += self.weights[:, j, None] * values[self.corners[:, j]]
        return total

    def positions(self) -> np.ndarray:
        """(n, 3) float64 world positions (exactly on the triangle's plane)."""
        return self.interpolate(self.scene.corner_positions)

    def image(self, values, background=0.0, dtype=np.float32) -> np.ndarray:
        """(h, w, k) image of per-pixel values (n, k), ``background`` where nothing is."""
        values = np.asarray(values)
        if values.ndim == 1:
            values = values[:, None]
        out = np.empty((self.width * self.height, values.shape[1]), dtype)
        out[:] = background
        out[self.pixels] = values
        return out.reshape(self.height, self.width, values.shape[1])


def _clip_near(depths, near):
    """Step 3. (source triangle (m,), corner weights (m, 3, 3)) after clipping at ``near``.

    depths: (t, 3) each corner's depth. Row k of a weight matrix gives the output corner k
    as a blend of the source triangle's three corners; the winding is kept.
    """
    inside = depths >= near
    count = inside.sum(axis=1)
    eye = np.eye(3)
    whole = np.flatnonzero(count == 3)
    parts_source, parts_weights = [whole], [np.broadcast_to(eye, (whole.size, 3, 3))]
    for kept in (2, 1):
        tri = np.flatnonzero(count == kept)
        if tri.size == 0:
            continue
        # a = the odd corner out (outside when two are in, inside when one is); b, c follow
        a = np.argmin(inside[tri], axis=1) if kept == 2 else np.argmax(inside[tri], axis=1)
        b, c = (a + 1) % 3, (a + 2) % 3
        d = depths[tri]
        da, db, dc = (np.take_along_axis(d, i[:, None], 1)[:, 0] for i in (a, b, c))
        ea, eb, ec = eye[a], eye[b], eye[c]
        t_ab = ((near - da) / (db - da))[:, None]
        t_ac = ((near - da) / (dc - da))[:, None]
        p_ab = ea + t_ab * (eb - ea)
        p_ac = ea + t_ac * (ec - ea)
        if kept == 2:  # the quad p_ab, b, c, p_ac as two triangles
            parts_source += [tri, tri]
            parts_weights += [np.stack([p_ab, eb, ec], 1), np.stack([p_ab, ec, p_ac], 1)]
        else:
            parts_source.append(tri)
            parts_weights.append(np.stack([ea, p_ab, p_ac], 1))
    return np.concatenate(parts_source), np.concatenate(parts_weights).astype(np.float64)


def _edge_setup(x, y):
    """Step 7's coefficients: (A, B, C) each (m, 3) and top-left flags (m, 3), for edge k
    opposite corner k, scaled so that A x + B y + C > 0 inside and equals the signed
    double area times corner k's screen barycentric.

    Each edge's line is computed from its endpoints in a canonical (lexicographic) order and
    only then given its sign, so a shared edge yields exactly opposite values on its two
    triangles, and the top-left rule gives a pixel exactly on it to exactly one of them.
    """
    ax, ay = x[:, [1, 2, 0]], y[:, [1, 2, 0]]
    bx, by = x[:, [2, 0, 1]], y[:, [2, 0, 1]]
    swap = (ax > bx) | ((ax == bx) & (ay > by))
    ax, bx = np.where(swap, bx, ax), np.where(swap, ax, bx)
    ay, by = np.where(swap, by, ay), np.where(swap, ay, by)
    A = ay - by
    B = bx - ax
    C = ax * by - ay * bx
    area2 = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) - (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    sign = np.where(swap, -1.0, 1.0) * np.sign(area2)[:, None]
    A, B, C = A * sign, B * sign, C * sign
    top_left = (A > 0) | ((A == 0) & (B > 0))
    return A, B, C, top_left, area2


def _slices(counts, budget):
    """Consecutive [start, stop) ranges of ``counts`` each summing to about ``budget``."""
    if counts.size == 0:
        return []
    ends = np.cumsum(counts)
    cuts = np.searchsorted(ends, np.arange(budget, ends[-1], budget), side="left") + 1
    bounds = np.unique(np.concatenate([[0], np.minimum(cuts, counts.size), [counts.size]]))
    return list(zip(bounds[:-1], bounds[1:]))


def rasterize(meshes, camera: Camera, *, cull_backfaces: bool = True,
              fragment_batch: int = FRAGMENT_BATCH) -> Surface:
    """Steps 1-9: which triangle each pixel shows, with perspective-correct weights.

    meshes : iterable of ``meshes.Mesh`` (world space). An empty scene gives an empty Surface.
    Triangles with non-finite corners, zero screen area, or wholly outside the near / far
    planes are skipped; nothing here produces NaN.
    """
    scene = _Scene.of(list(meshes))
    screen = _Screen.of(scene, camera, cull_backfaces)
    buffer = _ZBuffer(camera.resolution_x, camera.resolution_y, camera.clip_end)
    for rows in _row_batches(screen, buffer.width, buffer.height):
        buffer.draw(rows, fragment_batch)
    return buffer.surface(screen, scene)


def _in_front(scene: _Scene, camera: Camera):
    """Steps 2 and 3: (source triangle (m,), corner weights (m, 3, 3), camera-space corners
    (m * 3, 3)) of the triangles within the clip range, clipped at the near plane."""
    # Step 2: every corner into camera space once.
    cam = camera.camera_from_world(scene.corner_positions)
    tri_cam = cam[scene.triangles]                    # (t, 3 corners, xyz)
    depths = -tri_cam[..., 2]
    finite = np.isfinite(tri_cam).all(axis=(1, 2))
    wanted = finite & (depths.max(axis=1) >= camera.clip_start) \
        & (depths.min(axis=1) <= camera.clip_end)
    candidates = np.flatnonzero(wanted)

    # Step 3: near-plane clipping; ``source`` indexes ``candidates``.
    source, blend = _clip_near(depths[candidates], camera.clip_start)
    source = candidates[source]
    points = np.einsum("mij,mjk->mik", blend, tri_cam[source]).reshape(-1, 3)
    return source, blend, points


@dataclass
class _Screen:
    """Steps 2-5: the m triangles left after clipping and culling, on screen. x, y (m, 3)
    their corners' pixel coordinates; the edge functions A x + B y + C, their thresholds
    (the top-left rule), 1 / depth and depth as rows (3, m); source (m,) the scene's
    triangle each came from and blend (m, 3, 3) its corners as weights of that triangle's;
    backfacing and was_clipped (m,) bool."""

    x: np.ndarray
    y: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    threshold: np.ndarray
    inverse_depth: np.ndarray
    depth: np.ndarray
    source: np.ndarray
    blend: np.ndarray
    backfacing: np.ndarray
    was_clipped: np.ndarray
    orthographic: bool

    @classmethod
    def of(cls, scene: _Scene, camera: Camera, cull_backfaces: bool) -> "_Screen":
        source, blend, points = _in_front(scene, camera)

        # Step 4: projection. inv_w is what barycentrics divide by for perspective correction.
        x, y, depth = camera.pixels_from_camera(points)
        x, y, depth = x.reshape(-1, 3), y.reshape(-1, 3), depth.reshape(-1, 3)
        if not camera.orthographic:
            depth = np.maximum(depth, camera.clip_start)  # clipped corners lie on the plane

        # Step 5: culling. Front faces are clockwise on the y-down screen (negative area).
        A, B, C, top_left, area2 = _edge_setup(x, y)
        with np.errstate(invalid="ignore"):
            keep = np.isfinite(area2) & (area2 != 0) & np.isfinite(x).all(1) & np.isfinite(y).all(1)
        if cull_backfaces:
            keep &= area2 < 0
        keep = np.flatnonzero(keep)
        x, y, depth, A, B, C, top_left = (a[keep] for a in (x, y, depth, A, B, C, top_left))
        source, blend, backfacing = source[keep], blend[keep], area2[keep] > 0
        was_clipped = (blend != np.eye(3)).any(axis=(1, 2))

        # Per-triangle, per-edge rows of 1-D arrays ((3, m) each), so every fragment-level
        # operation below runs on contiguous 1-D arrays.
        A, B, C, top_left = A.T.copy(), B.T.copy(), C.T.copy(), top_left.T
        # "e > 0" is "e >= the smallest positive double", so one >= serves both tie rules.
        threshold = np.where(top_left, 0.0, np.nextafter(0.0, 1.0))
        with np.errstate(divide="ignore"):
            inverse_depth = (1.0 / depth).T.copy()
        return cls(x, y, A, B, C, threshold, inverse_depth, depth.T.copy(), source, blend,
                   backfacing, was_clipped, camera.orthographic)


@dataclass
class _Rows:
    """Step 6, one batch: r rows of triangles. tri, row (r,) the triangle and pixel row;
    col0, span (r,) the first column and the number of columns its edges bound (with a
    pixel of margin each side: the exact edge test decides); a, g, threshold,
    inverse_depth, depth (3, r) the row's terms of the edge functions A x + (B y + C) and
    its triangle's thresholds and corner depths (depth None for a perspective camera)."""

    tri: np.ndarray
    row: np.ndarray
    col0: np.ndarray
    span: np.ndarray
    a: np.ndarray
    g: np.ndarray
    threshold: np.ndarray
    inverse_depth: np.ndarray
    depth: np.ndarray | None


def _row_batches(screen: _Screen, width: int, height: int):
    """Step 6: pixel rows whose centres (j + 0.5) lie within each triangle's y extent, in
    batches of about ROW_BATCH rows (each a ``_Rows``)."""
    x, y = screen.x, screen.y
    row0 = np.clip(np.ceil(y.min(axis=1) - 0.5), 0, height).astype(np.int64)
    row1 = np.clip(np.floor(y.max(axis=1) - 0.5), -1, height - 1).astype(np.int64)
    rows_per_tri = np.maximum(row1 - row0 + 1, 0)
    for t0, t1 in _slices(rows_per_tri, ROW_BATCH):
        counts = rows_per_tri[t0:t1]
        tri = np.repeat(np.arange(t0, t1), counts)
        row = row0[tri] + np.arange(tri.size) - np.repeat(np.cumsum(counts) - counts, counts)
        yc = row + 0.5
        # The span: where the row's centre line crosses the triangle's edges.
        xa, ya = x[tri], y[tri]
        xb, yb = xa[:, [1, 2, 0]], ya[:, [1, 2, 0]]
        with np.errstate(all="ignore"):
            crosses = ((ya - yc[:, None]) * (yb - yc[:, None]) <= 0) & (ya != yb)
            at = xa + (yc[:, None] - ya) * (xb - xa) / (yb - ya)
        left = np.where(crosses, at, np.inf).min(axis=1)
        right = np.where(crosses, at, -np.inf).max(axis=1)
        ok = np.isfinite(left) & np.isfinite(right)
        # one pixel of margin each side: the exact edge test below decides
        col0 = np.where(ok, np.clip(np.ceil(left - 0.5) - 1, 0, width), 0).astype(np.int64)
        col1 = np.where(ok, np.clip(np.floor(right - 0.5) + 1, -1, width - 1), -1).astype(np.int64)
        span = np.maximum(col1 - col0 + 1, 0)
        # The edge functions are A x + (B y + C); the bracket is fixed along a row.
        yield _Rows(tri, row, col0, span, screen.A[:, tri], screen.B[:, tri] * yc + screen.C[:, tri],
                    screen.threshold[:, tri], screen.inverse_depth[:, tri],
                    screen.depth[:, tri] if screen.orthographic else None)


class _ZBuffer:
    """Steps 7-9's buffers, per pixel: the nearest depth so far, the triangle (of the
    ``_Screen``) that owns the pixel and its three perspective-correct weights there."""

    def __init__(self, width: int, height: int, clip_end: float):
        self.width, self.height, self.clip_end = width, height, clip_end
        npix = width * height
        self.depth = np.full(npix, np.inf)
        self.owner = np.full(npix, -1, np.int64)
        self.weights = [np.zeros(npix) for _ in range(3)]
        self.fragments = 0

    def draw(self, rows: _Rows, fragment_batch: int) -> None:
        """Every fragment of these rows, in batches of about ``fragment_batch``."""
        for r0, r1 in _slices(rows.span, fragment_batch):
            n = rows.span[r0:r1]
            total = int(n.sum())
            if total == 0:
                continue
            self.fragments += total
            self._draw_fragments(rows, r0, r1, n, total)

    def _draw_fragments(self, rows: _Rows, r0, r1, n, total) -> None:
        """Steps 7-9 for the fragments of rows r0 to r1 (n columns each, ``total`` in all)."""

        def per_fragment(values):
            return np.repeat(values[..., r0:r1], n, axis=-1)

        column = np.arange(total) - np.repeat(np.cumsum(n) - n - rows.col0[r0:r1], n)
        pix = per_fragment(rows.row * self.width) + column
        frag_tri = per_fragment(rows.tri)
        # Step 7: the three edge functions and the top-left rule.
        e = per_fragment(rows.a) * (column + 0.5) + per_fragment(rows.g)
        inside = e >= per_fragment(rows.threshold)
        inside = inside[0] & inside[1] & inside[2]
        if not inside.all():
            e, pix, frag_tri = e[:, inside], pix[inside], frag_tri[inside]
            frag_sel = np.flatnonzero(inside)
        else:
            frag_sel = slice(None)
        # Step 8: screen barycentrics e / sum(e); perspective-correct ones divide each
        # by its corner's depth and renormalise; depth is then sum(e) / sum(e / d).
        total_e = e[0] + e[1] + e[2]
        if rows.depth is not None:  # orthographic
            lam = e / total_e
            z = (lam * per_fragment(rows.depth)[:, frag_sel]).sum(axis=0)
        else:
            q = e * per_fragment(rows.inverse_depth)[:, frag_sel]
            total_q = q[0] + q[1] + q[2]
            lam = q / total_q
            z = total_e / total_q
        self._keep_nearest(pix, frag_tri, lam, z)

    def _keep_nearest(self, pix, tri, lam, z) -> None:
        """Step 9: the z-test of fragments (pixel, triangle, weights, depth) against this and
        all earlier batches."""
        before = self.depth[pix]
        z = np.where(z <= self.clip_end, z, np.inf)
        np.minimum.at(self.depth, pix, z)
        win = np.flatnonzero((z < before) & (z == self.depth[pix]))
        # equal depths within one batch (coplanar overlaps) keep any one of them
        pix = pix[win]
        self.owner[pix] = tri[win]
        for k in range(3):
            self.weights[k][pix] = lam[k][win]

    def surface(self, screen: _Screen, scene: _Scene) -> Surface:
        """What the buffer kept, as weights of the scene's original (unclipped) corners."""
        covered = np.flatnonzero(self.owner >= 0)
        tri = self.owner[covered]
        corner_weights = np.stack([w[covered] for w in self.weights], axis=1)
        clipped = np.flatnonzero(screen.was_clipped[tri])
        if clipped.size:  # blend the clipped triangles' weights back onto the original corners
            corner_weights[clipped] = np.einsum("nk,nkj->nj", corner_weights[clipped],
                                                screen.blend[tri[clipped]])
        src = screen.source[tri]
        return Surface(self.width, self.height, covered, self.depth[covered],
                       scene.triangles[src], corner_weights, scene.triangle_face[src],
                       screen.backfacing[tri], scene, triangles_drawn=int(len(screen.source)),
                       fragments=self.fragments)
