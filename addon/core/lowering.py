"""Lowering: typed IR -> scalar array operations (:class:`Node`), folding constants and
traced constants as it goes and applying the algebraic rewrites (``REWRITES``).

Every vector and color is split into three scalar components. Constants are computed at
once (in float64), ``x*0``, ``x+0``, ``x*1``, ``select`` with a constant condition and
integer powers are simplified, and equal subexpressions are shared. A model's parameters
are traced constants (``traced.Known``): they fold exactly as constants do, so a zero
specular color leaves no half vector (it is never reachable from the outputs).
"""

from __future__ import annotations

import math

from .numerics import MAX_INTEGER_POWER, NEGLIGIBLE_EXPONENT
from .operations import COLORBAND, SCALAR, Components, scalar_value, walk
from .traced import Known, Trace


class Node:
    """A scalar operation on arrays. Interned per Lowering, so identity means equality.
    fixed: the same at every point (it reads only constants and :class:`Uniform` values)."""

    __slots__ = ("op", "args", "fixed")

    def __init__(self, op: str, args: tuple):
        self.op, self.args = op, args
        self.fixed = all(map(_fixed, args))

    def __repr__(self) -> str:
        return f"{self.op}{self.args!r}"


class Var(Node):
    """A varying input component: ``name`` is e.g. 'P' and ``component`` 0, 1 or 2."""

    __slots__ = ()

    def __init__(self, name: str, component: int):
        self.op, self.args, self.fixed = "var", (name, component), False


class Uniform(Var):
    """A value the same at every point but known only when the program runs (a light's
    position, a spot's axis, the viewer): ``name`` and ``component`` as for Var. Lowering
    treats it as unknown, so one program serves every placement of the lights and camera
    (a moved light, or the lights brought into an object's own space) without compiling
    again; the operations that read only uniforms and constants run once per ``run``, in
    float64 as folding would have done them, not per point."""

    __slots__ = ()

    def __init__(self, name: str, component: int):
        self.op, self.args, self.fixed = "uniform", (name, component), True


def _fixed(value) -> bool:
    """A constant, or a Node the same at every point."""
    return isinstance(value, float) or value.fixed


Scalar = "float | Node"


def _is(value, number: float) -> bool:
    return isinstance(value, float) and value == number


#: Algebraic rewrites on top of folding, each exact up to float32 rounding:
#:   gather       constants of a product gathered in front: c (d x) y -> (c d) (x y)
#:   reciprocals  1/p 1/q -> 1/(p q), (z 1/p) 1/q -> z 1/(p q): one division
#:   clamp        max(x s, 0) -> max(x, 0) s for s >= 0 (the factor meets the others)
#:   numerator    c (x k/q) -> x (c k)/q: a constant product ends in a reciprocal's
#:                numerator (the light's intensity and k_d on 1/r^2), and c1 x + c2 y ->
#:                c1 (x + (c2/c1) y): the constants of a sum's terms meet after it
#:   dot          (s x) . y -> s (x . y): the 1/|v| of a normalize leaves the components
#: gather, reciprocals, clamp and numerator reorder products only (relative error stays
#: ~1e-7 of the terms). dot
#: reorders a sum: where it cancels (n.l near 0, at the terminator) the rounding differs
#: from the node backend's, which sums the same terms in the formula's order: up to 2.3e-4
#: relative at such pixels (the rewritten value being the closer to float64), beyond the
#: 1e-4 the node tests allow. So dot is available but not used by default (see
#: docs/software-pass.md, "The lowering").
REWRITES = frozenset({"gather", "reciprocals", "clamp", "numerator", "dot"})

#: The rewrite sets ``compile_shortest`` tries, best first (ties keep the earlier). Each
#: helps most formulas, but a rewrite can cost sharing elsewhere (a node used twice, once
#: rewritten), so the shortest program wins.
REWRITE_SETS = (frozenset({"gather", "reciprocals", "clamp", "numerator"}),
                frozenset({"gather", "reciprocals", "clamp"}),
                frozenset({"gather", "reciprocals"}), frozenset({"gather"}), frozenset())


class Lowering(Components):
    """Lower typed expressions to scalar components, folding and sharing as it goes: each
    operation in terms of scalar ones is ``operations.Components``; here a scalar operation
    on a non-constant builds a :class:`Node`.

    bindings: input name -> float (scalar) or 3 floats (vector/color): these become constants.
    varying: input name -> number of components; these become :class:`Var` nodes.
    uniform: input name -> number of components, or per component None or a float: these
        become :class:`Uniform` nodes (the floats constants: a placement's exact zeros,
        which fold as before).
    trace: a :class:`Trace`: its inputs become :class:`Known` constants (fold as bindings
        do, recomputed when the program runs; see the module docstring).
    Any other input is an error (it names what is missing).
    """

    def __init__(self, bindings: dict | None = None, varying: dict[str, int] | None = None,
                 unit: tuple = (), rewrites=None, uniform: dict[str, int] | None = None,
                 trace: Trace | None = None):
        """unit: names of varying vectors known to be unit length already (Blender's
        normals): normalizing them is the identity, so it costs nothing.
        rewrites: which of the algebraic rewrites of ``REWRITES`` to apply (default: the
        first of ``REWRITE_SETS``)."""
        self.rewrites = REWRITE_SETS[0] if rewrites is None else frozenset(rewrites)
        self.bindings = bindings or {}
        self.trace = trace
        self.varying = varying or {}
        self._memo: dict[int, tuple] = {}
        self._keep: list = []  # keeps memoised Exprs alive, so their ids stay unique
        self._interned: dict[tuple, Node] = {}
        self._normalized: dict[tuple, tuple] = {}
        self._vars = {name: tuple(Var(name, i) for i in range(count))
                      for name, count in self.varying.items()}
        for name, components in (uniform or {}).items():
            if isinstance(components, int):
                components = (None,) * components
            self._vars[name] = tuple(Uniform(name, i) if c is None else float(c)
                                     for i, c in enumerate(components))
        for name in unit:
            self._normalized[_components_key(self._vars[name])] = self._vars[name]

    # -- scalar construction with folding ------------------------------------------------
    def op(self, op: str, *args):
        if all(isinstance(a, float) for a in args):
            if self.trace is not None and any(isinstance(a, Known) for a in args):
                return self.trace.make(op, args)
            return scalar_value(op, *args)
        simplified = self._simplify(op, args)
        if simplified is not None:
            return simplified
        # a Known keys as its value: it is shared with an equal constant as a float would
        # be, the equality then a guard of the trace
        key = (op, *(a if isinstance(a, float) else id(a) for a in args),
               *(isinstance(a, float) for a in args))
        node = self._interned.get(key)
        if node is None:
            node = self._interned[key] = Node(op, args)
        return node

    def _simplify(self, op: str, args: tuple):
        a = args[0]
        b = args[1] if len(args) > 1 else None
        if op == "add":
            if _is(a, 0.0):
                return b
            if _is(b, 0.0):
                return a
            if "numerator" in self.rewrites and _constant_factor(a) and _constant_factor(b) \
                    and all(never_negative(v) for v in (*a.args, *b.args)):
                # c1 x + c2 y = c1 (x + (c2/c1) y): c2/c1 can meet y's reciprocal, c1 the
                # factors the sum is multiplied by. Only for terms >= 0 (the lights' terms,
                # diffuse + specular): a sum that cancels (a dot product, the spot cone's
                # n.d - cos) would round differently from the node backend's, which the
                # cone's slope then magnifies (2.2e-4 relative at a spot's blend, Cycles)
                c1, c2 = a.args[0], b.args[0]
                return self.op("mul", c1, self.op("add", a.args[1],
                                                  self.op("mul", c2 / c1, b.args[1])))
        elif op == "sub":
            if _is(b, 0.0):
                return a
            if _is(a, 0.0):
                return self.op("neg", b)
            if a is b:
                return 0.0
        elif op == "mul":
            if _is(a, 0.0) or _is(b, 0.0):
                return 0.0
            if a is b and isinstance(a, Node) and a.op == "sqrt" and never_negative(a.args[0]):
                return a.args[0]  # sqrt(x)^2 = x for x >= 0 (r * r of a length)
            if _is(a, 1.0):
                return b
            if _is(b, 1.0):
                return a
            if _is(a, -1.0):
                return self.op("neg", b)
            if _is(b, -1.0):
                return self.op("neg", a)
            return self._product(a, b)
        elif op == "div":
            if _is(a, 0.0) or _is(b, 0.0):
                return 0.0
            if _is(b, 1.0):
                return a
            if isinstance(b, float):
                return self.op("mul", a, 1.0 / b)
            if b.fixed and not _fixed(a):
                # by a uniform: its reciprocal once per run (0 for 0, as the division's
                # x / 0 = 0 for every finite x), then a product that gathers
                return self.op("mul", a, self.op("div", 1.0, b))
            if _op_of(a) == "div":  # (x / y) / b = x / (y b): one division
                return self.op("div", a.args[0], self.op("mul", a.args[1], b))
        elif op == "neg":
            if isinstance(a, Node) and a.op == "neg":
                return a.args[0]
        elif op in ("max", "min"):
            if a is b:
                return a
            if op == "max" and _is(b, 0.0) and "clamp" in self.rewrites and _op_of(a) in ("mul", "div"):
                # max(x s, 0) = max(x, 0) s and max(x / s, 0) = max(x, 0) / s for s >= 0:
                # the scalar factor is applied after the clamp, where it meets the term's
                # other factors
                x, s = a.args
                if a.op == "mul" and not never_negative(s) and never_negative(x):
                    x, s = s, x
                if never_negative(s):
                    return self.op(a.op, self.op("max", x, 0.0), s)
        elif op == "select":
            if isinstance(a, float):
                return args[1] if a != 0 else args[2]
            if args[1] is args[2]:
                return args[1]
        elif op == "pow":
            return self._power(a, b)
        return None

    def _product(self, a, b):
        """a * b with the constants gathered in front and reciprocals merged: so the scalar
        factors of a term (a coefficient, 1/r, 1/r^2, a light's intensity) combine into as
        few operations as possible before they meet the color channels. Constants come
        first (c * x, never x * c); a reciprocal stays a factor 1/q (never distributed into
        per-component divisions)."""
        swapped = _fixed(b) and not _fixed(a)  # a uniform value gathers like a constant
        if swapped:
            a, b = b, a
        if _fixed(a) and not _fixed(b):
            if _op_of(b) == "mul" and _fixed(b.args[0]):  # c (d x) = (c d) x
                return self.op("mul", self.op("mul", a, b.args[0]), b.args[1])
            if "numerator" in self.rewrites and isinstance(a, float):
                if _constant_ratio(b):  # c (k/q) = (c k)/q
                    return self.op("div", a * b.args[0], b.args[1])
                if _op_of(b) == "mul":
                    for x, y in (b.args, b.args[::-1]):
                        if _constant_ratio(y):  # c (x k/q) = x (c k)/q
                            return self.op("mul", x, self.op("div", a * y.args[0], y.args[1]))
            return self.op("mul", a, b) if swapped else None
        for x, y in (((a, b), (b, a)) if "gather" in self.rewrites else ()):
            if _op_of(x) == "mul" and _fixed(x.args[0]) and not _fixed(y):  # (c x) y = c (x y)
                return self.op("mul", x.args[0], self.op("mul", x.args[1], y))
        if "reciprocals" not in self.rewrites:
            return None
        if _constant_ratio(a) and _constant_ratio(b):  # k/p m/q = (k m)/(p q): one division
            return self.op("div", a.args[0] * b.args[0], self.op("mul", a.args[1], b.args[1]))
        for x, y in ((a, b), (b, a)):
            if _constant_ratio(y) and _op_of(x) == "mul":  # (z k/p) m/q = z (k m)/(p q)
                for z, p in (x.args, x.args[::-1]):
                    if _constant_ratio(p):
                        return self.op("mul", z, self.op("mul", p, y))
        return None

    def _power(self, base, exponent):
        """Integer powers as multiplications (exact, and faster than exp/log)."""
        if not isinstance(exponent, float):
            return None
        if exponent == 0.0:
            return 1.0
        if _is(base, 0.0):
            return 0.0 if exponent > 0 else None
        if 0 < exponent < NEGLIGIBLE_EXPONENT:
            # x^p is exactly 1 for x > 0 (in float64 too) and 0 for x = 0. Said so here
            # because p itself would round to 0 in float32, and 0^0 is 1.
            return self.op("gt", base, 0.0)
        whole = math.floor(float(exponent)) if math.isfinite(exponent) else None
        if isinstance(exponent, Known):
            # guarded: that it is an integer, and then which one (the shape depends on it)
            integral = exponent == exponent.trace.make("floor", (exponent,))
            if integral:
                integral = exponent == (float(whole) if whole is not None else float(exponent))
                integral = integral and whole is not None
        else:
            integral = whole is not None and exponent == whole
        if integral and 0 < exponent <= MAX_INTEGER_POWER:
            n, result, square = whole, None, base
            while n:  # square-and-multiply
                if n & 1:
                    result = square if result is None else self.op("mul", result, square)
                n >>= 1
                if n:
                    square = self.op("mul", square, square)
            return result
        return None

    # -- typed IR -> components ----------------------------------------------------------
    def lower(self, expr) -> tuple:
        """Components of ``expr`` (an ``ir.Expr``): 1 for a scalar, 3 for a vector or color."""
        for node in walk([expr]):
            if id(node) not in self._memo:
                self._memo[id(node)] = self._lower_node(node)
                self._keep.append(node)
        return self._memo[id(expr)]

    def _lower_node(self, node) -> tuple:
        if node.op == "const":
            return (node.value,) if node.type == SCALAR else tuple(node.value)
        if node.op == "input":
            return self._input(node)
        return self.apply(node.op, [self._memo[id(a)] for a in node.args])

    def _input(self, node) -> tuple:
        name = node.value
        if self.trace is not None and name in self.trace.values:
            return self.trace.leaves(name)
        if name in self.bindings:
            value = self.bindings[name]
            if node.type == SCALAR:
                return (float(value),)
            if node.type == COLORBAND:  # a constant table: its stops, as the operations read it
                return tuple(tuple(float(v) for v in stop) for stop in value)
            return tuple(float(v) for v in value)
        if name in self._vars:
            return self._vars[name]
        raise KeyError(f"no value bound for input '{name}'")

    def dot(self, a, b):
        """a . b; a scalar factor common to all of a vector's components (the 1/|v| of a
        normalize, the 1/r of a light direction) is taken out: (s x) . y = s (x . y), so
        dot(N, normalize(v)) costs the dot and one multiply, not three more."""
        scale = 1.0
        for side in ((0, 1) if "dot" in self.rewrites else ()):
            factor, rest = _common_factor((a, b)[side])
            if factor is not None:
                scale = self.op("mul", scale, factor)
                a, b = (rest, b) if side == 0 else (a, rest)
        return self.op("mul", scale, super().dot(a, b))

    def normalize(self, v):
        """normalize(v); normalizing a result of normalize returns it unchanged."""
        key = _components_key(v)
        unit = self._normalized.get(key)
        if unit is None:
            unit = super().normalize(v)
            self._normalized[key] = self._normalized[_components_key(unit)] = unit
        return unit


def _op_of(value) -> str | None:
    return value.op if isinstance(value, Node) else None


def _constant_ratio(value) -> bool:
    """value is k/q for a constant k (a reciprocal when k is 1)."""
    return _op_of(value) == "div" and isinstance(value.args[0], float)


def _constant_factor(value) -> bool:
    """value is c x for a non-zero constant c (gather puts constants first)."""
    return _op_of(value) == "mul" and isinstance(value.args[0], float) and value.args[0] != 0


def _common_factor(v):
    """(s, (x0, x1, x2)) when every component of v is s * x_i (or exactly 0) for one
    non-constant s; else (None, v)."""
    candidates = None
    for c in v:
        if _is(c, 0.0):
            continue
        if _op_of(c) != "mul":
            return None, v
        factors = {id(f): f for f in c.args if isinstance(f, Node)}
        candidates = factors if candidates is None else \
            {k: f for k, f in candidates.items() if k in factors}
        if not candidates:
            return None, v
    if not candidates:
        return None, v
    s = next(iter(candidates.values()))
    rest = []
    for c in v:
        if _is(c, 0.0):
            rest.append(0.0)
        else:
            rest.append(c.args[1] if c.args[0] is s else c.args[0])
    return s, tuple(rest)


def _components_key(v) -> tuple:
    return tuple(c if isinstance(c, float) else id(c) for c in v)


def never_negative(value, depth: int = 0) -> bool:
    """True when ``value`` is >= 0 or NaN for every input: x*x, sums and products of such
    values, sqrt, abs, exp, comparisons, max with a non-negative, non-negative constants."""
    if isinstance(value, float):
        return value >= 0
    if depth > 8 or isinstance(value, Var):
        return False
    op, args = value.op, value.args
    if op == "mul" and args[0] is args[1]:
        return True
    if op in ("add", "mul", "div"):
        return all(never_negative(a, depth + 1) for a in args)
    if op in ("sqrt", "abs", "exp", "gt", "lt", "eq"):  # comparisons give 0 or 1
        return True
    if op == "select":
        return all(never_negative(a, depth + 1) for a in args[1:])
    if op == "max":
        return any(never_negative(a, depth + 1) for a in args)
    return False


def _operands(node) -> tuple:
    """The Nodes ``node`` reads (a Var reads none: its args name its input)."""
    return () if isinstance(node, Var) else tuple(a for a in node.args if isinstance(a, Node))


def reachable(components) -> list[Node]:
    """The Nodes the components read, each after those it reads (the order of the steps)."""
    return walk([c for c in components if isinstance(c, Node)], _operands)
