"""A Blender camera in numpy: what it accepts, its axes, the view it gives the models, the
projection of world points to pixels (hand-computed), and rays through pixel centres."""

import numpy as np
import pytest

from addon.core.camera import Camera
from addon.core.lighting import View


@pytest.mark.parametrize("options, message", [
    ({"sensor_fit": "DIAGONAL"},
     "sensor_fit must be one of AUTO, HORIZONTAL, VERTICAL; got 'DIAGONAL'"),
    ({"resolution_x": 0}, "resolution must be at least 1 x 1"),
    ({"clip_start": 0.0}, "need 0 < clip_start < clip_end"),
    ({"clip_start": 5.0, "clip_end": 5.0}, "need 0 < clip_start < clip_end"),
    ({"lens": 0.0}, "lens and ortho_scale must be positive"),
    ({"orthographic": True, "ortho_scale": -1.0}, "lens and ortho_scale must be positive"),
    ({"world_from_camera": np.eye(3)}, "world_from_camera must be a finite 4x4 matrix; got shape (3, 3)"),
    ({"world_from_camera": np.full((4, 4), np.nan)},
     "world_from_camera must be a finite 4x4 matrix; got shape (4, 4)"),
])
def test_bad_settings_are_refused_with_what_is_wrong(options, message):
    with pytest.raises(ValueError) as error:
        Camera(**options)
    assert str(error.value) == message


def test_a_3x4_matrix_gets_its_last_row_and_resolutions_become_ints():
    m = np.arange(12, dtype=float).reshape(3, 4)
    cam = Camera(world_from_camera=m, resolution_x=64.0, resolution_y=48.0)
    np.testing.assert_array_equal(cam.world_from_camera, np.vstack([m, [0, 0, 0, 1]]))
    assert cam.position.tolist() == [3.0, 7.0, 11.0]
    assert type(cam.resolution_x) is int and (cam.resolution_x, cam.resolution_y) == (64, 48)


def test_look_at_builds_blenders_axes():
    cam = Camera.look_at((0, -5, 0), (0, 0, 0))
    # right = up x back = (1, 0, 0), camera up = world +Z, back (+Z local) = (0, -1, 0)
    np.testing.assert_allclose(cam.rotation, [[1, 0, 0], [0, 0, -1], [0, 1, 0]], atol=1e-15)
    np.testing.assert_allclose(cam.forward, [0, 1, 0], atol=1e-15)
    # looking straight down its own up: any right will do, here world X
    down = Camera.look_at((0, 0, 5), (0, 0, 0))
    np.testing.assert_allclose(down.rotation, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(down.forward, [0, 0, -1])


def test_the_view_is_the_eye_or_the_orthographic_direction():
    cam = Camera.look_at((0, -5, 0), (0, 0, 0))
    assert cam.view() == View(position=(0.0, -5.0, 0.0), direction=(0.0, 1.0, 0.0))
    ortho = Camera.look_at((0, -5, 0), (0, 0, 0), orthographic=True)
    assert ortho.view() == View(position=(0.0, -5.0, 0.0), direction=(0.0, 1.0, 0.0),
                                orthographic=True)


def test_pixel_aspect_stretches_the_view_plane():
    # 100 x 100 pixels twice as wide as tall: the image is 200 x 100 "square" units
    cam = Camera(lens=50, sensor_width=36, resolution_x=100, resolution_y=100, pixel_aspect_x=2)
    assert cam.view_plane() == pytest.approx((-0.36, 0.36, -0.18, 0.18))


def test_perspective_projection_of_hand_computed_points():
    # at the origin looking down -Z; the view plane at depth 1 is [-0.36, 0.36] x [-0.18, 0.18]
    cam = Camera(lens=50, sensor_width=36, resolution_x=200, resolution_y=100)
    x, y, depth = cam.project([(0, 0, -1), (0.36, 0.18, -1), (0.18, -0.09, -2)])
    np.testing.assert_allclose(x, [100, 200, 125])
    np.testing.assert_allclose(y, [50, 0, 62.5])
    np.testing.assert_allclose(depth, [1, 1, 2])


def test_orthographic_projection_ignores_depth():
    cam = Camera(orthographic=True, ortho_scale=4, resolution_x=100, resolution_y=200)
    x, y, depth = cam.project([(0.5, -1, -3), (0.5, -1, -30)])
    np.testing.assert_allclose(x, [75, 75])
    np.testing.assert_allclose(y, [150, 150])
    np.testing.assert_allclose(depth, [3, 30])


@pytest.mark.parametrize("orthographic", [False, True])
def test_pixel_rays_start_on_the_near_plane_through_each_pixel_centre(orthographic):
    cam = Camera.look_at((1, -4, 2), (0, 0, 0), orthographic=orthographic, ortho_scale=3.0,
                         resolution_x=5, resolution_y=3, clip_start=0.25, shift_x=0.1)
    origins, directions = cam.pixel_rays()
    assert origins.shape == directions.shape == (3, 5, 3)
    np.testing.assert_allclose(np.linalg.norm(directions, axis=-1), 1.0)
    x, y, depth = cam.project(origins.reshape(-1, 3))
    columns, rows = np.meshgrid(np.arange(5) + 0.5, np.arange(3) + 0.5)
    np.testing.assert_allclose(x, columns.ravel(), atol=1e-9)
    np.testing.assert_allclose(y, rows.ravel(), atol=1e-9)
    np.testing.assert_allclose(depth, 0.25)
    if orthographic:
        np.testing.assert_allclose(directions, np.broadcast_to(cam.forward, directions.shape))
    else:  # from the eye through the origin
        towards = origins - cam.position
        np.testing.assert_allclose(directions, towards / np.linalg.norm(towards, axis=-1,
                                                                        keepdims=True))
