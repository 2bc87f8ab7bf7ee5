"""The comparison sheet (numpy only): each model at each frequency next to its heat map,
labelled with its time and errors, and the reference with the polar plot of the lobes.

    cell_label(cell)                           a cell's two label lines
    displayed_images(cells, reference, view)   the linear images through a view transform
    compose_sheet(...)                         the sheet: cells, labels, reference, polar plot

Display (linear -> 8 bits through a view transform) is ``core.colour``; images are (h, w, 3)
float32 linear radiance, row 0 at the top, as the rasterizer makes them.
"""

from __future__ import annotations

import math

import numpy as np

from .colour import STANDARD, ViewSettings, to_display
from .drawing import ADVANCE, blank, draw_text, text_width
from .metrics import heat_ramp
from .report import FREQUENCY_LABELS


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
#: The colours of a cell's label and of the reference's (the lines that print run times:
#: a run's sheet differs from the last one's only in these pixels, tests/blender/test_docs)
LABEL_TEXT, REFERENCE_TEXT = (225, 225, 225), (250, 220, 120)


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
    sheet = blank(height, width, (16, 17, 20))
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
                          FAILED_TEXT if failed and k else LABEL_TEXT)
            if heat_maps and (model, frequency) in heat_maps:
                sheet[y:y + h, x + w + pad:x + 2 * w + pad] = heat_maps[(model, frequency)]
                draw_text(sheet, x + w + pad + 2, y + h + 4, "DIFFERENCE", (160, 160, 160))
    x = pad + (columns - 1) * (w + pad)
    sheet[head:head + h, x:x + w] = shown["reference"]
    lines = (reference_label,) if isinstance(reference_label, str) else tuple(reference_label)
    for k, line in enumerate(lines[:2]):
        draw_text(sheet, x + 2, head + h + 4 + 10 * k, line, REFERENCE_TEXT)
    if polar is not None:
        ph, pw = polar.shape[:2]
        y = head + h + label_h + pad
        pw = min(pw, w)
        sheet[y:y + ph, x:x + pw] = polar[:, :pw]
    return sheet

