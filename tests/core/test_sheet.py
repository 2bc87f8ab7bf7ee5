"""core.sheet and core.report: the comparison sheet and the HTML report it goes into."""

import numpy as np

from addon.core import bundled
from addon.core.colour import to_display
from addon.core.lobes import lobe_curves
from addon.core.metrics import error_metrics, heat_map
from addon.core.plots import polar_plot_image, polar_svg
from addon.core.report import report_html
from addon.core.sheet import (FAILED_CELL, FAILED_TEXT, SHEET_HEAD, SHEET_PAD, cell_label,
                              compose_sheet)


def test_sheet_and_report(tmp_path):
    registry = bundled()
    h, w = 24, 32
    ref = np.full((h, w, 3), 0.2, np.float32)
    cells = {}
    for model in ("lambert", "phong"):
        for frequency in ("flat", "phong"):
            image = ref + (0.01 if frequency == "flat" else 0.0)
            cells[(model, frequency)] = {"model": model, "frequency": frequency, "image": image,
                                         "seconds": 0.0123,
                                         **error_metrics(image, ref)}
    heat = {k: heat_map(c["image"], ref, np.ones((h, w), bool), 0.02) for k, c in cells.items()}
    curves = lobe_curves({"lambert": (registry["lambert"], {})}, 45.0)
    polar = polar_plot_image(curves, 45.0, w)
    sheet = compose_sheet(cells, ref, models=["lambert", "phong"], frequencies=["flat", "phong"],
                              title="T", reference_label=("CYCLES", "16 SPP"), polar=polar,
                              heat_maps=heat)
    assert sheet.dtype == np.uint8 and sheet.shape[1] == 8 + 5 * (w + 8)
    report = {"scene": {"file": "x.blend", "objects": ["A"], "lights": ["L"],
                        "resolution": [w, h]},
              "reference": {"samples": 16, "seconds": 1.0},
              "cells": [{k: v for k, v in c.items() if k != "image"} for c in cells.values()]}
    images = {"sheet": sheet, "reference": to_display(ref)}
    images.update({k: to_display(c["image"]) for k, c in cells.items()})
    images.update({("heat", *k): v for k, v in heat.items()})
    text = report_html(report, images, polar_svg(curves, 45.0))
    assert text.count("data:image/png;base64,") == 1 + 1 + 4 + 4
    assert "<svg" in text and "addEventListener('click'" in text
    assert "http://" not in text.replace("http://www.w3.org/2000/svg", "")  # self-contained
    assert 'data-value="0.01"' in text or 'data-value="0.0100000' in text
    assert "explorer.html" not in text  # no explorer written, no link
    report["files"] = {"explorer": str(tmp_path / "explorer.html")}
    linked = report_html(report, images, polar_svg(curves, 45.0))
    models = ",".join(dict.fromkeys(c["model"] for c in report["cells"]))
    assert f'<a href="explorer.html#models={models}">Open the model explorer</a>' in linked


def test_a_failed_cell_and_a_failed_reference_are_shown_as_failed():
    h, w = 24, 64
    ref = np.zeros((h, w, 3), np.float32)
    good = {"model": "lambert", "frequency": "flat", "image": ref + 0.1, "seconds": 0.01,
            **error_metrics(ref + 0.1, ref)}
    failed = {"model": "lambert", "frequency": "phong", "seconds": None, "bad": 0,
              "rmse": None, "max": None, "pixels": 0, "error": "its worker died 3 times"}
    cells = {("lambert", "flat"): good, ("lambert", "phong"): failed}
    sheet = compose_sheet(cells, ref, models=["lambert"], frequencies=["flat", "phong"],
                              title="T", reference_label=("CYCLES", "FAILED: X"))
    x, y = SHEET_PAD + w + SHEET_PAD, SHEET_HEAD
    tile = sheet[y:y + h, x:x + w]
    assert (tile == FAILED_CELL).all(-1).mean() > 0.5  # the red square...
    assert (tile == FAILED_TEXT).all(-1).any()  # ...saying FAILED
    assert cell_label(failed) == ("lambert / per pixel", "FAILED: its worker died 3 times")
    report = {"scene": {"file": "x.blend", "objects": ["A"], "lights": ["L"],
                        "resolution": [w, h]},
              "reference": {"samples": 4, "seconds": None, "error": "no Cycles"},
              "cells": [{k: v for k, v in c.items() if k != "image"} for c in cells.values()]}
    images = {"sheet": sheet, "reference": to_display(ref),
              ("lambert", "flat"): to_display(good["image"])}
    text = report_html(report, images)
    assert "FAILED: its worker died 3 times" in text and "FAILED: no Cycles" in text
    assert text.count("data:image/png;base64,") == 3
