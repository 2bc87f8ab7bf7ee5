"""Steps 1-9 of the rasterizer on their own (``rasterize`` and its ``Surface``): the pixels a
triangle owns and its exact weights there, how many triangles were drawn, which mesh a pixel
shows, the tie rule across batches, and the Surface's images and interpolation."""

import numpy as np

from addon.core.camera import Camera
from addon.core.meshes import Mesh
from addon.core.zbuffer import rasterize

# An orthographic camera at the origin looking down -Z, 4 x 4 pixels of 1 m: the world
# point (column - 2, 2 - row) is at pixel coordinates (column, row).
CAMERA = Camera(orthographic=True, ortho_scale=4.0, resolution_x=4, resolution_y=4)


def at(column, row, depth):
    return (column - 2.0, 2.0 - row, -depth)


def corner_triangle(depths=(5.0, 6.0, 7.0), **extra):
    """Corners at pixel coordinates (0, 0), (0, 4.2), (4.2, 0): front facing (clockwise on
    the y-down screen)."""
    points = [at(0, 0, depths[0]), at(0, 4.2, depths[1]), at(4.2, 0, depths[2])]
    return Mesh(np.array(points), [0, 1, 2], [0, 3], **extra)


def test_a_triangle_owns_the_centres_inside_it_with_screen_linear_weights():
    surface = rasterize([corner_triangle()], CAMERA)
    columns, rows = np.meshgrid(np.arange(4), np.arange(4))
    np.testing.assert_array_equal(surface.coverage, columns + rows <= 3)  # x + y < 4.2
    assert surface.count == 10
    x, y = surface.pixels % 4 + 0.5, surface.pixels // 4 + 0.5
    expected = np.stack([1 - (x + y) / 4.2, y / 4.2, x / 4.2], axis=1)
    np.testing.assert_allclose(surface.weights, expected, atol=1e-12)
    assert (surface.corners == [0, 1, 2]).all() and (surface.face == 0).all()
    np.testing.assert_allclose(surface.depth, expected @ [5.0, 6.0, 7.0], atol=1e-12)
    assert not surface.backfacing.any()


def test_the_surface_interpolates_corner_values_and_makes_images():
    surface = rasterize([corner_triangle()], CAMERA)
    values = np.array([[1.0, 0.0], [0.0, 10.0], [0.0, 0.0]])
    np.testing.assert_allclose(surface.interpolate(values),
                               surface.weights[:, :2] * [1.0, 10.0], atol=1e-12)
    np.testing.assert_allclose(surface.positions()[:, 2], -surface.depth, atol=1e-12)
    image = surface.image(np.arange(surface.count), background=-1, dtype=np.int32)
    assert image.shape == (4, 4, 1) and image.dtype == np.int32
    assert image[3, 3, 0] == -1 and sorted(image[image >= 0].tolist()) == list(range(10))
    assert image.ravel()[surface.pixels].tolist() == list(range(10))


def test_back_faces_count_only_when_drawn():
    flipped = Mesh(corner_triangle().positions, [0, 2, 1], [0, 3])
    culled = rasterize([corner_triangle(), flipped], CAMERA)
    assert culled.triangles_drawn == 1
    both = rasterize([flipped], CAMERA, cull_backfaces=False)
    assert both.triangles_drawn == 1 and both.backfacing.all() and both.count == 10
    assert both.fragments >= both.count


def test_each_pixel_says_which_mesh_and_face_it_shows():
    left = Mesh(np.array([at(0, 0, 5), at(0, 4, 5), at(2, 4, 5), at(2, 0, 5)]),
                [0, 1, 2, 3], [0, 4])
    right = Mesh(np.array([at(2, 0, 5), at(2, 4, 5), at(4, 4, 5), at(4, 0, 5)]),
                 [0, 1, 2, 3], [0, 4])
    surface = rasterize([left, right], CAMERA)
    assert surface.count == 16
    shown = surface.image(surface.mesh, -1, np.int32)[..., 0]
    np.testing.assert_array_equal(shown, [[0, 0, 1, 1]] * 4)
    np.testing.assert_array_equal(surface.image(surface.face, -1, np.int32)[..., 0], shown)
    # the second mesh's corners follow the first's four
    assert set(surface.corners[surface.mesh == 1].ravel()) <= {4, 5, 6, 7}


def test_a_tie_across_batches_goes_to_the_earlier_triangle():
    first, second = corner_triangle(), corner_triangle()  # the same triangle twice
    surface = rasterize([first, second], CAMERA, fragment_batch=1)
    assert surface.count == 10 and (surface.mesh == 0).all()
    nearer = rasterize([first, corner_triangle(depths=(4.0, 4.0, 4.0))], CAMERA,
                       fragment_batch=1)
    assert (nearer.mesh == 1).all() and np.allclose(nearer.depth, 4.0)


def test_an_empty_scene_gives_an_empty_surface():
    surface = rasterize([], CAMERA)
    assert surface.count == 0 and surface.triangles_drawn == 0 and surface.fragments == 0
    assert not surface.coverage.any() and surface.coverage.shape == (4, 4)
    assert (surface.image(np.zeros((0, 3)), 0.5) == 0.5).all()
