"""Models at points (core/shading.py): the colours of known configurations, bad points
black and counted, the store into an RGBA buffer, spot culling, flat shading, and a
light's power or colour changed compiling nothing."""

import math

import numpy as np
import pytest

from addon.core import Light, View, bundled, shading
from addon.core.looks import Look
from addon.core.lowering import Lowering
from addon.core.program import compile_shortest
from tests.core import test_traced_parameters

compiles = test_traced_parameters.compiles  # the fixture: how many programs shading compiles

LAMBERT = bundled()["lambert"]
VIEW = View(position=(0.0, -5.0, 5.0))


def _lambert(power, albedo, r, cos):
    """Lambert's radiance in float64: rho/pi * P/(4 pi) / r^2 * cos."""
    return albedo / math.pi * power / (4 * math.pi) / (r * r) * cos


def test_lambert_under_a_point_light_is_the_formula():
    light = Light("POINT", 1000.0, position=(0.0, 0.0, 2.0))
    positions = np.float32([[0, 0, 0], [0, 0, 0], [2, 0, 0], [0, 0, 0]])
    up, tilted = (0.0, 0.0, 1.0), (0.0, 0.6, 0.8)
    normals = np.float32([up, tilted, up, (0, 0, -1)])
    result = shading.shade_points(Look(LAMBERT, {"diffuse": (0.8, 0.5, 0.2)}), positions,
                                  normals, [light], VIEW)
    r_side = math.sqrt(8.0)
    for albedo, column in ((0.8, 0), (0.5, 1), (0.2, 2)):
        expected = [_lambert(1000, albedo, 2, 1.0), _lambert(1000, albedo, 2, 0.8),
                    _lambert(1000, albedo, r_side, 2 / r_side), 0.0]
        np.testing.assert_allclose(result.colors[:, column], expected, rtol=1e-6)
    assert result.bad == 0 and result.lights_used == [""] and result.operations > 0


def test_bad_points_are_black_and_counted():
    light = Light("POINT", 1000.0, position=(0.0, 0.0, 2.0))
    positions = np.float32([[0, 0, 0], [np.nan, 0, 0], [0, 0, 0], [0, np.inf, 0]])
    normals = np.float32([[0, 0, 1], [0, 0, 1], [0, 0, 0], [0, 0, 1]])
    ambient = Look(LAMBERT, {"ambient": (0.1, 0.1, 0.1)})
    result = shading.shade_points(ambient, positions, normals, [light], VIEW)
    assert result.bad == 3 and result.bad_rows.tolist() == [1, 2, 3]
    assert result.colors[1:].tolist() == [[0.0] * 3] * 3
    assert result.colors[0, 0] == np.float32(0.1 + _lambert(1000, 0.8, 2, 1.0))


def test_the_colours_go_into_an_rgba_buffer_and_leave_its_alpha():
    light = Light("SUN", 2.0, direction=(0.0, 0.0, -1.0))
    out = np.full((3, 4), 0.5, np.float32)
    normals = np.float32([[0, 0, 1]] * 3)
    result = shading.shade_points(Look(LAMBERT, {"diffuse": (1.0, 1.0, 1.0)}),
                                  np.zeros((3, 3), np.float32), normals, [light], VIEW,
                                  out=out)
    assert np.shares_memory(result.colors, out)
    assert out[:, 3].tolist() == [0.5] * 3
    assert out[:, :3].tolist() == [[np.float32(2.0 / math.pi)] * 3] * 3  # E cos / pi
    with pytest.raises(ValueError, match="out must be"):
        shading.shade_points(Look(LAMBERT), np.zeros((3, 3), np.float32), normals, [light],
                             VIEW, out=np.empty((3, 4), np.float64))


def _points(count=512):
    rng = np.random.default_rng(26)
    normals = rng.normal(size=(count, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return rng.uniform(-1, 1, (count, 3)).astype(np.float32), normals


def _folded_colours(look, lights, positions, normals):
    """What a program compiled with the lights' settings folded in as constants gives."""
    uniforms = shading.placement(lights, VIEW)
    zeros = {n: tuple(0.0 if c == 0 else None for c in v) for n, v in uniforms.items()}
    expression = shading.radiance_expression(look, lights, VIEW, placed=False)
    program = compile_shortest(lambda rewrites: list(Lowering(
        varying=shading.VARYING, rewrites=rewrites, uniform=zeros).lower(expression)))
    return program.run({"P": positions, "normal": normals}, len(positions), uniforms=uniforms)


@pytest.mark.parametrize("model_id", ["lambert", "blinn_phong", "cook_torrance"])
def test_a_light_power_colour_or_cone_changed_compiles_nothing(model_id, compiles):
    look = Look(bundled()[model_id])
    positions, normals = _points()
    settings = [(1000.0, (1.0, 0.9, 0.8), 0.9), (1500.0, (0.5, 0.7, 0.6), 1.1),
                (20.0, (0.2, 0.3, 0.4), 0.7)]
    for power, color, size in settings:
        lights = (Light("POINT", power, color=color, position=(1.0, 2.0, 3.0)),
                  Light("SPOT", power / 2, color=color, position=(-1.0, 0.5, 4.0),
                        direction=(0.1, 0.0, -1.0), spot_size=size))
        colours = shading.shade_points(look, positions, normals, lights, VIEW).colors
        assert compiles[0] == 1, f"compiled again for {power} W, {color}, {size}"
        folded = np.maximum(_folded_colours(look, lights, positions, normals), 0)
        assert np.array_equal(colours, folded)


def test_a_light_colour_with_a_zero_channel_is_a_shape_of_its_own(compiles):
    positions, normals = _points()
    look = Look(LAMBERT, {"diffuse": (0.3, 0.6, 0.9)})
    for color in ((1.0, 0.5, 0.25), (1.0, 0.0, 0.25)):
        lights = (Light("POINT", 800.0, color=color, position=(0.0, 0.0, 3.0)),)
        colours = shading.shade_points(look, positions, normals, lights, VIEW).colors
        assert np.array_equal(colours, np.maximum(_folded_colours(look, lights, positions,
                                                                  normals), 0))
    assert compiles[0] == 2  # the zero green channel folds its term away
    assert not colours[:, 1].any()


def test_inside_cone_and_spot_groups():
    spot = Light("SPOT", 500.0, position=(0.0, 0.0, 4.0), direction=(0.0, 0.0, -1.0),
                 spot_size=math.radians(60.0), name="spot")
    point = Light("POINT", 500.0, position=(0.0, 0.0, 4.0), name="point")
    # on the axis, at 29 and 31 degrees off it (the half angle is 30), behind the spot
    off = lambda degrees: (4.0 * math.tan(math.radians(degrees)), 0.0, 0.0)  # noqa: E731
    positions = np.float32([(0, 0, 0), off(29), off(31), (0, 0, 5)])
    assert shading.inside_cone(positions, spot).tolist() == [True, True, False, False]
    groups, outside = shading.spot_groups(Look(LAMBERT), positions, [point, spot])
    assert outside[1].tolist() == [False, False, True, True]
    assert sorted((rows.tolist(), lights) for rows, lights in groups) == [
        ([0, 1], [0, 1]), ([2, 3], [0])]
    assert shading.spot_groups(Look(LAMBERT), positions, [point]) == (None, {})


def test_flat_shades_each_face_at_its_centroid_with_its_normal():
    positions = np.float32([[0, 0, 0], [1, 0, 0], [0, 1, 0], [3, 0, 0], [3, 0, 1]])
    corner_verts = np.int32([0, 1, 2, 1, 3, 4])
    face_offsets = np.int32([0, 3, 6])
    light = Light("POINT", 1000.0, position=(0.0, 0.0, 2.0))
    flat = shading.shade_flat(Look(LAMBERT), positions, corner_verts, face_offsets, [light],
                              VIEW)
    centroids = np.float32([[1 / 3, 1 / 3, 0], [7 / 3, 0, 1 / 3]])
    normals = np.float32([[0, 0, 1], [0, -1, 0]])
    points = shading.shade_points(Look(LAMBERT), centroids, normals, [light], VIEW)
    np.testing.assert_allclose(flat.colors, points.colors, rtol=1e-6)
    assert flat.colors.shape == (2, 3) and flat.colors[1].tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("rows", [False, True])
def test_unit_normals_find_zero_and_bad_normals(rows):
    """Without computing n.n per point: from the normals' staged rows, either layout."""
    light = Light("POINT", 1000.0, position=(0.0, 0.0, 2.0))
    # axis-aligned normals (zero components, not zero normals), a zero one, a NaN one
    normals = np.float32([[0, 0, 1], [1, 0, 0], [0, 0, 0], [0, np.nan, 0], [0, -1, 0]])
    positions = np.zeros((5, 3), np.float32)
    look = Look(LAMBERT, {"ambient": (0.25, 0.25, 0.25)})
    taken = (positions.T.copy(), normals.T.copy()) if rows else (positions, normals)
    result = shading.shade_points(look, *taken, [light], VIEW, unit_normals=True, rows=rows)
    assert result.bad_rows.tolist() == [2, 3]
    assert result.colors[[0, 1, 4], 0].tolist() == [
        np.float32(0.25 + _lambert(1000, 0.8, 2, 1.0)), 0.25, 0.25]
    with_length = shading._cached_program(look, (light,), VIEW, with_normal_length=True,
                                          unit_normals=True)
    assert len(with_length.steps) == result.operations + 5  # 3 mul + 2 add
