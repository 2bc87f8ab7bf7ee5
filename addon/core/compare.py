"""The comparison sheet's pure parts (numpy, zlib, struct; no bpy, no Pillow, no matplotlib).

    error_metrics(image, reference, mask)      RMSE and maximum, linear values, shared pixels
    heat_map(image, reference, mask, scale)    |difference| as a colour ramp
    draw_text / text_width                     a built-in 5 x 7 bitmap font (upper case)
    lobe_curves(models, incidence)             each model's reflected radiance over the
                                               plane of incidence, for the polar plot
    polar_plot_image / polar_svg               that plot as pixels or as inline SVG
    error_time_plot(series)                    error against time, one curve per frequency,
                                               the Pareto front marked
    curve_plot(series)                         linear curves, e.g. albedo against incidence
    compose_sheet(...)                         the sheet: cells, labels, reference, polar plot
    report_html / write_text                   the self-contained HTML report, atomic writes

Display (linear -> 8 bits through a view transform) is ``core.colour``; image files are
``core.imageio`` (every file is written to a temporary name next to its destination and
renamed into place, so a failed or interrupted run never leaves a half-written file); both
are imported here under their old names. Images are (h, w, 3) float32 linear radiance, row
0 at the top, as the rasterizer makes them.
"""

from __future__ import annotations

import base64
import contextlib
import html
import json
import math
import os
import sys

import numpy as np

from .colour import STANDARD, ViewSettings, srgb_encode, to_display  # noqa: F401
from .imageio import (atomic_write, exr_rgba, png_bytes, read_exr, read_png,  # noqa: F401
                      staged, write_exr, write_png, write_text)
from . import frequencies
from .lighting import Light, View
from .shading import shade_points

#: Rec. 709 luminance weights (linear RGB), used for the lobe curves and heat maps.
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])

#: The polar plot's directions: outgoing angles from the normal, in degrees (both sides).
LOBE_ANGLES = np.linspace(-89.0, 89.0, 179)

#: Distinct colours (8-bit sRGB) for curves, one per model or frequency, in order.
PALETTE = ((31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
           (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207))

FREQUENCY_LABELS = {f: label.lower() for f, label in frequencies.LABELS.items()}


@contextlib.contextmanager
def stdout_to_stderr():
    """Send what is written to file descriptor 1 (Blender's own "Read blend" and "Saved"
    lines) to stderr for the duration, so stdout carries only the report (``--json``)."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError, AttributeError):
        yield
        return
    try:
        os.dup2(2, 1)
        yield
    finally:
        try:
            sys.stdout.flush()
        except (OSError, ValueError):
            pass
        os.dup2(saved, 1)
        os.close(saved)


# --------------------------------------------------------------------------- errors

def error_metrics(image, reference, mask=None) -> dict:
    """RMSE and maximum absolute difference in linear values over the pixels of ``mask``
    (e.g. covered in both), all three channels: {'rmse', 'max', 'pixels'}. No pixel in
    common gives NaN errors (JSON null), never a division by zero."""
    image = np.asarray(image, np.float64)[..., :3]
    reference = np.asarray(reference, np.float64)[..., :3]
    if image.shape != reference.shape:
        raise ValueError(f"image {image.shape} and reference {reference.shape} differ in size")
    mask = np.ones(image.shape[:2], bool) if mask is None else np.asarray(mask, bool)
    count = int(mask.sum())
    if count == 0:
        return {"rmse": float("nan"), "max": float("nan"), "pixels": 0}
    diff = image[mask] - reference[mask]
    return {"rmse": float(np.sqrt(np.mean(diff * diff))), "max": float(np.abs(diff).max()),
            "pixels": count}


def heat_ramp(t) -> np.ndarray:
    """[0, 1] -> (..., 3) uint8: black, red, yellow, white (an "inferno"-like ramp)."""
    t = np.clip(np.nan_to_num(np.asarray(t, np.float64)), 0.0, 1.0)[..., None]
    stops = np.array([[0, 0, 0], [180, 20, 20], [250, 200, 40], [255, 255, 255]], np.float64)
    x = t * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)[..., 0]
    f = x - i[..., None]
    return np.round(stops[i] * (1 - f) + stops[i + 1] * f).astype(np.uint8)


def heat_map(image, reference, mask, scale: float) -> np.ndarray:
    """(h, w, 3) uint8: the largest channel of |image - reference| divided by ``scale`` on
    the heat ramp where ``mask``; dark blue-grey elsewhere (not compared)."""
    diff = np.abs(np.asarray(image, np.float64)[..., :3]
                  - np.asarray(reference, np.float64)[..., :3]).max(axis=-1)
    out = heat_ramp(diff / scale if scale > 0 else diff * 0)
    out[~np.asarray(mask, bool)] = (40, 44, 52)
    return out


# --------------------------------------------------------------------------- font

#: A 5 x 7 bitmap font: each glyph is seven rows of five bits (bit 4 is the left column).
_GLYPHS = {
    " ": "00 00 00 00 00 00 00", "A": "0E 11 11 1F 11 11 11", "B": "1E 11 11 1E 11 11 1E",
    "C": "0E 11 10 10 10 11 0E", "D": "1E 11 11 11 11 11 1E", "E": "1F 10 10 1E 10 10 1F",
    "F": "1F 10 10 1E 10 10 10", "G": "0E 11 10 17 11 11 0F", "H": "11 11 11 1F 11 11 11",
    "I": "0E 04 04 04 04 04 0E", "J": "07 02 02 02 02 12 0C", "K": "11 12 14 18 14 12 11",
    "L": "10 10 10 10 10 10 1F", "M": "11 1B 15 15 11 11 11", "N": "11 11 19 15 13 11 11",
    "O": "0E 11 11 11 11 11 0E", "P": "1E 11 11 1E 10 10 10", "Q": "0E 11 11 11 15 12 0D",
    "R": "1E 11 11 1E 14 12 11", "S": "0F 10 10 0E 01 01 1E", "T": "1F 04 04 04 04 04 04",
    "U": "11 11 11 11 11 11 0E", "V": "11 11 11 11 11 0A 04", "W": "11 11 11 15 15 15 0A",
    "X": "11 11 0A 04 0A 11 11", "Y": "11 11 0A 04 04 04 04", "Z": "1F 01 02 04 08 10 1F",
    "0": "0E 11 13 15 19 11 0E", "1": "04 0C 04 04 04 04 0E", "2": "0E 11 01 02 04 08 1F",
    "3": "1F 02 04 02 01 11 0E", "4": "02 06 0A 12 1F 02 02", "5": "1F 10 1E 01 01 11 0E",
    "6": "06 08 10 1E 11 11 0E", "7": "1F 01 02 04 08 08 08", "8": "0E 11 11 0E 11 11 0E",
    "9": "0E 11 11 0F 01 02 0C", ".": "00 00 00 00 00 0C 0C", ",": "00 00 00 00 0C 04 08",
    ":": "00 0C 0C 00 0C 0C 00", ";": "00 0C 0C 00 0C 04 08", "-": "00 00 00 1F 00 00 00",
    "_": "00 00 00 00 00 00 1F", "+": "00 04 04 1F 04 04 00", "=": "00 00 1F 00 1F 00 00",
    "/": "00 01 02 04 08 10 00", "(": "02 04 08 08 08 04 02", ")": "08 04 02 02 02 04 08",
    "%": "18 19 02 04 08 13 03", "*": "00 04 15 0E 15 04 00", "'": "0C 04 08 00 00 00 00",
    "?": "0E 11 01 02 04 00 04", "!": "04 04 04 04 04 00 04", "[": "0E 08 08 08 08 08 0E",
    "]": "0E 02 02 02 02 02 0E", "<": "02 04 08 10 08 04 02", ">": "08 04 02 01 02 04 08",
    "#": "0A 0A 1F 0A 1F 0A 0A", "|": "04 04 04 04 04 04 04", '"': "0A 0A 00 00 00 00 00",
}
GLYPH_W, GLYPH_H, ADVANCE = 5, 7, 6


def _glyph_masks() -> dict:
    masks = {}
    for char, rows in _GLYPHS.items():
        bits = [int(r, 16) for r in rows.split()]
        masks[char] = np.array([[(b >> (4 - k)) & 1 for k in range(5)] for b in bits], bool)
    return masks


_MASKS = _glyph_masks()


def text_width(text: str, scale: int = 1) -> int:
    return max(0, len(text) * ADVANCE - 1) * scale


def draw_text(canvas, x: int, y: int, text: str, color=(230, 230, 230), scale: int = 1) -> int:
    """Draw ``text`` (shown upper case; unknown characters as '?') with its top-left corner
    at pixel (x, y) into an (h, w, 3) uint8 canvas, clipped at the edges. Returns the x
    after the text."""
    h, w = canvas.shape[:2]
    for char in str(text).upper():
        mask = _MASKS.get(char, _MASKS["?"])
        if scale > 1:
            mask = np.kron(mask, np.ones((scale, scale), bool))
        y0, x0 = max(y, 0), max(x, 0)
        y1, x1 = min(y + mask.shape[0], h), min(x + mask.shape[1], w)
        if y1 > y0 and x1 > x0:
            canvas[y0:y1, x0:x1][mask[y0 - y:y1 - y, x0 - x:x1 - x]] = color
        x += ADVANCE * scale
    return x


# --------------------------------------------------------------------------- drawing

def draw_polyline(canvas, xs, ys, color, width: int = 2) -> None:
    """Draw a polyline (pixel coordinates, y down) of about ``width`` pixels, clipped."""
    h, w = canvas.shape[:2]
    xs, ys = np.asarray(xs, np.float64), np.asarray(ys, np.float64)
    for k in range(len(xs) - 1):
        if not (np.isfinite(xs[k:k + 2]).all() and np.isfinite(ys[k:k + 2]).all()):
            continue
        n = int(max(abs(xs[k + 1] - xs[k]), abs(ys[k + 1] - ys[k]), 1) * 2) + 1
        t = np.linspace(0.0, 1.0, n)
        px = xs[k] + (xs[k + 1] - xs[k]) * t
        py = ys[k] + (ys[k + 1] - ys[k]) * t
        for dy in range(width):
            for dx in range(width):
                ix = np.round(px - (width - 1) / 2 + dx).astype(int)
                iy = np.round(py - (width - 1) / 2 + dy).astype(int)
                ok = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
                canvas[iy[ok], ix[ok]] = color


def draw_marker(canvas, x, y, color, radius: int = 3, ring: bool = False) -> None:
    h, w = canvas.shape[:2]
    yy, xx = np.mgrid[-radius - 1:radius + 2, -radius - 1:radius + 2]
    d = np.hypot(xx, yy)
    sel = (np.abs(d - radius) < 0.8) if ring else (d <= radius)
    iy, ix = (yy[sel] + int(round(y))), (xx[sel] + int(round(x)))
    ok = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    canvas[iy[ok], ix[ok]] = color


# --------------------------------------------------------------------------- lobes

def sun_from_incidence(incidence_degrees: float, power: float = 1.0) -> Light:
    """A sun of irradiance ``power`` arriving at angle ``incidence`` from +Z, from the -X
    side of the plane of incidence (the XZ plane), so the mirror lobe leans towards +X."""
    t = math.radians(incidence_degrees)
    return Light("SUN", power, direction=(math.sin(t), 0.0, -math.cos(t)), name="probe sun")


def lobe_curves(models, incidence_degrees: float = 45.0, angles=LOBE_ANGLES) -> dict:
    """Each model's lobe over the plane of incidence: {label: (angles (k,), values (k,))}.

    ``models``: {label: (Model, params)}. The surface is a point at the origin with normal
    +Z, lit by a sun of irradiance 1 W/m^2 (perpendicular) at ``incidence_degrees``; each
    value is the luminance of the reflected radiance towards V = (sin a, 0, cos a) for the
    outgoing angle a, i.e. f_r(L, V) cos(incidence) for a BRDF model.

    Seen by an orthographic viewer from each direction V in turn. Because a sun and a
    constant normal make the result depend on V alone, all directions are evaluated in one
    call: a perspective viewer at the origin looking at points P = -V on the unit circle
    sees each with exactly V (tested against the orthographic view per direction).
    """
    a = np.radians(np.asarray(angles, np.float64))
    directions = np.stack([np.sin(a), np.zeros_like(a), np.cos(a)], 1)
    normals = np.tile([0.0, 0.0, 1.0], (len(a), 1))
    sun = sun_from_incidence(incidence_degrees)
    curves = {}
    for label, (model, params) in models.items():
        result = shade_points(model, -directions, normals, [sun], View(position=(0.0, 0.0, 0.0)),
                              params, dtype=np.float64)
        curves[label] = (np.asarray(angles, np.float64), result.colors @ LUMINANCE)
    return curves


def lobe_orthographic(model, params, incidence_degrees: float, angle_degrees: float) -> float:
    """One value of lobe_curves the direct way: an orthographic view along -V (for tests)."""
    a = math.radians(angle_degrees)
    v = (math.sin(a), 0.0, math.cos(a))
    view = View(position=v, direction=tuple(-c for c in v), orthographic=True)
    result = shade_points(model, [[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]],
                          [sun_from_incidence(incidence_degrees)], view, params, dtype=np.float64)
    return float(result.colors[0] @ LUMINANCE)


def _lobe_scale(curves) -> float:
    peak = max((float(np.max(v)) for _, v in curves.values() if len(v)), default=0.0)
    return peak if peak > 0 and math.isfinite(peak) else 1.0


def polar_plot_image(curves, incidence_degrees: float, size: int = 300,
                     background=(24, 26, 30)) -> np.ndarray:
    """(h, w, 3) uint8: the lobes as an upper half-disk polar plot with a common scale, the
    incoming direction dashed, and a legend."""
    legend_h = 12 * len(curves) + 6
    h = size // 2 + 40 + legend_h
    canvas = np.empty((h, size, 3), np.uint8)
    canvas[:] = background
    cx, cy, radius = size / 2, size // 2 + 22, size / 2 - 12
    grid = (70, 74, 82)
    for frac in (0.25, 0.5, 0.75, 1.0):  # half circles at quarters of the peak
        t = np.linspace(-math.pi / 2, math.pi / 2, 90)
        draw_polyline(canvas, cx + frac * radius * np.sin(t), cy - frac * radius * np.cos(t),
                      grid, 1)
    for deg in (-60, -30, 0, 30, 60, 90, -90):
        t = math.radians(deg)
        draw_polyline(canvas, [cx, cx + radius * math.sin(t)], [cy, cy - radius * math.cos(t)],
                      grid, 1)
    t = math.radians(incidence_degrees)
    for k in range(0, 10, 2):  # the incoming light, dashed, from the -X side
        f0, f1 = k / 10, (k + 1) / 10
        draw_polyline(canvas, [cx - f0 * radius * math.sin(t), cx - f1 * radius * math.sin(t)],
                      [cy - f0 * radius * math.cos(t), cy - f1 * radius * math.cos(t)],
                      (250, 220, 90), 2)
    scale = _lobe_scale(curves)
    for k, (label, (angles, values)) in enumerate(curves.items()):
        r = np.clip(np.asarray(values) / scale, 0, 1.05) * radius
        a = np.radians(angles)
        draw_polyline(canvas, cx + r * np.sin(a), cy - r * np.cos(a), PALETTE[k % len(PALETTE)], 2)
    draw_text(canvas, 6, 6, f"LOBES AT {incidence_degrees:g} DEG INCIDENCE", (230, 230, 230))
    draw_text(canvas, 6, cy + 6, f"RADIUS = RADIANCE / IRRADIANCE, PEAK {scale:.3g}", (160, 160, 160))
    for k, label in enumerate(curves):
        y = cy + 22 + 12 * k
        canvas[y + 2:y + 5, 6:18] = PALETTE[k % len(PALETTE)]
        draw_text(canvas, 24, y, label, (220, 220, 220))
    return canvas


def _hex(color) -> str:
    return "#%02x%02x%02x" % tuple(color)


def polar_svg(curves, incidence_degrees: float, size: int = 360) -> str:
    """The polar plot as inline SVG (same content as polar_plot_image)."""
    cx, cy, radius = size / 2, size / 2 + 10, size / 2 - 20
    scale = _lobe_scale(curves)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{size}" '
             f'height="{int(size / 2 + 40 + 18 * len(curves))}" class="polar">',
             f'<rect width="100%" height="100%" fill="#181a1e"/>']
    for frac in (0.25, 0.5, 0.75, 1.0):
        r = frac * radius
        parts.append(f'<path d="M {cx - r:.1f} {cy:.1f} A {r:.1f} {r:.1f} 0 0 1 {cx + r:.1f} '
                     f'{cy:.1f}" fill="none" stroke="#464a52"/>')
    for deg in range(-90, 91, 30):
        t = math.radians(deg)
        parts.append(f'<line x1="{cx:.1f}" y1="{cy:.1f}" x2="{cx + radius * math.sin(t):.1f}" '
                     f'y2="{cy - radius * math.cos(t):.1f}" stroke="#464a52"/>')
    t = math.radians(incidence_degrees)
    parts.append(f'<line x1="{cx:.1f}" y1="{cy:.1f}" x2="{cx - radius * math.sin(t):.1f}" '
                 f'y2="{cy - radius * math.cos(t):.1f}" stroke="#fadc5a" stroke-width="2" '
                 f'stroke-dasharray="6 6"/>')
    for k, (label, (angles, values)) in enumerate(curves.items()):
        r = np.clip(np.asarray(values) / scale, 0, 1.05) * radius
        a = np.radians(angles)
        points = " ".join(f"{cx + ri * math.sin(ai):.1f},{cy - ri * math.cos(ai):.1f}"
                          for ri, ai in zip(r, a))
        color = _hex(PALETTE[k % len(PALETTE)])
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


# --------------------------------------------------------------------------- the sheet

def _blank(h, w, color=(24, 26, 30)) -> np.ndarray:
    canvas = np.empty((h, w, 3), np.uint8)
    canvas[:] = color
    return canvas


def cell_label(cell: dict) -> tuple:
    """The two label lines of a cell: model and frequency with time; RMSE and maximum (or,
    for a cell that failed, FAILED and why)."""
    name = f"{cell['model']} / {FREQUENCY_LABELS.get(cell['frequency'], cell['frequency'])}"
    if cell.get("error"):
        return name, f"FAILED: {cell['error']}"
    first = f"{name}  {cell['seconds'] * 1e3:.1f} MS"
    rmse, peak = cell.get("rmse"), cell.get("max")
    if rmse is None or not math.isfinite(rmse):
        second = "NO PIXELS IN COMMON"
    else:
        second = f"RMSE {rmse:.4f}  MAX {peak:.3f}"
    return first, second


def displayed_images(cells, reference, view=STANDARD, config=None, displayed=None) -> dict:
    """{'reference': uint8, (model, frequency): uint8}: each linear image through ``view``
    (core.colour.to_display), except those already in ``displayed`` (which the Blender layer
    has Blender itself make, with the scene's colour management)."""
    out = dict(displayed or {})
    if "reference" not in out:
        out["reference"] = to_display(reference, view, config)
    for key, cell in cells.items():
        if key not in out and "image" in cell:  # a failed cell has none
            out[key] = to_display(cell["image"], view, config)
    return out


def heat_scale_bar(width: int = 96, height: int = 7) -> np.ndarray:
    """(height, width, 3) uint8: the heat ramp from 0 (left) to the scale (right)."""
    return np.repeat(heat_ramp(np.linspace(0.0, 1.0, width))[None], height, axis=0)


#: The sheet's layout: the margin between tiles, and the header's height (title, view line,
#: heat scale); the first cell's top-left corner is (SHEET_HEAD, SHEET_PAD).
SHEET_PAD, SHEET_HEAD = 8, 52

#: A cell that failed on every try (a farm job): a dark red square saying FAILED.
FAILED_CELL, FAILED_TEXT = (70, 18, 22), (255, 120, 110)


def compose_sheet(cells, reference, *, models, frequencies, title: str, reference_label,
                  polar=None, heat_maps=None, view=STANDARD, displayed=None,
                  heat_scale=None, config=None) -> np.ndarray:
    """The comparison sheet, (H, W, 3) uint8.

    cells     : {(model, frequency): {'image': (h, w, 3) linear, 'seconds', 'rmse', 'max'}};
                a cell without 'image' failed and shows FAILED with its 'error'.
    reference : (h, w, 3) linear (Cycles), shown at the top of the last column with
                ``reference_label`` (a line or a tuple of lines); ``polar`` (uint8 image)
                goes under it.
    heat_maps : optional {(model, frequency): (h, w, 3) uint8}, each shown right of its cell,
                with ``heat_scale`` (the linear difference at the top of the ramp) printed
                next to the ramp under the title.
    view      : the ViewSettings the cells and the reference are shown through (printed
                under the title); ``displayed`` holds images already shown through it
                (see displayed_images), the others are made with ``config``.
    Rows are models, columns frequencies (each with its heat map), then the reference.
    """
    view = ViewSettings(view_transform=view) if isinstance(view, str) else view
    shown = displayed_images(cells, reference, view, config, displayed)
    h, w = reference.shape[:2]
    pad, label_h, head = SHEET_PAD, 24, SHEET_HEAD
    per_freq = 2 if heat_maps else 1
    columns = len(frequencies) * per_freq + 1
    polar_h = polar.shape[0] if polar is not None else 0
    rows_h = len(models) * (h + label_h + pad)
    side_h = h + label_h + pad + polar_h + pad
    width = pad + columns * (w + pad)
    height = head + max(rows_h, side_h) + pad
    sheet = _blank(height, width, (16, 17, 20))
    draw_text(sheet, pad, 8, title, (240, 240, 240), 2)
    draw_text(sheet, pad, 28, f"VIEW: {view.label()}", (200, 200, 200))
    if heat_maps:
        x = draw_text(sheet, pad, 40, "DIFFERENCE |CELL - REFERENCE|, LARGEST CHANNEL, LINEAR: 0",
                      (200, 200, 200)) + 4
        bar = heat_scale_bar()
        bar = bar[:, :max(0, min(bar.shape[1], width - x))]
        sheet[40:40 + bar.shape[0], x:x + bar.shape[1]] = bar
        scale = "?" if heat_scale is None else f"{heat_scale:.3g}"
        draw_text(sheet, x + bar.shape[1] + 4, 40, scale, (200, 200, 200))
    for r, model in enumerate(models):
        y = head + r * (h + label_h + pad)
        for c, frequency in enumerate(frequencies):
            x = pad + c * per_freq * (w + pad)
            cell = cells.get((model, frequency))
            if cell is None:
                continue
            failed = "image" not in cell
            if failed:
                sheet[y:y + h, x:x + w] = FAILED_CELL
                draw_text(sheet, x + max(2, (w - text_width("FAILED", 2)) // 2), y + h // 2 - 7,
                          "FAILED", FAILED_TEXT, 2)
            else:
                sheet[y:y + h, x:x + w] = shown[(model, frequency)]
            for k, line in enumerate(cell_label(cell)):
                if failed:  # the reason can be long: cut at the cell's width
                    line = line[:max(1, (w + 1) // ADVANCE)]
                draw_text(sheet, x + 2, y + h + 4 + 10 * k, line,
                          FAILED_TEXT if failed and k else (225, 225, 225))
            if heat_maps and (model, frequency) in heat_maps:
                sheet[y:y + h, x + w + pad:x + 2 * w + pad] = heat_maps[(model, frequency)]
                draw_text(sheet, x + w + pad + 2, y + h + 4, "DIFFERENCE", (160, 160, 160))
    x = pad + (columns - 1) * (w + pad)
    sheet[head:head + h, x:x + w] = shown["reference"]
    lines = (reference_label,) if isinstance(reference_label, str) else tuple(reference_label)
    for k, line in enumerate(lines[:2]):
        draw_text(sheet, x + 2, head + h + 4 + 10 * k, line, (250, 220, 120))
    if polar is not None:
        ph, pw = polar.shape[:2]
        y = head + h + label_h + pad
        pw = min(pw, w)
        sheet[y:y + ph, x:x + pw] = polar[:, :pw]
    return sheet


# --------------------------------------------------------------------------- reports

def data_uri_png(rgb) -> str:
    return "data:image/png;base64," + base64.b64encode(png_bytes(rgb)).decode("ascii")


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        return _json_safe(value.item())
    return value


def report_json(report: dict) -> str:
    """JSON text of a report (NaN errors become null)."""
    return json.dumps(_json_safe(report), indent=2, default=str)


_SORT_JS = """
document.querySelectorAll('table.sortable').forEach(function (table) {
  table.querySelectorAll('th').forEach(function (th, col) {
    th.addEventListener('click', function () {
      var body = table.tBodies[0], rows = Array.from(body.rows);
      var up = th.getAttribute('data-order') !== 'up';
      table.querySelectorAll('th').forEach(function (h) { h.removeAttribute('data-order'); });
      th.setAttribute('data-order', up ? 'up' : 'down');
      rows.sort(function (a, b) {
        var x = a.cells[col].getAttribute('data-value'), y = b.cells[col].getAttribute('data-value');
        var nx = parseFloat(x), ny = parseFloat(y);
        var c = (isNaN(nx) || isNaN(ny)) ? String(x).localeCompare(String(y)) : nx - ny;
        return up ? c : -c;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
// report.html#sort=rmse (or time, max, model, ...) opens the table sorted by that column.
var wanted = location.hash.match(/sort=([a-z]+)/);
if (wanted) {
  var th = document.querySelector('th[data-key="' + wanted[1] + '"]');
  if (th) { th.click(); }
}
"""

_CSS = """
body { background: #111215; color: #ddd; font-family: sans-serif; margin: 20px; }
h1 { font-size: 20px; } h2 { font-size: 16px; margin-top: 28px; }
table { border-collapse: collapse; margin: 10px 0; }
th, td { border: 1px solid #333; padding: 4px 10px; text-align: right; }
th { background: #222; cursor: pointer; user-select: none; }
th[data-order=up]::after { content: ' \\25B2'; } th[data-order=down]::after { content: ' \\25BC'; }
td.name { text-align: left; } td img { display: block; width: 160px; image-rendering: pixelated; }
.grid { display: flex; flex-wrap: wrap; gap: 24px; align-items: flex-start; }
.muted { color: #888; } figure { margin: 0; } figcaption { font-size: 12px; color: #aaa; }
"""


def _colour_note(report: dict) -> str:
    """The HTML paragraph saying which view the images are shown through, and the heat
    maps' scale (empty when the report says neither)."""
    view, scale = report.get("view") or {}, report.get("heat_map_scale")
    parts = []
    if view.get("label"):
        parts.append(f"Images are shown through {html.escape(view['label'])} "
                     f"({html.escape(str(view.get('source', '')))}), as Blender shows "
                     "the render; errors stay linear.")
    if scale:
        parts.append("Difference maps: the largest channel of |cell &minus; reference| in "
                     f"linear values, black at 0 to white at {scale:.4g}.")
    return f'<p class="muted" id="colour">{" ".join(parts)}</p>' if parts else ""


def report_html(report: dict, images: dict, polar: str = "") -> str:
    """The self-contained HTML report: ``report`` as written to report.json; ``images``
    {'sheet': uint8, 'reference': uint8, (model, frequency): uint8, ('heat', model,
    frequency): uint8} become base64 data URIs; ``polar`` is inline SVG."""
    esc = html.escape
    rows = []
    for cell in report["cells"]:
        key = (cell["model"], cell["frequency"])
        thumb = f'<img alt="{esc(cell["model"])} {esc(cell["frequency"])}" ' \
                f'src="{data_uri_png(images[key])}">' if key in images else ""
        failed = esc(f"FAILED: {cell['error']}") if cell.get("error") else ""
        heat = images.get(("heat", *key))
        heat_td = (f'<td><img alt="difference" src="{data_uri_png(heat)}"></td>'
                   if heat is not None else "")

        def num(value, fmt):
            if value is None or (isinstance(value, float) and not math.isfinite(value)):
                return '<td data-value="">n/a</td>'
            return f'<td data-value="{value:.9g}">{format(value, fmt)}</td>'

        rows.append(f'<tr><td class="name" data-value="{esc(cell["model"])}">{esc(cell["model"])}'
                    f'</td><td class="name" data-value="{esc(cell["frequency"])}">'
                    f'{esc(FREQUENCY_LABELS.get(cell["frequency"], cell["frequency"]))}</td>'
                    + num(None if cell.get("seconds") is None else cell["seconds"] * 1e3,
                          ".2f") + num(cell.get("rmse"), ".5f")
                    + num(cell.get("max"), ".4f")
                    + f'<td data-value="{cell.get("pixels", 0)}">{cell.get("pixels", 0)}</td>'
                    + f'<td data-value="">{failed or thumb}</td>{heat_td}</tr>')
    has_heat = any(isinstance(k, tuple) and k and k[0] == "heat" for k in images)
    ref = report.get("reference", {})
    scene = report.get("scene", {})
    head = ('<tr><th data-key="model">model</th><th data-key="frequency">frequency</th>'
            '<th data-key="time">time (ms)</th><th data-key="rmse">RMSE</th>'
            '<th data-key="max">max error</th><th data-key="pixels">pixels</th>'
            '<th data-key="image">image</th>'
            + ('<th data-key="difference">difference</th>' if has_heat else "") + "</tr>")
    took = (f'FAILED: {esc(str(ref["error"]))}' if ref.get("error")
            else f'{ref.get("seconds") or 0:.2f} s')
    ref_img = (f'<figure><img alt="reference" style="width:320px" '
               f'src="{data_uri_png(images["reference"])}"><figcaption>Reference: Cycles, '
               f'{ref.get("samples", "?")} samples, {took}</figcaption>'
               f'</figure>' if "reference" in images else "")
    sheet_img = (f'<img alt="comparison sheet" style="max-width:100%" '
                 f'src="{data_uri_png(images["sheet"])}">' if "sheet" in images else "")
    notes = "".join(f"<li>{esc(str(n))}</li>" for n in report.get("notes", []))
    colour = _colour_note(report)
    explorer = report.get("files", {}).get("explorer")
    shown = ",".join(dict.fromkeys(c["model"] for c in report["cells"]))
    explorer_link = (f'<p><a href="{esc(os.path.basename(explorer))}#models={esc(shown)}">Open the model '
                     f'explorer</a>: these models\' parameters, lobes, lit spheres and albedo, '
                     f'live.</p>' if explorer else "")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Shading Models: comparison of {esc(str(scene.get('file', '')))}</title>
<style>{_CSS}</style></head><body>
<h1>Shading Models: comparison sheet of {esc(str(scene.get('file', '')))}</h1>
<p class="muted">Objects: {esc(', '.join(scene.get('objects', [])))}. Lights: {esc(', '.join(scene.get('lights', [])))}.
{scene.get('resolution', ['?', '?'])[0]} x {scene.get('resolution', ['?', '?'])[1]} px. Errors are in linear radiance over the pixels covered
both in the cell and in the reference; time is the software render of the cell. Click a column heading to sort.</p>
{colour}
{explorer_link}
<div class="grid">{ref_img}<figure>{polar}<figcaption>Each model's lobe (reflected radiance per unit irradiance) over the plane of incidence</figcaption></figure></div>
<h2>Cells</h2>
<table class="sortable" id="cells"><thead>{head}</thead><tbody>
{''.join(rows)}
</tbody></table>
<h2>The sheet</h2>
{sheet_img}
<ul class="muted">{notes}</ul>
<script>{_SORT_JS}</script>
</body></html>
"""
