"""The traced terms in the rasterizer: Whitted's mirror against the analytic reflection of
a lit wall, the depth limit, Snell's refraction, Hall's filter over the distance inside,
the world color, and local models untouched."""

import math

import numpy as np
import pytest

from addon.core import Light, bundled
from addon.core.camera import Camera
from addon.core.meshes import Mesh
from addon.core.raster import render
from addon.core.tracing import TracedScene

SUN = Light("SUN", 3.0, direction=(0.3, 0.4, -1.0), name="sun")
RHO = 0.8


def quad(corners, normal):
    corners = np.asarray(corners, np.float64)
    return Mesh(corners, [0, 1, 2, 3], [0, 4],
                vertex_normals=np.broadcast_to(np.asarray(normal, np.float64), (4, 3)))


def floor(z=0.0, size=6.0):
    s = size / 2
    return quad([(-s, -s, z), (s, -s, z), (s, s, z), (-s, s, z)], (0, 0, 1))


def wall():
    """A vertical wall at y = 3 facing -y (towards the camera side)."""
    return quad([(-3, 3, 0), (3, 3, 0), (3, 3, 4), (-3, 3, 4)], (0, -1, 0))


def camera():
    return Camera.look_at((0.0, -6.0, 3.0), (0.0, 0.5, 0.0), orthographic=False,
                          resolution_x=48, resolution_y=32, clip_end=50.0)


def lambert(normal):
    n = np.asarray(normal, float)
    l = -np.asarray(SUN.direction, float) / np.linalg.norm(SUN.direction)
    return RHO / math.pi * SUN.power * max(float(n @ l), 0.0)


MIRROR = {"diffuse": (0.0, 0.0, 0.0), "highlight": (0.0, 0.0, 0.0), "reflectivity": (0.5,) * 3}
MATTE = {"diffuse": (RHO,) * 3, "highlight": (0.0, 0.0, 0.0), "reflectivity": (0.0,) * 3}


def test_whitted_mirror_floor_reflects_the_lit_wall_exactly():
    model = bundled()["whitted"]
    meshes = [floor(), wall()]
    params = [MIRROR, MATTE]
    world = (0.05, 0.1, 0.2)
    scene = TracedScene(meshes, model, [SUN], params, world=world, depth=2)
    cam = camera()
    frame = render([meshes[0]], cam, model, [SUN], MIRROR, "phong", buffers=True,
                   traced=scene)
    on = frame.mesh == 0
    p = frame.position[on].astype(float)
    eye = cam.position
    v = p - eye
    mirror = v / np.linalg.norm(v, axis=1, keepdims=True)
    mirror[:, 2] *= -1  # the reflection of the view ray in the floor z = 0
    t = (3.0 - p[:, 1]) / mirror[:, 1]  # where it meets the wall's plane y = 3
    hit = p + t[:, None] * mirror
    on_wall = (t > 0) & (np.abs(hit[:, 0]) < 2.9) & (hit[:, 2] > 0.1) & (hit[:, 2] < 3.9)
    missed = (t < 0) | (hit[:, 2] > 4.1) | (np.abs(hit[:, 0]) > 3.1)
    got = frame.image[on]
    assert on_wall.sum() > 50 and missed.sum() > 50
    np.testing.assert_allclose(got[on_wall], 0.5 * lambert((0, -1, 0)), rtol=1e-5)
    np.testing.assert_allclose(got[missed], np.broadcast_to(0.5 * np.float32(world),
                                                            got[missed].shape), rtol=1e-6)
    # no traced scene (or a local model): the mirror floor is black, as before
    plain = render([meshes[0]], cam, model, [SUN], MIRROR, "phong")
    assert np.all(plain == 0)


def test_depth_limits_the_bounces_between_two_mirrors():
    """Floor and wall both mirrors (the wall matte too), a colored world: depth 1 sees the
    wall's local color in the floor; depth 2 adds the wall's own mirror ray, which leaves
    the scene: 0.5 x 0.5 x world more, exactly; depth 0 is no traced term."""
    model = bundled()["whitted"]
    meshes = [floor(), wall()]
    params = [MIRROR, {**MIRROR, "diffuse": (RHO,) * 3}]
    world = np.float32([0.2, 0.4, 0.8])
    cam = camera()
    images = {d: render([meshes[0]], cam, model, [SUN], MIRROR, "phong",
                        traced=TracedScene(meshes, model, [SUN], params, world=world, depth=d))
              for d in (0, 1, 2)}
    assert np.all(images[0] == 0)
    wall_color = np.float32(0.5 * lambert((0, -1, 0)))
    seen = np.abs(images[1] - wall_color).max(axis=2) < 1e-6
    assert seen.sum() > 50
    np.testing.assert_allclose(images[2][seen], np.broadcast_to(
        wall_color + np.float32(0.25) * world, images[2][seen].shape), rtol=1e-5)


def glass(z=1.0):
    return floor(z, size=4.0)


def through_the_sheet(model, meshes, params):
    """The sheet's pixels seen from above at 45 degrees, one bounce traced: (colors (n, 3),
    positions (n, 3), unit view rays (n, 3)) of the pixels on the sheet."""
    scene = TracedScene(meshes, model, [SUN], params, depth=1)
    cam = Camera.look_at((0.0, -4.0, 4.0), (0.0, 0.0, 0.0), resolution_x=32, resolution_y=32)
    frame = render([meshes[0]], cam, model, [SUN], params[0], "phong", buffers=True,
                   traced=scene)
    on = frame.mesh == 0
    p = frame.position[on].astype(float)
    d = p - cam.position
    return frame.image[on], p, d / np.linalg.norm(d, axis=1, keepdims=True)


@pytest.mark.parametrize("ior", [1.0, 1.5])
def test_whitted_refraction_follows_snells_law(ior):
    """A glass sheet over a checker of two albedos: the pixel shows the floor where the
    ray bent by Snell's law (it stays bent: one interface, then inside) meets it."""
    model = bundled()["whitted"]
    checker_rho = 0.8
    meshes = [glass(), floor()]
    clear = {"diffuse": (0.0,) * 3, "highlight": (0.0,) * 3, "reflectivity": (0.0,) * 3,
             "transmissivity": (1.0,) * 3, "ior": ior}
    params = [clear, {**MATTE, "diffuse": (checker_rho,) * 3}]
    image, p, d = through_the_sheet(model, meshes, params)
    eta = 1.0 / ior
    cos = -d[:, 2]
    bent = eta * d + (eta * cos - np.sqrt(1 - eta * eta * (1 - cos * cos)))[:, None] * [0, 0, 1]
    hit = p + (p[:, 2] / -bent[:, 2])[:, None] * bent
    inside = (np.abs(hit[:, :2]) < 2.9).all(axis=1)
    assert inside.sum() > 100
    np.testing.assert_allclose(image[inside],
                               checker_rho / math.pi * SUN.power * (-SUN.direction[2])
                               / np.linalg.norm(SUN.direction), rtol=1e-5)


def test_hall_filter_over_the_distance_inside():
    """Hall with ior 1 (no Fresnel reflection, no bending): the floor seen through the
    sheet times filter^d, d the distance from the sheet to the floor along the ray."""
    model = bundled()["hall"]
    meshes = [glass(), floor()]
    filter_ = (0.5, 0.7, 0.9)
    sheet = {"diffuse": (0.0,) * 3, "ior": 1.0, "filter": filter_, "transmission": (1.0,) * 3}
    ground = {"diffuse": (RHO,) * 3, "specular": (0.0,) * 3, "transmission": (0.0,) * 3}
    image, p, d = through_the_sheet(model, meshes, [sheet, ground])
    distance = p[:, 2] / -d[:, 2]
    hit = p + distance[:, None] * d
    inside = (np.abs(hit[:, :2]) < 2.9).all(axis=1)
    floor_color = RHO / math.pi * SUN.power * (-SUN.direction[2]) / np.linalg.norm(SUN.direction)
    want = floor_color * np.float64(filter_) ** distance[:, None]
    assert inside.sum() > 100
    np.testing.assert_allclose(image[inside], want[inside], rtol=2e-5)
