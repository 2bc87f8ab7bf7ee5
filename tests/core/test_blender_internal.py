"""The ``blender_internal`` model against an independent float64 restatement of Blender
2.79's shadeoutput.c (tests/core/bi_reference.py): every diffuse x specular pair, hardness
values around spec()'s cut-offs, the quirks by hand, and Lambert equivalence."""

import itertools
import math

import numpy as np
import pytest

from addon.core import Light, View, bundled, shade_points
from tests.core import bi_reference as bi
from tests.core import reference

DIFFUSE = ("lambert", "oren_nayar", "toon", "minnaert", "fresnel")
SPECULAR = ("cooktorr", "phong", "blinn", "toon", "wardiso")
#: Agreement with the float64 restatement, as a fraction of the brightest value.
OF_PEAK = 1e-5


def float32_of_peak(params: dict) -> float:
    """float32's own limit. A lobe x^k carries k times x's rounding (6e-8): k is the
    hardness for Phong and CookTorr, about 1 / (2 width^2) for Blinn (the exponent of its
    Gaussian in acos(n.h)^2 ~ 2 (1 - n.h)) and 1 / alpha^2 for WardIso. Above k = 64 the
    float32 pass is held to 1e-5 of the peak times k / 64 (measured: 1.0e-5 at hardness 510
    for Phong, 1.3e-5 at 255 for Blinn, 1.5e-5 for WardIso at slope 0.1)."""
    p = bundled(colorbands=True)["blender_internal"].resolve(params)
    hard, kind = p["specular_hardness"], p["specular_shader"]
    if kind == "blinn":
        width = math.sqrt(1 / hard) if hard < 100 else 10 / hard
        k = 1 / (2 * width * width)
    elif kind == "wardiso":
        k = 1 / max(p["specular_slope"], 0.001) ** 2
    elif kind == "toon" or p["specular_intensity"] == 0:
        k = 1
    else:
        k = hard
    return OF_PEAK * max(1.0, k / 64)


LIGHTS = (Light("POINT", 600.0, color=(1.0, 0.9, 0.8), position=(2.0, -1.5, 2.5)),
          Light("SUN", 2.0, direction=(0.3, 0.8, -0.5)))
VIEW = View(position=(0.5, -4.0, 3.0))


def _points(count=400, seed=7):
    """Points on a unit sphere with slightly tilted normals: every angle to the light and
    the viewer, the far side included."""
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(count, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    n = p + 0.15 * rng.normal(size=(count, 3))
    return p, n / np.linalg.norm(n, axis=1, keepdims=True)


POSITIONS, NORMALS = _points()


def expected(params, positions=POSITIONS, normals=NORMALS, lights=LIGHTS, view=VIEW):
    """Ambient + per light shade_one_light, from the C restatement, (n, 3) float64."""
    p = bundled()["blender_internal"].resolve(params)
    out = np.zeros((len(positions), 3)) + p["ambient"] * np.asarray(p["world_ambient"])
    V = reference.view_vector(view, positions)
    for light in lights:
        L, E = reference.incident(light, positions)
        for i in range(len(positions)):
            out[i] += bi.shade_one_light(p, tuple(normals[i]), tuple(L[i]), tuple(V[i]),
                                         tuple(E[i]))
    return out


def shaded(params, dtype, positions=POSITIONS, normals=NORMALS, lights=LIGHTS, view=VIEW):
    result = shade_points(bundled()["blender_internal"], positions, normals, lights, view,
                          params, dtype=dtype)
    assert result.bad == 0
    return result.colors.astype(np.float64)


#: Non-default values that make every shader's parameter matter (Fresnel's factor above 1,
#: where it is not simply clamped to 1; Minnaert on both sides of darkness 1).
VARIANT = {"roughness": 1.2, "darkness": 0.6, "diffuse_toon_size": 0.9,
           "diffuse_toon_smooth": 0.3, "diffuse_fresnel": 1.5, "diffuse_fresnel_factor": 2.5,
           "specular_hardness": 30, "specular_ior": 2.5, "specular_toon_size": 0.3,
           "specular_toon_smooth": 0.2, "specular_slope": 0.25, "diffuse_color": (0.9, 0.6, 0.3),
           "specular_color": (0.7, 0.8, 1.0), "specular_intensity": 0.8,
           "world_ambient": (0.01, 0.02, 0.03)}


def _worst(params, dtype):
    """(max error / peak, peak) and the tolerance for this dtype."""
    want = expected(params)
    got = shaded(params, dtype)
    peak = float(np.abs(want).max())
    limit = float32_of_peak(params) if dtype is np.float32 else OF_PEAK
    return float(np.abs(got - want).max()) / peak, peak, limit


@pytest.mark.parametrize("diffuse, specular", list(itertools.product(DIFFUSE, SPECULAR)))
@pytest.mark.parametrize("variant", [False, True], ids=["defaults", "variant"])
def test_every_pair_matches_the_c_restatement(diffuse, specular, variant):
    params = {"diffuse_shader": diffuse, "specular_shader": specular,
              **(VARIANT if variant else {})}
    for dtype in (np.float64, np.float32):
        worst, peak, limit = _worst(params, dtype)
        assert peak > 0.01
        assert worst <= limit, (dtype.__name__, worst)


def test_minnaert_above_darkness_one():
    params = {"diffuse_shader": "minnaert", "darkness": 1.7, "specular_intensity": 0.0}
    for dtype in (np.float64, np.float32):
        worst, _, limit = _worst(params, dtype)
        assert worst <= limit


HARDNESS = (1, 2, 3, 15, 16, 17, 31, 32, 33, 63, 64, 65, 99, 100, 101, 127, 128, 129, 255,
            256, 257, 383, 384, 510, 511)


@pytest.mark.parametrize("specular", ["cooktorr", "phong", "blinn"])
def test_hardness_around_the_cut_offs(specular):
    """spec()'s bits and its two 0.001 cut-offs (after the 32 and the 128 squarings), and
    Blinn's switch of width formula at 100. Points dense around the highlight."""
    rng = np.random.default_rng(3)
    light = Light("POINT", 400.0, position=(0.0, -2.0, 3.0))
    view = View(position=(0.0, 2.0, 3.0))
    # normals fanned around the mirror direction: n.h from 1 down to about 0.5
    tilt = rng.uniform(-1.0, 1.0, size=(400, 2))
    normals = np.column_stack([tilt, np.ones(400)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    positions = np.zeros((400, 3))
    # spec()'s cut-offs are steps: where b1 = nh^32 or nh^128 is within float32 rounding of
    # 0.001 (Blender's float32 C code itself could fall either side), float32 is not held
    # to the float64 answer. Those points are few and counted.
    L, _ = reference.incident(light, positions)
    H = reference.unit(L + reference.view_vector(view, positions))
    nh = np.sum(normals * H, axis=1)
    with np.errstate(divide="ignore"):
        near_cut = np.zeros(len(nh), bool)
        for k in (32, 128):
            near_cut |= np.abs(k * np.log(np.maximum(nh * nh, 0.01)) / 2 - np.log(1e-3)) < 1e-4
    assert near_cut.sum() <= 4
    for hard in HARDNESS:
        params = {"specular_shader": specular, "specular_hardness": hard,
                  "diffuse_intensity": 0.0, "specular_intensity": 1.0}
        want = expected(params, positions, normals, (light,), view)
        peak = float(np.abs(want).max())
        for dtype in (np.float64, np.float32):
            got = shaded(params, dtype, positions, normals, (light,), view)
            compared = ~near_cut if dtype is np.float32 else slice(None)
            error = float(np.abs(got - want)[compared].max())
            limit = float32_of_peak(params) if dtype is np.float32 else OF_PEAK
            assert error <= limit * peak, (hard, dtype.__name__, error / peak)


def _spec_at(nh, hard, shader="phong"):
    """The model's specular factor where n.h = nh exactly (light and viewer both along l)."""
    s = math.sqrt(1 - nh * nh)
    l = np.array([s, 0.0, nh])
    light = Light("POINT", 4 * math.pi * 100, position=tuple(10 * l))  # E = 1 at r = 10
    params = {"specular_shader": shader, "specular_hardness": hard, "diffuse_intensity": 0.0,
              "specular_intensity": 1.0}
    (c,) = shaded(params, np.float64, np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]),
                  (light,), View(position=tuple(10 * l)))
    return c[0] * math.pi


class TestQuirks:
    def test_hardness_is_not_pow(self):
        """The issue's example: at hardness 33 and n.h = 0.8 spec() gives 0 (0.8^32 < 0.001
        is cut), where pow gives 6e-4; at 31 (no 32 bit) it is pow."""
        assert _spec_at(0.8, 33) == 0.0
        assert 0.8 ** 33 == pytest.approx(6.3e-4, rel=0.01)
        assert _spec_at(0.8, 32) == 0.0
        assert _spec_at(0.8, 31) == pytest.approx(0.8 ** 31, rel=1e-12)

    def test_hardness_floor_of_b1(self):
        """b1 = inp^2 is at least 0.01: at n.h = 0.05, hardness 2 gives 0.01, not 0.0025."""
        assert _spec_at(0.05, 2) == pytest.approx(0.01, rel=1e-12)
        assert _spec_at(0.05, 3) == pytest.approx(0.05 * 0.01, rel=1e-12)

    def test_cooktorr_divides_by_a_tenth_plus_nv(self):
        # light = viewer along n: n.h = 1, spec = 1, n.v = 1  ->  1 / 1.1
        assert _spec_at(1.0, 50, "cooktorr") == pytest.approx(1 / 1.1, rel=1e-12)

    def test_a_zero_smooth_toon_is_a_hard_step(self):
        params = {"diffuse_shader": "toon", "diffuse_toon_smooth": 0.0,
                  "diffuse_toon_size": 0.7, "specular_intensity": 0.0}
        for dtype in (np.float64, np.float32):
            worst, _, limit = _worst(params, dtype)
            assert worst <= limit

    def test_toon_and_fresnel_diffuse_light_the_far_side(self):
        """No n.l factor: a point facing away from the light is lit (toon size > 90 deg)."""
        far = np.array([[math.sqrt(0.75), 0.0, -0.5]])  # n.l = -0.5
        light = (Light("SUN", 1.0, direction=(0.0, 0.0, -1.0)),)
        for params in ({"diffuse_shader": "toon", "diffuse_toon_size": 3.0},
                       {"diffuse_shader": "fresnel", "diffuse_fresnel": 1.0,
                        "diffuse_fresnel_factor": 1.5}):
            params = {**params, "specular_intensity": 0.0}
            (c,) = shaded(params, np.float64, np.zeros((1, 3)), far, light)
            assert c[0] > 0.05
            assert c == pytest.approx(expected(params, np.zeros((1, 3)), far, light)[0],
                                      rel=1e-12)


def test_lambert_with_no_specular_is_the_lambert_model():
    """diffuse_shader = lambert, specular_intensity = 0 is this project's Lambert with
    albedo diffuse_intensity * diffuse_color (and the ambient world_ambient * ambient)."""
    color, intensity = (0.9, 0.5, 0.2), 0.7
    bi_params = {"diffuse_shader": "lambert", "specular_intensity": 0.0,
                 "diffuse_color": color, "diffuse_intensity": intensity,
                 "ambient": 0.5, "world_ambient": (0.02, 0.04, 0.06)}
    lambert = {"diffuse": tuple(intensity * c for c in color), "ambient": (0.01, 0.02, 0.03)}
    for dtype, tolerance in ((np.float64, 1e-14), (np.float32, 1e-6)):
        ours = shade_points(bundled()["blender_internal"], POSITIONS, NORMALS, LIGHTS, VIEW,
                            bi_params, dtype=dtype).colors
        theirs = shade_points(bundled()["lambert"], POSITIONS, NORMALS, LIGHTS, VIEW,
                              lambert, dtype=dtype).colors
        assert np.abs(ours - theirs).max() <= tolerance * np.abs(theirs).max()


def test_zero_specular_intensity_computes_no_specular():
    """With the parameters bound, only the chosen shaders remain in the program."""
    from addon.core.looks import Look
    from addon.core.shading import compile_program

    model = bundled()["blender_internal"]
    lambert = compile_program(Look(model, {"specular_intensity": 0.0}), LIGHTS[:1], VIEW)
    full = compile_program(Look(model, {"specular_shader": "blinn"}), LIGHTS[:1], VIEW)
    plain = compile_program(Look(bundled()["lambert"]), LIGHTS[:1], VIEW)
    assert len(lambert.steps) == len(plain.steps) < len(full.steps)


@pytest.mark.parametrize("choices, shown, hidden", [
    ({}, {"specular_hardness", "diffuse_color", "specular_color"},
     {"roughness", "darkness", "diffuse_toon_size", "specular_ior", "specular_slope",
      "diffuse_fresnel", "falloff_constant", "falloff_distance"}),
    ({"diffuse_shader": "toon", "specular_shader": "toon"},
     {"diffuse_toon_size", "diffuse_toon_smooth", "specular_toon_size", "specular_toon_smooth"},
     {"specular_hardness", "roughness", "specular_ior"}),
    ({"diffuse_shader": "oren_nayar", "specular_shader": "wardiso"},
     {"roughness", "specular_slope"}, {"specular_hardness", "darkness"}),
    ({"diffuse_shader": "minnaert", "specular_shader": "blinn"},
     {"darkness", "specular_hardness", "specular_ior"}, {"roughness", "specular_slope"}),
    ({"diffuse_shader": "fresnel", "specular_shader": "phong"},
     {"diffuse_fresnel", "diffuse_fresnel_factor", "specular_hardness"},
     {"diffuse_toon_size", "specular_ior"}),
    ({"falloff": "opengl"}, {"falloff_constant", "falloff_linear", "falloff_quadratic"},
     {"falloff_distance"}),
    ({"falloff": "bi_inverse_square"}, {"falloff_distance"}, {"falloff_linear"}),
])
def test_used_inputs_follow_the_chosen_shaders(choices, shown, hidden):
    """What the panel shows: the inputs the formula still reads with these choices."""
    used = bundled()["blender_internal"].used_inputs(choices)
    assert shown <= used and not (hidden & used)
    assert {"diffuse_shader", "specular_shader", "falloff", "ambient"} <= used


def test_every_input_of_every_model_is_used_by_some_choice():
    """Each choice of each enum in turn, the others at their defaults: the product of all
    choices is 19 million with the ramps' inputs and blend modes, and no input here needs
    two choices changed at once to be read."""
    for model in bundled():
        enums = [n for n, s in model.inputs.items() if s.type == "enum"]
        combos = [{name: choice} for name in enums for choice in model.inputs[name].choices]
        used = set().union(*(model.used_inputs(c) for c in combos))
        assert used == set(model.inputs), (model.id, set(model.inputs) - used)


def test_any_input_gives_finite_nonnegative_colors():
    """Nasty points, normals, lights and views (test_stability's strategies), every shader
    pair, hardness, the clamps' edges and the falloffs: finite, non-negative colors, bad
    points black."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    from tests.core import test_stability as ts

    model = bundled()["blender_internal"]
    choices = st.fixed_dictionaries({
        "diffuse_shader": st.sampled_from(DIFFUSE), "specular_shader": st.sampled_from(SPECULAR),
        "specular_hardness": st.integers(1, 511), "diffuse_toon_smooth": st.sampled_from([0.0, 0.1]),
        "specular_slope": st.sampled_from([0.0, 0.4]), "darkness": st.sampled_from([0.0, 1.0, 2.0]),
        "diffuse_fresnel": st.sampled_from([0.0, 5.0]), "roughness": st.sampled_from([0.0, 3.14]),
        "falloff": st.sampled_from(["inverse_square", "bi_inverse_linear", "bi_inverse_square"]),
        "falloff_distance": st.sampled_from([0.0, 25.0])})

    @settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow],
              derandomize=True)
    @given(params=choices, data=st.data(), lights=ts.lights, view=ts.views)
    def check(params, data, lights, view):
        positions = data.draw(ts.points())
        normals = data.draw(hnp_like(positions, ts))
        result = shade_points(model, positions, normals, lights, view, params)
        ts.assert_sane(result, positions, normals)

    check()


def hnp_like(positions, ts):
    """Normals for ``positions``: as many nasty (n, 3) float32 rows."""
    from hypothesis.extra import numpy as hnp

    return hnp.arrays(np.float32, positions.shape, elements=ts.nasty_float)
