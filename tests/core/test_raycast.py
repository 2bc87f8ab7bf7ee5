"""The ray caster: exact hits against an independent float64 brute force, the any-hit and
closest-hit queries, distances, degenerate input, and the self-hit rule on a plane of many
triangles at grazing light and on a smooth sphere."""

import math

import numpy as np
import pytest

from addon.core import primitives
from addon.core.numerics import SELF_HIT_RELATIVE_DISTANCE
from addon.core.raycast import RayCaster, triangulate


def brute_force(vertices, triangles, origins, directions, near, far):
    """(t, triangle) of the closest hit per ray, float64, every triangle tested
    (Moller-Trumbore written out again, with no tree), hits counting only when the origin
    is farther than ``near`` from the triangle's plane (the self-hit rule)."""
    a, b, c = (vertices[triangles[:, k]].astype(np.float64) for k in range(3))
    o = origins.astype(np.float64)[:, None]
    d = directions.astype(np.float64)
    d = (d / np.linalg.norm(d, axis=1, keepdims=True))[:, None]
    e1, e2 = b - a, c - a
    p = np.cross(d, e2)
    det = np.sum(e1 * p, -1)
    with np.errstate(all="ignore"):
        s = o - a
        u = np.sum(s * p, -1) / det
        q = np.cross(s, e1)
        v = np.sum(d * q, -1) / det
        t = np.sum(e2 * q, -1) / det
    far = np.broadcast_to(far, (len(origins),))[:, None]
    plane = np.abs(t * det) / np.linalg.norm(np.cross(e1, e2), axis=-1)
    hit = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > near) & (plane > near) & (t < far)
    t = np.where(hit, t, np.inf)
    best = np.argmin(t, axis=1)
    best_t = t[np.arange(len(t)), best]
    return best_t, np.where(np.isfinite(best_t), best, -1)


@pytest.fixture(scope="module")
def soup():
    """Random triangles in a box, and random rays through it."""
    rng = np.random.default_rng(7)
    centres = rng.uniform(-2, 2, (400, 1, 3))
    vertices = (centres + rng.normal(0, 0.25, (400, 3, 3))).reshape(-1, 3)
    triangles = np.arange(1200).reshape(-1, 3)
    origins = rng.uniform(-3, 3, (3000, 3)).astype(np.float32)
    directions = rng.normal(0, 1, (3000, 3)).astype(np.float32)
    return vertices, triangles, origins, directions


def test_one_triangle_hit_distance_and_barycentrics():
    caster = RayCaster([[0, 0, 0], [2, 0, 0], [0, 2, 0]], [[0, 1, 2]])
    hits = caster.intersect([[0.5, 0.25, 3.0], [1.5, 1.5, 3.0]], [[0, 0, -2.0], [0, 0, -1.0]])
    assert hits.triangle.tolist() == [0, -1]
    assert hits.t[0] == pytest.approx(3.0, rel=1e-6)  # distances in scene units
    assert (hits.u[0], hits.v[0]) == pytest.approx((0.25, 0.125), abs=1e-6)
    assert np.isinf(hits.t[1])
    # the edge x + y = 2 belongs to the triangle, so a ray through it cannot slip through
    assert caster.occluded([[1.0, 1.0, 1.0]], [[0, 0, -1.0]], 5.0).tolist() == [True]


def test_closest_hit_matches_brute_force(soup):
    vertices, triangles, origins, directions = soup
    caster = RayCaster(vertices, triangles)
    hits = caster.intersect(origins, directions)
    t, tri = brute_force(vertices, triangles, origins, directions, caster.min_distance, np.inf)
    # the caster's triangles are BARYCENTRIC_TOLERANCE larger: a ray through an edge of
    # a soup triangle may differ, no other
    assert np.count_nonzero(np.isfinite(hits.t) != np.isfinite(t)) <= 2
    assert hits.hit.sum() > 500  # the test means something
    found = np.isfinite(t) & np.isfinite(hits.t)
    np.testing.assert_allclose(hits.t[found], t[found], rtol=1e-5, atol=1e-5)
    assert np.mean(hits.triangle[found] == tri[found]) > 0.999
    # the barycentrics give the hit point
    corners = vertices[triangles[hits.triangle[found]]]
    u, v = hits.u[found, None], hits.v[found, None]
    point = (1 - u - v) * corners[:, 0] + u * corners[:, 1] + v * corners[:, 2]
    unit = directions[found] / np.linalg.norm(directions[found], axis=1, keepdims=True)
    np.testing.assert_allclose(point, origins[found] + hits.t[found, None] * unit, atol=1e-4)


def test_any_hit_matches_brute_force_with_max_distance(soup):
    vertices, triangles, origins, directions = soup
    caster = RayCaster(vertices, triangles, leaf_size=2)
    far = np.linspace(0.1, 6.0, len(origins)).astype(np.float32)
    blocked = caster.occluded(origins, directions, far)
    t, _ = brute_force(vertices, triangles, origins, directions, caster.min_distance, far)
    assert np.count_nonzero(blocked != np.isfinite(t)) <= 2  # edges, as above
    assert 0.1 < blocked.mean() < 0.9


def test_degenerate_input():
    caster = RayCaster([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 1, 3]])
    # a zero-area triangle is never hit; a zero or NaN direction hits nothing
    hits = caster.intersect([[1.0, 0.0, 1.0], [0.2, 0.2, 1.0], [0.2, 0.2, 1.0]],
                            [[0, 0, -1.0], [0, 0, 0.0], [np.nan, 0, -1.0]])
    assert hits.triangle.tolist() == [1, -1, -1]
    empty = RayCaster(np.zeros((0, 3)), np.zeros((0, 3), int))
    assert empty.occluded([[0, 0, 0.0]], [[0, 0, 1.0]]).tolist() == [False]
    with pytest.raises(ValueError, match="outside"):
        RayCaster([[0, 0, 0]], [[0, 1, 2]])


def test_triangulate_fans_quads_and_ngons():
    corner_verts = [0, 1, 2, 3, 4, 5, 6, 7, 8]  # a quad then a pentagon
    assert triangulate(corner_verts, [0, 4, 9]).tolist() == [
        [0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [4, 7, 8]]


# -- the self-hit rule ----------------------------------------------------------------

def rays_to(points, elevation_degrees, azimuth=0.3):
    e, a = math.radians(elevation_degrees), azimuth
    return np.broadcast_to(np.float32([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a),
                                       math.sin(e)]), points.shape)


@pytest.mark.parametrize("elevation", [60.0, 5.0, 1.0, 0.5])
def test_plane_of_many_triangles_never_shadows_itself(elevation):
    """Rays from every vertex and every face centre of a 60 x 60-quad plane (7200
    triangles sharing every edge and vertex), also moved and turned off the axes so its
    float32 vertices are not exactly coplanar: none is blocked, down to grazing light."""
    positions, corner_verts, face_offsets = primitives.grid(60, 6.0)
    angle = 0.7
    turn = np.array([[1, 0, 0], [0, math.cos(angle), -math.sin(angle)],
                     [0, math.sin(angle), math.cos(angle)]])
    for transform, offset in ((np.eye(3), 0.0), (turn, np.array([3.0, -7.0, 11.0]))):
        vertices = (positions @ transform.T + offset).astype(np.float32)
        triangles = triangulate(corner_verts, face_offsets)
        caster = RayCaster(vertices, triangles)
        centres = vertices[triangles].mean(axis=1).astype(np.float32)
        flat_centres = positions[triangles].mean(axis=1)
        for points, flat in ((vertices, positions), (centres, flat_centres)):
            directions = rays_to(points, elevation) @ transform.T.astype(np.float32)
            assert not caster.occluded(points, directions).any()
            # and the same plane blocks rays that come from below it (inside its border)
            inner = np.flatnonzero(np.abs(flat[:, :2]).max(axis=1) < 2.5)[::7]
            below = points[inner] - 0.2 * directions[inner]
            assert caster.occluded(below, directions[inner], 0.4).all()


def test_smooth_sphere_at_grazing_light():
    """A sun almost in the plane of a smooth sphere's terminator. Face centres (flat
    shading, the face's own normal) facing the light are never blocked: a convex mesh lies
    behind each face's plane. Vertices (Gouraud, smooth normals): blocked only within one
    facet's angle of the terminator, where the faceted mesh really is in the way (Cycles
    self-shadows there too, docs/shadows.md); everywhere else lit."""
    segments, rings = 64, 32
    positions, corner_verts, face_offsets, normals = primitives.uv_sphere(segments, rings)
    triangles = triangulate(corner_verts, face_offsets)
    caster = RayCaster(positions, triangles)
    light = np.float32([0.3, -0.2, 1.0])
    light /= np.linalg.norm(light)
    directions = np.broadcast_to(light, positions.shape)
    facing = normals @ light
    blocked = caster.occluded(positions, directions)
    facet = 2 * math.pi / segments
    assert not blocked[facing > math.sin(facet)].any()
    assert blocked[facing < -math.sin(facet)].all()  # the far side: the sphere is in the way
    corners = positions[triangles]
    face_normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face_normal /= np.linalg.norm(face_normal, axis=1, keepdims=True)
    lit_faces = face_normal @ light > 0
    centres = corners.mean(axis=1)[lit_faces]
    assert not caster.occluded(centres, directions[:len(centres)]).any()


def test_a_hit_counts_only_off_the_plane_of_the_origin():
    """The self-hit rule: no hit on a triangle whose plane passes within min_distance of
    the origin, however far along the ray; an occluder off that plane still counts."""
    caster = RayCaster([[0, 0, 0], [4, 0, 0], [0, 4, 0], [2, 1, 1], [3, 1, 1], [2, 2, 1]],
                       [[0, 1, 2], [3, 4, 5]])
    # from a point 1e-6 above the ground triangle, almost along it: the ground is ignored
    grazing = caster.occluded([[0.5, 0.5, 1e-6]], [[1.0, 1.0, -1e-6]], 10.0)
    assert not grazing.any()
    # the small triangle 1 m up is hit from the ground
    assert caster.intersect([[2.2, 1.2, 0.0]], [[0, 0, 1.0]]).triangle.tolist() == [1]


def test_min_distance_is_relative_to_the_scene_size():
    far_away = np.array([[1000, 0, 0], [1002, 0, 0], [1000, 2, 0]], np.float32)
    caster = RayCaster(far_away, [[0, 1, 2]])
    assert caster.min_distance == pytest.approx(1002 * SELF_HIT_RELATIVE_DISTANCE)
    near = RayCaster(far_away / 2000, [[0, 1, 2]])
    assert near.min_distance == SELF_HIT_RELATIVE_DISTANCE  # the scale is at least 1
    # a hit nearer than min_distance does not count; one beyond it does
    o = np.float32([[1000.5, 0.5, 0.005]])
    assert not caster.occluded(o, [[0, 0, -1.0]]).any()
    assert caster.occluded(o + np.float32([0, 0, 0.1]), [[0, 0, -1.0]]).all()


@pytest.mark.parametrize("light", ["point", "sun", "inside"])
def test_light_bins_give_the_trees_answer_ray_for_ray(light):
    """occluded_toward (triangles binned by direction around the light) and occluded (the
    tree) run the same exact test: the same answer for every ray, for a point light above
    the scene, one inside it (triangles around it on every cube face, some crossing a
    face's plane) and a sun."""
    sphere, corners, offsets, _ = primitives.uv_sphere(48, 24)
    ground, ground_corners, ground_offsets = primitives.grid(40, 8.0, -1.5)
    torus, torus_corners, torus_offsets, _ = primitives.torus(32, 12, 2.5, 0.4)
    vertices = np.concatenate([sphere, ground, torus])
    triangles = np.concatenate([
        triangulate(corners, offsets), triangulate(ground_corners, ground_offsets) + len(sphere),
        triangulate(torus_corners, torus_offsets) + len(sphere) + len(ground)])
    caster = RayCaster(vertices, triangles)
    rng = np.random.default_rng(3)
    points = np.concatenate([vertices[::3], rng.uniform(-4, 4, (3000, 3))]).astype(np.float32)
    if light == "sun":
        direction = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
        got = caster.occluded_toward(points, direction=direction, method="bins")
        want = caster.occluded(points, np.broadcast_to(direction, points.shape))
    else:
        position = np.array([0.5, 0.7, 4.0] if light == "point" else [1.7, 0.3, 0.1])
        got = caster.occluded_toward(points, position=position, method="bins")
        directions = position - points
        want = caster.occluded(points, directions, np.linalg.norm(directions, axis=1))
    assert 0.05 < want.mean() < 0.95
    assert np.array_equal(got, want)
    where = {"direction": direction} if light == "sun" else {"position": position}
    assert np.array_equal(caster.occluded_toward(points[::-1], **where), got[::-1])  # kept
    fresh = RayCaster(vertices, triangles)
    assert np.array_equal(fresh.occluded_toward(points[:100], **where), got[:100])  # tree
    assert not fresh._bins  # too few rays to be worth binning
