"""The small meshes: their counts (hand-computed), closed and consistently wound surfaces
(every edge used once each way), normals pointing out, and where their points lie."""

from collections import Counter

import numpy as np
import pytest

from addon.core import geometry, primitives


def directed_edges(corner_verts, face_offsets) -> Counter:
    edges = Counter()
    for f in range(len(face_offsets) - 1):
        face = list(corner_verts[face_offsets[f]:face_offsets[f + 1]])
        edges.update(zip(face, face[1:] + face[:1]))
    return edges


def assert_closed_and_consistent(corner_verts, face_offsets):
    edges = directed_edges(corner_verts, face_offsets)
    assert set(edges.values()) == {1}  # no edge twice the same way: one winding
    assert all((b, a) in edges for a, b in edges)  # every edge has its twin: closed


def test_uv_sphere_counts_and_layout():
    positions, corners, offsets, normals = primitives.uv_sphere(8, 4, radius=2.0)
    # two poles and rings - 1 rings of segments; 2 fans of triangles, rings - 2 rows of quads
    assert positions.shape == normals.shape == (2 + 3 * 8, 3)
    assert len(offsets) - 1 == 2 * 8 + 2 * 8 and len(corners) == 2 * 8 * 3 + 2 * 8 * 4
    assert positions.dtype == normals.dtype == np.float32
    assert corners.dtype == offsets.dtype == np.int32
    np.testing.assert_allclose(np.linalg.norm(positions, axis=1), 2.0, rtol=1e-6)
    np.testing.assert_allclose(positions, 2.0 * normals, rtol=1e-6, atol=1e-6)
    assert positions[0].tolist() == [0, 0, 2] and positions[-1].tolist() == [0, 0, -2]


@pytest.mark.parametrize("mesh", ["uv_sphere", "torus"])
def test_closed_meshes_are_wound_with_their_normals_out(mesh):
    positions, corners, offsets, normals = getattr(primitives, mesh)()
    assert_closed_and_consistent(corners, offsets)
    face_normals, valid = geometry.face_normals(positions, corners, offsets, np.float64)
    assert valid.all()
    # each face's normal agrees with the exact normals at its corners
    per_face = np.add.reduceat(normals[corners].astype(np.float64), offsets[:-1], axis=0)
    assert (np.sum(face_normals * per_face, axis=1) > 0).all()


def test_torus_points_lie_at_the_minor_radius_from_the_major_circle():
    positions, corners, offsets, normals = primitives.torus(8, 4, 1.5, 0.25)
    assert positions.shape == (32, 3) and len(offsets) - 1 == 32 and len(corners) == 128
    radial = np.linalg.norm(positions[:, :2], axis=1) - 1.5
    np.testing.assert_allclose(np.hypot(radial, positions[:, 2]), 0.25, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-6)


def test_grid_is_a_flat_square_facing_up():
    positions, corners, offsets = primitives.grid(3, 2.0, z=1.0)
    assert positions.shape == (16, 3) and len(offsets) - 1 == 9 and len(corners) == 36
    assert positions[:, 2].tolist() == [1.0] * 16
    assert positions[:, :2].min() == -1.0 and positions[:, :2].max() == 1.0
    face_normals, _ = geometry.face_normals(positions, corners, offsets, np.float64)
    np.testing.assert_allclose(face_normals, np.tile([0.0, 0.0, 1.0], (9, 1)))
    edges = directed_edges(corners, offsets)
    assert set(edges.values()) == {1}
    assert sum((b, a) not in edges for a, b in edges) == 4 * 3  # the boundary: 12 edges
