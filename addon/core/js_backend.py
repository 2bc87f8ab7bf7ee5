"""The JavaScript backend: typed IR -> the numpy backend's scalar lowering -> JavaScript.

The IR is lowered by ``program.Lowering``, the numpy backend's own (so vectors, dot,
normalize, reflect, cross, folding and sharing are defined once), with *every* input
varying: the model's parameters too, since the explorer's sliders change them. Each
interned scalar node of that lowering becomes one ``const`` statement, from the table
``JS_OPERATIONS`` whose entries have the numpy backend's edge semantics (``operations.KERNELS``):

    div        x / 0 = 0 (so normalize(0) = 0: 1 / sqrt(0) = 0)
    sqrt, log  of x <= 0 = 0 (NaN stays NaN, as numpy's maximum and log give)
    pow        negative base with a fractional exponent = 0; 1^y = 1 and (-1)^inf = 1 as
               C's pow (Math.pow gives NaN there)
    select     cond != 0 ? a : b, both sides computed
    gt, lt, eq 1 or 0

An operation missing from the table raises :class:`JsBackendError` when the code is
emitted, never a silent NaN in the page. Adding an operation is one line of the table.

Nodes that read parameters only (no direction) are emitted into ``prepare(q)``, run once
per parameter change; the rest into ``shade(u, d, out)``, run per direction.
"""

from __future__ import annotations

import math

from . import ir
from .program import Lowering, Node, Var, reachable

#: Scalar operation -> JavaScript expression; {0}, {1}, {2} are the operands (names or
#: literals, never expressions, so each is evaluated once).
JS_OPERATIONS = {
    "add": "{0} + {1}",
    "sub": "{0} - {1}",
    "mul": "{0} * {1}",
    "div": "({1} === 0 ? 0 : {0} / {1})",
    "neg": "-{0}",
    "max": "Math.max({0}, {1})",
    "min": "Math.min({0}, {1})",
    "abs": "Math.abs({0})",
    "sqrt": "Math.sqrt(Math.max({0}, 0))",
    "exp": "Math.exp({0})",
    "log": "({0} <= 0 ? 0 : Math.log({0}))",
    "pow": "pow({0}, {1})",
    "gt": "({0} > {1} ? 1 : 0)",
    "lt": "({0} < {1} ? 1 : 0)",
    "eq": "({0} === {1} ? 1 : 0)",
    "select": "({0} !== 0 ? {1} : {2})",
    # Blender's Math FLOOR, MODULO (fmod, fmod(a, 0) = 0), ARCCOSINE (clamped to [-1, 1]),
    # SINE, COSINE, TANGENT (radians), as the numpy backend runs them.
    "floor": "Math.floor({0})",
    "fmod": "({1} === 0 ? 0 : {0} % {1})",
    "acos": "Math.acos(Math.min(Math.max({0}, -1), 1))",
    "sin": "Math.sin({0})",
    "cos": "Math.cos({0})",
    "tan": "Math.tan({0})",
}

#: Helpers the emitted code calls, defined once in the page.
JS_RUNTIME = """
function pow(a, b) {
  if (a < 0 && b !== Math.floor(b)) { return 0; }  // Blender's safe_powf (NaN b too)
  if (a === 1 || (a === -1 && (b === Infinity || b === -Infinity))) { return 1; }  // C's pow
  return Math.pow(a, b);
}
"""


class JsBackendError(ValueError):
    """An operation the JavaScript backend cannot emit."""


def literal(value: float) -> str:
    """A float as JavaScript source that parses to the same double."""
    if math.isnan(value):
        return "NaN"
    if math.isinf(value):
        return "Infinity" if value > 0 else "(-Infinity)"
    text = repr(float(value))
    return f"({text})" if text.startswith("-") else text


def input_layout(inputs: dict[str, str]) -> list[tuple[str, int]]:
    """(name, component) of each scalar an input dict {name: IR type} becomes, in order."""
    return [(name, c) for name, type_ in inputs.items()
            for c in range(1 if type_ == ir.SCALAR else 3)]


def emit(outputs, parameters: dict[str, str], directions: dict[str, str]) -> dict:
    """JavaScript for typed-IR ``outputs`` (a list of Exprs).

    parameters, directions: {input name: IR type}. Parameters are packed, in the order of
    ``input_layout(parameters)``, into the array ``q`` given to ``prepare``; directions,
    likewise, into ``d`` given to ``shade``.

    Returns {'prepare': source of ``function (q) -> u``, 'shade': source of ``function (u,
    d, out)`` writing the outputs' components to out[0..], 'statements': how many nodes
    were emitted}. Raises JsBackendError for an operation JS_OPERATIONS lacks.
    """
    varying = {name: 1 if t == ir.SCALAR else 3 for name, t in {**parameters,
                                                                  **directions}.items()}
    lowering = Lowering(varying=varying)
    components = [c for expr in outputs for c in lowering.lower(expr)]
    nodes = reachable(components)
    slot = {key: k for k, key in enumerate(input_layout(parameters))}
    direction_slot = {key: k for k, key in enumerate(input_layout(directions))}

    uniform: dict[int, bool] = {}  # node id -> reads parameters only
    names: dict[int, str] = {}
    prepare, shade = [], []
    exported: dict[str, int] = {}  # uniform names shade reads -> index in u

    def operand(value, in_shade: bool) -> str:
        if isinstance(value, float):
            return literal(value)
        name = names[id(value)]
        if in_shade and uniform[id(value)]:
            return f"u[{exported.setdefault(name, len(exported))}]"
        return name

    for index, node in enumerate(nodes):
        name = names[id(node)] = f"t{index}"
        if isinstance(node, Var):
            key = tuple(node.args)
            if key in slot:
                uniform[id(node)] = True
                prepare.append(f"const {name} = q[{slot[key]}];")
            else:
                uniform[id(node)] = False
                shade.append(f"const {name} = d[{direction_slot[key]}];")
            continue
        template = JS_OPERATIONS.get(node.op)
        if template is None:
            raise JsBackendError(f"the JavaScript backend has no operation '{node.op}' "
                                 f"(it has: {', '.join(JS_OPERATIONS)}): add it to "
                                 "js_backend.JS_OPERATIONS")
        uniform[id(node)] = all(uniform.get(id(a), True) for a in node.args
                                if isinstance(a, Node))
        target = prepare if uniform[id(node)] else shade
        args = [operand(a, not uniform[id(node)]) for a in node.args]
        target.append(f"const {name} = {template.format(*args)};")
    writes = [f"out[{k}] = {operand(c, True)};" for k, c in enumerate(components)]
    prepare_source = ("function (q) {\n  " + "\n  ".join(prepare)
                      + f"\n  return [{', '.join(exported)}];\n}}")
    shade_source = ("function (u, d, out) {\n  " + "\n  ".join(shade + writes) + "\n}")
    return {"prepare": prepare_source, "shade": shade_source,
            "statements": len(nodes)}
