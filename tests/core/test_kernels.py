"""The scalar operations on arrays (core/kernels.py): each with the edge semantics of its
Blender node, as ``operations.scalar_value`` gives them on floats."""

import numpy as np
import pytest

from addon.core.kernels import (KERNELS, POW_FRACTIONAL_NEGATIVE_BASE, UFUNCS, divide_nonnegative,
                                 power_nonnegative)
from addon.core.operations import SCALAR_OPERATIONS, scalar_value

F = np.float32


def _run(op, *args):
    args = [np.asarray(a, F) if isinstance(a, (list, tuple)) else a for a in args]
    n = max(len(a) for a in args if isinstance(a, np.ndarray))
    out, mask = np.empty(n, F), np.empty(n, bool)
    with np.errstate(all="ignore"):  # as a program runs them
        KERNELS[op](out, mask, *args)
    return out


def test_division_by_zero_gives_zero():
    assert _run("div", [1.0, 2.0, 3.0], [1.0, 0.0, 2.0]).tolist() == [1.0, 0.0, 1.5]


@pytest.mark.parametrize("divisor", [[1.0, 0.0, 4.0], [1.0, np.nan, 4.0], [1.0, 2.0, 4.0]])
def test_divide_nonnegative_is_the_division(divisor):
    a, b = np.array([1.0, 2.0, 3.0], F), np.array(divisor, F)
    fast, mask = np.empty(3, F), np.empty(3, bool)
    with np.errstate(all="ignore"):
        divide_nonnegative(fast, mask, a, b)
    np.testing.assert_array_equal(fast, _run("div", a, b))


def test_sqrt_log_acos_fmod_at_their_edges():
    assert _run("sqrt", [-4.0, 0.0, 9.0]).tolist() == [0.0, 0.0, 3.0]
    assert _run("log", [-1.0, 0.0, 1.0]).tolist() == [0.0, 0.0, 0.0]
    assert _run("acos", [2.0, 1.0, -3.0]).tolist() == [0.0, 0.0, np.float32(np.pi)]
    assert _run("fmod", [7.0, -7.0, 5.0], [2.0, 2.0, 0.0]).tolist() == [1.0, -1.0, 0.0]


def test_pow_integer_fractional_and_negative_bases():
    assert _run("pow", [2.0, -2.0, 3.0], F(3.0)).tolist() == [8.0, -8.0, 27.0]
    base = np.array([4.0, 0.0, -4.0], F)
    fractional = _run("pow", base, F(0.5))
    with np.errstate(divide="ignore"):
        expected = np.exp(F(0.5) * np.log(base[:2]))  # exp(b log a), as the kernel runs it
    assert fractional[:2].tolist() == expected.tolist()
    assert fractional[2] == POW_FRACTIONAL_NEGATIVE_BASE == scalar_value("pow", -4.0, 0.5)
    # an exponent per point: numpy's pow, with the same rule for a negative base
    per_point = _run("pow", [-4.0, 4.0], [0.5, 2.0])
    assert per_point.tolist() == [0.0, 16.0]


def test_select_keeps_a_where_the_condition_holds():
    assert _run("select", [1.0, 0.0, 2.0], [10.0, 20.0, 30.0], [-1.0, -2.0, -3.0]).tolist() \
        == [10.0, -2.0, 30.0]
    # written into the buffer of its first choice (the allocator reuses buffers)
    a = np.array([10.0, 20.0, 30.0], F)
    KERNELS["select"](a, np.empty(3, bool), np.array([0.0, 1.0, 0.0], F), a,
                      np.array([-1.0, -2.0, -3.0], F))
    assert a.tolist() == [-1.0, 20.0, -3.0]


def test_every_scalar_operation_has_a_kernel_and_ufuncs_are_kernels_too():
    assert set(SCALAR_OPERATIONS) <= set(KERNELS) | set(UFUNCS)
    assert set(UFUNCS) - {"floor", "sin", "cos", "tan"} <= set(KERNELS)


@pytest.mark.parametrize("exponent", [F(0.37), F(3.0), F(np.inf), F(np.nan),
                                      np.float32([0.5, 2.0, 1.5, 0.0])])
def test_pow_of_a_nonnegative_base_is_pow_without_the_mask(exponent):
    base = np.float32([0.0, 0.25, 2.0, np.nan])
    fast, mask = np.empty(4, F), np.empty(4, bool)
    with np.errstate(all="ignore"):
        power_nonnegative(fast, mask, base, exponent)
    np.testing.assert_array_equal(fast, _run("pow", base, exponent))
