"""Each scalar operation on arrays, into a buffer, as the numpy backend runs it, with the
edge semantics ``operations.scalar_value`` gives on floats (x / 0 = 0, Blender's safe pow).
"""

from __future__ import annotations

import numpy as np

#: What pow gives for a negative base and a fractional exponent (Blender's safe_powf)
POW_FRACTIONAL_NEGATIVE_BASE = 0.0


# Each operation may write into the buffer of one of its arguments (the allocator reuses
# buffers at their last use), so masks are taken before the output is written.

def _safe_divide(out, mask, a, b):
    np.equal(b, 0, out=mask)
    np.divide(a, b, out=out)
    if mask.any():  # rare: skip the masked copy when no divisor is zero
        np.copyto(out, 0, where=mask)


def divide_nonnegative(out, mask, a, b):
    """_safe_divide for a divisor known to be >= 0 or NaN (a length, a sum of squares): one
    reduction (its minimum) says whether any is 0, instead of a mask and its test."""
    if np.minimum.reduce(b) > 0:  # False for a NaN too: that chunk takes the masked path
        np.divide(a, b, out=out)
    else:
        _safe_divide(out, mask, a, b)


def _safe_sqrt(out, mask, a):
    np.maximum(a, 0, out=out)
    np.sqrt(out, out=out)


def _safe_log(out, mask, a):
    np.less_equal(a, 0, out=mask)
    np.log(a, out=out)
    np.copyto(out, 0, where=mask)


def _power(out, mask, a, b):
    if isinstance(b, np.generic) or b.size == 1:  # a constant, or a run's uniform
        b = b if isinstance(b, np.generic) else b.reshape(-1)[0]
        fractional = bool(b != np.floor(b))  # as the array case: inf is not, NaN is
        if fractional:
            # a^b = exp(b log a) for a >= 0 (log 0 = -inf gives 0 for b > 0 and inf for
            # b < 0, as pow does; a < 0 is masked to 0 below): numpy's float32 pow is a
            # scalar loop, 14 ns a point on numpy 1.26 and 8 on 2.3 against 3 and 2.4 for
            # the three vectorized passes, within a few ulps of b log a of pow's value
            np.less(a, 0, out=mask)
            np.log(a, out=out)
            np.multiply(out, b, out=out)
            np.exp(out, out=out)
            np.copyto(out, POW_FRACTIONAL_NEGATIVE_BASE, where=mask)
            return
    else:
        fractional = True
        np.logical_and(np.less(a, 0), b != np.floor(b), out=mask)
    np.power(a, b, out=out)
    if fractional:
        np.copyto(out, POW_FRACTIONAL_NEGATIVE_BASE, where=mask)


def power_nonnegative(out, mask, a, b):
    """_power for a base known to be >= 0 or NaN (max(n.h, 0), a length): no negative base
    to mask, so a fractional uniform exponent is the three passes of exp(b log a) alone
    (the mask's two passes skipped); the same values."""
    if isinstance(b, np.generic) or b.size == 1:
        b = b if isinstance(b, np.generic) else b.reshape(-1)[0]
        if b != np.floor(b):  # as _power: inf is not fractional, NaN is
            np.log(a, out=out)
            np.multiply(out, b, out=out)
            np.exp(out, out=out)
            return
    _power(out, mask, a, b)


def _safe_fmod(out, mask, a, b):
    np.equal(b, 0, out=mask)
    np.fmod(a, b, out=out)
    if mask.any():
        np.copyto(out, 0, where=mask)


def _safe_acos(out, mask, a):
    np.clip(a, -1, 1, out=out)
    np.arccos(out, out=out)


def _select(out, mask, c, a, b):
    if out is a:  # keep a where c != 0, take b elsewhere
        np.equal(c, 0, out=mask)
        np.copyto(out, b, where=mask)
    else:
        np.not_equal(c, 0, out=mask)
        out[...] = b
        np.copyto(out, a, where=mask)


#: Operations that are one numpy ufunc, called as ufunc(*args, out=buffer).
UFUNCS = {"add": np.add, "sub": np.subtract, "mul": np.multiply, "neg": np.negative,
          "max": np.maximum, "min": np.minimum, "abs": np.absolute, "gt": np.greater,
          "lt": np.less, "eq": np.equal, "floor": np.floor, "sin": np.sin, "cos": np.cos,
          "tan": np.tan}

#: Every scalar operation as kernel(out, mask, *args): ``out`` the result's buffer, ``mask``
#: a bool buffer of the same length to use as scratch.
KERNELS = {
    "add": lambda out, m, a, b: np.add(a, b, out=out),
    "sub": lambda out, m, a, b: np.subtract(a, b, out=out),
    "mul": lambda out, m, a, b: np.multiply(a, b, out=out),
    "div": _safe_divide,
    "neg": lambda out, m, a: np.negative(a, out=out),
    "max": lambda out, m, a, b: np.maximum(a, b, out=out),
    "min": lambda out, m, a, b: np.minimum(a, b, out=out),
    "abs": lambda out, m, a: np.absolute(a, out=out),
    "sqrt": _safe_sqrt,
    "exp": lambda out, m, a: np.exp(a, out=out),
    "log": _safe_log,
    "pow": _power,
    "gt": lambda out, m, a, b: np.greater(a, b, out=out),
    "lt": lambda out, m, a, b: np.less(a, b, out=out),
    "eq": lambda out, m, a, b: np.equal(a, b, out=out),
    "select": _select,
    "fmod": _safe_fmod,
    "acos": _safe_acos,
}
