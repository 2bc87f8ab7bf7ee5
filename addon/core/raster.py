"""The software rasterizer: a scene's meshes seen from a Blender camera, in numpy, no GPU.

``render`` takes ``meshes.Mesh`` objects (world space) and a ``camera.Camera``; steps 1-9
(triangulate, clip, project, cull, scan, the edge test, barycentrics, the z-test) are
``zbuffer.rasterize``'s, and step 10 is here:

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

from dataclasses import dataclass

import numpy as np

from . import frequencies, geometry, shadows
from .camera import Camera
from .looks import bind
from .zbuffer import FRAGMENT_BATCH, Surface, rasterize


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
    """(n, 3) float64 unit shading normals at the covered pixels: the corners' normals
    interpolated and renormalised, flipped towards the viewer on back faces."""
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
    """Render ``meshes`` (a list of ``meshes.Mesh``, world space) seen from ``camera``.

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
    shading = _Shading(model, params, lights, camera.view(), shadow_caster)
    needed = surface.count > 0 or buffers
    normals, bad = None, 0
    if frequency == "phong" and surface.count:
        normals = pixel_normals(surface, meshes)
        colors, bad = _pixel_colors(shading, surface, meshes, camera, normals, traced)
    elif frequency == "flat" and needed:
        colors = _face_colors(shading, meshes)[surface.face]
    elif frequency == "gouraud" and needed:
        colors = np.maximum(surface.interpolate(_corner_colors(shading, meshes)), 0)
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


class _Shading:
    """How ``render`` shades points: the look (bound and validated once, when a mesh first
    needs shading), the lights, the camera's view and the shadow caster."""

    def __init__(self, model, params, lights, view, caster):
        self.model, self.params, self.lights, self.view, self.caster = \
            model, params, lights, view, caster
        self._look = None

    def look(self):
        if self.model is None:
            raise ValueError("render needs a model to shade meshes that bring no colors")
        if self._look is None:
            self._look = bind(self.model, self.params)
        return self._look

    def shade(self, points, normals, own=None):
        """``shadows.shade`` of the points: a ShadeResult."""
        return shadows.shade(self.caster, self.look(), points, normals, self.lights,
                             self.view, own=own)


def _pixel_colors(shading: _Shading, surface: Surface, meshes, camera: Camera, normals,
                  traced):
    """Per pixel: (colors (n, 3) of the covered pixels, how many shade_points made black)."""
    positions = surface.positions().astype(np.float32)
    result = shading.shade(positions, normals.astype(np.float32))
    colors = result.colors
    if traced is not None and traced.active:
        colors = colors + _traced_terms(traced, surface, meshes, camera, positions,
                                        normals.astype(np.float32))
    return colors, result.bad


def _face_colors(shading: _Shading, meshes) -> np.ndarray:
    """Flat: (faces of every mesh, 3) a colour per face, given or shaded at its centroid."""
    per_face = []
    for mesh in meshes:
        if mesh.face_colors is not None:
            per_face.append(np.asarray(mesh.face_colors, np.float32))
        elif mesh.face_count:
            face_normals, _ = geometry.face_normals(mesh.positions, mesh.corner_verts,
                                                    mesh.face_offsets, np.float32)
            centroids = geometry.face_centroids(mesh.positions, mesh.corner_verts,
                                                mesh.face_offsets, np.float32)
            own = shadows.own_faces(shading.caster, mesh.name, mesh.face_offsets)
            per_face.append(shading.shade(centroids, face_normals, own=own).colors)
    return np.concatenate(per_face) if per_face else np.zeros((0, 3), np.float32)


def _corner_colors(shading: _Shading, meshes) -> np.ndarray:
    """Gouraud: (corners of every mesh, 3) a colour per corner: given per corner or per
    vertex, or shaded at the corners (split normals) or at the vertices."""
    per_corner = []
    for mesh in meshes:
        if mesh.corner_colors is not None:
            per_corner.append(np.asarray(mesh.corner_colors, np.float32))
        elif mesh.vertex_colors is not None:
            per_corner.append(np.asarray(mesh.vertex_colors, np.float32)[mesh.corner_verts])
        elif mesh.corner_normals is not None:
            corner_positions = np.asarray(mesh.positions)[mesh.corner_verts]
            own = shadows.own_faces(shading.caster, mesh.name, mesh.face_offsets,
                                    mesh.corner_verts, samples=mesh.corner_verts)
            per_corner.append(shading.shade(corner_positions, mesh.corner_normals,
                                            own=own).colors)
        elif len(mesh.corner_verts):
            vertex_normals = mesh.vertex_normals
            if vertex_normals is None:
                vertex_normals, _ = geometry.vertex_normals(
                    mesh.positions, mesh.corner_verts, mesh.face_offsets)
            own = shadows.own_faces(shading.caster, mesh.name, mesh.face_offsets,
                                    mesh.corner_verts, samples=np.arange(len(mesh.positions)))
            per_vertex = shading.shade(mesh.positions, vertex_normals, own=own).colors
            per_corner.append(per_vertex[mesh.corner_verts])
    return np.concatenate(per_corner) if per_corner else np.zeros((0, 3), np.float32)
