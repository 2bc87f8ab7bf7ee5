"""core.drawing: the bitmap font."""

import numpy as np

from addon.core.drawing import _GLYPHS, ADVANCE, draw_text, text_width


def test_font_draws_known_glyphs_and_clips():
    canvas = np.zeros((12, 40, 3), np.uint8)
    end = draw_text(canvas, 1, 1, "Hi", (255, 0, 0))
    assert end == 1 + 2 * ADVANCE
    h = canvas[1:8, 1:6, 0] > 0
    assert h[:, 0].all() and h[:, 4].all() and h[3].all() and not h[0, 2]   # an H
    assert text_width("abc") == 17
    draw_text(canvas, 35, 8, "~~~", (0, 255, 0), scale=2)  # clipped, unknown glyphs: '?'
    assert set(_GLYPHS) >= set("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789./-_:()% ")
