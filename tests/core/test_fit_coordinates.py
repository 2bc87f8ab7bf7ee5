"""A model's fitted inputs as the solver's coordinates: the vector and back, the bounds and
the log scale of a range that spans decades, and the starts of a fit, all hand-computed."""

import math

import numpy as np
import pytest

from addon.core.fit_coordinates import Bounds, starts, unpack, vector
from addon.core.models import parse_model

MODEL = parse_model('''
id = "probe"
name = "Probe"

[inputs.a]
type = "float"
default = 0.5
min = 0.0
max = 1.0

[inputs.s]
type = "float"
default = 10.0
min = 0.0
max = 1000.0
soft_max = 200.0

[inputs.c]
type = "color"
default = [0.1, 0.2, 0.3]
min = 0.0
max = 1.0

[inputs.n]
type = "int"
default = 2
min = 0
max = 10

[formula]
per_light = "radiance = c * (a * s * n * max(dot(N, L), 0) * E)"
''')
FREE = ["a", "s", "c", "n"]


def test_the_vector_holds_a_value_per_float_and_three_per_colour_and_unpacks_back():
    params = MODEL.resolve({})
    x = vector(MODEL, params, FREE)
    assert x.tolist() == [0.5, 10.0, 0.1, 0.2, 0.3, 2.0]
    assert unpack(MODEL, x, FREE) == {name: params[name] for name in FREE}
    assert unpack(MODEL, [0.25, 3.5, 1, 0, 0, 3.4], FREE) == \
        {"a": 0.25, "s": 3.5, "c": (1.0, 0.0, 0.0), "n": 3}  # an int is rounded
    assert vector(MODEL, params, []).shape == (0,)


def test_bounds_are_the_ranges_with_decades_in_log_one_plus_x():
    bounds = Bounds.of(MODEL, FREE)
    assert bounds.log.tolist() == [False, True, False, False, False, False]
    assert bounds.lower.tolist() == [0.0] * 6
    assert bounds.upper.tolist() == [1.0, math.log1p(1000.0), 1.0, 1.0, 1.0, 10.0]


def test_the_bounds_map_model_values_to_fitted_ones_and_clip():
    bounds = Bounds.of(MODEL, FREE)
    x = np.array([0.5, 10.0, 0.1, 0.2, 0.3, 2.0])
    fitted = bounds.to_fitted(x)
    assert fitted.tolist() == [0.5, math.log1p(10.0), 0.1, 0.2, 0.3, 2.0]
    np.testing.assert_allclose(bounds.to_model(fitted), x, rtol=1e-15)
    clipped = bounds.to_fitted([2.0, -5.0, -1.0, 0.5, 0.5, 11.0])
    assert clipped.tolist() == [1.0, 0.0, 0.0, 0.5, 0.5, 10.0]


def test_starts_are_the_rule_the_defaults_and_the_scalars_at_a_quarter_and_three():
    bounds = Bounds.of(MODEL, FREE)
    rule = MODEL.resolve({"a": 0.9, "s": 100.0, "n": 5})
    found = starts(MODEL, rule, FREE, bounds)
    assert len(found) == 4
    np.testing.assert_allclose(found[0], [0.9, math.log1p(100.0), 0.1, 0.2, 0.3, 5.0])
    np.testing.assert_allclose(found[1], [0.5, math.log1p(10.0), 0.1, 0.2, 0.3, 2.0])
    top = [1.0, math.log1p(200.0), None, None, None, 10.0]  # s to its soft maximum
    for start, t in zip(found[2:], (0.25, 0.75)):
        np.testing.assert_allclose(start, [t * top[0], t * top[1], 0.1, 0.2, 0.3, t * top[5]])


def test_a_rule_at_the_defaults_is_one_start_not_two():
    bounds = Bounds.of(MODEL, ["c"])
    found = starts(MODEL, MODEL.resolve({}), ["c"], bounds)
    assert len(found) == 1  # colours only: no scalar starts, and the rule is the defaults
    assert found[0].tolist() == pytest.approx([0.1, 0.2, 0.3])
