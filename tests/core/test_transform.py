"""The one world transform (core.transform) against a direct numpy reference: negative
scale, shear, chunks, the rows layout, a mirror's face order."""

import numpy as np
import pytest

from addon.core.transform import TRANSFORM_CHUNK, Transform


def _matrix(linear, translation=(0.3, -0.5, 0.8)):
    m = np.eye(4)
    m[:3, :3] = linear
    m[:3, 3] = translation
    return m


def _rotation(a, b, c):
    x = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    y = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    z = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return z @ y @ x


SHEAR = np.array([[1.0, 0.7, 0.0], [0.0, 1.0, -0.3], [0.4, 0.0, 1.0]])
CASES = {
    "rotation": _rotation(0.4, -0.2, 1.1),
    "scaled": _rotation(0.4, -0.2, 1.1) @ np.diag([1.5, 0.5, 2.0]),
    "mirrored": _rotation(0.4, -0.2, 1.1) @ np.diag([-1.0, 1.0, 1.0]),
    "negative": _rotation(0.1, 0.2, 0.3) @ np.diag([-1.2, -0.7, -2.0]),
    "sheared": SHEAR @ np.diag([2.0, 1.0, 0.5]),
    "sheared and mirrored": SHEAR @ np.diag([2.0, -1.0, 0.5]),
}


def _points(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 3)).astype(np.float32)


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("n", [1, 7, TRANSFORM_CHUNK + 5])
def test_points_and_normals_against_numpy(name, n):
    linear = CASES[name]
    m = _matrix(linear)
    t = Transform(m)
    p, normals = _points(n, 1), _points(n, 2)
    world = p.astype(np.float64) @ linear.T + m[:3, 3]
    normal_world = normals.astype(np.float64) @ np.linalg.inv(linear)  # (A^-T n) as rows
    assert np.allclose(t.points(p, dtype=np.float64), world, rtol=1e-12, atol=1e-12)
    assert np.allclose(t.normals(normals, dtype=np.float64), normal_world, rtol=1e-12,
                       atol=1e-12)
    assert np.allclose(t.points(p), world, rtol=1e-5, atol=1e-5)
    rows = np.empty((3, n), np.float32)
    assert t.points(p, rows, rows=True) is rows
    assert np.array_equal(rows, t.points(p).T)
    t.normals(normals, rows, rows=True)
    assert np.array_equal(rows, t.normals(normals).T)
    unit = t.normals(normals, dtype=np.float64, unit=True)
    reference = normal_world / np.linalg.norm(normal_world, axis=1, keepdims=True)
    assert np.allclose(unit, reference, atol=1e-12)
    assert t.negative == (np.linalg.det(linear) < 0)
    assert t.keeps_unit_normals == (name in ("rotation", "mirrored"))  # orthogonal
    assert not t.degenerate and not t.pure_translation and not t.identity


@pytest.mark.parametrize("name", CASES)
def test_normals_stay_perpendicular_and_outward(name):
    """A tangent plane maps to a tangent plane, and a normal that points away from the
    surface still does (also under a mirror)."""
    linear = CASES[name]
    t = Transform(_matrix(linear))
    rng = np.random.default_rng(5)
    normal = rng.normal(size=(50, 3))
    tangent = np.cross(normal, rng.normal(size=(50, 3)))
    outward = rng.normal(size=(50, 3))  # a step off the surface along the normal's side
    outward = np.where((np.einsum("ij,ij->i", outward, normal) > 0)[:, None], outward, -outward)
    n_world = t.normals(normal, dtype=np.float64)
    assert np.allclose(np.einsum("ij,ij->i", n_world, tangent @ linear.T), 0, atol=1e-9)
    assert np.all(np.einsum("ij,ij->i", n_world, outward @ linear.T) > 0)


def test_inverse_and_determinant_handed_in_are_used():
    linear = CASES["sheared"]
    inverse = np.linalg.inv(linear)
    given = Transform(_matrix(linear), inverse=inverse, determinant=np.linalg.det(linear))
    computed = Transform(_matrix(linear))
    n = _points(20)
    assert np.array_equal(given.normals(n, dtype=np.float64), computed.normals(n, dtype=np.float64))
    assert given.determinant == pytest.approx(np.linalg.det(linear))


def test_identity_translation_and_degenerate():
    p = _points(10)
    identity = Transform(np.eye(4))
    assert identity.identity and identity.pure_translation and identity.keeps_unit_normals
    assert np.array_equal(identity.points(p), p)
    moved = Transform(_matrix(np.eye(3), (1.0, 2.0, 3.0)))
    assert moved.pure_translation and not moved.identity
    assert np.array_equal(moved.points(p), p + np.float32([1.0, 2.0, 3.0]))
    assert np.array_equal(moved.normals(p), p)
    flat = Transform(_matrix(np.diag([1.0, 0.0, 1.0])))
    assert flat.degenerate
    assert Transform(_matrix(np.diag([1.0, np.nan, 1.0]))).degenerate
    with pytest.raises(ValueError):
        Transform(np.eye(3))


def test_a_mirror_reverses_each_face_and_keeps_its_front():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], np.float32)
    corner_verts = np.array([0, 1, 2, 3, 0, 1, 2], np.int64)
    face_offsets = np.array([0, 4, 7])
    mirror = Transform(_matrix(np.diag([-1.0, 1.0, 1.0])))
    assert np.array_equal(mirror.corner_order(face_offsets), [3, 2, 1, 0, 6, 5, 4])
    assert Transform(np.eye(4)).corner_order(face_offsets) is None
    world, verts, offsets, corner_normals, vertex_normals = mirror.mesh(
        square, corner_verts, face_offsets, corner_normals=np.tile([0, 0, 2.0], (7, 1)))
    assert vertex_normals is None and np.array_equal(offsets, face_offsets)
    assert np.array_equal(verts, [3, 2, 1, 0, 2, 1, 0])
    assert np.allclose(corner_normals, [0, 0, 1])  # unit, and still +Z
    # the reversed first face is counter-clockwise seen from +Z again
    a, b, c = world[verts[:3]]
    assert np.cross(b - a, c - a)[2] > 0


def test_lights_and_viewer_brought_into_a_rigid_objects_space_see_the_same_geometry():
    """Under a rotation and a translation, a light's vector to a point and the point's
    normal keep their lengths and angles in the object's space (what the pass's own-space
    shading relies on); a mirror or a scale is not rigid."""
    from addon.core.lighting import Light, View
    rng = np.random.default_rng(8)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))  # a proper rotation
    matrix = np.eye(4)
    matrix[:3, :3], matrix[:3, 3] = q, (1.5, -2.0, 0.5)
    world = Transform(matrix)
    assert world.rigid
    assert not Transform(np.diag([-1.0, 1.0, 1.0, 1.0])).rigid
    assert not Transform(np.diag([2.0, 2.0, 2.0, 1.0])).rigid
    points = rng.normal(size=(50, 3))
    normals = rng.normal(size=(50, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    light = Light("SPOT", 10.0, position=(3.0, 1.0, 4.0), direction=(0.2, -0.3, -1.0))
    local = world.local_light(light)
    to_light_world = np.asarray(light.position) - world.points(points, dtype=np.float64)
    to_light_local = np.asarray(local.position) - points
    np.testing.assert_allclose(np.linalg.norm(to_light_local, axis=1),
                               np.linalg.norm(to_light_world, axis=1), rtol=1e-12)
    world_normals = world.normals(normals, dtype=np.float64)
    np.testing.assert_allclose(np.einsum("ij,ij->i", normals, to_light_local),
                               np.einsum("ij,ij->i", world_normals, to_light_world),
                               rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(to_light_local @ np.asarray(local.direction),
                               to_light_world @ np.asarray(light.direction), rtol=1e-10)
    view = View(position=(0.0, -6.0, 2.0), direction=(0.0, 1.0, -0.3))
    seen = world.local_view(view)
    np.testing.assert_allclose(world.points(np.asarray([seen.position]), dtype=np.float64)[0],
                               view.position, atol=1e-12)
    assert seen.orthographic == view.orthographic
