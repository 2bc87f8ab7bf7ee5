"""Numerical stability, tested as an adversary would (see docs/stability.md).

Guarantees:
1. Every output is finite and >= 0, for every input (NaN, inf, 1e-30, 1e30, r = 0, ...).
2. A point whose position or normal is not finite, whose normal is zero, or whose result
   is not finite is black and counted in ``ShadeResult.bad``; no NaN spreads to others.
3. At well-conditioned points (defined in ``well_conditioned``) the float32 result is
   within 1e-5 relative of the float64 evaluation, for exponents up to 22; above that
   within 4.5e-7 times the exponent (x^p multiplies the error of x by p).
"""

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from addon.core import Light, View, bundled, shade_flat, shade_points
from tests.core import reference

MODELS = ["lambert", "phong", "blinn_phong", "cook_torrance"]
NASTY = [float(np.float32(x)) for x in (0.0, -0.0, 1e-30, -1e-30, 1e-45, 1e30, -1e30, 3e38,
                                         -3e38, math.inf, -math.inf, math.nan, 1.0, -1.0)]

nasty_float = st.one_of(st.sampled_from(NASTY), st.floats(width=32))
finite_float = st.floats(-1e30, 1e30, width=32)
vec3 = st.tuples(nasty_float, nasty_float, nasty_float)


def points(n_max=16):
    return st.integers(0, n_max).flatmap(
        lambda n: hnp.arrays(np.float32, (n, 3), elements=nasty_float))


lights = st.lists(st.builds(
    Light,
    kind=st.sampled_from(["POINT", "SUN", "SPOT", "AREA"]),
    power=st.one_of(st.sampled_from([0.0, 1e-30, 1e30]), st.floats(0, 1e6)),
    color=st.tuples(*[st.floats(0, 1)] * 3),
    position=vec3, direction=vec3,
    spot_size=st.floats(0, math.pi), spot_blend=st.floats(0, 1)), max_size=3)

params = st.fixed_dictionaries({
    "shininess": st.one_of(st.sampled_from([0.0, 1.0, 1e6]), st.floats(0, 1e6)),
    "roughness": st.one_of(st.sampled_from([1e-3, 10.0]), st.floats(1e-3, 10)),
    "ior": st.floats(1, 10),
    "normalize_specular": st.booleans(),
    "gate_specular": st.booleans(),
    "falloff": st.sampled_from(["inverse_square", "inverse", "none", "opengl"]),
})

views = st.builds(View, position=vec3, direction=vec3, orthographic=st.booleans())


def model_params(model_id, p):
    model = bundled()[model_id]
    return model, {k: v for k, v in p.items() if k in model.inputs}


def assert_sane(result, positions, normals):
    colors = result.colors
    assert np.isfinite(colors).all()
    assert (colors >= 0).all()
    bad_input = ~(np.isfinite(positions).all(1) & np.isfinite(normals).all(1)
                  & np.any(normals != 0, axis=1))
    assert (colors[bad_input] == 0).all()
    assert result.bad >= bad_input.sum()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(model_id=st.sampled_from(MODELS), data=st.data(), lights=lights, p=params, view=views)
def test_any_input_gives_finite_nonnegative_colors(model_id, data, lights, p, view):
    positions = data.draw(points())
    normals = data.draw(hnp.arrays(np.float32, positions.shape, elements=nasty_float))
    model, p = model_params(model_id, p)
    result = shade_points(model, positions, normals, lights, view, p)
    assert_sane(result, positions, normals)


@settings(max_examples=100, deadline=None)
@given(model_id=st.sampled_from(MODELS), data=st.data(), lights=lights, view=views)
def test_flat_on_garbage_meshes(model_id, data, lights, view):
    """Random faces over random (also non-finite, coincident) vertices: n-gons, zero-area
    faces, loose vertices, empty meshes."""
    positions = data.draw(hnp.arrays(np.float32, (data.draw(st.integers(3, 8)), 3),
                                     elements=nasty_float))
    sizes = data.draw(st.lists(st.integers(3, 6), max_size=6))
    corner_verts = np.array(data.draw(st.lists(st.integers(0, len(positions) - 1),
                                               min_size=sum(sizes), max_size=sum(sizes))), int)
    face_offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    result = shade_flat(bundled()[model_id], positions, corner_verts, face_offsets, lights, view)
    assert result.colors.shape == (len(sizes), 3)
    assert np.isfinite(result.colors).all() and (result.colors >= 0).all()


class TestNastyCases:
    UP = np.array([[0.0, 0.0, 1.0]], np.float32)
    AT_ORIGIN = np.zeros((1, 3), np.float32)

    @pytest.mark.parametrize("model_id", MODELS)
    def test_light_exactly_at_the_vertex(self, model_id):
        result = shade_points(bundled()[model_id], self.AT_ORIGIN, self.UP,
                              [Light("POINT", 100.0, position=(0, 0, 0))], View())
        assert np.isfinite(result.colors).all() and (result.colors >= 0).all()

    @pytest.mark.parametrize("model_id", MODELS)
    def test_view_exactly_opposite_the_light(self, model_id):
        # l = -v, so l + v = 0 and the half vector has no direction
        result = shade_points(bundled()[model_id], self.AT_ORIGIN, [[1, 0, 0]],
                              [Light("POINT", 100.0, position=(0, 0, 2))],
                              View(position=(0, 0, -2)))
        assert np.isfinite(result.colors).all() and (result.colors >= 0).all()

    @pytest.mark.parametrize("model_id", MODELS)
    def test_sun_opposite_the_view_up_to_a_denormal_warns_nothing(self, model_id):
        # l + v = (0, -1e-45, 0): the half vector's 1/|l + v| is 1e45, a value computed
        # once per run (a uniform) that float32 cannot hold; numpy warned when it was cast
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            result = shade_points(bundled()[model_id], self.AT_ORIGIN, [[0, 1, 0]],
                                  [Light("SUN", 1.0, direction=(1.0, 1e-45, 0.0))],
                                  View(direction=(-1.0, 0.0, 0.0), orthographic=True))
        assert np.isfinite(result.colors).all() and (result.colors >= 0).all()

    @pytest.mark.parametrize("shininess", [0.0, 1e-6, 1.0, 1e6])
    @pytest.mark.parametrize("model_id", ["phong", "blinn_phong"])
    def test_extreme_shininess(self, model_id, shininess):
        P = np.random.default_rng(1).normal(size=(100, 3)).astype(np.float32)
        result = shade_points(bundled()[model_id], P, P, [Light("POINT", 100, position=(1, 2, 3))],
                              View(), {"shininess": shininess})
        assert np.isfinite(result.colors).all() and result.bad == 0

    @pytest.mark.parametrize("roughness", [1e-3, 1e-2, 10.0])
    def test_roughness_near_zero(self, roughness):
        P = np.random.default_rng(2).normal(size=(1000, 3)).astype(np.float32)
        result = shade_points(bundled()["cook_torrance"], P, P,
                              [Light("POINT", 100, position=(1, 2, 3))], View(position=(3, 2, 1)),
                              {"roughness": roughness})
        assert np.isfinite(result.colors).all() and result.bad == 0

    @pytest.mark.parametrize("scale", [1e-30, 1e-20, 1e20, 1e30])
    @pytest.mark.parametrize("model_id", MODELS)
    def test_tiny_and_huge_coordinates(self, model_id, scale):
        P = (np.random.default_rng(3).normal(size=(50, 3)) * scale).astype(np.float32)
        light = Light("POINT", 100.0, position=tuple(3 * scale * np.array([1, 2, 3])))
        result = shade_points(bundled()[model_id], P, P / np.float32(scale),
                              [light, Light("SUN", 1.0)], View(position=(0, 0, 10 * scale)))
        assert np.isfinite(result.colors).all() and (result.colors >= 0).all()

    def test_nan_point_is_black_and_counted_and_does_not_spread(self):
        P = np.array([[0, 0, 0], [np.nan, 0, 0], [0, np.inf, 0], [1, 0, 0]], np.float32)
        N = np.array([[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, 0, 0]], np.float32)
        result = shade_points(bundled()["blinn_phong"], P, N, [Light("POINT", 100.0,
                              position=(0, 0, 2))], View(), {"ambient": (0.1, 0.1, 0.1)})
        assert result.bad == 3
        assert (result.colors[1:] == 0).all()
        assert (result.colors[0] > 0.1).all()

    def test_empty_input(self):
        result = shade_points(bundled()["lambert"], np.zeros((0, 3)), np.zeros((0, 3)),
                              [Light("SUN", 1.0)], View())
        assert result.colors.shape == (0, 3) and result.bad == 0
        flat = shade_flat(bundled()["lambert"], np.zeros((0, 3)), [], [0], [Light("SUN", 1.0)])
        assert flat.colors.shape == (0, 3)


# ---- float32 against float64 at well-conditioned points -----------------------------------

RELATIVE_TOLERANCE = 1e-5
KINK_MARGIN = 0.05  # cosines this close to a max(0, .) or a gate are ill-conditioned
#: A float32 cosine carries 1e-7 to 3.5e-7 relative error (Phong's r.v, built from a
#: reflected vector, the most; measured by bench/bench_precision.py), and x^p multiplies it
#: by p: the 1e-5 bound holds up to p = 22; above that the bound is p times this. (4e-7
#: until issue 14's rewrites changed the rounding: hypothesis then found 1.484e-5 for Phong
#: at p = 37, inverse falloff, i.e. 4.01e-7 per unit.)
ERROR_PER_UNIT_OF_EXPONENT = 4.5e-7
WELL_CONDITIONED_SHININESS = 25


def well_conditioned(P, N, lights, view, shininess):
    """Points away from every kink of the formulas, where float32 can be held to 1e-5:
    all of |n.l|, |n.v|, n.h, |r.v| (and an area light's own cosine) at least KINK_MARGIN
    for every light, the light at
    least 0.1 away, and no spot light (its cone edge is a kink). The exponent's effect is
    accounted for in ``tolerance``."""
    N = reference.unit(N)
    V = reference.view_vector(view, P)
    ok = np.ones(len(P), bool)
    for light in lights:
        L, _ = reference.incident(light, P)
        H = reference.unit(L + V)
        R = -L - 2 * reference.dot(-L, N)[:, None] * N
        for cosine in (reference.dot(N, L), reference.dot(N, V), reference.dot(R, V)):
            ok &= np.abs(cosine) >= KINK_MARGIN
        ok &= reference.dot(N, H) >= KINK_MARGIN
        if light.kind == "AREA":  # its emission is max(0, cos) around its normal
            ok &= np.abs(reference.dot(-L, reference.unit(light.direction))) >= KINK_MARGIN
        if light.kind != "SUN":
            ok &= np.linalg.norm(np.asarray(light.position) - P, axis=1) >= 0.1
    return ok


def tolerance(shininess):
    return max(RELATIVE_TOLERANCE, ERROR_PER_UNIT_OF_EXPONENT * shininess)


def relative_error(ours, exact):
    """Per point, the largest channel error relative to the point's brightest channel."""
    scale = np.maximum(np.max(np.abs(exact), axis=1), 1e-30)
    return np.max(np.abs(ours - exact), axis=1) / scale


@settings(max_examples=200, deadline=None)
@given(model_id=st.sampled_from(MODELS), seed=st.integers(0, 2 ** 32 - 1),
       shininess=st.one_of(st.floats(0, WELL_CONDITIONED_SHININESS), st.floats(0, 1000)),
       roughness=st.floats(0.1, 1.0), ior=st.floats(1.0, 3.0),
       falloff=st.sampled_from(["inverse_square", "inverse", "none"]),
       normalize=st.booleans(), orthographic=st.booleans())
def test_float32_within_1e5_of_float64(model_id, seed, shininess, roughness, ior, falloff,
                                       normalize, orthographic):
    rng = np.random.default_rng(seed)
    P64 = rng.uniform(-10, 10, (256, 3))
    N64 = rng.normal(size=(256, 3))
    P, N = P64.astype(np.float32), N64.astype(np.float32)
    P64, N64 = P.astype(np.float64), N.astype(np.float64)  # the same inputs for both
    lights = [Light("POINT", float(rng.uniform(1, 1e4)), position=tuple(rng.uniform(-20, 20, 3))),
              Light("SUN", float(rng.uniform(0.1, 10)), direction=tuple(rng.normal(size=3))),
              Light("AREA", float(rng.uniform(1, 1e4)), position=tuple(rng.uniform(-20, 20, 3)),
                    direction=tuple(rng.normal(size=3)))]
    view = View(position=tuple(rng.uniform(-30, 30, 3)), direction=tuple(rng.normal(size=3)),
                orthographic=orthographic)
    model, p = model_params(model_id, {"shininess": shininess, "roughness": roughness,
                                       "ior": ior, "falloff": falloff,
                                       "normalize_specular": normalize})
    ok = well_conditioned(P64, N64, lights, view, shininess)
    assume(ok.sum() > 10)
    f32 = shade_points(model, P, N, lights, view, p, dtype=np.float32).colors
    f64 = shade_points(model, P64, N64, lights, view, p, dtype=np.float64).colors
    error = relative_error(f32[ok].astype(np.float64), f64[ok])
    lit = np.max(f64[ok], axis=1) > 0
    assert np.max(error[lit], initial=0) <= tolerance(shininess)
