"""Directional albedo (the white-furnace test) and reciprocity of every model, in float64:
exact answers where the integral is known, and the table of docs/explorer.md pinned."""

import json
import math
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from addon.core import brdf, bundled

NUMBERS = Path(__file__).resolve().parents[2] / "docs" / "explorer.json"
LOBE = {"diffuse": (0.0, 0.0, 0.0), "specular": (1.0, 1.0, 1.0)}
#: A sum of ~18,000 products in float64: a few hundred ulps of 1 at most.
ROUNDING = 1e-12


def test_the_quadrature_integrates_solid_angle_and_cosine_exactly():
    directions, weights = brdf.hemisphere_quadrature(8, 16)
    assert np.allclose(np.linalg.norm(directions, axis=1), 1.0)
    assert weights.sum() == pytest.approx(2 * math.pi, abs=ROUNDING)
    assert weights @ directions[:, 2] == pytest.approx(math.pi, abs=ROUNDING)


def test_lambert_reflects_its_albedo_exactly_at_every_angle():
    rho = brdf.directional_albedo(bundled()["lambert"], {"diffuse": (0.8, 0.5, 0.2)})
    assert np.abs(rho - [0.8, 0.5, 0.2]).max() < ROUNDING


def test_phong_lobes_at_normal_incidence_are_exact():
    """At normal incidence r = n, so the lobe is mu^p: the normalized lobe's albedo is
    (p + 2)/(2 pi) * 2 pi / (p + 2) = 1, the seed's unnormalized one 2 pi / (p + 2).
    Gauss-Legendre with 96 nodes integrates mu^(p+1) exactly for p <= 190."""
    phong = bundled()["phong"]
    for p in (1.0, 8.0, 32.0, 100.0):
        normalized = brdf.directional_albedo(phong, {**LOBE, "shininess": p,
                                                     "normalize_specular": True}, [0.0])
        seed = brdf.directional_albedo(phong, {**LOBE, "shininess": p}, [0.0])
        assert abs(normalized[0, 0] - 1.0) < ROUNDING
        assert abs(seed[0, 0] - 2 * math.pi / (p + 2)) < ROUNDING


def test_normalized_blinn_phong_at_normal_incidence_against_the_exact_integral():
    """At normal incidence n.h = cos(theta_o / 2) = sqrt((1 + mu) / 2), so the albedo is
    (p + 8)/(8 pi) * 2 pi * integral_0^1 ((1 + mu) / 2)^(p/2) mu dmu: for even p a
    polynomial, integrated here in exact rational arithmetic."""
    model = bundled()["blinn_phong"]
    for p in (4, 16, 32):
        k = p // 2  # integral of ((1+mu)/2)^k mu over [0, 1], by the binomial expansion
        integral = sum(Fraction(math.comb(k, j), 2 ** k) * Fraction(1, j + 2) for j in range(k + 1))
        exact = (p + 8) / 4 * float(integral)
        rho = brdf.directional_albedo(model, {**LOBE, "shininess": float(p),
                                              "normalize_specular": True}, [0.0])
        assert abs(rho[0, 0] - exact) < ROUNDING, p
    assert exact > 1.04  # the (p + 8)/(8 pi) factor is an approximation: 4.6 % too much at p = 32


def test_reciprocity_holds_where_the_formula_is_a_symmetric_brdf_and_only_there():
    registry = bundled()
    assert brdf.reciprocity(registry["lambert"])["absolute"] == 0.0
    for model, params in (("cook_torrance", {}), ("cook_torrance", {"normalization": "modern"}),
                          ("blinn_phong", {"normalize_specular": True}),
                          ("phong", {"normalize_specular": True})):
        assert brdf.reciprocity(registry[model], params)["relative"] < ROUNDING, model
    # The seed's lobes are k_s max(0, .)^p times E, without n.l: f = lobe / cos(theta_i).
    for model in ("phong", "blinn_phong", "whitted", "hall"):
        assert brdf.reciprocity(registry[model])["relative"] > 0.5, model


def test_directional_form_replaces_the_prelude():
    """evaluate() is the model's own shading: the same radiance as the software pass for a
    sun and an orthographic view (the path every other backend is tested on)."""
    from addon.core import Light, View, shade_points

    model = bundled()["cook_torrance"]
    l = np.array([-0.6, 0.0, 0.8])
    v = np.array([0.28, 0.0, 0.96])
    v /= np.linalg.norm(v)
    view = View(position=tuple(v), direction=tuple(-v), orthographic=True)
    sun = Light("SUN", 2.0, direction=tuple(-l))
    expected = shade_points(model, [[0, 0, 0]], [[0, 0, 1]], [sun], view, {}, dtype=np.float64)
    got = brdf.evaluate(model, {}, [[0, 0, 1]], [l], [v], [[2.0, 2.0, 2.0]])
    np.testing.assert_allclose(got, expected.colors, rtol=1e-12)


# ------------------------------------------------------------------ the docs' table, pinned

@pytest.fixture(scope="module")
def pinned():
    return json.loads(NUMBERS.read_text())


def test_every_bundled_model_is_in_the_table(pinned):
    listed = {r["model"] for r in pinned["rows"]}
    missing = [m.id for m in bundled() if m.id not in listed]
    assert not missing, (f"docs/explorer.md has no numbers for {missing}: run "
                         ".venv-bpy5.3/bin/python docs/tools/explorer_numbers.py")


def test_the_table_is_what_the_models_give_today(pinned):
    """Every row recomputed: the same quadrature on the same formula gives the same sums up
    to rounding (ROUNDING), so any change of a model's formula shows here. Each row's own
    quadrature error (the difference from twice the nodes) says how far the pinned
    albedo is from the true integral; the table prints it."""
    registry = bundled()
    assert pinned["nodes"] == list(brdf.ALBEDO_NODES)
    for row in pinned["rows"]:
        if row["model"] not in registry:
            continue
        model = registry[row["model"]]
        params = {k: tuple(v) if isinstance(v, list) else v for k, v in row["params"].items()}
        rho = brdf.directional_albedo(model, params, row["thetas"]).max(axis=1)
        np.testing.assert_allclose(rho, row["albedo"], rtol=ROUNDING, atol=ROUNDING)
        recip = brdf.reciprocity(model, params)
        assert recip["absolute"] == pytest.approx(row["reciprocity_absolute"], rel=1e-9,
                                                  abs=1e-11)


def test_the_table_says_what_the_issue_expects(pinned):
    rows = {(r["model"], r["variant"]): r for r in pinned["rows"]}
    assert rows[("lambert", "defaults")]["max_albedo"] == pytest.approx(0.8, abs=ROUNDING)
    blinn = rows[("blinn_phong", "lobe, normalize_specular = true")]
    assert 1.0 < blinn["max_albedo"] < 1.05 and blinn["quadrature_error"] < 1e-5
    # The seed's unnormalized lobes and the 1982 Cook-Torrance are not energy-conserving.
    assert rows[("blinn_phong", "defaults")]["max_albedo"] > 1.1
    assert rows[("cook_torrance", "defaults")]["max_albedo"] > 2.0
    if "blender_internal" in bundled():
        bi = {v: r for (m, v), r in rows.items() if m == "blender_internal"}
        assert bi["lobe"]["reciprocity_relative"] > 0.3  # CookTorr: spec / (0.1 + n.v)
        assert bi["lobe, specular_shader = wardiso"]["reciprocity_relative"] < ROUNDING
        assert bi["diffuse alone"]["reciprocity_relative"] < ROUNDING
        assert bi["diffuse alone, diffuse_shader = oren_nayar"]["reciprocity_relative"] < ROUNDING
        assert bi["diffuse alone, diffuse_shader = toon"]["reciprocity_relative"] == 1.0
    sweep = pinned["blinn_phong_normalized"]
    assert max(r["max_albedo"] for r in sweep) == pytest.approx(1.0669, abs=1e-4)


def test_the_pages_coarser_albedo_is_within_a_hundredth_of_the_table():
    """The explorer's live curve uses fewer nodes (so a slider stays interactive): for every
    bundled model and setting it is within 0.01 of the table's quadrature."""
    from addon.core.explorer import PAGE_ALBEDO_NODES

    for model in bundled():
        for params in brdf.variants(model).values():
            page = brdf.directional_albedo(model, params, nodes=PAGE_ALBEDO_NODES)
            table = brdf.directional_albedo(model, params)
            assert np.abs(page - table).max() < 0.01, model.id


@pytest.mark.parametrize("params", [
    {},  # ramps off: the result formula is the sum plus ambient
    {"use_diffuse_ramp": True, "diffuse_ramp_input": "result", "diffuse_ramp_blend": "subtract",
     "diffuse_ramp": [[0.0, [0.1, 0.2, 0.9, 1.0]], [0.4, [0.9, 0.2, 0.1, 0.7]]],
     "use_specular_ramp": True, "specular_ramp_input": "energy", "world_ambient": (0.05, 0.02, 0.01)},
    {"use_specular_ramp": True, "specular_ramp_input": "result", "specular_ramp_blend": "screen",
     "world_ambient": (0.2, 0.1, 0.05)},
], ids=["ramps off", "result diffuse, energy specular", "result specular"])
def test_one_light_is_the_numpy_pass_under_one_sun(params):
    """brdf.one_light's lit colour is the numpy pass's (shade_points, one sun, an
    orthographic view: the result formula on that light's sums, clamped at 0 as the pass
    clamps) and its colour alone the same without the ambient."""
    from addon.core import shade_points
    from addon.core.lighting import Light, View
    from addon.core.looks import Look
    from addon.core.program import Lowering, Program

    model = bundled(colorbands=True)["blender_internal"]
    rng = np.random.default_rng(1)
    N = rng.normal(size=(400, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    L = np.array([-0.48, 0.6, 0.64]) / np.linalg.norm([-0.48, 0.6, 0.64])
    inputs = {"N": N, "L": np.tile(L, (400, 1)), "V": np.tile([0.0, 0.0, 1.0], (400, 1)),
              "E": np.full((400, 3), 1.5)}
    sun = Light("SUN", 1.5, direction=tuple(-L))
    view = View(direction=(0, 0, -1), orthographic=True)
    alone, lit = brdf.one_light(model)
    lowering = Lowering(Look(model, params).bindings(), {k: 3 for k in brdf.DIRECTION_INPUTS})
    got = [np.maximum(Program.compile(list(lowering.lower(e))).run(inputs, 400, np.float64), 0)
           for e in (alone, lit)]
    dark = {**params, "world_ambient": (0.0, 0.0, 0.0)}
    for colours, settings in ((got[0], dark), (got[1], params)):
        want = shade_points(model, N, N, [sun], view, settings, dtype=np.float64).colors
        assert np.abs(colours - want).max() <= ROUNDING, settings
    if params.get("world_ambient"):  # the ambient is in the lit colour only
        assert np.abs(got[1] - got[0]).max() > 0.01
