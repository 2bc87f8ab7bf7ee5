"""Traced constants (core/traced.py): a Known is its float for arithmetic, remembers how it
was made, and every comparison of one is a guard of its Trace."""

import math

import pytest

from addon.core.traced import Known, Trace


def test_leaves_are_knowns_of_each_component_and_the_same_objects_each_time():
    trace = Trace({"k": 0.5, "c": (0.1, 0.2, 0.3)})
    (k,) = trace.leaves("k")
    r, g, b = trace.leaves("c")
    assert isinstance(k, Known) and k.recipe == ("input", "k", 0) and float(k) == 0.5
    assert (float(r), float(g), float(b)) == (0.1, 0.2, 0.3) and b.recipe == ("input", "c", 2)
    assert trace.leaves("c")[1] is g


def test_arithmetic_gives_knowns_computed_as_folding_computes():
    trace = Trace({"a": 3.0, "b": 0.25})
    (a,), (b,) = trace.leaves("a"), trace.leaves("b")
    total = a * b + 1.0
    assert isinstance(total, Known) and float(total) == 1.75
    assert total.recipe[:2] == ("op", "add") and total.recipe[2][1] == 1.0
    assert float(2.0 - a) == -1.0 and float(a / b) == 12.0 and float(-a) == -3.0
    assert float(abs(-a)) == 3.0 and +a is a
    assert a * b is trace.make("mul", (a, b))  # made once: lowerings share it
    with pytest.raises(ZeroDivisionError):
        a / 0.0


def test_every_comparison_is_a_guard_with_its_outcome():
    trace = Trace({"k": 2.0})
    (k,) = trace.leaves("k")
    assert (k > 1.0) is True and (k == 0.0) is False and bool(k) is True
    assert (k <= 2.0) is True
    assert sorted((op, float(b), outcome) for op, a, b, outcome in trace.guards.values()) == [
        ("eq", 0.0, False), ("gt", 1.0, True), ("le", 2.0, True), ("ne", 0.0, True)]
    k > 1.0  # the same comparison again: still one guard
    assert len(trace.guards) == 4


def test_a_known_cannot_become_an_int_unguarded():
    (k,) = Trace({"k": 3.0}).leaves("k")
    for convert in (int, math.floor, math.ceil, round):
        with pytest.raises(TypeError, match="unguarded"):
            convert(k)
    with pytest.raises(TypeError):
        range(k)


def test_a_known_hashes_as_its_float():
    (k,) = Trace({"k": 1.5}).leaves("k")
    assert hash(k) == hash(1.5)
