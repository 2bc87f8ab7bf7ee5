"""The numpy backend: typed IR -> a flat program of scalar array operations -> run in chunks.

Lowering splits every vector and color into three scalar components and folds as it goes:
constants are computed at once (in float64), ``x*0``, ``x+0``, ``x*1``, ``select`` with a
constant condition and integer powers are simplified, and equal subexpressions are shared.
A model's parameters are *traced constants* (:class:`Known`): they fold exactly as
constants do, so a zero specular color leaves no half vector in the program (it is never
reachable from the outputs), but the program remembers how each folded constant was
computed from them and which of their values its shape depends on (its ``guards``: a
coefficient is zero, an exponent is 32, a condition is true). A new value that passes
the guards runs the same program with its constants recomputed (``Program.admits``):
what lowering would have built for it, so a parameter change compiles nothing and gives
the colors a new compile would, bit for bit.

The program's operations are then run over cache-sized chunks of points, each into a
reused buffer (``out=``), so temporaries stay in cache instead of streaming through memory.
"""

from __future__ import annotations

import math
import operator
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from .numerics import MAX_INTEGER_POWER, NEGLIGIBLE_EXPONENT
from .operations import (COLORBAND, KERNELS, SCALAR, UFUNCS, Components, divide_nonnegative,
                         scalar_value, walk)
from .uniforms import equal_to_first, generate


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


class Known(float):
    """A constant of a :class:`Trace`: an input's value (a model's parameter) or one
    computed from such values while lowering. It is a float, so lowering folds and
    simplifies it as any constant; it also records how it was made (``recipe``) and every
    comparison made of it (the trace's guards), which is all lowering decides from a value.
    Arithmetic on it gives Knowns; a conversion to int (which would bake the value in
    unguarded) raises."""

    __slots__ = ("recipe", "trace")
    __hash__ = float.__hash__

    def _compare(self, other, op):
        if not isinstance(other, (float, int)):
            return NotImplemented
        return self.trace.compare(op, self, other)

    def __eq__(self, other):
        return self._compare(other, "eq")

    def __ne__(self, other):
        return self._compare(other, "ne")

    def __lt__(self, other):
        return self._compare(other, "lt")

    def __le__(self, other):
        return self._compare(other, "le")

    def __gt__(self, other):
        return self._compare(other, "gt")

    def __ge__(self, other):
        return self._compare(other, "ge")

    def __bool__(self):
        return self.trace.compare("ne", self, 0.0)

    def _arithmetic(self, op, a, b):
        if not all(isinstance(v, (float, int)) for v in (a, b)):
            return NotImplemented
        if op == "div" and float(b) == 0.0:
            raise ZeroDivisionError("float division by zero")
        return self.trace.make(op, tuple(v if isinstance(v, Known) else float(v) for v in (a, b)))

    def __add__(self, other):
        return self._arithmetic("add", self, other)

    def __radd__(self, other):
        return self._arithmetic("add", other, self)

    def __sub__(self, other):
        return self._arithmetic("sub", self, other)

    def __rsub__(self, other):
        return self._arithmetic("sub", other, self)

    def __mul__(self, other):
        return self._arithmetic("mul", self, other)

    def __rmul__(self, other):
        return self._arithmetic("mul", other, self)

    def __truediv__(self, other):
        return self._arithmetic("div", self, other)

    def __rtruediv__(self, other):
        return self._arithmetic("div", other, self)

    def __neg__(self):
        return self.trace.make("neg", (self,))

    def __pos__(self):
        return self

    def __abs__(self):
        return self.trace.make("abs", (self,))

    def _unguarded(self, *_):
        raise TypeError("a traced constant cannot become an int unguarded; compare it "
                        "(Known.trace.compare) instead")

    __int__ = __trunc__ = __floor__ = __ceil__ = __round__ = __index__ = _unguarded


_COMPARISONS = {"eq": operator.eq, "ne": operator.ne, "lt": operator.lt, "le": operator.le,
                "gt": operator.gt, "ge": operator.ge}


class Trace:
    """The traced constants of one compile (shared by the lowerings ``compile_shortest``
    tries): their inputs' leaves, what was computed from them (hash-consed, so the
    lowerings share it) and the guards: every comparison of a Known, with its outcome.
    A program built from the trace is valid for any input values whose guards come out
    the same (``Program.admits``)."""

    def __init__(self, values: dict):
        """values: input name -> float, or a tuple of floats (a vector or color)."""
        self.values = values
        self.guards: dict = {}  # (op, a, b) key -> (op, a, b, outcome)
        self._made: dict = {}
        self._leaves: dict = {}

    def leaves(self, name: str) -> tuple:
        """The input's components as Knowns (the same objects on every call)."""
        found = self._leaves.get(name)
        if found is None:
            value = self.values[name]
            components = tuple(value) if isinstance(value, (tuple, list)) else (value,)
            found = self._leaves[name] = tuple(
                self._known(float(c), ("input", name, i)) for i, c in enumerate(components))
        return found

    def _known(self, value: float, recipe: tuple) -> Known:
        known = Known(value)
        known.recipe, known.trace = recipe, self
        return known

    def make(self, op: str, args: tuple) -> Known:
        """``op`` of floats and Knowns, computed as folding computes it (``scalar_value``)."""
        key = (op, *((id(a), True) if isinstance(a, Known) else (float(a), False) for a in args))
        known = self._made.get(key)
        if known is None:
            value = scalar_value(op, *(float(a) for a in args))
            known = self._made[key] = self._known(value, ("op", op, args))
        return known

    def compare(self, op: str, a, b) -> bool:
        outcome = _COMPARISONS[op](float(a), float(b))
        key = (op, *((id(v), True) if isinstance(v, Known) else (float(v), False) for v in (a, b)))
        if key not in self.guards:
            self.guards[key] = (op, a, b, outcome)
        return outcome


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
                    and all(_never_negative(v) for v in (*a.args, *b.args)):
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
            if a is b and isinstance(a, Node) and a.op == "sqrt" and _never_negative(a.args[0]):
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
                if a.op == "mul" and not _never_negative(s) and _never_negative(x):
                    x, s = s, x
                if _never_negative(s):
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


def compile_shortest(lower, rewrite_sets=REWRITE_SETS, trace: Trace | None = None
                     ) -> "Program":
    """The shortest Program among ``lower(rewrites)`` for each rewrite set (``lower`` returns
    the output components lowered with a fresh Lowering of those rewrites). trace: the
    Trace those lowerings share: the program keeps the guards of all of them, so a value
    that passes them would also have chosen the same rewrite set."""
    best = None
    for rewrites in rewrite_sets:
        program = Program.compile(lower(rewrites), trace)
        if best is None or len(program.steps) < len(best.steps):
            best = program
    if trace is not None:
        best.bind_guards(trace)
        best._known_slots = {}  # ids of the trace's Knowns: not to outlive them
    return best


def _components_key(v) -> tuple:
    return tuple(c if isinstance(c, float) else id(c) for c in v)


# --------------------------------------------------------------------------------------
# Scheduling and running
# --------------------------------------------------------------------------------------

@dataclass
class Program:
    """A straight-line program computing ``outputs`` from varying inputs.

    steps: (op, arg slots, result slot) in order; a slot is a buffer index, a float
    constant, or ('var', name, component).
    outputs: per output component, a slot or a float.
    """

    steps: list = field(default_factory=list)
    outputs: list = field(default_factory=list)
    buffers: int = 0
    varying: tuple = ()
    #: uniform values (slot ('u', index)): ``uniforms`` of them, the inputs among them as
    #: (index, name, component), the rest computed once per run from those and constants
    #: by ``uniform_steps``: (op, arg slots, index) in order
    uniforms: int = 0
    uniform_inputs: tuple = ()
    uniform_steps: list = field(default_factory=list)
    #: indices of 'sqrt' steps whose argument cannot be negative (a sum of squares, ...):
    #: they skip the clamp at 0, which changes no result (NaN stays NaN either way)
    plain_sqrt: frozenset = frozenset()
    #: indices of 'div' steps whose divisor cannot be negative: the cheaper zero test of
    #: operations.divide_nonnegative (same results)
    nonnegative_div: frozenset = frozenset()
    #: indices of the outputs that cannot be negative (``_never_negative``: a clamp at 0
    #: changes nothing there)
    never_negative: frozenset = frozenset()
    #: what the program's shape assumed of its traced constants (:class:`Trace`): (op,
    #: slot, slot or float, outcome) each; see ``admits``
    guards: tuple = ()
    traced_slots: tuple = ()
    traced_equal: tuple = ()
    #: ``_evaluator``'s two functions, made on first use
    _generated: tuple | None = field(default=None, repr=False, compare=False)

    @classmethod
    def compile(cls, components, trace: Trace | None = None) -> "Program":
        """The program of the output components. trace: the Trace their Knowns came from
        (each Known becomes a uniform, computed once per run as folding computed it; the
        guards are bound too)."""
        nodes = reachable(components)
        last_use: dict[int, int] = {}
        for index, node in enumerate(nodes):
            for a in node.args:
                if isinstance(a, Node):
                    last_use[id(a)] = index
        for c in components:
            if isinstance(c, Node):
                last_use[id(c)] = len(nodes)  # outputs live to the end
        slot_of: dict[int, object] = {}
        free: list[int] = []
        program = cls()
        program._known_slots = {}
        varying = set()

        def slot(value):
            if isinstance(value, float):
                return program._known_slot(value) if isinstance(value, Known) else value
            return slot_of[id(value)]

        for index, node in enumerate(nodes):
            if isinstance(node, Uniform):
                slot_of[id(node)] = ("u", program.uniforms)
                program.uniform_inputs += ((program.uniforms, *node.args),)
                program.uniforms += 1
                continue
            if isinstance(node, Var):
                slot_of[id(node)] = ("var", *node.args)
                varying.add(node.args[0])
                continue
            args = tuple(slot(a) for a in node.args)
            if node.fixed:  # the same at every point: once per run
                slot_of[id(node)] = ("u", program.uniforms)
                program.uniform_steps.append((node.op, args, program.uniforms))
                program.uniforms += 1
                continue
            for a in {id(a): a for a in node.args}.values():  # mul(x, x) frees x once
                if (isinstance(a, Node) and isinstance(slot_of[id(a)], int)
                        and last_use[id(a)] == index):
                    free.append(slot_of[id(a)])  # its buffer can hold this step's result
            if free:
                target = free.pop()
            else:
                target, program.buffers = program.buffers, program.buffers + 1
            slot_of[id(node)] = target
            if node.op == "sqrt" and _never_negative(node.args[0]):
                program.plain_sqrt = program.plain_sqrt | {len(program.steps)}
            if node.op == "div" and _never_negative(node.args[1]):
                program.nonnegative_div = program.nonnegative_div | {len(program.steps)}
            program.steps.append((node.op, args, target))
        program.outputs = [slot(c) for c in components]
        program.never_negative = frozenset(i for i, c in enumerate(components)
                                           if _never_negative(c))
        program.varying = tuple(sorted(varying))
        if trace is not None:
            program.bind_guards(trace)
        return program

    def _known_slot(self, known: Known) -> tuple:
        """A Known's uniform slot ('u', index): an input, or a step computed from those
        before it (its recipe's arguments first)."""
        slots = self._known_slots
        found = slots.get(id(known))
        if found is not None:
            return found
        for k in walk([known], _recipe_operands):  # (a long sum's recipe is deep)
            if id(k) in slots:
                continue
            recipe = k.recipe
            if recipe[0] == "input":
                self.uniform_inputs += ((self.uniforms, recipe[1], recipe[2]),)
            else:
                args = tuple(slots[id(a)] if isinstance(a, Known) else a for a in recipe[2])
                self.uniform_steps.append((recipe[1], args, self.uniforms))
            slots[id(k)] = ("u", self.uniforms)
            self.uniforms += 1
        return slots[id(known)]

    def bind_guards(self, trace: Trace) -> None:
        """Take every guard of ``trace`` (its Knowns computed by the uniform steps too), and
        which components of each traced colour or vector were equal: lowering shares the
        work of equal values (a grey's three components intern as one), and a comparison
        that finds two values unequal is never made, so no guard records it; a program
        compiled for unequal ones, given equal ones, would round differently from a fresh
        one (1 ulp, measured on a shadowed Lambert)."""
        slot = lambda v: self._known_slot(v) if isinstance(v, Known) else float(v)  # noqa: E731
        self._generated = None  # the guards and uniform steps change here
        self.guards = tuple((op, slot(a), slot(b), outcome)
                            for op, a, b, outcome in trace.guards.values())
        # within one input (a colour's components): equal values of different inputs
        # meet far more rarely, and a guard on them would compile again on every
        # coincidence of a dragged slider
        by_input: dict = {}
        for index, name, component in self.uniform_inputs:
            value = trace.values.get(name)
            if isinstance(value, (tuple, list)):
                by_input.setdefault(name, []).append((index, float(value[component])))
        slots = tuple(tuple(i for i, _ in found) for found in by_input.values() if len(found) > 1)
        self.traced_slots = slots
        self.traced_equal = tuple(equal_to_first([v for _, v in found])
                                  for found in by_input.values() if len(found) > 1)

    def admits(self, values) -> bool:
        """True when ``values`` (``uniform_values``) pass every guard and each traced
        colour's components are equal where they were: the program is then what lowering
        would build for them."""
        return self._evaluator()[1](values)

    def uniform_values(self, uniforms: dict | None, dtype=None):
        """The program's uniform values (float64) for ``uniforms``: name -> a float or a
        tuple of components; the computed ones as folding computes constants. With
        ``dtype``, an array of that dtype: each rounded once, a value beyond its range
        becoming inf quietly, as that dtype's arithmetic would make it (an intermediate
        uniform such as 1/|L + V| of a sun facing the viewer can be 1e45)."""
        values = self._evaluator()[0](uniforms)
        if dtype is not None:
            with np.errstate(all="ignore"):
                return np.array(values, dtype)
        return values

    def _evaluator(self):
        """(values(uniforms), admits(values)): ``uniform_values`` and ``admits`` as two
        straight-line Python functions, generated once per program (``uniforms.generate``):
        a lookup of a traced program then costs a few microseconds, not one interpreted
        step per uniform and guard."""
        found = self._generated
        if found is None:
            found = self._generated = generate(self)
        return found

    def run(self, inputs: dict[str, np.ndarray], count: int, dtype=np.float32,
            chunk: int = 16384, *, out: np.ndarray | None = None,
            on_chunk=None, rows: bool = False, uniforms: dict | None = None,
            threads: int = 1, values: list | None = None) -> np.ndarray:
        """Evaluate over ``count`` points. inputs: name -> (count, k) arrays of ``dtype``,
        or with ``rows`` (k, count): one contiguous row per component.

        Returns (count, len(outputs)) of ``dtype``, or fills ``out`` (count, m): its m
        columns take the first m outputs. With ``on_chunk(start, stop, values)`` the caller
        takes each chunk's output values (arrays or floats, still in cache) and stores them
        itself; nothing is written to ``out``. Non-finite values are left as they are: the
        caller decides what a bad point becomes.

        Each chunk's inputs are first copied into contiguous per-component rows (one
        strided copy, then every use is a contiguous read), and the chunk's operations are
        bound to their buffers once per program, chunk size and dtype (kept across calls,
        see ``_workspace``), so a chunk costs one ufunc call per step (about 0.9 us of
        Python and numpy each, with the output buffer passed positionally). Not re-entrant: the
        buffers are shared by every call of the same program.

        uniforms: the values of the program's :class:`Uniform` inputs (``uniform_values``),
        rounded once to ``dtype`` into the workspace, where the bound steps read them.
        values: ``uniform_values(uniforms)`` when the caller has it already (it checked
        the guards with it).

        threads: up to this many threads each run a contiguous share of the chunks, in a
        workspace of its own (numpy lets go of the GIL inside each operation); the results
        are the same bit for bit. ``on_chunk`` is then called from those threads, each time
        for its own rows.
        """
        dtype = np.dtype(dtype)
        if out is None and on_chunk is None:
            out = np.empty((count, len(self.outputs)), dtype)
        if count == 0:
            return out
        chunk = max(1, min(int(chunk), count))
        widths = tuple(np.shape(inputs[name])[0 if rows else 1] for name in self.varying)
        starts = range(0, count, chunk)
        lanes = max(1, min(int(threads), len(starts)))
        spaces = [_workspace(self, chunk, dtype, widths, lane) for lane in range(lanes)]
        run = _Run(self, inputs, count, chunk, rows, out, on_chunk)
        # numpy's error state is per thread: this one's once for the uniforms' rounding
        # (a value beyond dtype's range becomes inf quietly) and its own chunks
        with np.errstate(all="ignore"):
            if self.uniforms:
                values = np.array(self.uniform_values(uniforms) if values is None else values,
                                  dtype)
                for space in spaces:
                    space.uniforms[:] = values
                run.uniform_outputs = [(column, float(spaces[0].uniforms[s[1]]))
                                       for column, s in enumerate(self.outputs)
                                       if isinstance(s, tuple) and s[0] == "u"]
            if lanes == 1:
                run.chunks(spaces[0], starts)
                return out
            # contiguous runs of chunks per lane; the calling thread takes the first
            parts = [starts[len(starts) * k // lanes:len(starts) * (k + 1) // lanes]
                     for k in range(lanes)]
            pending = [_pool(lanes).submit(run.quiet_chunks, space, part)
                       for space, part in zip(spaces[1:], parts[1:])]
            try:
                run.chunks(spaces[0], parts[0])
            finally:
                for future in pending:
                    future.result()
        return out

    def _bind(self, n, buffers, staging, masks, dtype, uniforms):
        """(steps, outputs) for chunks of n points: each step a (callable, arguments)."""
        views = [b[:n] for b in buffers]
        mask = masks[:n]

        def get(s):
            if isinstance(s, tuple):
                if s[0] == "u":  # a 0-d view, set per run: a ufunc takes it as fast as a
                    # scalar (a (1,) view: 1.4x slower per multiply of 32k on numpy 2.3)
                    return uniforms[s[1]:s[1] + 1].reshape(())
                return staging[s[1]][s[2], :n]
            if isinstance(s, float):
                return dtype.type(s)
            return views[s]

        steps = []
        for index, (op, args, target) in enumerate(self.steps):
            values = tuple(map(get, args))
            ufunc = np.sqrt if index in self.plain_sqrt else UFUNCS.get(op)
            if ufunc is not None and ufunc not in _KEYWORD_OUT:
                # out positional: half the call's overhead of out=
                steps.append((ufunc, (*values, views[target])))
            else:
                kernel = divide_nonnegative if index in self.nonnegative_div else KERNELS[op]
                steps.append((kernel, (views[target], mask, *values)))
        return steps, [get(s) for s in self.outputs]


class _Run:
    """One ``Program.run``: its chunks, lane by lane (a lane: a workspace and a contiguous
    share of the chunks)."""

    def __init__(self, program, inputs, count, chunk, rows, out, on_chunk):
        self.program, self.inputs, self.count, self.chunk = program, inputs, count, chunk
        self.rows, self.out, self.on_chunk = rows, out, on_chunk
        self.columns = min(out.shape[1], len(program.outputs)) if out is not None else 0
        self.uniform_outputs = ()  # (column, float of dtype's rounding), set once per run

    def quiet_chunks(self, space, lane_starts):
        """``chunks`` on a thread of its own, with numpy's errors ignored there."""
        with np.errstate(all="ignore"):
            self.chunks(space, lane_starts)

    def chunks(self, space, lane_starts):
        """Stage each chunk's inputs into contiguous rows, run the bound steps, hand the
        output values on (``on_chunk``) or write them into ``out``."""
        program, inputs, rows, count, chunk = (self.program, self.inputs, self.rows,
                                               self.count, self.chunk)
        staging, uniform_outputs, on_chunk = space.staging, self.uniform_outputs, self.on_chunk
        for start in lane_starts:
            stop = min(start + chunk, count)
            n = stop - start
            steps, values = space.plan(program, n)
            if uniform_outputs:
                values = list(values)
                for column, value in uniform_outputs:
                    values[column] = value
            for name, staged in staging.items():
                source = inputs[name]
                np.copyto(staged[:, :n], source[:, start:stop] if rows
                          else source[start:stop].T, casting="unsafe")
            for function, args in steps:
                function(*args)
            if on_chunk is not None:
                on_chunk(start, stop, values)
                continue
            for column in range(self.columns):
                self.out[start:stop, column] = values[column]


#: numpy 2.4 deprecates a positional out for these two (a later numpy refuses it): they run
#: as their KERNELS, with out= (operations.KERNELS["max"], ["min"]).
_KEYWORD_OUT = (np.maximum, np.minimum)


class _Workspace:
    """A program's buffers for one chunk size and dtype, and its bound plans by chunk
    length (the full chunk and a few last, shorter ones)."""

    PLANS = 4
    #: Elements between rows, on top of the chunk: rows 64 KB apart (16k float32 chunks,
    #: and separately allocated arrays are page-aligned) put every step's operands at the
    #: same address modulo 4 KB, and a step then runs up to 3.5x slower (an add of two rows
    #: into a third, 16k float32: 7.2 us, against 2.1 us with rows 128 bytes further apart)
    PAD = 32

    def __init__(self, program: Program, chunk: int, dtype, widths):
        self.dtype = dtype
        # one block for the buffers and the staged inputs, so every row is PAD apart
        block = np.empty((program.buffers + sum(widths), chunk + self.PAD), dtype)
        self.buffers = block[:program.buffers, :chunk]
        self.staging, row = {}, program.buffers
        for name, width in zip(program.varying, widths):
            self.staging[name], row = block[row:row + width, :chunk], row + width
        self.masks = np.empty(chunk, bool)
        self.uniforms = np.zeros(max(program.uniforms, 1), dtype)
        self.plans: "OrderedDict[int, tuple]" = OrderedDict()

    def plan(self, program: Program, n: int):
        plan = self.plans.get(n)
        if plan is None:
            plan = self.plans[n] = program._bind(n, self.buffers, self.staging, self.masks,
                                                 self.dtype, self.uniforms)
            if len(self.plans) > self.PLANS:
                self.plans.popitem(last=False)
        return plan


#: The most recently used workspaces: (id(program), chunk, dtype, widths, lane) ->
#: (program, workspace). A few, since each holds its program's buffers (buffers x chunk
#: floats); one per lane of a threaded run.
_workspaces: "OrderedDict[tuple, tuple]" = OrderedDict()
_WORKSPACES = 8


_pools: dict = {}


def _pool(lanes: int) -> ThreadPoolExecutor:
    """A pool of ``lanes - 1`` threads (the calling thread is the first lane), kept."""
    pool = _pools.get(lanes)
    if pool is None:
        pool = _pools[lanes] = ThreadPoolExecutor(lanes - 1, thread_name_prefix="sm-program")
    return pool


def _workspace(program: Program, chunk: int, dtype, widths, lane: int = 0) -> _Workspace:
    key = (id(program), chunk, dtype, widths, lane)
    cached = _workspaces.get(key)
    if cached is not None and cached[0] is program:  # the key's id is this program's
        _workspaces.move_to_end(key)
        return cached[1]
    space = _Workspace(program, chunk, dtype, widths)
    _workspaces[key] = (program, space)
    if len(_workspaces) > _WORKSPACES:
        _workspaces.popitem(last=False)
    return space


def _never_negative(value, depth: int = 0) -> bool:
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
        return all(_never_negative(a, depth + 1) for a in args)
    if op in ("sqrt", "abs", "exp", "gt", "lt", "eq"):  # comparisons give 0 or 1
        return True
    if op == "select":
        return all(_never_negative(a, depth + 1) for a in args[1:])
    if op == "max":
        return any(_never_negative(a, depth + 1) for a in args)
    return False


def _recipe_operands(known: Known) -> tuple:
    """The Knowns a Known was computed from."""
    recipe = known.recipe
    return () if recipe[0] == "input" else tuple(a for a in recipe[2] if isinstance(a, Known))


def _operands(node) -> tuple:
    """The Nodes ``node`` reads (a Var reads none: its args name its input)."""
    return () if isinstance(node, Var) else tuple(a for a in node.args if isinstance(a, Node))


def reachable(components) -> list[Node]:
    """The Nodes the components read, each after those it reads (the order of the steps)."""
    return walk([c for c in components if isinstance(c, Node)], _operands)
