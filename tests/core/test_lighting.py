"""Lights and the view (core/lighting.py): Blender's units, the homogeneous light and view
vectors, the light settings every backend folds or drives, the prelude's names."""

import math

import pytest

from addon.core import ir, lighting
from addon.core.lighting import SHARP_CONE_SLOPE, Light, View


@pytest.mark.parametrize("kind, per_unit", [("POINT", 1 / (4 * math.pi)),
                                            ("SPOT", 1 / (4 * math.pi)),
                                            ("AREA", 1 / math.pi), ("SUN", 1.0)])
def test_intensity_per_unit_of_power(kind, per_unit):
    assert Light(kind, 300.0).intensity == 300.0 * per_unit


def test_what_contributes():
    assert Light("POINT", 10.0).contributes
    assert not Light("POINT", 0.0).contributes
    assert not Light("POINT", 10.0, color=(0.0, 0.0, 0.0)).contributes
    assert not Light("POINT", math.inf).contributes
    assert Light("SUN", 1.0, color=(0.0, 0.0, 0.1)).contributes
    with pytest.raises(ValueError, match="POINT, SUN, SPOT, AREA"):
        Light("LAMP", 1.0)


def test_the_view_vector_is_homogeneous():
    assert lighting.view_bindings(View(position=(1.0, 2.0, 3.0))) == {
        "view_vector": (1.0, 2.0, 3.0), "view_w": 1.0}
    ortho = lighting.view_bindings(View(direction=(0.0, 0.0, -2.0), orthographic=True))
    assert ortho == {"view_vector": (-0.0, -0.0, 1.0), "view_w": 0.0}


def test_light_placement():
    point = Light("POINT", 1.0, position=(1.0, 2.0, 3.0), direction=(0.0, 3.0, 4.0))
    assert lighting.light_placement(point) == {"light_vector": (1.0, 2.0, 3.0),
                                               "spot_direction": (0.0, 0.6, 0.8)}
    sun = Light("SUN", 1.0, direction=(0.0, 0.0, -5.0))
    assert lighting.light_placement(sun) == {"light_vector": (-0.0, -0.0, 1.0),
                                             "spot_direction": (0.0, 0.0, -1.0)}


def test_light_bindings_fold_the_light_settings():
    spot = Light("SPOT", 800.0, color=(1.0, 0.5, 0.25), position=(0.0, 0.0, 4.0),
                 spot_size=math.radians(60.0), spot_blend=0.5)
    bound = lighting.light_bindings(spot)
    intensity = 800.0 / (4 * math.pi)
    assert bound["light_color"] == pytest.approx((intensity, intensity / 2, intensity / 4),
                                                 rel=1e-15)
    cos_half = math.cos(math.radians(30.0))
    assert bound["spot_cos_half_angle"] == pytest.approx(cos_half, rel=1e-15)
    assert bound["spot_smooth"] == pytest.approx(1 / ((1 - cos_half) * 0.5), rel=1e-12)
    assert (bound["light_w"], bound["light_is_spot"], bound["light_is_area"]) == (1.0, 1.0, 0.0)
    sharp = lighting.light_bindings(Light("SPOT", 1.0, spot_blend=0.0))
    assert sharp["spot_smooth"] == SHARP_CONE_SLOPE
    sun = lighting.light_bindings(Light("SUN", 2.0))
    assert (sun["light_w"], sun["light_color"]) == (0.0, (2.0, 2.0, 2.0))
    assert set(lighting.LIGHT_SETTINGS_OUTPUTS) <= set(bound)


def test_builtins_are_the_prelude_results_or_its_inputs():
    position = lighting.builtin("P")
    assert (position.op, position.value, position.type) == ("input", "P", ir.VECTOR)
    assert lighting.builtin("N") is lighting.prelude().names["N"]
    assert lighting.builtin("E").type == ir.COLOR
    assert lighting.builtin("r").type == ir.SCALAR
    assert lighting.prelude() is lighting.prelude()  # parsed once
