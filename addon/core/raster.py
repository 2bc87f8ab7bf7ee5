"""The software rasterizer: a scene's meshes seen from a Blender camera, in numpy, no GPU.

Short enough to read in one sitting; each step is commented once where it happens:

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
   10. shade         flat: the face's color; Gouraud: corner colors interpolated; per pixel
                     ("phong"): position and normal interpolated, the normal renormalised,
                     and the model evaluated on all covered pixels in one shade_points call

Conventions (the same as the image file Blender writes):
    the image is (h, w, 3) float32 linear radiance, row 0 at the top, column 0 at the left;
    pixel (row j, column i) is sampled at its centre, x = i + 0.5, y = j + 0.5, where y
    grows downwards from the image's top edge. Front faces are counter-clockwise seen from
    their front (Blender's winding), so clockwise on this y-down screen.

Geometry is float64 inside; colors, positions and normals come out float32.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import frequencies, geometry, shadows
from .lighting import View
from .looks import bind

#: Shading frequencies, with the names the add-on's preferences use ("phong" = per pixel).

SENSOR_FITS = ("AUTO", "HORIZONTAL", "VERTICAL")

#: Fragments (candidate pixels) expanded at once: about 100 bytes each while in flight.
FRAGMENT_BATCH = 1 << 19

#: Triangle rows expanded at once before their spans are cut into fragment batches.
ROW_BATCH = 1 << 18


# --------------------------------------------------------------------------- camera

@dataclass
class Camera:
    """A camera in Blender's terms.

    world_from_camera : (4, 4) rigid transform; the camera looks down its local -Z with +Y
        up (Blender's ``matrix_world`` with its scale removed).
    orthographic : False for Blender's 'PERSP', True for 'ORTHO'.
    lens : focal length in mm; sensor_width, sensor_height in mm; sensor_fit 'AUTO' (the
        sensor width spans the larger image side), 'HORIZONTAL' (sensor_width spans the
        width) or 'VERTICAL' (sensor_height spans the height).
    ortho_scale : the orthographic view's extent in metres along the fitted side.
    shift_x, shift_y : lens shift in units of the fitted side's extent (Blender's).
    clip_start, clip_end : near and far clip depths along the view axis, metres.
    resolution_x, resolution_y : image size in pixels (after Blender's percentage).
    pixel_aspect_x, pixel_aspect_y : Blender's pixel aspect.
    """

    world_from_camera: np.ndarray = field(default_factory=lambda: np.eye(4))
    orthographic: bool = False
    lens: float = 50.0
    sensor_width: float = 36.0
    sensor_height: float = 24.0
    sensor_fit: str = "AUTO"
    ortho_scale: float = 6.0
    shift_x: float = 0.0
    shift_y: float = 0.0
    clip_start: float = 0.1
    clip_end: float = 100.0
    resolution_x: int = 1920
    resolution_y: int = 1080
    pixel_aspect_x: float = 1.0
    pixel_aspect_y: float = 1.0

    def __post_init__(self):
        m = np.array(self.world_from_camera, dtype=np.float64)
        if m.shape == (3, 4):
            m = np.vstack([m, [0.0, 0.0, 0.0, 1.0]])
        if m.shape != (4, 4) or not np.isfinite(m).all():
            raise ValueError(f"world_from_camera must be a finite 4x4 matrix; got shape {m.shape}")
        self.world_from_camera = m
        if self.sensor_fit not in SENSOR_FITS:
            raise ValueError(f"sensor_fit must be one of {', '.join(SENSOR_FITS)}; "
                             f"got {self.sensor_fit!r}")
        self.resolution_x, self.resolution_y = int(self.resolution_x), int(self.resolution_y)
        if self.resolution_x < 1 or self.resolution_y < 1:
            raise ValueError("resolution must be at least 1 x 1")
        if not 0 < self.clip_start < self.clip_end:
            raise ValueError("need 0 < clip_start < clip_end")
        if (self.ortho_scale if self.orthographic else self.lens) <= 0:
            raise ValueError("lens and ortho_scale must be positive")

    @classmethod
    def from_position_rotation(cls, position, rotation, **options) -> "Camera":
        """From a position (3,) and a 3x3 rotation whose columns are the camera's X, Y, Z axes."""
        m = np.eye(4)
        m[:3, :3] = np.asarray(rotation, dtype=np.float64)
        m[:3, 3] = np.asarray(position, dtype=np.float64)
        return cls(world_from_camera=m, **options)

    @classmethod
    def look_at(cls, position, target, up=(0.0, 0.0, 1.0), **options) -> "Camera":
        """A camera at ``position`` looking at ``target`` with ``up`` kept upwards on screen."""
        position = np.asarray(position, dtype=np.float64)
        back = position - np.asarray(target, dtype=np.float64)  # the camera's +Z
        back /= np.linalg.norm(back)
        right = np.cross(np.asarray(up, dtype=np.float64), back)
        if np.linalg.norm(right) < 1e-12:  # looking along ``up``: any right will do
            right = np.cross((0.0, 1.0, 0.0), back)
        right /= np.linalg.norm(right)
        return cls.from_position_rotation(position, np.stack([right, np.cross(back, right), back], 1),
                                          **options)

    @property
    def position(self) -> np.ndarray:
        return self.world_from_camera[:3, 3].copy()

    @property
    def rotation(self) -> np.ndarray:
        return self.world_from_camera[:3, :3].copy()

    @property
    def forward(self) -> np.ndarray:
        """(3,) unit world direction the camera looks along (its -Z axis)."""
        z = self.world_from_camera[:3, 2]
        return -z / np.linalg.norm(z)

    def view(self) -> View:
        """The View the shading models need (the eye, or the orthographic direction)."""
        if self.orthographic:
            return View(position=tuple(float(c) for c in self.position),
                        direction=tuple(float(c) for c in self.forward), orthographic=True)
        return View(position=tuple(float(c) for c in self.position),
                    direction=tuple(float(c) for c in self.forward))

    def view_plane(self):
        """(left, right, bottom, top) of the image in camera space: at depth 1 for a
        perspective camera (so tangents of the half angles), in metres for orthographic.

        This is Blender's ``BKE_camera_params_compute_viewplane`` (and Cycles'
        ``blender_camera_viewplane``): the fitted side spans sensor / lens (or ortho_scale),
        the other side follows the pixel aspect, and shift moves the plane by shift times
        the fitted side's extent.
        """
        width = self.resolution_x * self.pixel_aspect_x
        height = self.resolution_y * self.pixel_aspect_y
        fit = self.sensor_fit
        if fit == "AUTO":
            fit = "HORIZONTAL" if width >= height else "VERTICAL"
        if self.orthographic:
            extent = self.ortho_scale
        else:
            sensor = self.sensor_height if self.sensor_fit == "VERTICAL" else self.sensor_width
            extent = sensor / self.lens
        if fit == "HORIZONTAL":
            half_x, half_y = extent / 2, extent / 2 * height / width
        else:
            half_x, half_y = extent / 2 * width / height, extent / 2
        dx, dy = self.shift_x * extent, self.shift_y * extent
        return (-half_x + dx, half_x + dx, -half_y + dy, half_y + dy)

    def camera_from_world(self, points) -> np.ndarray:
        """(n, 3) float64 camera-space points (x right, y up, -z forward)."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        with np.errstate(invalid="ignore", over="ignore"):
            return (points - self.world_from_camera[:3, 3]) @ self.world_from_camera[:3, :3]

    def project(self, points):
        """World points -> (x, y, depth): pixel coordinates (x right, y down from the top
        edge; a pixel's centre is at i + 0.5, j + 0.5) and the depth along the view axis."""
        return self._pixels_from_camera(self.camera_from_world(points))

    def _pixels_from_camera(self, camera_points):
        depth = -camera_points[:, 2]
        if self.orthographic:
            u, v = camera_points[:, 0], camera_points[:, 1]
        else:
            with np.errstate(all="ignore"):
                u, v = camera_points[:, 0] / depth, camera_points[:, 1] / depth
        left, right, bottom, top = self.view_plane()
        x = (u - left) * (self.resolution_x / (right - left))
        y = (top - v) * (self.resolution_y / (top - bottom))
        return x, y, depth

    def pixel_rays(self):
        """Rays through every pixel centre: origins and unit directions, (h, w, 3) float64,
        row 0 at the top. Origins are on the near plane, as Cycles starts its rays."""
        left, right, bottom, top = self.view_plane()
        h, w = self.resolution_y, self.resolution_x
        u = left + (np.arange(w) + 0.5) * ((right - left) / w)
        v = top - (np.arange(h) + 0.5) * ((top - bottom) / h)
        uu, vv = np.meshgrid(u, v)
        rotation, eye = self.world_from_camera[:3, :3], self.world_from_camera[:3, 3]
        if self.orthographic:
            local = np.stack([uu, vv, np.full_like(uu, -self.clip_start)], -1)
            directions = np.broadcast_to(self.forward, local.shape).copy()
        else:
            local = np.stack([uu, vv, -np.ones_like(uu)], -1) * self.clip_start
            directions = local @ rotation.T
            directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
        return local @ rotation.T + eye, directions


# --------------------------------------------------------------------------- meshes

@dataclass
class Mesh:
    """One mesh in world space, in Blender's layout (see ``geometry``).

    positions (v, 3), corner_verts (c,), face_offsets (f + 1,). Normals: corner_normals
    (c, 3) if given (split normals), else vertex_normals (v, 3), else computed with
    ``geometry.vertex_normals``. Optional precomputed colors (linear, (.., 3)): face_colors
    (f, 3) are used at the flat frequency, corner_colors (c, 3) or vertex_colors (v, 3) at
    the Gouraud one, instead of shading the mesh; per pixel always shades.
    """

    positions: np.ndarray
    corner_verts: np.ndarray
    face_offsets: np.ndarray
    vertex_normals: np.ndarray | None = None
    corner_normals: np.ndarray | None = None
    vertex_colors: np.ndarray | None = None
    corner_colors: np.ndarray | None = None
    face_colors: np.ndarray | None = None
    name: str = ""

    def __post_init__(self):
        self.positions = np.asarray(self.positions)
        self.corner_verts = np.asarray(self.corner_verts, dtype=np.int64)
        self.face_offsets = np.asarray(self.face_offsets, dtype=np.int64)
        if self.face_offsets.size == 0:
            self.face_offsets = np.zeros(1, np.int64)
        v, c, f = len(self.positions), len(self.corner_verts), len(self.face_offsets) - 1
        if self.positions.ndim != 2 or self.positions.shape[1] != 3:
            raise ValueError(f"mesh {self.name!r}: positions must be (v, 3); got {self.positions.shape}")
        if self.face_offsets[0] != 0 or self.face_offsets[-1] != c \
                or np.any(np.diff(self.face_offsets) < 3):
            raise ValueError(f"mesh {self.name!r}: face_offsets must start at 0, end at "
                             "len(corner_verts) and give every face at least 3 corners")
        if c and (self.corner_verts.min() < 0 or self.corner_verts.max() >= v):
            raise ValueError(f"mesh {self.name!r}: corner_verts has indices outside positions")
        for name, rows in (("vertex_normals", v), ("corner_normals", c), ("vertex_colors", v),
                           ("corner_colors", c), ("face_colors", f)):
            value = getattr(self, name)
            if value is not None:
                value = np.asarray(value)
                if value.shape != (rows, 3):
                    raise ValueError(f"mesh {self.name!r}: {name} must be ({rows}, 3); "
                                     f"got {value.shape}")
                setattr(self, name, value)

    @property
    def face_count(self) -> int:
        return len(self.face_offsets) - 1

    def normals_at_corners(self) -> np.ndarray:
        """(c, 3) the normal each corner interpolates from."""
        if self.corner_normals is not None:
            return self.corner_normals
        normals = self.vertex_normals
        if normals is None:
            normals, _ = geometry.vertex_normals(self.positions, self.corner_verts,
                                                 self.face_offsets, np.float64)
        return np.asarray(normals)[self.corner_verts]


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

    meshes : iterable of :class:`Mesh` (world space). An empty scene gives an empty Surface.
    Triangles with non-finite corners, zero screen area, or wholly outside the near / far
    planes are skipped; nothing here produces NaN.
    """
    meshes = list(meshes)
    scene = _Scene.of(meshes)
    width, height = camera.resolution_x, camera.resolution_y
    npix = width * height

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

    # Step 4: projection. inv_w is what barycentrics divide by for perspective correction.
    x, y, depth = camera._pixels_from_camera(points)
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
    depth = depth.T.copy()

    zbuffer = np.full(npix, np.inf)
    owner = np.full(npix, -1, np.int64)
    weights = [np.zeros(npix) for _ in range(3)]
    fragments = 0

    # Step 6: pixel rows whose centres (j + 0.5) lie within each triangle's y extent.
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
        row_a = A[:, tri]
        row_g = B[:, tri] * yc + C[:, tri]
        row_t, row_r = threshold[:, tri], inverse_depth[:, tri]
        row_d = depth[:, tri] if camera.orthographic else None
        for r0, r1 in _slices(span, fragment_batch):
            n = span[r0:r1]
            total = int(n.sum())
            if total == 0:
                continue
            fragments += total

            def per_fragment(values):
                return np.repeat(values[..., r0:r1], n, axis=-1)

            column = np.arange(total) - np.repeat(np.cumsum(n) - n - col0[r0:r1], n)
            pix = per_fragment(row * width) + column
            frag_tri = per_fragment(tri)
            # Step 7: the three edge functions and the top-left rule.
            e = per_fragment(row_a) * (column + 0.5) + per_fragment(row_g)
            inside = e >= per_fragment(row_t)
            inside = inside[0] & inside[1] & inside[2]
            if not inside.all():
                e, pix, frag_tri = e[:, inside], pix[inside], frag_tri[inside]
                frag_sel = np.flatnonzero(inside)
            else:
                frag_sel = slice(None)
            # Step 8: screen barycentrics e / sum(e); perspective-correct ones divide each
            # by its corner's depth and renormalise; depth is then sum(e) / sum(e / d).
            total_e = e[0] + e[1] + e[2]
            if camera.orthographic:
                lam = e / total_e
                z = (lam * per_fragment(row_d)[:, frag_sel]).sum(axis=0)
            else:
                q = e * per_fragment(row_r)[:, frag_sel]
                total_q = q[0] + q[1] + q[2]
                lam = q / total_q
                z = total_e / total_q
            # Step 9: z-test against this and all earlier batches.
            before = zbuffer[pix]
            z = np.where(z <= camera.clip_end, z, np.inf)
            np.minimum.at(zbuffer, pix, z)
            win = np.flatnonzero((z < before) & (z == zbuffer[pix]))
            # equal depths within one batch (coplanar overlaps) keep any one of them
            pix = pix[win]
            owner[pix] = frag_tri[win]
            for k in range(3):
                weights[k][pix] = lam[k][win]

    covered = np.flatnonzero(owner >= 0)
    tri = owner[covered]
    corner_weights = np.stack([w[covered] for w in weights], axis=1)
    clipped = np.flatnonzero(was_clipped[tri])
    if clipped.size:  # blend the clipped triangles' weights back onto the original corners
        corner_weights[clipped] = np.einsum("nk,nkj->nj", corner_weights[clipped],
                                            blend[tri[clipped]])
    src = source[tri]
    return Surface(width, height, covered, zbuffer[covered], scene.triangles[src],
                   corner_weights, scene.triangle_face[src], backfacing[tri], scene,
                   triangles_drawn=int(len(keep)), fragments=fragments)


# --------------------------------------------------------------------------- render

@dataclass
class Frame:
    """image (h, w, 3) float32 linear radiance and the per-pixel buffers behind it:
    coverage (h, w) bool, depth (h, w) float32 (inf where empty), position and normal
    (h, w, 3) float32 (zero where empty; the normal is the interpolated, renormalised
    shading normal, flipped on back faces), face and mesh (h, w) int32 (-1 where empty),
    and ``bad``, the pixels shade_points made black."""

    image: np.ndarray
    coverage: np.ndarray
    depth: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    face: np.ndarray
    mesh: np.ndarray
    surface: Surface
    bad: int = 0


def _frequency(frequency: str) -> str:
    name = frequencies.ALIASES.get(frequency, frequency)
    if name not in frequencies.RENDERED:
        frequencies.check(frequency, frequencies.RENDERED)  # raises, naming what was typed
    return name


def pixel_normals(surface: Surface, meshes) -> np.ndarray:
    normals = [np.asarray(m.normals_at_corners(), np.float64) for m in meshes]
    per_corner = np.concatenate(normals) if normals else np.zeros((0, 3))
    unit, _ = geometry.unitize(surface.interpolate(per_corner))
    unit[surface.backfacing] *= -1  # seen from behind, as Cycles flips N towards the viewer
    return unit


def _traced_terms(traced, surface, meshes, camera, positions, normals):
    """(n, 3) the traced terms at the covered pixels, mesh by mesh (each its own params)."""
    if camera.orthographic:
        towards = np.broadcast_to(-camera.forward.astype(np.float32), positions.shape)
    else:
        towards = camera.position.astype(np.float32) - positions
        towards = towards / np.linalg.norm(towards, axis=1, keepdims=True)
    out = np.zeros_like(positions)
    mesh_of = surface.mesh
    for j in np.unique(mesh_of):
        rows = np.flatnonzero(mesh_of == j)
        out[rows] = traced.traced(traced.index_of(meshes[j]), positions[rows], normals[rows],
                                  towards[rows], entering=~surface.backfacing[rows])
    return out


def render(meshes, camera: Camera, model=None, lights=(), params: dict | None = None,
           frequency: str = "phong", *, background=(0.0, 0.0, 0.0), cull_backfaces: bool = True,
           buffers: bool = False, fragment_batch: int = FRAGMENT_BATCH, shadow_caster=None,
           traced=None):
    """Render ``meshes`` (a list of :class:`Mesh`, world space) seen from ``camera``.

    frequency : 'flat' (one color per face, ``shade_flat``), 'gouraud' (a color per vertex
        or per corner, ``shade_gouraud`` / ``shade_corners``, interpolated perspective-
        correctly) or 'phong' (alias 'pixel': the model evaluated at every covered pixel).
    model, lights, params : as for ``shade_points`` (``model`` a Look, or a model with its
        ``params``, bound once here); the view is the camera's. ``model`` may be None only
        when every mesh brings the colors its frequency needs.
    shadow_caster : a ``raycast.RayCaster`` of the scene's shadow casters (e.g.
        ``shadows.caster_of(meshes)``): every light with ``casts_shadow`` is blocked per
        pixel, face or vertex (as the frequency shades) where the caster is in the way.
        None: the classic formula, bit for bit.
    traced : a ``tracing.TracedScene`` holding these meshes: per pixel ('phong'), a model
        with traced terms (Whitted, Hall) adds its mirror and refracted rays, traced in
        that scene. None: local terms only.
    Returns the image (h, w, 3) float32 linear, row 0 at the top, pixel centres at
    (i + 0.5, j + 0.5); with ``buffers=True`` a :class:`Frame` with the buffers as well.
    """
    meshes = list(meshes)
    frequency = _frequency(frequency)
    surface = rasterize(meshes, camera, cull_backfaces=cull_backfaces,
                        fragment_batch=fragment_batch)
    view = camera.view()
    needed = surface.count > 0 or buffers
    bad = 0

    bound = []

    def need_model():
        """The look, bound (and validated) once, when a mesh first needs shading."""
        if model is None:
            raise ValueError("render needs a model to shade meshes that bring no colors")
        if not bound:
            bound.append(bind(model, params))
        return bound[0]

    normals = None
    if frequency == "phong" and surface.count:
        normals = pixel_normals(surface, meshes)
        positions = surface.positions().astype(np.float32)
        result = shadows.shade(shadow_caster, need_model(), positions,
                               normals.astype(np.float32), lights, view)
        colors, bad = result.colors, result.bad
        if traced is not None and traced.active:
            colors = colors + _traced_terms(traced, surface, meshes, camera, positions,
                                            normals.astype(np.float32))
    elif frequency == "flat" and needed:
        per_face = []
        for mesh in meshes:
            if mesh.face_colors is not None:
                per_face.append(np.asarray(mesh.face_colors, np.float32))
            elif mesh.face_count:
                face_normals, _ = geometry.face_normals(mesh.positions, mesh.corner_verts,
                                                        mesh.face_offsets, np.float32)
                centroids = geometry.face_centroids(mesh.positions, mesh.corner_verts,
                                                    mesh.face_offsets, np.float32)
                own = shadows.own_faces(shadow_caster, mesh.name, mesh.face_offsets)
                per_face.append(shadows.shade(shadow_caster, need_model(), centroids,
                                              face_normals, lights, view, own=own).colors)
        per_face = np.concatenate(per_face) if per_face else np.zeros((0, 3), np.float32)
        colors = per_face[surface.face]
    elif frequency == "gouraud" and needed:
        per_corner = []
        for mesh in meshes:
            if mesh.corner_colors is not None:
                per_corner.append(np.asarray(mesh.corner_colors, np.float32))
            elif mesh.vertex_colors is not None:
                per_corner.append(np.asarray(mesh.vertex_colors, np.float32)[mesh.corner_verts])
            elif mesh.corner_normals is not None:
                corner_positions = np.asarray(mesh.positions)[mesh.corner_verts]
                own = shadows.own_faces(shadow_caster, mesh.name, mesh.face_offsets,
                                        mesh.corner_verts, samples=mesh.corner_verts)
                per_corner.append(shadows.shade(shadow_caster, need_model(), corner_positions,
                                                mesh.corner_normals, lights, view,
                                                own=own).colors)
            elif len(mesh.corner_verts):
                vertex_normals = mesh.vertex_normals
                if vertex_normals is None:
                    vertex_normals, _ = geometry.vertex_normals(
                        mesh.positions, mesh.corner_verts, mesh.face_offsets)
                own = shadows.own_faces(shadow_caster, mesh.name, mesh.face_offsets,
                                        mesh.corner_verts,
                                        samples=np.arange(len(mesh.positions)))
                per_vertex = shadows.shade(shadow_caster, need_model(), mesh.positions,
                                           vertex_normals, lights, view, own=own).colors
                per_corner.append(per_vertex[mesh.corner_verts])
        per_corner = np.concatenate(per_corner) if per_corner else np.zeros((0, 3), np.float32)
        colors = np.maximum(surface.interpolate(per_corner), 0)
    else:
        colors = np.zeros((0, 3), np.float32)

    image = surface.image(colors, background)
    if not buffers:
        return image
    if normals is None:
        normals = pixel_normals(surface, meshes)
    ids = np.stack([surface.face, surface.mesh], 1)
    id_image = surface.image(ids, -1, np.int32)
    return Frame(image=image, coverage=surface.coverage,
                 depth=surface.image(surface.depth, np.inf)[..., 0],
                 position=surface.image(surface.positions()),
                 normal=surface.image(normals), face=id_image[..., 0], mesh=id_image[..., 1],
                 surface=surface, bad=bad)
