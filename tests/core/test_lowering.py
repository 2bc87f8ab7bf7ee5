"""Lowering (core/lowering.py): typed IR -> scalar Nodes, folding constants and traced
constants, simplifying, sharing equal subexpressions, and the algebraic rewrites."""

import pytest

from addon.core import ir
from addon.core.lowering import (REWRITE_SETS, Lowering, Node, Uniform, Var, never_negative,
                                 reachable)
from addon.core.traced import Known, Trace


def _x(lowering, name="x"):
    (x,) = lowering.lower(ir.inp(name, ir.SCALAR))
    return x


def test_inputs_become_vars_uniforms_and_constants():
    lowering = Lowering(bindings={"k": 2.5, "c": (0.1, 0.2, 0.3)}, varying={"P": 3},
                        uniform={"L": (None, 0.0, None)})
    assert lowering.lower(ir.inp("k", ir.SCALAR)) == (2.5,)
    assert lowering.lower(ir.inp("c", ir.COLOR)) == (0.1, 0.2, 0.3)
    p = lowering.lower(ir.inp("P", ir.VECTOR))
    assert [type(v) for v in p] == [Var, Var, Var] and [v.args for v in p] == [
        ("P", 0), ("P", 1), ("P", 2)]
    x, zero, z = lowering.lower(ir.inp("L", ir.VECTOR))
    assert isinstance(x, Uniform) and x.fixed and zero == 0.0 and z.args == ("L", 2)
    with pytest.raises(KeyError, match="'missing'"):
        lowering.lower(ir.inp("missing", ir.SCALAR))


def test_constants_fold_in_float64_and_identities_vanish():
    lowering = Lowering(varying={"x": 1})
    x = _x(lowering)
    assert lowering.op("mul", 3.0, 0.25) == 0.75
    assert lowering.op("div", 1.0, 0.0) == 0.0  # x / 0 = 0, as Math > Divide
    assert lowering.op("add", x, 0.0) is x
    assert lowering.op("mul", x, 1.0) is x
    assert lowering.op("mul", x, 0.0) == 0.0
    assert lowering.op("sub", x, x) == 0.0
    assert lowering.op("select", 1.0, x, 2.0) is x
    assert lowering.op("select", 0.0, x, 2.0) == 2.0
    neg = lowering.op("mul", x, -1.0)
    assert neg.op == "neg" and lowering.op("neg", neg) is x
    assert lowering.op("div", x, 4.0).args == (0.25, x)  # a multiply by the reciprocal


def test_equal_subexpressions_are_one_node():
    lowering = Lowering(varying={"x": 1, "y": 1})
    x, y = _x(lowering), _x(lowering, "y")
    assert lowering.op("add", x, y) is lowering.op("add", x, y)
    assert lowering.op("add", x, y) is not lowering.op("add", y, x)


def test_integer_powers_are_multiplications():
    lowering = Lowering(varying={"x": 1})
    x = _x(lowering)
    assert lowering.op("pow", x, 0.0) == 1.0
    assert lowering.op("pow", x, 1.0) is x
    cube = lowering.op("pow", x, 3.0)  # x * (x * x): square and multiply
    assert cube.op == "mul" and len(reachable([cube])) == 3  # x, x*x, x*x*x
    assert lowering.op("pow", x, 2.5).op == "pow"  # fractional: the kernel's pow
    tiny = lowering.op("pow", x, 1e-40)  # rounds to 0 in float32: x > 0 instead
    assert tiny.op == "gt" and tiny.args == (x, 0.0)


def test_gather_puts_the_constants_of_a_product_in_front():
    lowering = Lowering(varying={"x": 1, "y": 1})
    x, y = _x(lowering), _x(lowering, "y")
    product = lowering.op("mul", lowering.op("mul", 2.0, x), lowering.op("mul", 3.0, y))
    assert product.op == "mul" and product.args[0] == 6.0
    assert product.args[1].op == "mul" and set(map(id, product.args[1].args)) == {id(x), id(y)}
    plain = Lowering(varying={"x": 1, "y": 1}, rewrites=())
    x, y = _x(plain), _x(plain, "y")
    unsorted = plain.op("mul", plain.op("mul", 2.0, x), plain.op("mul", 3.0, y))
    assert not isinstance(unsorted.args[0], float)  # without the rewrite: as written


def test_unit_vectors_are_not_normalized_again():
    lowering = Lowering(varying={"normal": 3}, unit=("normal",))
    normal = lowering.lower(ir.inp("normal", ir.VECTOR))
    assert lowering.normalize(normal) == normal
    other = Lowering(varying={"v": 3})
    v = other.lower(ir.inp("v", ir.VECTOR))
    unit = other.normalize(v)
    assert unit != v and other.normalize(unit) is unit  # normalize(normalize(v)) is one


def test_never_negative():
    lowering = Lowering(varying={"x": 1})
    x = _x(lowering)
    assert never_negative(2.0) and not never_negative(-1.0)
    assert not never_negative(x)
    assert never_negative(lowering.op("mul", x, x))
    assert never_negative(lowering.op("sqrt", x))
    assert never_negative(lowering.op("max", x, 0.0))
    assert not never_negative(lowering.op("min", x, 0.0))
    assert never_negative(lowering.op("add", lowering.op("mul", x, x), 1.0))


def test_reachable_orders_each_node_after_what_it_reads():
    lowering = Lowering(varying={"x": 1})
    x = _x(lowering)
    square = lowering.op("mul", x, x)
    total = lowering.op("add", square, x)
    order = reachable([total, 1.0])
    assert order == [x, square, total]
    assert all(isinstance(n, Node) for n in order)


def test_a_traced_constant_folds_as_its_value_and_records_what_was_assumed():
    trace = Trace({"k": 0.0, "s": 2.0})
    lowering = Lowering(varying={"x": 1}, trace=trace)
    x = _x(lowering)
    (k,) = lowering.lower(ir.inp("k", ir.SCALAR))
    (s,) = lowering.lower(ir.inp("s", ir.SCALAR))
    assert isinstance(k, Known) and k == 0.0
    assert lowering.op("mul", x, k) == 0.0  # the zero coefficient removes its term...
    assert [(op, a is k, float(b), outcome) for op, a, b, outcome in trace.guards.values()
            ] == [("eq", True, 0.0, True)]  # ...assuming k == 0, the one thing it assumed
    doubled = lowering.op("mul", s, 3.0)
    assert isinstance(doubled, Known) and doubled == 6.0 and doubled.recipe[:2] == ("op", "mul")


def test_the_default_rewrites_are_the_first_set():
    assert Lowering().rewrites == REWRITE_SETS[0]
    assert "dot" not in REWRITE_SETS[0]  # it changes rounding at the terminator
    assert REWRITE_SETS[-1] == frozenset()  # and the plain lowering is always tried
