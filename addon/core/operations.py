"""The operations of formulas and what each computes: the one definition that the IR
(``core.ir``: typing, folding constants) and the numpy backend (``core.program``: lowering,
running) both read, so neither reads the other.

Every operation has the semantics of the Blender node it maps onto (``OPERATIONS``), so the
numpy backend and the shader-node backend cannot disagree: division by zero gives 0 (Math >
Divide), the normalize of a zero vector is the zero vector (Vector Math > Normalize),
``sqrt`` and ``log`` of non-positive numbers give 0, ``acos`` clamps its argument to
[-1, 1] and ``fmod(a, 0)`` is 0 (Math > Modulo).

    scalar_value(op, *floats)      one scalar operation on floats (folding)
    Components                     each operation on tuples of components (1 for a scalar,
                                   3 for a vector or color) in terms of scalar operations
    UFUNCS, KERNELS                the scalar operations on numpy arrays, into a buffer
    divide_nonnegative             KERNELS' div for a divisor that cannot be negative
    walk(roots, children)          a DAG's nodes, children before parents

Types: ``scalar`` (one float), ``vector`` (xyz) and ``color`` (linear RGB).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SCALAR, VECTOR, COLOR = "scalar", "vector", "color"
TYPES = (SCALAR, VECTOR, COLOR)


# --------------------------------------------------------------------------------------
# Operations. `arity`, and how Blender spells them (used by the node backend).
# Component-wise ops work on scalars, vectors and colors alike.
# --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Operation:
    name: str
    arity: int
    componentwise: bool  # applies per component of vectors/colors
    blender: str  # the Blender node and operation this maps onto


OPERATIONS = {op.name: op for op in (
    Operation("add", 2, True, "Math/Vector Math ADD"),
    Operation("sub", 2, True, "Math/Vector Math SUBTRACT"),
    Operation("mul", 2, True, "Math/Vector Math MULTIPLY (SCALE for vector*scalar)"),
    Operation("div", 2, True, "Math/Vector Math DIVIDE (x/0 = 0)"),
    Operation("neg", 1, True, "Math MULTIPLY by -1 / Vector Math SCALE by -1"),
    Operation("max", 2, True, "Math/Vector Math MAXIMUM"),
    Operation("min", 2, True, "Math/Vector Math MINIMUM"),
    Operation("abs", 1, True, "Math/Vector Math ABSOLUTE"),
    Operation("pow", 2, False, "Math POWER (negative base with fractional exponent = 0)"),
    Operation("sqrt", 1, False, "Math SQRT (sqrt of x<=0 = 0)"),
    Operation("exp", 1, False, "Math EXPONENT"),
    Operation("log", 1, False, "Math LOGARITHM base e (log of x<=0 = 0)"),
    Operation("gt", 2, False, "Math GREATER_THAN"),
    Operation("lt", 2, False, "Math LESS_THAN"),
    Operation("eq", 2, False, "Math COMPARE (epsilon 0)"),
    Operation("select", 3, True, "Mix (factor = condition): cond != 0 ? a : b"),
    Operation("dot", 2, False, "Vector Math DOT_PRODUCT"),
    Operation("cross", 2, False, "Vector Math CROSS_PRODUCT"),
    Operation("length", 1, False, "Vector Math LENGTH"),
    Operation("normalize", 1, False, "Vector Math NORMALIZE (zero vector stays zero)"),
    Operation("reflect", 2, False, "Vector Math REFLECT (normal need not be unit)"),
    Operation("combine", 3, False, "Combine XYZ / Combine Color"),
    # Scalar only. Exact semantics (a JavaScript or GLSL backend must match them):
    Operation("floor", 1, False, "Math FLOOR: the largest integer <= x (C floorf)"),
    Operation("fmod", 2, False, "Math MODULO: C fmodf(a, b), the remainder with the sign "
                                "of a (truncated, not floored); fmod(a, 0) = 0"),
    Operation("acos", 1, False, "Math ARCCOSINE: acos of x clamped to [-1, 1] "
                                "(acos(x >= 1) = 0, acos(x <= -1) = pi), radians"),
    Operation("sin", 1, False, "Math SINE: sin(x), x in radians"),
    Operation("cos", 1, False, "Math COSINE: cos(x), x in radians"),
    Operation("tan", 1, False, "Math TANGENT: tan(x), x in radians, unguarded (huge near pi/2)"),
)}

#: The operations that take and give one scalar each argument (no vector form).
SCALAR_OPERATIONS = ("pow", "sqrt", "exp", "log", "gt", "lt", "eq",
                     "floor", "fmod", "acos", "sin", "cos", "tan")

_POW_FRACTIONAL_NEGATIVE_BASE = 0.0  # Blender's safe_powf


# --------------------------------------------------------------------------------------
# On floats: one scalar operation, and every operation in terms of them
# --------------------------------------------------------------------------------------

def scalar_value(op: str, *a: float) -> float:
    """``op`` on plain floats (in float64), with the Blender-node semantics above."""
    with np.errstate(all="ignore"):
        return scalar_value_quiet(op, *a)


def scalar_value_quiet(op: str, *a: float) -> float:
    """``scalar_value`` for a caller that has numpy's errors ignored already (entering
    ``np.errstate`` costs 2.5 us, the operation itself well under 1)."""
    x = np.float64
    if op == "add":
        return float(x(a[0]) + a[1])
    if op == "sub":
        return float(x(a[0]) - a[1])
    if op == "mul":
        return float(x(a[0]) * a[1])
    if op == "div":
        return float(x(a[0]) / a[1]) if a[1] != 0 else 0.0
    if op == "neg":
        return -a[0]
    if op == "max":
        return float(np.maximum(a[0], a[1]))
    if op == "min":
        return float(np.minimum(a[0], a[1]))
    if op == "abs":
        return abs(a[0])
    if op == "sqrt":
        return math.sqrt(a[0]) if a[0] > 0 else 0.0
    if op == "exp":
        return float(np.exp(x(a[0])))
    if op == "log":
        return math.log(a[0]) if a[0] > 0 else 0.0
    if op == "pow":
        base, exponent = a
        if base < 0 and exponent != int(exponent):
            return _POW_FRACTIONAL_NEGATIVE_BASE
        return float(np.power(x(base), exponent))
    if op == "gt":
        return 1.0 if a[0] > a[1] else 0.0
    if op == "lt":
        return 1.0 if a[0] < a[1] else 0.0
    if op == "eq":
        return 1.0 if a[0] == a[1] else 0.0
    if op == "select":
        return a[1] if a[0] != 0 else a[2]
    if op == "floor":
        return float(math.floor(a[0])) if math.isfinite(a[0]) else a[0]
    if op == "fmod":
        return float(np.fmod(x(a[0]), a[1])) if a[1] != 0 else 0.0
    if op == "acos":
        return math.acos(min(max(a[0], -1.0), 1.0)) if a[0] == a[0] else a[0]
    if op in ("sin", "cos", "tan"):
        return float(getattr(np, op)(x(a[0])))
    raise KeyError(op)


class Components:
    """Every operation on its arguments' components (tuples: 1 for a scalar, 3 for a vector
    or color) in terms of scalar operations ``op(name, *scalars)``.

    Here the scalars are floats and ``op`` is ``scalar_value``: what folding a constant
    node computes. ``program.Lowering`` builds array operations instead, with its own
    ``op``, ``dot`` and ``normalize`` (simplifying, sharing), so the vector semantics (the
    order of a dot product's sum, reflect's normalized normal) are written once.
    """

    def op(self, op: str, *args):
        return scalar_value(op, *args)

    def dot(self, a, b):
        o = self.op
        return o("add", o("add", o("mul", a[0], b[0]), o("mul", a[1], b[1])), o("mul", a[2], b[2]))

    def normalize(self, v):
        inverse_length = self.op("div", 1.0, self.op("sqrt", self.dot(v, v)))
        return tuple(self.op("mul", c, inverse_length) for c in v)

    def apply(self, op: str, args) -> tuple:
        """The components of ``op`` on ``args`` (one tuple of components each)."""
        o = self.op
        if OPERATIONS[op].componentwise:
            width = max(len(a) for a in args)
            wide = [a * width if len(a) == 1 else a for a in args]
            return tuple(o(op, *(a[i] for a in wide)) for i in range(width))
        if op in SCALAR_OPERATIONS:
            return (o(op, *(a[0] for a in args)),)
        if op == "dot":
            return (self.dot(*args),)
        if op == "length":
            return (o("sqrt", self.dot(args[0], args[0])),)
        if op == "normalize":
            return self.normalize(args[0])
        if op == "cross":
            (ax, ay, az), (bx, by, bz) = args
            return (o("sub", o("mul", ay, bz), o("mul", az, by)),
                    o("sub", o("mul", az, bx), o("mul", ax, bz)),
                    o("sub", o("mul", ax, by), o("mul", ay, bx)))
        if op == "reflect":
            incident, normal = args[0], self.normalize(args[1])
            twice = o("mul", 2.0, self.dot(incident, normal))
            return tuple(o("sub", i, o("mul", twice, n)) for i, n in zip(incident, normal))
        if op == "combine":
            return tuple(a[0] for a in args)
        raise KeyError(op)  # pragma: no cover


# --------------------------------------------------------------------------------------
# On arrays: each scalar operation into a buffer, as the numpy backend runs it
# --------------------------------------------------------------------------------------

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
            np.copyto(out, _POW_FRACTIONAL_NEGATIVE_BASE, where=mask)
            return
    else:
        fractional = True
        np.logical_and(np.less(a, 0), b != np.floor(b), out=mask)
    np.power(a, b, out=out)
    if fractional:
        np.copyto(out, _POW_FRACTIONAL_NEGATIVE_BASE, where=mask)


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


# --------------------------------------------------------------------------------------
# The DAG
# --------------------------------------------------------------------------------------

def _args(node):
    return node.args


def walk(roots, children=_args) -> list:
    """All nodes reachable from ``roots``, each once, children before parents (a depth-first
    topological order). ``children(node)``: the nodes it reads (default: its ``args``, as
    for the IR's Exprs)."""
    order, seen = [], set()
    stack = [(r, False) for r in reversed(list(roots))]
    while stack:
        node, expanded = stack.pop()
        if id(node) in seen:
            continue
        if expanded:
            seen.add(id(node))
            order.append(node)
        else:
            stack.append((node, True))
            stack.extend((a, False) for a in reversed(children(node)) if id(a) not in seen)
    return order
