"""The software rasterizer: coverage and edges, z-test, culling, near-plane clipping,
perspective-correct interpolation, the three frequencies, and the degenerate cases."""

import math

import numpy as np
import pytest

from addon.core import Light, bundled, primitives, shade_points
from addon.core.camera import Camera
from addon.core.meshes import Mesh
from addon.core.raster import render
from addon.core.zbuffer import rasterize

# An orthographic camera at the origin looking down -Z whose pixels are 1 m squares:
# world (x, y) = (column + 0.5 - w/2, h/2 - row - 0.5) at each pixel centre.
W, H = 16, 12


def pixel_camera(**options):
    settings = dict(orthographic=True, ortho_scale=float(W), resolution_x=W, resolution_y=H,
                    clip_start=0.1, clip_end=100.0)
    settings.update(options)
    return Camera(**settings)


def screen_point(column, row, z=-5.0):
    """The world point that the pixel camera shows at pixel coordinates (column, row)."""
    return (column - W / 2, H / 2 - row, z)


def triangle(points, **extra):
    return Mesh(np.array(points, np.float64), [0, 1, 2], [0, 3], **extra)


def brute_force_inside(points_xy, x, y):
    """Pixel centres strictly inside a (counter-clockwise in y-up) triangle."""
    (ax, ay), (bx, by), (cx, cy) = points_xy
    e = [(bx - ax) * (y - ay) - (by - ay) * (x - ax), (cx - bx) * (y - by) - (cy - by) * (x - bx),
         (ax - cx) * (y - cy) - (ay - cy) * (x - cx)]
    return (e[0] > 0) & (e[1] > 0) & (e[2] > 0)


def test_camera_view_plane_follows_blender_sensor_fit_and_shift():
    cam = Camera(lens=50, sensor_width=36, resolution_x=200, resolution_y=100)
    left, right, bottom, top = cam.view_plane()
    assert right - left == pytest.approx(36 / 50) and top - bottom == pytest.approx(18 / 50)
    tall = Camera(lens=50, sensor_width=36, resolution_x=100, resolution_y=200)  # AUTO: height
    assert tall.view_plane()[3] - tall.view_plane()[2] == pytest.approx(36 / 50)
    vertical = Camera(lens=50, sensor_height=24, sensor_fit="VERTICAL", resolution_x=200,
                      resolution_y=100)
    assert vertical.view_plane()[3] - vertical.view_plane()[2] == pytest.approx(24 / 50)
    shifted = Camera(lens=50, sensor_width=36, shift_x=0.25, shift_y=-0.1,
                     resolution_x=200, resolution_y=100)
    left, right, bottom, top = shifted.view_plane()
    assert (left + right) / 2 == pytest.approx(0.25 * 36 / 50)
    assert (bottom + top) / 2 == pytest.approx(-0.1 * 36 / 50)
    ortho = Camera(orthographic=True, ortho_scale=4, resolution_x=100, resolution_y=200)
    assert ortho.view_plane() == pytest.approx((-1, 1, -2, 2))


def test_project_puts_pixel_centres_at_half_integers_row_zero_at_top():
    cam = pixel_camera()
    x, y, depth = cam.project([screen_point(0.5, 0.5), screen_point(W - 0.5, H - 0.5)])
    np.testing.assert_allclose(x, [0.5, W - 0.5])
    np.testing.assert_allclose(y, [0.5, H - 0.5])
    np.testing.assert_allclose(depth, [5, 5])
    cam = Camera.look_at((0, -5, 0), (0, 0, 0), resolution_x=64, resolution_y=48)
    x, y, _ = cam.project([(0, 0, 0), (0, 0, 1)])
    assert x[0] == pytest.approx(32) and y[0] == pytest.approx(24)
    assert y[1] < 24  # world up is screen up: a smaller row


def test_triangle_coverage_matches_pixel_centres_inside_it():
    corners = [(1.3, 1.1), (13.7, 4.2), (5.2, 10.9)]  # (column, row) on screen
    points = [screen_point(c, r) for c, r in corners]
    mesh = triangle(points[::-1])  # counter-clockwise seen from the camera (y up)
    surface = rasterize([mesh], pixel_camera())
    xs, ys = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
    world_xy = [(c - W / 2, H / 2 - r) for c, r in corners[::-1]]
    expected = brute_force_inside(world_xy, xs - W / 2, H / 2 - ys)
    np.testing.assert_array_equal(surface.coverage, expected)
    assert 20 < expected.sum() < W * H


def test_a_shared_edge_through_pixel_centres_is_drawn_exactly_once():
    # A square split along its diagonal, both edges and the diagonal through pixel centres;
    # every pixel inside or on the boundary of the union is owned by exactly one triangle.
    a, b, c, d = (screen_point(*p) for p in [(2.5, 9.5), (10.5, 9.5), (10.5, 1.5), (2.5, 1.5)])
    quad = Mesh(np.array([a, b, c, d]), [0, 1, 2, 3], [0, 4])
    surface = rasterize([quad], pixel_camera())
    counts = np.bincount(surface.pixels, minlength=W * H)
    assert counts.max() == 1
    # The two triangles apart: no pixel owned by both, none of the diagonal missed.
    first = rasterize([triangle([a, b, c])], pixel_camera()).coverage
    second = rasterize([triangle([a, c, d])], pixel_camera()).coverage
    assert not (first & second).any()
    np.testing.assert_array_equal(first | second, surface.coverage)
    # top-left rule: the square's top and left edges are in, bottom and right are out
    assert surface.coverage.sum() == 8 * 8


def test_nearer_surface_wins_whatever_the_drawing_order():
    near = [screen_point(1, 1, -3), screen_point(1, 11, -3), screen_point(15, 6, -3)]
    far = [screen_point(1, 1, -6), screen_point(1, 11, -6), screen_point(15, 6, -6)]
    colors = lambda c: np.full((1, 3), c, np.float32)
    for order in ([near, far], [far, near]):
        meshes = [triangle(p, face_colors=colors(0.25 if p is near else 0.75)) for p in order]
        frame = render(meshes, pixel_camera(), frequency="flat", buffers=True)
        covered = frame.coverage
        assert covered.sum() > 30
        np.testing.assert_allclose(frame.image[covered], 0.25)
        np.testing.assert_allclose(frame.depth[covered], 3)


def test_back_faces_are_culled_unless_asked_for():
    points = [screen_point(1, 1), screen_point(1, 11), screen_point(15, 6)]  # counter-clockwise
    front = triangle(points)
    back = triangle(points[::-1])
    assert rasterize([back], pixel_camera()).count == 0
    assert rasterize([front], pixel_camera()).count > 30
    both = rasterize([back], pixel_camera(), cull_backfaces=False)
    assert both.count == rasterize([front], pixel_camera()).count
    assert both.backfacing.all()


def test_near_plane_clips_a_triangle_crossing_it():
    # A floor seen from a perspective camera; part of it is behind the near plane.
    cam = Camera.look_at((0, 0, 1), (0, 5, 1), resolution_x=48, resolution_y=32, clip_start=1.0)
    floor = triangle([(-5, -3, 0), (5, -3, 0), (0, 20, 0)])
    surface = rasterize([floor], cam)
    assert surface.count > 0
    position = surface.positions()
    depth = cam.camera_from_world(position)[:, 2] * -1
    assert depth.min() >= 1.0 - 1e-9
    np.testing.assert_allclose(depth, surface.depth, rtol=1e-9)
    np.testing.assert_allclose(position[:, 2], 0, atol=1e-9)
    np.testing.assert_allclose(surface.weights.sum(axis=1), 1, rtol=1e-12)
    assert (surface.weights >= -1e-12).all()
    # The same floor entirely behind the camera draws nothing.
    behind = triangle([(-5, -3, 0), (5, -3, 0), (0, -20, 0)])
    assert rasterize([behind], cam).count == 0


def test_far_plane_discards_what_lies_beyond_it():
    cam = pixel_camera(clip_end=4.0)
    assert rasterize([triangle([screen_point(1, 1), screen_point(1, 11), screen_point(15, 6)])],
                     cam).count == 0


@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.2, -0.1)])
def test_perspective_correct_interpolation_lands_on_the_analytic_plane(shift):
    # A tilted plane; each covered pixel centre's interpolated position must be where that
    # pixel's ray meets the plane, and its depth and weights consistent with it.
    cam = Camera.look_at((0.3, -6, 2), (0, 0, 0), lens=35, resolution_x=80, resolution_y=60,
                         shift_x=shift[0], shift_y=shift[1])
    positions, corner_verts, face_offsets = primitives.grid(4, 6.0)
    tilt = math.radians(35)
    rotation = np.array([[1, 0, 0], [0, math.cos(tilt), -math.sin(tilt)],
                         [0, math.sin(tilt), math.cos(tilt)]])
    positions = positions.astype(np.float64) @ rotation.T
    mesh = Mesh(positions, corner_verts, face_offsets)
    frame = render([mesh], cam, bundled()["lambert"], [Light("SUN", 1.0, direction=(0, 0, -1))],
                   buffers=True)
    origins, directions = cam.pixel_rays()
    normal = rotation @ np.array([0, 0, 1.0])
    t = -(origins @ normal) / (directions @ normal)
    hit = origins + t[..., None] * directions
    covered = frame.coverage
    assert covered.sum() > 1000
    error = np.linalg.norm(frame.position[covered] - hit[covered], axis=1)
    assert error.max() < 1e-5 * np.linalg.norm(hit[covered] - cam.position, axis=1).max()
    depth = (hit - cam.position) @ cam.forward
    np.testing.assert_allclose(frame.depth[covered], depth[covered], rtol=1e-5)
    # a linear attribute interpolates exactly too: the normal is the plane's
    np.testing.assert_allclose(frame.normal[covered], np.broadcast_to(normal, (covered.sum(), 3)),
                               atol=1e-6)


def test_orthographic_interpolation_is_linear_in_screen_space():
    cam = Camera.look_at((0, 0, 10), (0, 0, 0), orthographic=True, ortho_scale=4.0,
                         resolution_x=32, resolution_y=32)
    positions = np.array([[-3, -3, 0], [3, -3, -2], [3, 3, -4], [-3, 3, -2]], np.float64)
    mesh = Mesh(positions, [0, 1, 2, 3], [0, 4])
    frame = render([mesh], cam, bundled()["lambert"], buffers=True)
    origins, directions = cam.pixel_rays()
    # on this plane z = -(x + 3)/3 - (y + 3)/3: the ray through each pixel centre hits it at
    got, xy = frame.position[frame.coverage], origins[frame.coverage][:, :2]
    np.testing.assert_allclose(got[:, :2], xy, atol=1e-9)
    np.testing.assert_allclose(got[:, 2], -(xy[:, 0] + 3) / 3 - (xy[:, 1] + 3) / 3, atol=1e-6)


def sphere_scene(resolution=(96, 72)):
    positions, corner_verts, face_offsets, normals = primitives.uv_sphere(16, 8)
    mesh = Mesh(positions, corner_verts, face_offsets, vertex_normals=normals)
    cam = Camera.look_at((0.5, -4.5, 1.0), (0, 0, 0), resolution_x=resolution[0],
                         resolution_y=resolution[1])
    lights = [Light("POINT", 200.0, position=(2.0, -2.5, 2.5))]
    return mesh, cam, bundled()["blinn_phong"], lights


def test_flat_gouraud_and_per_pixel_on_a_sphere():
    mesh, cam, model, lights = sphere_scene()
    frames = {f: render([mesh], cam, model, lights, frequency=f, buffers=True)
              for f in ("flat", "gouraud", "phong")}
    coverage = frames["phong"].coverage
    for frame in frames.values():
        np.testing.assert_array_equal(frame.coverage, coverage)
        assert np.isfinite(frame.image).all() and (frame.image >= 0).all()
        assert frame.image.dtype == np.float32 and frame.image.shape == (72, 96, 3)
        assert (frame.image[~coverage] == 0).all()
    # flat: every pixel of a face has that face's one color
    flat = frames["flat"]
    faces = flat.face[coverage]
    for face in np.unique(faces)[:20]:
        values = flat.image[coverage][faces == face]
        assert np.ptp(values, axis=0).max() == 0
    # per pixel: exactly the model evaluated at the interpolated position and normal
    phong = frames["phong"]
    expected = shade_points(model, phong.position[coverage], phong.normal[coverage], lights,
                            cam.view()).colors
    np.testing.assert_allclose(phong.image[coverage], expected, rtol=1e-5, atol=1e-7)
    # Gouraud: at a pixel the color lies within the range of its triangle's corner colors
    gouraud = frames["gouraud"]
    vertex_colors = shade_points(model, mesh.positions, mesh.vertex_normals, lights,
                                 cam.view()).colors
    corner_colors = vertex_colors[mesh.corner_verts][gouraud.surface.corners]
    got = gouraud.image[coverage]
    assert (got <= corner_colors.max(axis=1) + 1e-6).all()
    assert (got >= corner_colors.min(axis=1) - 1e-6).all()
    # the three differ where the light's highlight is, and agree on average
    assert not np.allclose(flat.image, phong.image)
    assert not np.allclose(gouraud.image, phong.image)
    means = [f.image[coverage].mean() for f in frames.values()]
    assert max(means) / min(means) < 1.5


def test_given_colors_are_used_instead_of_shading():
    mesh, cam, _, _ = sphere_scene((32, 24))
    mesh.vertex_colors = np.tile([0.2, 0.4, 0.6], (len(mesh.positions), 1))
    mesh.face_colors = np.tile([1.0, 0.0, 0.5], (mesh.face_count, 1))
    gouraud = render([mesh], cam, None, frequency="gouraud", buffers=True)
    got = gouraud.image[gouraud.coverage]
    np.testing.assert_allclose(got, np.broadcast_to([0.2, 0.4, 0.6], got.shape), rtol=1e-6)
    flat = render([mesh], cam, None, frequency="flat", buffers=True)
    got = flat.image[flat.coverage]
    np.testing.assert_allclose(got, np.broadcast_to([1.0, 0.0, 0.5], got.shape))


def test_empty_scenes_render_the_background():
    cam = pixel_camera()
    model = bundled()["lambert"]
    empty = Mesh(np.zeros((0, 3)), np.zeros(0, int), [0])
    for meshes in ([], [empty]):
        for frequency in ("flat", "gouraud", "phong"):
            frame = render(meshes, cam, model, frequency=frequency, buffers=True,
                           background=(0.1, 0.2, 0.3))
            assert frame.image.shape == (H, W, 3)
            np.testing.assert_allclose(frame.image, np.broadcast_to([0.1, 0.2, 0.3], (H, W, 3)),
                                       rtol=1e-6)
            assert not frame.coverage.any() and (frame.face == -1).all()


def test_degenerate_and_non_finite_triangles_are_skipped_without_nan():
    good = [screen_point(1, 1), screen_point(1, 11), screen_point(15, 6)]
    points = np.array(good + [screen_point(3, 3), screen_point(6, 6), screen_point(9, 9)]  # a line
                      + [screen_point(4, 4)] * 3                                            # a point
                      + [(np.nan, 0, -5), (1, 1, -5), (2, 5, -5)]                           # NaN
                      + [(np.inf, 0, -5), (1, 1, -5), (2, 5, -5)], np.float64)             # inf
    mesh = Mesh(points, np.arange(15), np.arange(0, 16, 3))
    model = bundled()["blinn_phong"]
    lights = [Light("POINT", 50.0, position=(0, 0, 5))]
    for frequency in ("flat", "gouraud", "phong"):
        frame = render([mesh], pixel_camera(), model, lights, frequency=frequency, buffers=True)
        assert np.isfinite(frame.image).all()
        assert set(np.unique(frame.face)) <= {-1, 0}
        assert frame.coverage.sum() == rasterize([triangle(good)], pixel_camera()).count


def test_a_large_render_in_small_batches_is_the_same_image():
    mesh, cam, model, lights = sphere_scene((120, 90))
    whole = render([mesh], cam, model, lights, frequency="gouraud")
    pieces = render([mesh], cam, model, lights, frequency="gouraud", fragment_batch=257)
    np.testing.assert_array_equal(whole, pieces)


def test_bad_arguments_are_reported():
    with pytest.raises(ValueError, match="sensor_fit"):
        Camera(sensor_fit="DIAGONAL")
    with pytest.raises(ValueError, match="clip_start"):
        Camera(clip_start=0.0)
    with pytest.raises(ValueError, match="frequency"):
        render([], pixel_camera(), bundled()["lambert"], frequency="wireframe")
    with pytest.raises(ValueError, match="corner_verts"):
        Mesh(np.zeros((3, 3)), [0, 1, 5], [0, 3])
