"""A model's formula as one expression (core/expressions.py): what is folded, what is
left an input (the placement, the light settings, the parameters) and under which name."""

import math

from addon.core import Light, View, bundled, ir
from addon.core import expressions
from addon.core.looks import Look

LAMBERT = bundled()["lambert"]
VIEW = View(position=(0.0, -5.0, 5.0))
LIGHTS = (Light("POINT", 1000.0, color=(1.0, 0.5, 0.25), position=(1.0, 2.0, 3.0)),
          Light("SUN", 2.0, direction=(0.0, 0.0, -1.0)))


def test_substitute_folds_what_becomes_constant():
    x, y = ir.inp("x", ir.SCALAR), ir.inp("y", ir.SCALAR)
    folded = expressions.substitute(ir.make("add", ir.make("mul", x, y), y), {"x": 2.0, "y": 3.0})
    assert folded.op == "const" and folded.value == 9.0
    partial = expressions.substitute(ir.make("mul", x, y), {"x": 0.0, "unused": 1.0})
    assert partial.op == "const" and partial.value == 0.0


def test_placement_and_light_settings_are_named_per_light():
    placed = expressions.placement(LIGHTS, VIEW)
    assert placed == {"view_vector": (0.0, -5.0, 5.0), "light_vector_0": (1.0, 2.0, 3.0),
                      "spot_direction_0": (0.0, 0.0, -1.0), "light_vector_1": (-0.0, -0.0, 1.0),
                      "spot_direction_1": (0.0, 0.0, -1.0)}
    settings = expressions.light_settings(LIGHTS)
    intensity = 1000.0 / (4 * math.pi)
    assert set(settings) == {f"{n}_{i}" for n in ("light_color", "spot_cos_half_angle",
                                                  "spot_smooth") for i in (0, 1)}
    assert [c / intensity for c in settings["light_color_0"]] == [1.0, 0.5, 0.25]
    assert settings["light_color_1"] == (2.0, 2.0, 2.0)


def test_what_an_expression_leaves_as_inputs():
    look = Look(LAMBERT)
    folded = expressions.radiance_expression(look, LIGHTS, VIEW)
    assert set(ir.inputs_of([folded])) == {"P", "normal"}
    placed = expressions.radiance_expression(look, LIGHTS, VIEW, placed=False)
    assert set(ir.inputs_of([placed])) == {"P", "normal", "light_vector_0", "light_vector_1"}
    traced = expressions.radiance_expression(look, LIGHTS, VIEW, placed=False, traced=True)
    falloff = {"falloff", "falloff_constant", "falloff_linear", "falloff_quadratic",
               "falloff_distance"}  # every model's (lighting.COMMON_INPUTS)
    assert set(ir.inputs_of([traced])) == {"P", "normal", "light_vector_0", "light_vector_1",
                                           "light_color_0", "light_color_1", "diffuse",
                                           "ambient"} | falloff
    shadowed = expressions.radiance_expression(look, LIGHTS, VIEW, shadowed=(1,))
    assert set(ir.inputs_of([shadowed])) == {"P", "normal", expressions.visibility_input(1)}


def test_colour_bands_are_the_tables_of_a_look():
    model = bundled(colorbands=True)["blender_internal"]
    bands = expressions.colour_bands(Look(model))
    assert sorted(bands) == sorted(n for n, spec in model.inputs.items()
                                   if spec.type == "colorband")
    assert "diffuse_ramp" in bands
    assert expressions.colour_bands(Look(LAMBERT)) == {}


def test_every_bundled_model_is_frame_invariant():
    assert all(expressions.frame_invariant(model) for model in bundled())
