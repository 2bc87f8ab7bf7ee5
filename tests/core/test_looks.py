"""The one mapping from a Principled BSDF's look to every model's starting parameters."""

import pytest

from addon.core import bundled
from addon.core.looks import DEFAULT_LOOK, params_from_look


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
