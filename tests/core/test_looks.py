"""The one mapping from a Principled BSDF's look to every model's starting parameters, and
the bound look (a model and its validated parameters) that every shade_* takes."""

import numpy as np
import pytest

from addon.core import Light, View, bundled, shade_points
from addon.core.looks import DEFAULT_LOOK, Look, bind, params_from_look


def test_blender_internal_reads_base_color_specular_level_tint_and_roughness():
    model = bundled()["blender_internal"]
    look = {**DEFAULT_LOOK, "base_color": (0.5, 0.25, 1.5), "roughness": 0.5, "ior": 1.45,
            "specular": 0.7, "specular_tint": (1.0, 0.9, 0.8)}
    params = params_from_look(model, look)
    assert params["diffuse_color"] == (0.5, 0.25, 1.0)  # clamped to the input's range
    assert params["diffuse_intensity"] == 1.0  # the albedo is the Base Color
    assert params["specular_intensity"] == pytest.approx(0.7)
    assert params["specular_color"] == (1.0, 0.9, 0.8)
    assert params["specular_hardness"] == 30  # 2 / (0.5^2)^2 - 2
    assert params["specular_slope"] == pytest.approx(0.25)
    assert params["specular_ior"] == pytest.approx(1.45)
    assert "roughness" not in params  # Oren-Nayar's is an angle, not Principled's
    model.resolve(params)  # every value is within range


@pytest.mark.parametrize("roughness, hardness", [(0.0, 511), (0.2, 511), (0.35, 131),
                                                 (1.0, 1)])
def test_hardness_from_roughness_is_clamped_to_2_79s_range(roughness, hardness):
    model = bundled()["blender_internal"]
    params = params_from_look(model, {**DEFAULT_LOOK, "roughness": roughness})
    assert params["specular_hardness"] == hardness
    assert isinstance(params["specular_hardness"], int)


def test_a_look_without_specular_keeps_the_models_defaults():
    model = bundled()["blender_internal"]
    look = {**DEFAULT_LOOK, "specular": None, "specular_tint": None, "ior": None}
    params = params_from_look(model, look)
    assert not {"specular_intensity", "specular_color", "specular_ior"} & set(params)


def test_other_models_by_input_name():
    look = {**DEFAULT_LOOK, "base_color": (0.5, 0.25, 0.125), "roughness": 0.5}
    assert params_from_look(bundled()["lambert"], look) == {"diffuse": (0.5, 0.25, 0.125)}
    assert params_from_look(bundled()["blinn_phong"], look)["shininess"] == pytest.approx(30.0)
    assert params_from_look(bundled()["phong"], look)["shininess"] == pytest.approx(7.5)
    assert params_from_look(bundled()["cook_torrance"], look)["roughness"] == pytest.approx(0.25)


def _points(n, seed=0):
    return np.random.default_rng(seed).normal(size=(n, 3)).astype(np.float32)


def test_a_look_is_validated_once_frozen_and_a_cache_key():
    model = bundled()["blinn_phong"]
    look = Look(model, {"shininess": 20.0})
    same = Look(model, {"shininess": 20, "specular": model.resolve()["specular"]})
    assert look == same and hash(look) == hash(same) and len({look, same}) == 1
    assert look != Look(model, {"shininess": 21.0})
    assert look != Look(bundled()["phong"], {"shininess": 20.0})
    assert look.resolved == model.resolve({"shininess": 20.0})
    with pytest.raises(AttributeError):
        look.params = ()
    with pytest.raises(ValueError):
        Look(model, {"shinyness": 3})
    with pytest.raises(ValueError):
        Look(model, {"shininess": -1})
    assert look.replace({"shininess": 21.0}) == Look(model, {"shininess": 21.0})
    assert bind(look) is look
    assert bind(model, {"shininess": 20.0}) == look
    with pytest.raises(ValueError):
        bind(look, {"shininess": 3.0})


def test_shading_a_look_equals_shading_the_model_with_its_params():
    model = bundled()["blinn_phong"]
    params = {"shininess": 20.0, "specular": (0.4, 0.3, 0.2)}
    p, n = _points(100, 3), _points(100, 4)
    lights = [Light("POINT", 100.0, position=(1, 2, 3))]
    view = View(position=(0, -5, 1))
    assert np.array_equal(shade_points(Look(model, params), p, n, lights, view).colors,
                          shade_points(model, p, n, lights, view, params).colors)


def test_culled_spots_leave_the_colors_and_say_where():
    """cull_spots shades each point with the lights that reach it: the same colors (a spot
    adds exactly 0 outside its cone), and ``outside`` is the cone test."""
    model = bundled()["lambert"]
    rng = np.random.default_rng(9)
    p = rng.uniform(-2, 2, (2000, 3)).astype(np.float32)
    n = np.tile(np.float32([0, 0, 1]), (2000, 1))
    spot = Light("SPOT", 500.0, position=(0, 0, 4), direction=(0, 0, -1), spot_size=0.6,
                 spot_blend=0.0)
    lights = [spot, Light("POINT", 100.0, position=(1, 2, 3))]
    look = Look(model)
    full = shade_points(look, p, n, lights)
    culled = shade_points(look, p, n, lights, cull_spots=True)
    assert np.allclose(culled.colors, full.colors, rtol=1e-6, atol=1e-7)
    outside = culled.outside[0]
    assert 0 < outside.sum() < len(p)
    assert np.all(full.colors[outside] <= shade_points(look, p[outside], n[outside],
                                                       lights[1:]).colors + 1e-6)
    assert sum(len(rows) for rows, _ in culled.groups) == len(p)
    assert full.outside == {} and full.groups == [(None, full.operations)]
