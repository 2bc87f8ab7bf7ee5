"""A model's declared parameter: what ``validate`` accepts and refuses for each type (the
exact messages), and the value the IR sees (``binding``). Colour bands: test_ramps.py."""

import math

import pytest

from addon.core import ir
from addon.core.inputs import Input

FLOAT = Input("x", "float", 0.5, min=0.0, max=1.0)
INT = Input("n", "int", 2, min=0.0, max=10.0)
COLOR = Input("tint", "color", (1.0, 1.0, 1.0), min=0.0, max=1.0)
BOOL = Input("flag", "bool", False)
ENUM = Input("mode", "enum", "a", choices=("a", "b"))


def refusal(spec, value) -> str:
    with pytest.raises(ValueError) as error:
        spec.validate(value)
    return str(error.value)


def test_each_type_has_its_canonical_form():
    assert FLOAT.validate(1) == 1.0 and type(FLOAT.validate(1)) is float
    assert INT.validate(3.0) == 3 and type(INT.validate(3.0)) is int
    assert COLOR.validate([0.1, 0, 1]) == (0.1, 0.0, 1.0)
    assert BOOL.validate(1) is True and BOOL.validate(False) is False
    assert ENUM.validate("b") == "b"


@pytest.mark.parametrize("spec, value, message", [
    (FLOAT, True, "'x' must be a number; got True"),
    (FLOAT, "0.5", "'x' must be a number; got '0.5'"),
    (FLOAT, 1.5, "'x' must be within [0.0, 1.0]; got 1.5"),
    (FLOAT, math.nan, "'x' must be within [0.0, 1.0]; got nan"),
    (INT, 2.5, "'n' must be a whole number; got 2.5"),
    (INT, math.inf, "'n' must be a whole number; got inf"),
    (INT, 11, "'n' must be within [0.0, 10.0]; got 11.0"),
    (COLOR, [1, 0], "'tint' must be three numbers (linear RGB); got [1, 0]"),
    (COLOR, "red", "'tint' must be three numbers (linear RGB); got 'red'"),
    (COLOR, [0, 0, 2], "'tint' must be within [0.0, 1.0]; got 2.0"),
    (BOOL, 2, "'flag' must be true or false; got 2"),
    (BOOL, "yes", "'flag' must be true or false; got 'yes'"),
    (ENUM, "c", "'mode' must be one of a, b; got 'c'"),
])
def test_a_bad_value_is_refused_with_what_is_wanted(spec, value, message):
    assert refusal(spec, value) == message


def test_the_ir_sees_numbers_an_enum_as_its_index_and_a_band_as_flat_stops():
    assert ENUM.binding("b") == 1.0 and BOOL.binding(True) == 1.0 and FLOAT.binding(1) == 1.0
    assert COLOR.binding([0.1, 0.2, 0.3]) == (0.1, 0.2, 0.3)
    band = Input("ramp", "colorband", ())
    assert band.binding(((0.25, (1.0, 0.5, 0.0, 1.0)),)) == ((0.25, 1.0, 0.5, 0.0, 1.0),)
    assert (COLOR.ir_type, FLOAT.ir_type, ENUM.ir_type, band.ir_type) == \
        (ir.COLOR, ir.SCALAR, ir.SCALAR, ir.COLORBAND)
