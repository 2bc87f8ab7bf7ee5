"""Small meshes built in numpy, in Blender's layout (see ``geometry``): for tests, the
CLI's shade-sphere and benchmarks when no Blender scene is at hand."""

from __future__ import annotations

import numpy as np


def uv_sphere(segments: int = 32, rings: int = 16, radius: float = 1.0):
    """A UV sphere like Blender's: quads, with triangle fans at the poles.

    Returns positions (v, 3) float32, corner_verts (c,) int32, face_offsets (f + 1,) int32,
    and the exact unit normals (v, 3) float32 (the sphere's, not the faceted mesh's).
    """
    theta = np.linspace(0, np.pi, rings + 1)[1:-1]  # polar angle of the inner rings
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring_points = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1)
    normals = np.concatenate([[[0, 0, 1]], ring_points.reshape(-1, 3), [[0, 0, -1]]])
    top, bottom = 0, len(normals) - 1

    def ring(i, j):
        return 1 + i * segments + (j % segments)

    faces = [[top, ring(0, j + 1), ring(0, j)] for j in range(segments)]
    for i in range(rings - 2):
        faces += [[ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j)]
                  for j in range(segments)]
    faces += [[bottom, ring(rings - 2, j), ring(rings - 2, j + 1)] for j in range(segments)]
    faces = [f[::-1] for f in faces]  # counter-clockwise seen from outside: normals point out
    corner_verts = np.concatenate(faces).astype(np.int32)
    face_offsets = np.concatenate([[0], np.cumsum([len(f) for f in faces])]).astype(np.int32)
    return ((normals * radius).astype(np.float32), corner_verts, face_offsets,
            normals.astype(np.float32))


def grid(count: int = 10, size: float = 2.0, z: float = 0.0):
    """A flat square of count x count quads facing +Z, centred on the origin."""
    axis = np.linspace(-size / 2, size / 2, count + 1)
    x, y = np.meshgrid(axis, axis, indexing="ij")
    positions = np.stack([x, y, np.full_like(x, z)], -1).reshape(-1, 3).astype(np.float32)
    i, j = np.meshgrid(np.arange(count), np.arange(count), indexing="ij")
    v = (i * (count + 1) + j).ravel()
    corner_verts = np.stack([v, v + count + 1, v + count + 2, v + 1], -1).ravel().astype(np.int32)
    face_offsets = np.arange(0, corner_verts.size + 1, 4, dtype=np.int32)
    return positions, corner_verts, face_offsets


def torus(major_segments: int = 48, minor_segments: int = 12, major_radius: float = 1.0,
          minor_radius: float = 0.25):
    """A torus around +Z like Blender's: quads. Returns positions (v, 3) float32,
    corner_verts (c,) int32, face_offsets (f + 1,) int32 and the exact unit normals."""
    u = np.linspace(0, 2 * np.pi, major_segments, endpoint=False)
    v = np.linspace(0, 2 * np.pi, minor_segments, endpoint=False)
    uu, vv = np.meshgrid(u, v, indexing="ij")
    normals = np.stack([np.cos(vv) * np.cos(uu), np.cos(vv) * np.sin(uu), np.sin(vv)], -1)
    centre = np.stack([np.cos(uu), np.sin(uu), np.zeros_like(uu)], -1) * major_radius
    positions = (centre + minor_radius * normals).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(major_segments), np.arange(minor_segments), indexing="ij")

    def index(a, b):
        return (a % major_segments) * minor_segments + (b % minor_segments)

    corner_verts = np.stack([index(i, j), index(i + 1, j), index(i + 1, j + 1),
                             index(i, j + 1)], -1).ravel().astype(np.int32)
    face_offsets = np.arange(0, corner_verts.size + 1, 4, dtype=np.int32)
    return (positions.astype(np.float32), corner_verts, face_offsets,
            normals.reshape(-1, 3).astype(np.float32))
