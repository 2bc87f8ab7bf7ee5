"""A compiled program's run-time values as generated Python: its uniforms computed from
the inputs (as folding computes constants) and the check of its guards (``Program.admits``).
"""

from __future__ import annotations

import math

import numpy as np

from .operations import scalar_value_quiet

#: Operations written inline, as Python float arithmetic: each gives what
#: ``operations.scalar_value_quiet`` gives, bit for bit (IEEE double either way; Python's
#: float +, -, *, / never raise for a non-zero divisor and overflow to inf quietly). The
#: others (max, min, exp, pow, ...) call ``scalar_value_quiet`` itself.
INLINE = {
    "add": "({0} + {1})",
    "sub": "({0} - {1})",
    "mul": "({0} * {1})",
    "div": "({0} / {1} if {1} != 0 else 0.0)",
    "neg": "(-{0})",
    "abs": "abs({0})",
    "sqrt": "(_sqrt({0}) if {0} > 0 else 0.0)",
    "log": "(_log({0}) if {0} > 0 else 0.0)",
    "gt": "(1.0 if {0} > {1} else 0.0)",
    "lt": "(1.0 if {0} < {1} else 0.0)",
    "eq": "(1.0 if {0} == {1} else 0.0)",
    "select": "({1} if {0} != 0 else {2})",
}

#: Python's comparison for each guard's op (``program.Trace.compare``).
COMPARISON_SYMBOLS = {"eq": "==", "ne": "!=", "lt": "<", "le": "<=", "gt": ">", "ge": ">="}


def equal_to_first(values) -> tuple:
    """For each value, the index of the first one equal to it (itself for a NaN)."""
    return tuple(next(j for j in range(i + 1) if j == i or values[j] == values[i])
                 for i in range(len(values)))


def _missing(name: str):
    raise KeyError(f"no value given for the uniform input '{name}'")


def generate(program) -> tuple:
    """(values, admits) for ``program`` (a ``program.Program``): ``values(uniforms)`` its
    ``uniforms`` values as a list of floats (float64) from ``uniforms`` (name -> a float or
    a tuple of components; KeyError naming a missing one), ``admits(values)`` whether they
    pass its guards and keep its traced colours' equal components equal."""
    constants: list = []

    def operand(slot) -> str:
        if isinstance(slot, tuple):
            return f"v{slot[1]}"
        constants.append(float(slot))
        return f"k[{len(constants) - 1}]"

    # in the order of the inputs, so the first missing one is the one named
    names = list(dict.fromkeys(name for _, name, _ in program.uniform_inputs))
    lines = ["def values(u):"]
    for i, name in enumerate(names):
        lines.append(f"    x{i} = u[{name!r}] if u is not None and {name!r} in u "
                     f"else _missing({name!r})")
    index_of = {name: i for i, name in enumerate(names)}
    for index, name, component in program.uniform_inputs:
        x = f"x{index_of[name]}"
        lines.append(f"    v{index} = float({x}[{component}] if hasattr({x}, '__getitem__') "
                     f"else {x})")
    for op, args, index in program.uniform_steps:
        operands = [operand(a) for a in args]
        if op in INLINE:
            lines.append(f"    v{index} = {INLINE[op].format(*operands)}")
        else:
            lines.append(f"    v{index} = _quiet({op!r}, {', '.join(operands)})")
    quiet = any(op not in INLINE for op, _, _ in program.uniform_steps)
    if quiet:  # numpy's errors ignored once, not per step (it costs more than a step)
        body = ["    with _errstate(all='ignore'):"] + ["    " + line for line in lines[1:]]
        lines = lines[:1] + body
    lines.append("    return [" + ", ".join(f"v{i}" for i in range(program.uniforms)) + "]")
    lines.append("def admits(v):")
    tests = []
    for slots, equal in zip(program.traced_slots, program.traced_equal):
        # equal_to_first of these components gives ``equal``: each is unequal to every
        # one before its first equal, and equal to that one
        for p, first in enumerate(equal):
            tests += [f"not (v[{slots[q]}] == v[{slots[p]}])" for q in range(first)]
            if first != p:
                tests.append(f"(v[{slots[first]}] == v[{slots[p]}])")
    for op, a, b, outcome in program.guards:
        x = f"v[{a[1]}]" if isinstance(a, tuple) else operand(a)
        y = f"v[{b[1]}]" if isinstance(b, tuple) else operand(b)
        test = f"{x} {COMPARISON_SYMBOLS[op]} {y}"
        tests.append(f"({test})" if outcome else f"not ({test})")
    lines.append("    return " + (" and ".join(tests) if tests else "True"))
    scope = {"k": tuple(constants), "_quiet": scalar_value_quiet, "_sqrt": math.sqrt,
             "_log": math.log, "_errstate": np.errstate, "_missing": _missing}
    exec(compile("\n".join(lines), "<program uniforms>", "exec"), scope)  # noqa: S102
    return scope["values"], scope["admits"]
