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

A colour band (``colorband``) among the parameters is a run-time table, not constants: the
explorer's band editor changes it. Its lookup is then one call of the runtime's
``colorband(band, interpolation, x)``, ``operations.Components.colorband`` (2.79's
do_colorband) restated step by step in JavaScript (``JS_COLORBAND``); everything around it
(the blend modes, the interpolation's choice) is lowered as above. A band bound as a
constant is lowered as the numpy backend lowers it.
"""

from __future__ import annotations

import math

from . import ir, operations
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

#: operations.Components.colorband in JavaScript, for a band known only at run time: band
#: is [[position, r, g, b, a], ...] sorted by position (1 to 32 stops), interpolation an
#: index into operations.COLORBAND_INTERPOLATIONS (any other value: the last, as the
#: lowering's select chain gives), x the place to read; returns [r, g, b, a]. Each step in
#: the order of the Python (fac as a product with the reciprocal, as the lowering makes a
#: division by a constant), so the page equals the numpy pass to the last bits.
JS_COLORBAND = """
function colorband(band, interpolation, x) {
  var n = band.length;
  if (n === 1) { return band[0].slice(1, 5); }
  var a = 0;  // the first stop whose position is above x (n: none)
  while (a < n && !(x < band[a][0])) { a++; }
  var right = a === n ? [1].concat(band[n - 1].slice(1)) : band[a];
  var left = a === n ? band[n - 1] : (a === 0 ? [0].concat(band[0].slice(1)) : band[a - 1]);
  function fac() {
    if (left[0] === right[0]) { return a === n ? 1 : 0; }
    var span = left[0] - right[0];
    return (x - right[0]) * (1 / span);
  }
  var kind = interpolation === %(ease)s ? "ease" : interpolation === %(cardinal)s ? "cardinal"
    : interpolation === %(linear)s ? "linear" : interpolation === %(b_spline)s ? "b_spline" : "constant";
  var out = [0, 0, 0, 0], c;
  if (kind === "constant") { return left.slice(1, 5); }
  if (kind === "linear" || kind === "ease") {
    if (!(x > band[0][0])) { return band[0].slice(1, 5); }
    if (a === n) { return band[n - 1].slice(1, 5); }
    var f = fac();
    if (kind === "ease") { var square = f * f; f = 3 * square - 2 * square * f; }
    var rest = 1 - f;
    for (c = 1; c < 5; c++) { out[c - 1] = rest * right[c] + f * left[c]; }
    return out;
  }
  var after = a >= n - 1 ? right : band[a + 1], before = a < 2 ? left : band[a - 2];
  var t = Math.min(Math.max(fac(), 0), 1), t2 = t * t, t3 = t2 * t, w0, w1, w2, w3;
  if (kind === "cardinal") {
    var k = %(tension)s;
    w0 = -k * t3 + 2 * k * t2 - k * t;
    w1 = (2 - k) * t3 + (k - 3) * t2 + 1;
    w2 = (k - 2) * t3 + (3 - 2 * k) * t2 + k * t;
    w3 = k * t3 - k * t2;
  } else {
    var sixth = %(sixth)s;
    w0 = -sixth * t3 + 0.5 * t2 - 0.5 * t + sixth;
    w1 = 0.5 * t3 - t2 + %(two_thirds)s;
    w2 = -0.5 * t3 + 0.5 * t2 + 0.5 * t + sixth;
    w3 = sixth * t3;
  }
  for (c = 1; c < 5; c++) {
    var v = w3 * before[c] + w2 * left[c] + w1 * right[c] + w0 * after[c];
    out[c - 1] = Math.min(Math.max(v, 0), 1);
  }
  return out;
}
""" % {**{kind: float(k) for k, kind in enumerate(operations.COLORBAND_INTERPOLATIONS)},
       "tension": repr(operations.CARDINAL_TENSION), "sixth": repr(operations.BSPLINE_SIXTH),
       "two_thirds": repr(operations.BSPLINE_TWO_THIRDS)}

#: The nodes a run-time band's lookup becomes: the call, and one channel of its result.
JS_BAND_OPERATIONS = {"colorband": "colorband({0}, {1}, {2})", "band_channel": "{0}[{1}]"}


#: Helpers the emitted code calls, defined once in the page.
JS_RUNTIME = """
function pow(a, b) {
  if (a < 0 && b !== Math.floor(b)) { return 0; }  // Blender's safe_powf (NaN b too)
  if (a === 1 || (a === -1 && (b === Infinity || b === -Infinity))) { return 1; }  // C's pow
  return Math.pow(a, b);
}
""" + JS_COLORBAND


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


def _width(type_: str) -> int:
    """How many slots an input of this IR type takes: a band is one (its table)."""
    return 1 if type_ in (ir.SCALAR, ir.COLORBAND) else 3


def input_layout(inputs: dict[str, str]) -> list[tuple[str, int]]:
    """(name, component) of each slot an input dict {name: IR type} becomes, in order: one
    per scalar, three per vector or color, one per colour band (the whole table)."""
    return [(name, c) for name, type_ in inputs.items() for c in range(_width(type_))]


class _RunTimeBands(Lowering):
    """The numpy backend's lowering, but a colour band that is an input (a :class:`Var`,
    not a table of constants) is looked up by one ``colorband`` node, read per channel."""

    def apply(self, op: str, args) -> tuple:
        if op in ("colorband", "colorband_alpha") and isinstance(args[0][0], Var):
            (band,), (interpolation,), (x,) = args
            lookup = self.op("colorband", band, interpolation, x)
            channels = (0, 1, 2) if op == "colorband" else (3,)
            return tuple(self.op("band_channel", lookup, float(k)) for k in channels)
        return super().apply(op, args)


def emit(outputs, parameters: dict[str, str], directions: dict[str, str]) -> dict:
    """JavaScript for typed-IR ``outputs`` (a list of Exprs).

    parameters, directions: {input name: IR type}. Parameters are packed, in the order of
    ``input_layout(parameters)``, into the array ``q`` given to ``prepare`` (a colour band
    as one entry: its stops, each [position, r, g, b, a], sorted); directions, likewise,
    into ``d`` given to ``shade``.

    Returns {'prepare': source of ``function (q) -> u``, 'shade': source of ``function (u,
    d, out)`` writing the outputs' components to out[0..], 'statements': how many nodes
    were emitted}. Raises JsBackendError for an operation JS_OPERATIONS lacks.
    """
    varying = {name: _width(t) for name, t in {**parameters, **directions}.items()}
    lowering = _RunTimeBands(varying=varying)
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
        template = JS_OPERATIONS.get(node.op, JS_BAND_OPERATIONS.get(node.op))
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
