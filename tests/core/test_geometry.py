"""Face normals (Newell), centroids, vertex normals, and the flat / Gouraud / corner passes."""

import math

import numpy as np
import pytest

from addon.core import (Light, View, bundled, face_centroids, face_normals, shade_corners,
                        shade_flat, shade_gouraud, shade_points, vertex_normals)
from addon.core import primitives

SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)


def test_newell_normal_of_a_quad_and_a_triangle():
    normals, valid = face_normals(SQUARE, [0, 1, 2, 0, 2, 3, 1], [0, 4, 7])
    assert valid.all()
    np.testing.assert_allclose(normals, [[0, 0, 1], [0, 0, 1]], atol=1e-7)


def test_concave_ngon_gets_the_right_normal():
    # an L-shaped hexagon in the XY plane, counter-clockwise: its first three corners
    # turn the other way (a concave corner), which fools a cross product of two edges
    L = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], np.float32)
    order = [3, 4, 5, 0, 1, 2]  # start at the concave corner
    normals, valid = face_normals(L, order, [0, 6])
    assert valid[0]
    np.testing.assert_allclose(normals[0], [0, 0, 1], atol=1e-7)


def test_tilted_nonplanar_quad_normal_is_the_average_orientation():
    quad = np.array([[0, 0, 0], [1, 0, 0.1], [1, 1, 0], [0, 1, 0.1]], np.float64)
    (n,), _ = face_normals(quad, [0, 1, 2, 3], [0, 4])
    assert n[2] > 0.98 and math.isclose(np.linalg.norm(n), 1.0, rel_tol=1e-12)


def test_far_from_the_origin_the_normal_stays_accurate():
    far = SQUARE * 1e-3 + np.float32(1e4)  # a 1 mm quad 10 km away, in float32
    (n,), valid = face_normals(far, [0, 1, 2, 3], [0, 4])
    assert valid[0]
    np.testing.assert_allclose(n, [0, 0, 1], atol=1e-3)


@pytest.mark.parametrize("positions", [
    [[0, 0, 0], [1, 0, 0], [2, 0, 0]],  # collinear
    [[1, 1, 1], [1, 1, 1], [1, 1, 1]],  # one point
    [[0, 0, 0], [1, 0, 0], [np.nan, 0, 0]],
])
def test_degenerate_faces_get_zero_normals_and_are_invalid(positions):
    normals, valid = face_normals(np.array(positions, np.float32), [0, 1, 2], [0, 3])
    assert not valid[0] and np.all(normals == 0)


def test_centroid_is_the_vertex_mean():
    np.testing.assert_allclose(face_centroids(SQUARE, [0, 1, 2, 3], [0, 4]), [[0.5, 0.5, 0]])


def test_vertex_normals_of_a_sphere_point_outwards():
    positions, corner_verts, face_offsets, exact = primitives.uv_sphere(32, 16)
    normals, valid = vertex_normals(positions, corner_verts, face_offsets)
    assert valid.all()
    assert np.min(np.sum(normals * exact, axis=1)) > 0.99


def test_loose_vertex_has_no_normal():
    positions = np.vstack([SQUARE, [[5, 5, 5]]])
    _, valid = vertex_normals(positions, [0, 1, 2, 3], [0, 4])
    assert list(valid) == [True, True, True, True, False]


@pytest.mark.parametrize("bad_offsets", [[0, 4, 6], [1, 4], [0, 2, 4]])
def test_inconsistent_topology_is_refused(bad_offsets):
    with pytest.raises(ValueError, match="face_offsets"):
        face_normals(SQUARE, [0, 1, 2, 3], bad_offsets)


LIGHTS = [Light("POINT", 500.0, position=(2, -3, 4)), Light("SUN", 1.0, direction=(0, 1, -1))]
VIEW = View(position=(0, -5, 2))


def test_flat_is_one_color_per_face_from_its_normal_at_its_centroid():
    positions, corner_verts, face_offsets, _ = primitives.uv_sphere(12, 6)
    model = bundled()["blinn_phong"]
    flat = shade_flat(model, positions, corner_verts, face_offsets, LIGHTS, VIEW)
    assert flat.colors.shape == (len(face_offsets) - 1, 3) and flat.bad == 0
    normals, _ = face_normals(positions, corner_verts, face_offsets)
    centroids = face_centroids(positions, corner_verts, face_offsets)
    direct = shade_points(model, centroids, normals, LIGHTS, VIEW).colors
    np.testing.assert_array_equal(flat.colors, direct)


def test_gouraud_is_one_color_per_vertex():
    positions, _, _, normals = primitives.uv_sphere(12, 6)
    result = shade_gouraud(bundled()["phong"], positions, normals, LIGHTS, VIEW)
    assert result.colors.shape == (len(positions), 3) and result.colors.dtype == np.float32


def test_split_normals_keep_a_hard_edge():
    """Two faces meeting at a right angle share an edge; per-corner normals give the shared
    vertices two different colors, one per face."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 0, -1], [1, 1, -1]],
                         np.float32)
    corner_verts = np.array([0, 1, 2, 3, 1, 4, 5, 2])
    face_offsets = np.array([0, 4, 8])
    normals, _ = face_normals(positions, corner_verts, face_offsets)
    corner_normals = np.repeat(normals, 4, axis=0)
    light = [Light("POINT", 300.0, position=(3, 0.5, 1))]
    result = shade_corners(bundled()["lambert"], positions, corner_verts, corner_normals, light,
                           VIEW)
    top_corner_of_vertex_1, side_corner_of_vertex_1 = result.colors[1], result.colors[4]
    assert not np.allclose(top_corner_of_vertex_1, side_corner_of_vertex_1)
    # and each equals the point shaded with its own face's normal
    expected = shade_points(bundled()["lambert"], positions[[1, 1]], normals, light, VIEW).colors
    np.testing.assert_array_equal(result.colors[[1, 4]], expected)


def test_float64_on_request():
    positions, _, _, normals = primitives.uv_sphere(8, 4)
    result = shade_gouraud(bundled()["lambert"], positions, normals, LIGHTS, VIEW,
                           dtype=np.float64)
    assert result.colors.dtype == np.float64


def test_results_do_not_depend_on_chunking():
    positions, _, _, normals = primitives.uv_sphere(64, 32)
    model = bundled()["cook_torrance"]
    whole = shade_points(model, positions, normals, LIGHTS, VIEW, chunk=1 << 20).colors
    pieces = shade_points(model, positions, normals, LIGHTS, VIEW, chunk=37).colors
    np.testing.assert_array_equal(whole, pieces)


def test_unit_normals_skip_normalize_and_still_catch_zero_normals():
    positions, _, _, normals = primitives.uv_sphere(32, 16)
    normals[5] = 0  # a zero normal must stay black and counted
    model = bundled()["blinn_phong"]
    full = shade_points(model, positions, normals, LIGHTS, VIEW)
    fast = shade_points(model, positions, normals, LIGHTS, VIEW, unit_normals=True)
    assert fast.operations < full.operations
    assert fast.bad == full.bad == 1 and (fast.colors[5] == 0).all()
    lit = full.colors.max(axis=1) > 1e-3
    np.testing.assert_allclose(fast.colors[lit], full.colors[lit], rtol=2e-5)


def test_degenerate_faces_from_areas_agrees_with_face_normals():
    from addon.core import primitives
    from addon.core.geometry import degenerate_faces, face_normals, newell_vectors

    positions, corner_verts, face_offsets, _ = primitives.uv_sphere(16, 8)
    positions = positions.copy()
    # collapse one triangle to a point (its neighbours sharing two of its corners too)
    tri = next(f for f in range(len(face_offsets) - 1) if face_offsets[f + 1] - face_offsets[f] == 3)
    verts = corner_verts[face_offsets[tri]:face_offsets[tri + 1]]
    positions[verts] = positions[verts[0]]
    areas = np.linalg.norm(newell_vectors(positions, corner_verts, face_offsets), axis=1) / 2
    _, valid = face_normals(positions, corner_verts, face_offsets)
    got = degenerate_faces(positions, corner_verts, face_offsets, areas)
    assert got.tolist() == (~valid).tolist()
    assert got.sum() >= 1 and got[tri]
