"""Traced constants: a model's parameters as floats that record how lowering used them,
so a compiled program knows which of their values its shape assumed (its guards).
"""

from __future__ import annotations

import operator

from .operations import scalar_value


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
