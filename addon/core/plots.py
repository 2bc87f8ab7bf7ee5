"""Plots as (h, w, 3) uint8 images (numpy only), drawn with ``core.drawing``.

    polar_plot_image / polar_svg               the lobes (core.lobes) as an upper half-disk
                                               polar plot: pixels, or inline SVG
    pareto_front(points)                       the points no other beats on time and error
    error_time_plot(series)                    error against time, one curve per frequency,
                                               the Pareto front marked
    curve_plot(series)                         linear curves, e.g. albedo against incidence
"""

from __future__ import annotations

import html
import math

import numpy as np

from .drawing import blank, draw_marker, draw_polyline, draw_text, text_width
from .report import FREQUENCY_LABELS

#: Distinct colours (8-bit sRGB) for curves, one per model or frequency, in order.
PALETTE = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
           (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))


# --------------------------------------------------------------------------- the polar plot

#: The polar plot's grid, shared by both drawings: half circles at these fractions of the
#: peak, and spokes at these angles from the normal (degrees).
POLAR_RINGS = (0.25, 0.5, 0.75, 1.0)
POLAR_SPOKES = (-90, -60, -30, 0, 30, 60, 90)


def _lobe_scale(curves) -> float:
    peak = max((float(np.max(v)) for _, v in curves.values() if len(v)), default=0.0)
    return peak if peak > 0 and math.isfinite(peak) else 1.0



def _polar_point(cx, cy, length, degrees):
    """The pixel (x, y down) at ``length`` from the centre (cx, cy), ``degrees`` from the
    normal (positive towards +X): a spoke's end, or a point of the incoming light."""
    t = math.radians(degrees)
    return cx + length * math.sin(t), cy - length * math.cos(t)


def _polar_lobes(curves, cx, cy, radius):
    """(scale, [(label, colour, xs, ys)]): each lobe in pixels, on the common scale (the
    largest value of all, at ``radius``)."""
    scale = _lobe_scale(curves)
    lobes = []
    for k, (label, (angles, values)) in enumerate(curves.items()):
        r = np.clip(np.asarray(values) / scale, 0, 1.05) * radius
        a = np.radians(angles)
        lobes.append((label, PALETTE[k % len(PALETTE)], cx + r * np.sin(a), cy - r * np.cos(a)))
    return scale, lobes


def polar_plot_image(curves, incidence_degrees: float, size: int = 300,
                     background=(24, 26, 30)) -> np.ndarray:
    """(h, w, 3) uint8: the lobes as an upper half-disk polar plot with a common scale, the
    incoming direction dashed, and a legend."""
    legend_h = 12 * len(curves) + 6
    h = size // 2 + 40 + legend_h
    canvas = blank(h, size, background)
    cx, cy, radius = size / 2, size // 2 + 22, size / 2 - 12
    grid = (70, 74, 82)
    for frac in POLAR_RINGS:
        t = np.linspace(-math.pi / 2, math.pi / 2, 90)
        draw_polyline(canvas, cx + frac * radius * np.sin(t), cy - frac * radius * np.cos(t),
                      grid, 1)
    for deg in POLAR_SPOKES:
        x, y = _polar_point(cx, cy, radius, deg)
        draw_polyline(canvas, [cx, x], [cy, y], grid, 1)
    for k in range(0, 10, 2):  # the incoming light, dashed, from the -X side
        (x0, y0), (x1, y1) = (_polar_point(cx, cy, f * radius, -incidence_degrees)
                              for f in (k / 10, (k + 1) / 10))
        draw_polyline(canvas, [x0, x1], [y0, y1], (250, 220, 90), 2)
    scale, lobes = _polar_lobes(curves, cx, cy, radius)
    for _, color, xs, ys in lobes:
        draw_polyline(canvas, xs, ys, color, 2)
    draw_text(canvas, 6, 6, f"LOBES AT {incidence_degrees:g} DEG INCIDENCE", (230, 230, 230))
    draw_text(canvas, 6, cy + 6, f"RADIUS = RADIANCE / IRRADIANCE, PEAK {scale:.3g}", (160, 160, 160))
    for k, (label, color, _, _) in enumerate(lobes):
        y = cy + 22 + 12 * k
        canvas[y + 2:y + 5, 6:18] = color
        draw_text(canvas, 24, y, label, (220, 220, 220))
    return canvas


def _hex(color) -> str:
    return "#%02x%02x%02x" % tuple(color)



def polar_svg(curves, incidence_degrees: float, size: int = 360) -> str:
    """The polar plot as inline SVG (same content as polar_plot_image)."""
    cx, cy, radius = size / 2, size / 2 + 10, size / 2 - 20
    scale, lobes = _polar_lobes(curves, cx, cy, radius)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}" '
             f'height="{int(size / 2 + 40 + 18 * len(curves))}" class="polar">',
             f'<rect width="100%" height="100%" fill="#181a1e"/>']
    for frac in POLAR_RINGS:
        r = frac * radius
        parts.append(f'<path d="M {cx - r:.1f} {cy:.1f} A {r:.1f} {r:.1f} 0 0 1 {cx + r:.1f} '
                     f'{cy:.1f}" fill="none" stroke="#464a52"/>')
    for deg in POLAR_SPOKES:
        x, y = _polar_point(cx, cy, radius, deg)
        parts.append(f'<line x1="{cx:.1f}" y1="{cy:.1f}" x2="{x:.1f}" y2="{y:.1f}" '
                     f'stroke="#464a52"/>')
    x, y = _polar_point(cx, cy, radius, -incidence_degrees)
    parts.append(f'<line x1="{cx:.1f}" y1="{cy:.1f}" x2="{x:.1f}" y2="{y:.1f}" '
                 f'stroke="#fadc5a" stroke-width="2" stroke-dasharray="6 6"/>')
    for k, (label, color, xs, ys) in enumerate(lobes):
        points = " ".join(f"{x:.1f},{y:.1f}" for x, y in zip(xs, ys))
        color = _hex(color)
        parts.append(f'<polyline points="{points}" fill="none" stroke="{color}" '
                     f'stroke-width="2"><title>{html.escape(label)}</title></polyline>')
        parts.append(f'<rect x="10" y="{cy + 16 + 18 * k:.0f}" width="14" height="4" '
                     f'fill="{color}"/><text x="30" y="{cy + 22 + 18 * k:.0f}" fill="#ddd" '
                     f'font-size="12" font-family="sans-serif">{html.escape(label)}</text>')
    parts.append(f'<text x="8" y="16" fill="#eee" font-size="12" font-family="sans-serif">'
                 f'Lobes at {incidence_degrees:g}&#176; incidence (peak {scale:.3g})</text>')
    parts.append("</svg>")
    return "\n".join(parts)



# --------------------------------------------------------------------------- time vs error

def pareto_front(points) -> list:
    """Indices of the points (time, error) no other point beats on both, by time."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], math.inf
    for i in order:
        e = points[i][1]
        if math.isfinite(e) and e < best:
            front.append(i)
            best = e
    return front


def _log_ticks(lo, hi):
    """Decades, and 2 and 5 times them when the range spans less than two decades."""
    decades = range(math.floor(math.log10(lo)), math.ceil(math.log10(hi)) + 1)
    steps = (1, 2, 5) if math.log10(hi / lo) < 2 else (1,)
    return [m * 10.0 ** k for k in decades for m in steps]


def error_time_plot(series: dict, title: str = "", width: int = 560, height: int = 380,
                    floor: float = 1e-7) -> np.ndarray:
    """(h, w, 3) uint8: error (y, log) against time (x, log), one curve per series label
    ({label: [(seconds, error, note), ...]} in the order drawn, e.g. tessellation levels),
    the Pareto front over all points as a dashed grey line with rings."""
    canvas = np.full((height, width, 3), 255, np.uint8)
    left, right, top, bottom = 62, width - 12, 26, height - 64
    points = [(t, max(e, floor), label, note) for label, rows in series.items()
              for t, e, note in rows if t > 0 and math.isfinite(e)]
    draw_text(canvas, left, 8, title, (20, 20, 20))
    if not points:
        return canvas
    ts = [p[0] for p in points]
    es = [p[1] for p in points]
    x_lo, x_hi = min(ts) / 1.5, max(ts) * 1.5
    y_lo, y_hi = min(es) / 2, max(es) * 2

    def px(t):
        return left + (math.log10(t) - math.log10(x_lo)) / (math.log10(x_hi) - math.log10(x_lo)) \
            * (right - left)

    def py(e):
        return bottom - (math.log10(e) - math.log10(y_lo)) / (math.log10(y_hi) - math.log10(y_lo)) \
            * (bottom - top)

    axis = (60, 60, 60)
    for tick in _log_ticks(x_lo, x_hi):
        if x_lo <= tick <= x_hi:
            x = px(tick)
            draw_polyline(canvas, [x, x], [top, bottom], (225, 225, 225), 1)
            label = f"{tick * 1e3:g} MS"
            draw_text(canvas, int(x - text_width(label) / 2), bottom + 6, label, axis)
    for tick in _log_ticks(y_lo, y_hi):
        if y_lo <= tick <= y_hi:
            y = py(tick)
            draw_polyline(canvas, [left, right], [y, y], (225, 225, 225), 1)
            label = f"{tick:.0e}".upper().replace("E-0", "E-").replace("E+0", "E")
            draw_text(canvas, left - 6 - text_width(label), int(y - 3), label, axis)
    draw_polyline(canvas, [left, right, right, left, left], [top, top, bottom, bottom, top], axis, 1)
    draw_text(canvas, (left + right) // 2 - 40, bottom + 20, "TIME (LOG)", axis)
    draw_text(canvas, 4, top - 14 if not title else top - 2, "RMSE (LOG)", axis)
    for k, (label, rows) in enumerate(series.items()):
        color = PALETTE[k % len(PALETTE)]
        good = [(t, max(e, floor)) for t, e, _ in rows if t > 0 and math.isfinite(e)]
        draw_polyline(canvas, [px(t) for t, _ in good], [py(e) for _, e in good], color, 2)
        for t, e in good:
            draw_marker(canvas, px(t), py(e), color, 3)
        x = left + 8 + 130 * k
        canvas[bottom + 40:bottom + 44, x:x + 14] = color
        draw_text(canvas, x + 18, bottom + 38, FREQUENCY_LABELS.get(label, label), (20, 20, 20))
    front = [points[i] for i in pareto_front([(p[0], p[1]) for p in points])]
    xs, ys = [px(p[0]) for p in front], [py(p[1]) for p in front]
    for k in range(len(xs) - 1):  # dashed: ten dashes per segment
        for d in range(0, 20, 2):
            f0, f1 = d / 20, (d + 1) / 20
            draw_polyline(canvas, [xs[k] + (xs[k + 1] - xs[k]) * f0, xs[k] + (xs[k + 1] - xs[k]) * f1],
                          [ys[k] + (ys[k + 1] - ys[k]) * f0, ys[k] + (ys[k + 1] - ys[k]) * f1],
                          (90, 90, 90), 1)
    for x, y in zip(xs, ys):
        draw_marker(canvas, x, y, (0, 0, 0), 6, ring=True)
    x = left + 8 + 130 * len(series)
    draw_marker(canvas, x + 6, bottom + 42, (0, 0, 0), 5, ring=True)
    draw_text(canvas, x + 16, bottom + 38, "PARETO FRONT", (20, 20, 20))
    return canvas


def curve_plot(series: dict, title: str = "", x_label: str = "", x_range=(0.0, 90.0),
               width: int = 420, height: int = 260, guide: float | None = 1.0) -> np.ndarray:
    """(h, w, 3) uint8: linear curves {label: (xs, ys)} on white, y from 0 to a little above
    the largest value (and ``guide``, drawn dashed: 1 for an albedo), a legend below."""
    legend_h = 12 * len(series) + 4
    canvas = np.full((height + legend_h, width, 3), 255, np.uint8)
    left, right, top, bottom = 44, width - 10, 22, height - 30
    draw_text(canvas, left, 8, title, (20, 20, 20))
    peaks = [float(np.nanmax(ys)) for _, ys in series.values() if len(ys)]
    y_hi = max([p for p in peaks if math.isfinite(p)] + [guide or 0.0, 1e-12]) * 1.1
    x_lo, x_hi = x_range

    def px(x):
        return left + (np.asarray(x, float) - x_lo) / (x_hi - x_lo) * (right - left)

    def py(y):
        return bottom - np.asarray(y, float) / y_hi * (bottom - top)

    axis, light = (60, 60, 60), (225, 225, 225)
    step = 10 ** math.floor(math.log10(y_hi / 2))
    step *= 5 if y_hi / step > 10 else (2 if y_hi / step > 5 else 1)
    for k in range(int(y_hi / step) + 1):
        y = float(py(k * step))
        draw_polyline(canvas, [left, right], [y, y], light, 1)
        label = f"{k * step:g}"
        draw_text(canvas, left - 4 - text_width(label), int(y - 3), label, axis)
    for x in np.arange(x_lo, x_hi + 1e-9, 15.0):
        draw_polyline(canvas, [px(x)] * 2, [top, bottom], light, 1)
        draw_text(canvas, int(px(x)) - 6, bottom + 6, f"{x:g}", axis)
    draw_polyline(canvas, [left, right, right, left, left], [top, top, bottom, bottom, top], axis, 1)
    draw_text(canvas, (left + right) // 2 - text_width(x_label) // 2, bottom + 18, x_label, axis)
    if guide is not None:
        for x0 in np.arange(left, right, 8.0):
            draw_polyline(canvas, [x0, min(x0 + 4, right)], [float(py(guide))] * 2, (120, 120, 120), 1)
    for k, (label, (xs, ys)) in enumerate(series.items()):
        color = PALETTE[k % len(PALETTE)]
        draw_polyline(canvas, px(xs), py(np.minimum(ys, y_hi)), color, 2)
        y = height + 12 * k
        canvas[y + 2:y + 5, left:left + 14] = color
        draw_text(canvas, left + 20, y, label, (20, 20, 20))
    return canvas

