"""Every model against hand-computed values (one or more per term) and against the
independent float64 implementation of the seed's formulas in reference.py."""

import math

import numpy as np
import pytest

from addon.core import Light, View, bundled, shade_points
from tests.core import reference

PI = math.pi
ORIGIN = np.zeros((1, 3))
UP = np.array([[0.0, 0.0, 1.0]])
ABOVE = View(position=(0.0, 0.0, 5.0))  # a perspective viewer straight above the origin
# A point light with radiant intensity I = P / (4 pi) = 8 W/sr.
POWER_8_SR = 8 * 4 * PI


def shade(model_id, params, lights, positions=ORIGIN, normals=UP, view=ABOVE, dtype=np.float64):
    result = shade_points(bundled()[model_id], positions, normals, lights, view, params,
                          dtype=dtype)
    assert result.bad == 0
    return result.colors


GREY = {"diffuse": (0.5, 0.5, 0.5)}


class TestLambert:
    def test_light_overhead(self):
        # r = 2: E = 8 / 4 = 2; n.l = 1; k_d = 0.5 / pi  ->  1 / pi
        (c,) = shade("lambert", GREY, [Light("POINT", POWER_8_SR, position=(0, 0, 2))])
        assert c == pytest.approx([1 / PI] * 3, rel=1e-12)

    def test_light_at_45_degrees_inverse_square(self):
        # light at (2, 0, 2): r^2 = 8, E = 1, n.l = 1/sqrt(2)  ->  0.5/pi / sqrt(2)
        (c,) = shade("lambert", GREY, [Light("POINT", POWER_8_SR, position=(2, 0, 2))])
        assert c[0] == pytest.approx(0.5 / PI / math.sqrt(2), rel=1e-12)

    @pytest.mark.parametrize("falloff, irradiance", [
        ("inverse", 8 / (2 * math.sqrt(2))),  # Wylie 1967: I / r
        ("none", 8.0),
    ])
    def test_other_falloffs(self, falloff, irradiance):
        (c,) = shade("lambert", {**GREY, "falloff": falloff},
                     [Light("POINT", POWER_8_SR, position=(2, 0, 2))])
        assert c[0] == pytest.approx(0.5 / PI / math.sqrt(2) * irradiance, rel=1e-12)

    def test_opengl_falloff(self):
        # 1 / (c + l r + q r^2) with c = 1, l = 0.5, q = 0.25 and r = 2 sqrt 2
        r = 2 * math.sqrt(2)
        params = {**GREY, "falloff": "opengl", "falloff_constant": 1.0, "falloff_linear": 0.5,
                  "falloff_quadratic": 0.25}
        (c,) = shade("lambert", params, [Light("POINT", POWER_8_SR, position=(2, 0, 2))])
        expected = 0.5 / PI / math.sqrt(2) * 8 / (1 + 0.5 * r + 0.25 * r * r)
        assert c[0] == pytest.approx(expected, rel=1e-12)

    @pytest.mark.parametrize("falloff, distance, attenuation", [
        # Blender 2.79 lamp_get_visibility: d0 / (d0 + r) and d0 / (d0 + r^2), r = 2 sqrt 2
        ("bi_inverse_linear", 25.0, 25.0 / (25.0 + 2 * math.sqrt(2))),
        ("bi_inverse_linear", 0.5, 0.5 / (0.5 + 2 * math.sqrt(2))),
        ("bi_inverse_square", 25.0, 25.0 / (25.0 + 8.0)),
        ("bi_inverse_square", 2.0, 2.0 / (2.0 + 8.0)),
        ("none", 3.0, 1.0),  # Blender Internal's Constant
    ])
    def test_blender_internal_falloffs(self, falloff, distance, attenuation):
        params = {**GREY, "falloff": falloff, "falloff_distance": distance}
        (c,) = shade("lambert", params, [Light("POINT", POWER_8_SR, position=(2, 0, 2))])
        assert c[0] == pytest.approx(0.5 / PI / math.sqrt(2) * 8 * attenuation, rel=1e-12)

    def test_sun_ignores_blender_internal_falloff(self):
        sun = Light("SUN", 3.0, direction=(0, 0, -1))
        params = {**GREY, "falloff": "bi_inverse_square", "falloff_distance": 0.1}
        (c,) = shade("lambert", params, [sun], positions=np.array([[10.0, 0.0, -40.0]]))
        assert c[0] == pytest.approx(0.5 / PI * 3, rel=1e-12)

    def test_sun_has_no_falloff(self):
        # strength 3 W/m^2 straight down, whatever the distance
        sun = Light("SUN", 3.0, direction=(0, 0, -1))
        far = np.array([[100.0, -50.0, -30.0]])
        for P in (ORIGIN, far):
            (c,) = shade("lambert", GREY, [sun], positions=P)
            assert c[0] == pytest.approx(0.5 / PI * 3, rel=1e-12)

    def test_light_behind_the_surface_gives_ambient_only(self):
        params = {**GREY, "ambient": (0.1, 0.2, 0.3)}
        (c,) = shade("lambert", params, [Light("POINT", POWER_8_SR, position=(0, 0, -2))])
        assert c == pytest.approx([0.1, 0.2, 0.3], rel=1e-12)

    def test_ambient_is_added_once_and_lights_are_summed(self):
        lights = [Light("POINT", POWER_8_SR, position=(0, 0, 2)),
                  Light("SUN", 3.0, direction=(0, 0, -1))]
        params = {**GREY, "ambient": (0.1, 0.2, 0.3)}
        (c,) = shade("lambert", params, lights)
        assert c == pytest.approx(np.array([0.1, 0.2, 0.3]) + 1 / PI + 1.5 / PI, rel=1e-12)

    def test_light_color_scales_each_channel(self):
        light = Light("POINT", POWER_8_SR, color=(1.0, 0.5, 0.0), position=(0, 0, 2))
        (c,) = shade("lambert", GREY, [light])
        assert c == pytest.approx([1 / PI, 0.5 / PI, 0.0], rel=1e-12, abs=1e-15)


class TestLightKinds:
    def spot(self, **kw):
        return Light("SPOT", POWER_8_SR, position=(0, 0, 2), direction=(0, 0, -1),
                     spot_size=math.radians(90), **kw)

    def test_spot_centre_is_a_point_light(self):
        (c,) = shade("lambert", GREY, [self.spot(spot_blend=0.5)])
        assert c[0] == pytest.approx(1 / PI, rel=1e-12)

    def test_spot_blend_is_blenders_smoothstep(self):
        # cone half angle 45 deg, blend 0.5: the blend band spans cos in [c45, c45 + w],
        # w = (1 - cos 45) * 0.5. Half way through it, smoothstep(0.5) = 0.5.
        cos_half = math.cos(math.radians(45))
        cos_mid = cos_half + (1 - cos_half) * 0.5 / 2
        x = 2 * math.tan(math.acos(cos_mid))  # where -L makes that angle with the axis
        P = np.array([[x, 0.0, 0.0]])
        (c,) = shade("lambert", GREY, [self.spot(spot_blend=0.5)], positions=P)
        r2 = x * x + 4
        expected = 0.5 / PI * (8 / r2) * (2 / math.sqrt(r2)) * 0.5
        assert c[0] == pytest.approx(expected, rel=1e-9)

    def test_outside_the_cone_is_dark(self):
        P = np.array([[3.0, 0.0, 0.0]])  # 56 degrees off the axis
        (c,) = shade("lambert", GREY, [self.spot(spot_blend=0.2)], positions=P)
        assert c[0] == 0.0

    def test_area_light_is_a_lambertian_point_emitter(self):
        # I = P / pi along its normal: P = 8 pi gives 8 W/sr; r = 2 -> E = 2
        area = Light("AREA", 8 * PI, position=(0, 0, 2), direction=(0, 0, -1))
        (c,) = shade("lambert", GREY, [area])
        assert c[0] == pytest.approx(1 / PI, rel=1e-12)
        # 45 degrees off its normal, on the ground: E = 8 cos45 / 8, times n.l = cos 45
        (c,) = shade("lambert", GREY, [area], positions=np.array([[2.0, 0.0, 0.0]]))
        assert c[0] == pytest.approx(0.5 / PI * 0.5, rel=1e-12)

    def test_zero_power_light_is_skipped(self):
        result = shade_points(bundled()["lambert"], ORIGIN, UP,
                              [Light("POINT", 0.0, name="Off")], ABOVE, GREY)
        assert result.lights_skipped == ["Off"] and result.lights_used == []


SPEC = {"diffuse": (0.0, 0.0, 0.0), "specular": (0.25, 0.25, 0.25), "shininess": 2.0}


class TestSpecular:
    def test_blinn_phong_highlight_at_the_mirror_direction(self):
        # overhead light and viewer: h = n, n.h = 1: k_s E = 0.25 * 2
        (c,) = shade("blinn_phong", SPEC, [Light("POINT", POWER_8_SR, position=(0, 0, 2))])
        assert c[0] == pytest.approx(0.5, rel=1e-12)

    def test_blinn_phong_half_vector(self):
        # light at 45 deg, viewer overhead: n.h = cos(22.5 deg); E = 1
        (c,) = shade("blinn_phong", SPEC, [Light("POINT", POWER_8_SR, position=(2, 0, 2))])
        assert c[0] == pytest.approx(0.25 * math.cos(math.radians(22.5)) ** 2, rel=1e-12)

    def test_phong_reflect_vector(self):
        # r = reflect(-l, n) is 45 deg the other way: r.v = cos 45, p = 2 -> 0.5; E = 1
        (c,) = shade("phong", SPEC, [Light("POINT", POWER_8_SR, position=(2, 0, 2))])
        assert c[0] == pytest.approx(0.25 * 0.5, rel=1e-12)

    def test_phong_and_blinn_differ_past_90_degrees(self):
        # Grazing light, viewer on the same side: r.v < 0 so Phong has no highlight,
        # while Blinn-Phong's n.h stays positive (the seed's point about the half vector).
        light = [Light("POINT", POWER_8_SR, position=(-10, 0, 0.5))]
        view = View(position=(-10, 0, 1.0))
        (phong,) = shade("phong", SPEC, light, view=view)
        (blinn,) = shade("blinn_phong", SPEC, light, view=view)
        assert phong[0] == 0.0 and blinn[0] > 0.0

    @pytest.mark.parametrize("model_id, scale", [("blinn_phong", (2 + 8) / (8 * PI)),
                                                 ("phong", (2 + 2) / (2 * PI))])
    def test_normalized_lobes(self, model_id, scale):
        # overhead light: lobe 1, n.l = 1: k_s (p + 8)/(8 pi) (or (p + 2)/(2 pi)) E
        params = {**SPEC, "normalize_specular": True}
        (c,) = shade(model_id, params, [Light("POINT", POWER_8_SR, position=(0, 0, 2))])
        assert c[0] == pytest.approx(0.25 * scale * 2, rel=1e-12)

    @pytest.mark.parametrize("model_id", ["phong", "blinn_phong"])
    def test_gate_specular(self, model_id):
        # light just below the horizon, viewer placed to see a highlight
        light = [Light("POINT", POWER_8_SR, position=(-3, 0, -0.05))]
        view = View(position=(3, 0, 0.3))
        params = {**SPEC, "shininess": 1.0}
        (gated,) = shade(model_id, params, light, view=view)
        (ungated,) = shade(model_id, {**params, "gate_specular": False}, light, view=view)
        assert gated[0] == 0.0 and ungated[0] > 0.0


class TestCookTorrance:
    BASE = {"diffuse": (0.0, 0.0, 0.0), "specular": (1.0, 1.0, 1.0), "roughness": 0.5,
            "ior": 1.5}
    LIGHT = [Light("POINT", POWER_8_SR, position=(0, 0, 2))]  # E = 2, l = v = h = n

    def test_normal_incidence_original_1982(self):
        # D = 1/m^2 = 4, G = 1, F(1) = ((n - 1)/(n + 1))^2 = 0.04; R_s = F D G / pi
        (c,) = shade("cook_torrance", self.BASE, self.LIGHT)
        assert c[0] == pytest.approx(0.04 * 4 / PI * 2, rel=1e-12)

    def test_modern_normalization_is_a_quarter(self):
        (c,) = shade("cook_torrance", {**self.BASE, "normalization": "modern"}, self.LIGHT)
        assert c[0] == pytest.approx(0.04 * 4 / (4 * PI) * 2, rel=1e-12)

    def test_schlick_equals_exact_at_normal_incidence(self):
        (c,) = shade("cook_torrance", {**self.BASE, "fresnel": "schlick"}, self.LIGHT)
        assert c[0] == pytest.approx(0.04 * 4 / PI * 2, rel=1e-12)

    def test_beckmann_and_geometry_off_peak(self):
        # light at 70 deg, viewer overhead: alpha = 35 deg between n and h
        light = [Light("POINT", POWER_8_SR, position=(2 * math.sin(math.radians(70)), 0,
                                                      2 * math.cos(math.radians(70))))]
        (c,) = shade("cook_torrance", self.BASE, light)
        a, m, n = math.radians(35), 0.5, 1.5
        D = math.exp(-(math.tan(a) / m) ** 2) / (m ** 2 * math.cos(a) ** 4)
        nh, nv, nl, vh = math.cos(a), 1.0, math.cos(math.radians(70)), math.cos(a)
        G = min(1, 2 * nh * nv / vh, 2 * nh * nl / vh)
        g = math.sqrt(n * n + vh * vh - 1)
        F = 0.5 * (g - vh) ** 2 / (g + vh) ** 2 * (1 + ((vh * (g + vh) - 1) / (vh * (g - vh) + 1)) ** 2)
        expected = F * D * G / (PI * nl * nv) * nl * 2  # E = 2 at r = 2
        assert G < 1  # the shadowing branch is exercised
        assert c[0] == pytest.approx(expected, rel=1e-12)


# ---- every model against the independent reference, at random points --------------------

def random_scene(rng, n=500):
    P = rng.uniform(-1, 1, (n, 3))
    N = reference.unit(rng.normal(size=(n, 3)))
    lights = [Light("POINT", 300.0, (1.0, 0.9, 0.8), position=(3, -2, 4)),
              Light("SUN", 2.0, (0.5, 0.6, 1.0), direction=(0.3, 0.5, -1)),
              Light("SPOT", 500.0, position=(-2, -2, 3), direction=(0.5, 0.5, -1),
                    spot_size=math.radians(60), spot_blend=0.3),
              Light("AREA", 200.0, position=(0, 3, 2), direction=(0, -1, -0.5))]
    return P, N, lights


PARAMS = {
    "lambert": [{"diffuse": (0.8, 0.5, 0.2), "ambient": (0.01, 0.02, 0.03)}],
    "phong": [{"shininess": 20.0}, {"normalize_specular": True, "gate_specular": False,
                                    "shininess": 7.5}],
    "blinn_phong": [{"shininess": 50.0, "falloff": "inverse"},
                    {"normalize_specular": True, "shininess": 3.3, "falloff": "none"}],
    "cook_torrance": [{"roughness": 0.2}, {"roughness": 0.6, "fresnel": "schlick",
                                           "normalization": "modern", "ior": 2.4}],
}


@pytest.mark.parametrize("model_id, params",
                         [(m, p) for m, ps in PARAMS.items() for p in ps])
@pytest.mark.parametrize("view", [View(position=(0.5, -4, 3)),
                                  View(direction=(0, 1, -0.5), orthographic=True)])
def test_matches_reference_implementation(model_id, params, view):
    rng = np.random.default_rng(7)
    P, N, lights = random_scene(rng)
    model = bundled()[model_id]
    expected = reference.shade(model_id, P, N, lights, view, model.resolve(params))
    ours = shade_points(model, P, N, lights, view, params, dtype=np.float64).colors
    with np.errstate(all="ignore"):
        ok = np.isfinite(expected).all(axis=1)  # reference divides by zero where we give 0
    assert ok.mean() > 0.95
    np.testing.assert_allclose(ours[ok], expected[ok], rtol=1e-10, atol=1e-13)
    assert np.all(ours >= 0)


def test_bundled_models_load_without_errors():
    registry = bundled()
    assert registry.errors == []
    assert list(registry.models) == ["blender_internal", "blinn_phong", "cook_torrance", "hall",
                                     "lambert", "phong", "whitted"]
    for model in registry:
        assert model.year and model.summary and model.source
        for name, spec in model.inputs.items():
            assert spec.description, f"{model.id}.{name} has no description"
