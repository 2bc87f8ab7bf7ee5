"""Drawing into (h, w, 3) uint8 canvases, row 0 at the top (numpy only): a built-in 5 x 7
bitmap font (upper case), polylines and markers, clipped at the edges. The sheet and the
plots draw their text and lines with these, so no image library is needed.
"""

from __future__ import annotations

import numpy as np


def blank(h, w, color=(24, 26, 30)) -> np.ndarray:
    """(h, w, 3) uint8 filled with ``color``."""
    canvas = np.empty((h, w, 3), np.uint8)
    canvas[:] = color
    return canvas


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



# --------------------------------------------------------------------------- lines and markers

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
