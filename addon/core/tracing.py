"""Whitted's and Hall's traced terms for the rasterizer: mirror and refracted rays, traced.

    scene = TracedScene(meshes, model, lights, params=[...], world=(0, 0, 0), depth=2)
    colors += scene.traced(mesh, positions, normals, view_directions)      # (n, 3)

From each shaded point, a model with ``[formula.traced]`` (Model.traced) sends a mirror
ray R = 2 (N.V) N - V weighted by its ``reflection`` color and a refracted ray (Snell's law
with its ``ior``; none under total internal reflection) weighted by ``transmission``. Each
ray's closest hit (``raycast.RayCaster.intersect``, the one ray caster) is shaded with the
hit mesh's own parameters: the model's local terms seen from where the ray came (with
shadows when the scene has them), plus its own traced terms, recursively, ``depth`` rays
deep (Cycles' Glossy and Transmission bounces mean the same). A ray that leaves the scene
takes the world's color. Hall's ``filter`` T multiplies a refracted ray that enters a mesh
by T^d, d the distance to where it next meets the mesh (inside the medium); outside, the
medium is clear.

Shapes: positions, normals, view_directions (n, 3) float32 (unit normals facing the
viewer, unit directions towards it); colors (n, 3) float32 linear.
"""

from __future__ import annotations

import numpy as np

from . import shading, shadows
from .lighting import View
from .looks import Look
from .raycast import RayCaster, triangulate

#: Default number of traced bounces (Cycles' default Glossy bounces is 4; 2 is Whitted's
#: figures' mirror-in-mirror depth and keeps the rasterizer quick).
DEFAULT_DEPTH = 2


class TracedScene:
    """Everything the traced rays see: the meshes (``meshes.Mesh``, world space) with each
    mesh's parameters, one model, the lights, the world color and the depth. params: per
    mesh a dict (or None: the defaults) or a Look of ``model``, bound once here.

    shadow_caster: the RayCaster that shadows the hits (lights that ``casts_shadow``), e.g.
    ``scene.caster`` itself (every mesh casts); None: hits are shaded without shadows.
    """

    def __init__(self, meshes, model, lights=(), params=None, *, world=(0.0, 0.0, 0.0),
                 depth: int = DEFAULT_DEPTH, shadow_caster=None):
        self.meshes = list(meshes)
        self.model = model
        self.lights = list(lights)
        self.params = list(params) if params is not None else [None] * len(self.meshes)
        self.looks = [p if isinstance(p, Look) else Look(model, p) for p in self.params]
        self.world = np.asarray(world, np.float32)
        self.depth = int(depth)
        corner_positions, corner_normals, triangles, owner = [], [], [], []
        offset = 0
        for k, mesh in enumerate(self.meshes):
            corners = np.asarray(mesh.positions, np.float64)[mesh.corner_verts]
            tris = triangulate(np.arange(len(corners)), mesh.face_offsets)
            corner_positions.append(corners)
            corner_normals.append(np.asarray(mesh.normals_at_corners(), np.float64))
            triangles.append(tris + offset)
            owner.append(np.full(len(tris), k))
            offset += len(corners)
        empty = not corner_positions
        self._positions = np.zeros((0, 3)) if empty else np.concatenate(corner_positions)
        self._normals = np.zeros((0, 3)) if empty else np.concatenate(corner_normals)
        self._triangles = np.zeros((0, 3), np.int64) if empty else np.concatenate(triangles)
        self._owner = np.zeros(0, np.int64) if empty else np.concatenate(owner)
        #: the ray caster of the whole scene, also the shadow caster of its hits
        self.caster = RayCaster(self._positions, self._triangles)
        self.shadow_caster = shadow_caster
        self._index = {id(m): k for k, m in enumerate(self.meshes)}
        terms = model.traced
        self._keys = [key for key in ("reflection", "transmission", "ior", "filter")
                      if key in terms]

    @property
    def active(self) -> bool:
        """Whether the model has traced terms and rays may be traced at all."""
        return bool(self._keys) and self.depth > 0

    def index_of(self, mesh) -> int:
        return self._index[id(mesh)]

    # -- the traced terms at shaded points --------------------------------------------
    def traced(self, mesh_index: int, positions, normals, view_directions, depth=None,
               entering=None):
        """(n, 3) float32: the traced terms at points of mesh ``mesh_index``. normals face
        the viewer; entering (n,) bool: the point's front side faces the viewer (default
        all True: primary pixels are front faces)."""
        depth = self.depth if depth is None else depth
        n = len(positions)
        out = np.zeros((n, 3), np.float32)
        if not self._keys or depth <= 0 or n == 0:
            return out
        positions = np.asarray(positions, np.float32)
        normals = np.asarray(normals, np.float32)
        view = np.asarray(view_directions, np.float32)
        entering = np.ones(n, bool) if entering is None else entering
        values = dict(zip(self._keys, shading.evaluate_expressions(
            self.looks[mesh_index], [self.model.traced[k] for k in self._keys], positions,
            normals, view)))
        cos = np.einsum("ij,ij->i", normals, view)
        if "reflection" in values:
            weight = values["reflection"]
            rows = np.flatnonzero(weight.max(axis=1) > 0)
            if len(rows):
                mirror = 2 * cos[rows, None] * normals[rows] - view[rows]
                color, _ = self._radiance_along(positions[rows], mirror, depth - 1)
                out[rows] += weight[rows] * color
        if "transmission" in values:
            weight = values["transmission"]
            ior = values["ior"][:, 0] if "ior" in values else np.ones(n, np.float32)
            eta = np.where(entering, 1.0 / ior, ior)
            k = 1 - eta * eta * (1 - cos * cos)
            rows = np.flatnonzero((weight.max(axis=1) > 0) & (k >= 0))  # none under TIR
            if len(rows):
                e, c = eta[rows, None], cos[rows, None]
                refracted = -e * view[rows] + (e * c - np.sqrt(k[rows, None])) * normals[rows]
                color, distance = self._radiance_along(positions[rows], refracted, depth - 1)
                if "filter" in values:  # through the medium to where the ray next meets it
                    inside = entering[rows] & np.isfinite(distance)
                    color[inside] *= values["filter"][rows][inside] ** distance[inside, None]
                out[rows] += weight[rows] * color
        return out

    # -- one bounce ----------------------------------------------------------------------
    def _radiance_along(self, origins, directions, depth):
        """(colors (n, 3) float32, hit distance (n,) inf where none) arriving at the
        origins from along the directions: the world where nothing is hit, else the hit
        point shaded by its mesh's model (local terms, shadows, and traced terms to
        ``depth``)."""
        directions = directions / np.linalg.norm(directions, axis=1, keepdims=True)
        hits = self.caster.intersect(origins, directions)
        colors = np.broadcast_to(self.world, (len(origins), 3)).astype(np.float32)
        found = np.flatnonzero(hits.hit)
        if not len(found):
            return colors, hits.t
        tri = hits.triangle[found]
        u, v = hits.u[found, None], hits.v[found, None]
        corners = self._triangles[tri]
        a, b, c = (self._positions[corners[:, i]] for i in range(3))
        point = ((1 - u - v) * a + u * b + v * c).astype(np.float32)
        normal = ((1 - u - v) * self._normals[corners[:, 0]] + u * self._normals[corners[:, 1]]
                  + v * self._normals[corners[:, 2]])
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-30)
        d = directions[found]
        front = np.einsum("ij,ij->i", np.cross(b - a, c - a), d) < 0  # the ray meets its front
        normal[~front] *= -1  # shading normal towards where the ray came from
        normal = normal.astype(np.float32)
        towards = (-d).astype(np.float32)
        owner = self._owner[tri]
        for k in np.unique(owner):
            rows = np.flatnonzero(owner == k)
            result = shadows.shade(self.shadow_caster, self.looks[k], point[rows],
                                   normal[rows], self.lights, View(),
                                   view_directions=towards[rows])
            color = result.colors
            if depth > 0:
                color = color + self.traced(k, point[rows], normal[rows], towards[rows], depth,
                                            entering=front[rows])
            colors[found[rows]] = color
        return colors, hits.t
