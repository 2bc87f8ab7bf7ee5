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
                                   (defined in ``core.kernels``)
    divide_nonnegative             KERNELS' div for a divisor that cannot be negative
    walk(roots, children)          a DAG's nodes, children before parents

Types: ``scalar`` (one float), ``vector`` (xyz) and ``color`` (linear RGB); and
``colorband``, a constant table (Blender's ColorRamp: 1 to 32 stops of position and RGBA)
that only the colour-band operations read.

Blender Internal's ramps (2.79) are operations too, written once here in terms of the
scalar operations (``Components.colorband``, ``Components.ramp_blend``), so folding, the
numpy backend and every backend that lowers through ``Components`` agree by construction:

    colorband(band, interpolation, x)        2.79's do_colorband (texture.c): the RGB
    colorband_alpha(band, interpolation, x)  of the band at x, and its alpha
    ramp_blend(mode, base, fac, color)       2.79's ramp_blend (material.c), 18 modes
    luminance(color)                         IMB_colormanagement_get_luminance: Rec.709
                                             weights, 2.79's default OCIO config
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# the array semantics of each operation (named here too: its callers import them from here)
from .kernels import KERNELS, POW_FRACTIONAL_NEGATIVE_BASE, UFUNCS, divide_nonnegative

__all__ = ["KERNELS", "UFUNCS", "divide_nonnegative"]

SCALAR, VECTOR, COLOR = "scalar", "vector", "color"
TYPES = (SCALAR, VECTOR, COLOR)
#: A constant table, not a value per point: its "components" are the stops, each
#: (position, r, g, b, a), sorted by position (``inputs.Input.validate`` sorts them).
COLORBAND = "colorband"
MAX_COLORBAND_STOPS = 32  # 2.79's MAXCOLORBAND

#: 2.79's ColorRamp interpolations, in the order of the model's choice input (its index is
#: what the operation reads), and the blend modes in MA_RAMP_* order (0 = MA_RAMP_BLEND).
COLORBAND_INTERPOLATIONS = ("ease", "cardinal", "linear", "b_spline", "constant")
RAMP_BLEND_MODES = ("mix", "add", "multiply", "subtract", "screen", "divide", "difference",
                    "darken", "lighten", "overlay", "dodge", "burn", "hue", "saturation",
                    "value", "color", "soft_light", "linear_light")
#: Rec.709 luminance weights: the luma of 2.79's bundled OCIO config, which
#: IMB_colormanagement_get_luminance reads (and Blender's RGB to BW node still uses).
LUMINANCE_WEIGHTS = (0.2126, 0.7152, 0.0722)
#: key_curve_position_weights (key.c): the tension of KEY_CARDINAL, and B-spline's 1/6
#: and 2/3 as 2.79 wrote them (float literals 0.16666666f, 0.66666666f).
CARDINAL_TENSION = 0.71
BSPLINE_SIXTH, BSPLINE_TWO_THIRDS = 0.16666666, 0.66666666
#: rgb_to_hsv's guard against dividing by a zero chroma or value (math_color.c).
HSV_EPSILON = 1e-20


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
    # Composite: defined below in terms of the scalar operations (Components).
    Operation("luminance", 1, False, "RGB to BW: 0.2126 r + 0.7152 g + 0.0722 b"),
    Operation("colorband", 3, False, "ColorRamp Color, computed (not Cycles' 256-entry "
                                     "table): 2.79 do_colorband"),
    Operation("colorband_alpha", 3, False, "ColorRamp Alpha: 2.79 do_colorband"),
    Operation("ramp_blend", 4, False, "Mix Color, blend_type by mode: 2.79 ramp_blend"),
)}

#: The operations that take and give one scalar each argument (no vector form).
SCALAR_OPERATIONS = ("pow", "sqrt", "exp", "log", "gt", "lt", "eq",
                     "floor", "fmod", "acos", "sin", "cos", "tan")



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
            return POW_FRACTIONAL_NEGATIVE_BASE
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
        if op == "luminance":
            (r, g, b), (wr, wg, wb) = args[0], LUMINANCE_WEIGHTS
            return (o("add", o("add", o("mul", wr, r), o("mul", wg, g)), o("mul", wb, b)),)
        if op in ("colorband", "colorband_alpha"):
            stops, (interpolation,), (x,) = args
            rgba = self.colorband(stops, interpolation, x)
            return rgba[:3] if op == "colorband" else rgba[3:]
        if op == "ramp_blend":
            (mode,), base, (fac,), color = args
            return self.ramp_blend(mode, base, fac, color)
        raise KeyError(op)  # pragma: no cover

    # -- 2.79's colour band (texture.c do_colorband, key.c key_curve_position_weights) ----
    def _choose(self, index, branches):
        """The branch ``index`` picks: at once when the index is known (a float, as a bound
        choice is; compared, never converted to int, so a traced parameter records the
        choice among its guards), else a select over every branch, compared with each
        choice's index. An index of no branch takes the last, as the select does."""
        if isinstance(index, float):
            for k in range(len(branches) - 1):
                if index == float(k):
                    return branches[k]()
            return branches[-1]()
        o, chosen = self.op, branches[-1]()
        for k in range(len(branches) - 2, -1, -1):
            branch = branches[k]()
            chosen = tuple(o("select", o("eq", index, float(k)), a, b)
                           for a, b in zip(branch, chosen))
        return chosen

    def colorband(self, stops, interpolation, x) -> tuple:
        """(r, g, b, a) of the band ``stops`` at ``x``. The stops are constants; x and the
        interpolation (an index into COLORBAND_INTERPOLATIONS) may vary."""
        stops = self.stop_values(stops)
        if len(stops) == 1:  # 'tot == 1': the one stop's colour everywhere
            return stops[0][1:]
        branch = {"ease": lambda: self._band_linear(stops, x, ease=True),
                  "linear": lambda: self._band_linear(stops, x, ease=False),
                  "constant": lambda: self._band_constant(stops, x),
                  "cardinal": lambda: self._band_spline(stops, x, cardinal=True),
                  "b_spline": lambda: self._band_spline(stops, x, cardinal=False)}
        return self._choose(interpolation, [branch[k] for k in COLORBAND_INTERPOLATIONS])

    def stop_values(self, stops) -> tuple:
        """The stops as the band's formulas read them: (position, r, g, b, a) floats. A
        subclass may group the channels (``node_plans``: (position, RGB, alpha) constants,
        so a node tree computes the colour with one vector operation, not three): every
        formula below treats the entries after the position alike, channel by channel."""
        return tuple(tuple(float(v) for v in stop) for stop in stops)

    def _by_segment(self, stops, x, segment):
        """segment(a) for a = the index of the first stop whose position is above x (0 to
        len(stops)), as do_colorband's search finds it. Stops at equal positions: x is
        below both or neither, so the second is never 'first above' (as in C)."""
        o, count = self.op, len(stops)
        chosen = segment(count)
        for a in range(count - 1, -1, -1):
            below = o("lt", x, stops[a][0])
            chosen = tuple(o("select", below, p, q) for p, q in zip(segment(a), chosen))
        return chosen

    @staticmethod
    def _neighbours(stops, a):
        """do_colorband's cbd1 (the stop right of x) and cbd2 (left of it); beyond the ends
        a copy of the end stop at position 1 (right) or 0 (left)."""
        count = len(stops)
        if a == count:
            return (1.0, *stops[-1][1:]), stops[-1]
        if a == 0:
            return stops[0], (0.0, *stops[0][1:])
        return stops[a], stops[a - 1]

    def _segment_fac(self, stops, a, x):
        """fac = (x - right.pos) / (left.pos - right.pos): 0 at the right stop, 1 at the
        left; where the two positions are equal, 0 (1 past the last stop, [#26732])."""
        right, left = self._neighbours(stops, a)
        if left[0] == right[0]:
            return 1.0 if a == len(stops) else 0.0
        return self.op("div", self.op("sub", x, right[0]), left[0] - right[0])

    def _band_linear(self, stops, x, ease: bool):
        o = self.op

        def segment(a):
            if a == len(stops):  # past the last stop: mixing its colour with itself
                return stops[-1][1:]
            right, left = self._neighbours(stops, a)
            fac = self._segment_fac(stops, a, x)
            if ease:  # 3 f^2 - 2 f^3, as 2.79 computes it
                square = o("mul", fac, fac)
                fac = o("sub", o("mul", 3.0, square), o("mul", o("mul", 2.0, square), fac))
            rest = o("sub", 1.0, fac)
            return tuple(o("add", o("mul", rest, r), o("mul", fac, l))
                         for r, l in zip(right[1:], left[1:]))

        inside = self._by_segment(stops, x, segment)
        first = o("sub", 1.0, o("gt", x, stops[0][0]))  # x <= the first position
        return tuple(o("select", first, c, v) for c, v in zip(stops[0][1:], inside))

    def _band_constant(self, stops, x):
        return self._by_segment(stops, x, lambda a: self._neighbours(stops, a)[1][1:])

    def _band_spline(self, stops, x, cardinal: bool):
        """B_SPLINE and CARDINAL: four stops weighted by key_curve_position_weights, ordered
        'from right to left: 3 2 1 0' (cbd3 = two left, cbd0 = one right), fac clamped to
        [0, 1] and the result to [0, 1]."""
        o, count = self.op, len(stops)

        def segment(a):
            right, left = self._neighbours(stops, a)
            after = right if a >= count - 1 else stops[a + 1]
            before = left if a < 2 else stops[a - 2]
            fac = self._segment_fac(stops, a, x)
            fac = o("min", o("max", fac, 0.0), 1.0)
            t2 = o("mul", fac, fac)
            t3 = o("mul", t2, fac)
            if cardinal:
                c = CARDINAL_TENSION
                w0 = o("sub", o("add", o("mul", -c, t3), o("mul", 2.0 * c, t2)), o("mul", c, fac))
                w1 = o("add", o("add", o("mul", 2.0 - c, t3), o("mul", c - 3.0, t2)), 1.0)
                w2 = o("add", o("add", o("mul", c - 2.0, t3), o("mul", 3.0 - 2.0 * c, t2)),
                       o("mul", c, fac))
                w3 = o("sub", o("mul", c, t3), o("mul", c, t2))
            else:
                sixth, two_thirds = BSPLINE_SIXTH, BSPLINE_TWO_THIRDS
                w0 = o("add", o("sub", o("add", o("mul", -sixth, t3), o("mul", 0.5, t2)),
                                o("mul", 0.5, fac)), sixth)
                w1 = o("add", o("sub", o("mul", 0.5, t3), t2), two_thirds)
                w2 = o("add", o("add", o("add", o("mul", -0.5, t3), o("mul", 0.5, t2)),
                                o("mul", 0.5, fac)), sixth)
                w3 = o("mul", sixth, t3)
            return tuple(
                o("min", o("max", o("add", o("add", o("add", o("mul", w3, p3), o("mul", w2, p2)),
                                                 o("mul", w1, p1)), o("mul", w0, p0)), 0.0), 1.0)
                for p3, p2, p1, p0 in zip(before[1:], left[1:], right[1:], after[1:]))

        return self._by_segment(stops, x, segment)

    # -- 2.79's ramp_blend (material.c) with rgb_to_hsv / hsv_to_rgb (math_color.c) -----
    def ramp_blend(self, mode, base, fac, color) -> tuple:
        """ramp_blend(mode, r_col = base, fac, col = color): the colour the mode makes; fac
        0 leaves base unchanged. mode: an index into RAMP_BLEND_MODES."""
        return self._choose(mode, [lambda name=name: _BLENDS[name](self, base, fac, color)
                                   for name in RAMP_BLEND_MODES])

    def rgb_to_hsv(self, r, g, b) -> tuple:
        """2.79's branch-light rgb_to_hsv: sort by swapping, hue from the offset k, with
        1e-20 guarding the divisions (so grey gives hue and saturation 0)."""
        o = self.op
        first = o("lt", g, b)  # if (g < b) swap(g, b), k = -1
        g, b = o("select", first, b, g), o("select", first, g, b)
        k = o("select", first, -1.0, 0.0)
        second = o("lt", r, g)  # if (r < g) swap(r, g), k = -2/6 - k, min_gb = min(g, b)
        r, g = o("select", second, g, r), o("select", second, r, g)
        k = o("select", second, o("sub", -2.0 / 6.0, k), k)
        smallest = o("select", second, o("min", g, b), b)
        chroma = o("sub", r, smallest)
        hue = o("abs", o("add", k, o("div", o("sub", g, b),
                                     o("add", o("mul", 6.0, chroma), HSV_EPSILON))))
        return hue, o("div", chroma, o("add", r, HSV_EPSILON)), r

    def hsv_to_rgb(self, h, s, v) -> tuple:
        o = self.op
        six = o("mul", h, 6.0)
        channels = (o("sub", o("abs", o("sub", six, 3.0)), 1.0),
                    o("sub", 2.0, o("abs", o("sub", six, 2.0))),
                    o("sub", 2.0, o("abs", o("sub", six, 4.0))))
        return tuple(o("mul", o("add", o("mul", o("sub", o("min", o("max", n, 0.0), 1.0), 1.0), s),
                                1.0), v) for n in channels)


def _mix(o, rest, fac, a, b):
    """facm * a + fac * b, in ramp_blend's order."""
    return o("add", o("mul", rest, a), o("mul", fac, b))


def _per_channel(formula):
    """A blend mode that treats each channel alone: formula(o, rest, fac, r, c) -> r'."""
    def blend(self, base, fac, color):
        o = self.op
        rest = o("sub", 1.0, fac)
        return tuple(formula(o, rest, fac, r, c) for r, c in zip(base, color))
    return blend


def _overlay(o, rest, fac, r, c):
    dark = o("mul", r, o("add", rest, o("mul", o("mul", 2.0, fac), c)))
    light = o("sub", 1.0, o("mul", o("add", rest, o("mul", o("mul", 2.0, fac), o("sub", 1.0, c))),
                            o("sub", 1.0, r)))
    return o("select", o("lt", r, 0.5), dark, light)


def _dodge(o, rest, fac, r, c):
    """r unchanged where it is 0; 1 where 1 - fac c <= 0; else min(r / (1 - fac c), 1)."""
    tmp = o("sub", 1.0, o("mul", fac, c))
    quotient = o("div", r, tmp)
    lit = o("select", o("gt", tmp, 0.0), o("select", o("gt", quotient, 1.0), 1.0, quotient), 1.0)
    return o("select", o("eq", r, 0.0), r, lit)


def _burn(o, rest, fac, r, c):
    """0 where facm + fac c <= 0; else 1 - (1 - r) / that, clamped to [0, 1]."""
    tmp = o("add", rest, o("mul", fac, c))
    burnt = o("sub", 1.0, o("div", o("sub", 1.0, r), tmp))
    clamped = o("select", o("lt", burnt, 0.0), 0.0, o("select", o("gt", burnt, 1.0), 1.0, burnt))
    return o("select", o("gt", tmp, 0.0), clamped, 0.0)


def _soft_light(o, rest, fac, r, c):
    screen = o("sub", 1.0, o("mul", o("sub", 1.0, c), o("sub", 1.0, r)))
    return _mix(o, rest, fac, r, o("add", o("mul", o("mul", o("sub", 1.0, r), c), r),
                                   o("mul", r, screen)))


def _linear_light(o, rest, fac, r, c):
    above = o("add", r, o("mul", fac, o("mul", 2.0, o("sub", c, 0.5))))
    below = o("add", r, o("mul", fac, o("sub", o("mul", 2.0, c), 1.0)))
    return o("select", o("gt", c, 0.5), above, below)


def _hsv_blend(kind):
    """HUE, SATURATION, VALUE, COLOR: through rgb_to_hsv / hsv_to_rgb. HUE and COLOR mix
    the converted colour in by fac and leave base unchanged where the band's colour is
    grey (its saturation 0); SATURATION sets the mixed saturation directly and leaves base
    unchanged where base is grey; VALUE sets the mixed value."""
    def blend(self, base, fac, color):
        o = self.op
        rest = o("sub", 1.0, fac)
        base_h, base_s, base_v = self.rgb_to_hsv(*base)
        color_h, color_s, color_v = self.rgb_to_hsv(*color)
        if kind in ("hue", "color"):
            saturation = base_s if kind == "hue" else color_s
            converted = self.hsv_to_rgb(color_h, saturation, base_v)
            mixed = tuple(_mix(o, rest, fac, r, t) for r, t in zip(base, converted))
            grey = o("eq", color_s, 0.0)
            return tuple(o("select", grey, r, m) for r, m in zip(base, mixed))
        if kind == "saturation":
            converted = self.hsv_to_rgb(base_h, _mix(o, rest, fac, base_s, color_s), base_v)
            grey = o("eq", base_s, 0.0)
            return tuple(o("select", grey, r, t) for r, t in zip(base, converted))
        return self.hsv_to_rgb(base_h, base_s, _mix(o, rest, fac, base_v, color_v))
    return blend


#: Each of 2.79's blend modes: blend(components, base, fac, color) -> the new colour.
_BLENDS = {
    "mix": _per_channel(lambda o, rest, fac, r, c: _mix(o, rest, fac, r, c)),
    "add": _per_channel(lambda o, rest, fac, r, c: o("add", r, o("mul", fac, c))),
    "multiply": _per_channel(
        lambda o, rest, fac, r, c: o("mul", r, o("add", rest, o("mul", fac, c)))),
    "subtract": _per_channel(lambda o, rest, fac, r, c: o("sub", r, o("mul", fac, c))),
    "screen": _per_channel(lambda o, rest, fac, r, c: o("sub", 1.0, o("mul", o("add", rest, o(
        "mul", fac, o("sub", 1.0, c))), o("sub", 1.0, r)))),
    # r unchanged where the band's channel is 0 (2.79 skips the division)
    "divide": _per_channel(lambda o, rest, fac, r, c: o("select", o("eq", c, 0.0), r, _mix(
        o, rest, fac, r, o("div", r, c)))),
    "difference": _per_channel(
        lambda o, rest, fac, r, c: _mix(o, rest, fac, r, o("abs", o("sub", r, c)))),
    "darken": _per_channel(lambda o, rest, fac, r, c: o("add", o("mul", o("min", r, c), fac),
                                                         o("mul", r, rest))),
    # max(fac c, r): not a mix, fac scales the band's colour only
    "lighten": _per_channel(lambda o, rest, fac, r, c: o("select", o("gt", o("mul", fac, c), r),
                                                          o("mul", fac, c), r)),
    "overlay": _per_channel(_overlay),
    "dodge": _per_channel(_dodge),
    "burn": _per_channel(_burn),
    "hue": _hsv_blend("hue"),
    "saturation": _hsv_blend("saturation"),
    "value": _hsv_blend("value"),
    "color": _hsv_blend("color"),
    "soft_light": _per_channel(_soft_light),
    "linear_light": _per_channel(_linear_light),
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
