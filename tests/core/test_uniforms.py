"""A program's run-time values as generated Python (core/uniforms.py): the uniforms
computed as folding computes constants (bit for bit ``operations.scalar_value``), and the
guards' check."""

import math

import numpy as np
import pytest

from addon.core.operations import scalar_value
from addon.core.program import Program
from addon.core.uniforms import equal_to_first, generate

U = lambda i: ("u", i)  # noqa: E731


def _program(steps, inputs=((0, "a", 0), (1, "b", 0)), guards=(), slots=(), equal=()):
    count = 1 + max([i for i, _, _ in inputs] + [index for _, _, index in steps])
    return Program(uniforms=count, uniform_inputs=tuple(inputs), uniform_steps=list(steps),
                   guards=tuple(guards), traced_slots=tuple(slots), traced_equal=tuple(equal))


@pytest.mark.parametrize("op, a, b, expected", [
    ("add", 0.1, 0.2, 0.1 + 0.2), ("sub", 1.0, 1e-17, 1.0), ("mul", 1e308, 10.0, math.inf),
    ("div", 1.0, 3.0, 1 / 3), ("div", 5.0, 0.0, 0.0), ("max", -0.5, 2.0, 2.0),
    ("min", -0.5, 2.0, -0.5), ("gt", 2.0, 1.0, 1.0), ("lt", 2.0, 1.0, 0.0), ("eq", 2.0, 2.0, 1.0),
    ("pow", 2.0, 10.0, 1024.0), ("pow", -8.0, 1 / 3, 0.0), ("fmod", 7.0, 0.0, 0.0),
])
def test_a_binary_step_gives_what_folding_gives(op, a, b, expected):
    values, _ = generate(_program([(op, (U(0), U(1)), 2)]))
    result = values({"a": a, "b": b})
    assert result[2] == expected == scalar_value(op, a, b)
    assert result[:2] == [a, b]


@pytest.mark.parametrize("op, a, expected", [
    ("neg", 2.0, -2.0), ("abs", -3.0, 3.0), ("sqrt", 16.0, 4.0), ("sqrt", -4.0, 0.0),
    ("log", 0.0, 0.0), ("log", math.e, 1.0), ("exp", 0.0, 1.0), ("floor", -1.5, -2.0),
    ("acos", 2.0, 0.0), ("cos", 0.0, 1.0),
])
def test_a_unary_step_gives_what_folding_gives(op, a, expected):
    values, _ = generate(_program([(op, (U(0),), 2)]))
    assert values({"a": a, "b": 0.0})[2] == expected == scalar_value(op, a)


def test_steps_chain_constants_and_components():
    # v2 = a.y * 2, v3 = v2 + c, v4 = select(b, v3, 7)
    program = _program([("mul", (U(0), 2.0), 2), ("add", (U(2), 0.5), 3),
                        ("select", (U(1), U(3), 7.0), 4)], inputs=((0, "a", 1), (1, "b", 0)))
    values, _ = generate(program)
    assert values({"a": (9.0, 1.25, 9.0), "b": 1.0}) == [1.25, 1.0, 2.5, 3.0, 3.0]
    assert values({"a": (9.0, 1.25, 9.0), "b": 0.0})[4] == 7.0
    assert program.uniform_values({"a": (0, 1, 0), "b": 0}, np.float32).dtype == np.float32


def test_a_missing_input_is_named():
    values, _ = generate(_program([]))
    with pytest.raises(KeyError, match="'b'"):
        values({"a": 1.0})
    with pytest.raises(KeyError, match="'a'"):
        values(None)


def test_guards_hold_only_for_the_outcomes_recorded():
    # the program assumed a != 0 and a < b
    _, admits = generate(_program([], guards=[("eq", U(0), 0.0, False),
                                              ("lt", U(0), U(1), True)]))
    assert admits([1.0, 2.0])
    assert not admits([0.0, 2.0])
    assert not admits([3.0, 2.0])
    assert not admits([math.nan, 2.0])  # NaN < 2 is False, as the trace would record it
    _, always = generate(_program([]))
    assert always([5.0, 6.0])


def test_equal_components_must_stay_equal_and_unequal_ones_unequal():
    # a colour in slots 0, 1, 2 whose first two components were equal
    _, admits = generate(_program([], inputs=((0, "c", 0), (1, "c", 1), (2, "c", 2)),
                                  slots=[(0, 1, 2)], equal=[(0, 0, 2)]))
    assert admits([0.5, 0.5, 0.2])
    assert not admits([0.5, 0.4, 0.2])  # now unequal
    assert not admits([0.5, 0.5, 0.5])  # now all three equal


def test_equal_to_first():
    assert equal_to_first((1.0, 2.0, 1.0, 2.0)) == (0, 1, 0, 1)
    assert equal_to_first((math.nan, math.nan)) == (0, 1)  # a NaN equals nothing
    assert equal_to_first(()) == ()
