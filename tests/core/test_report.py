"""The report's own contract (the whole page with a real sheet: test_sheet.py): JSON that
stays valid with NaN and numpy values, PNG data URIs that decode back, what the HTML says
about missing numbers and the colour view, and that a cell's text is escaped."""

import base64
import json
from pathlib import Path

import numpy as np

from addon.core.imageio import decode_png
from addon.core.report import FREQUENCY_LABELS, data_uri_png, report_html, report_json


def test_json_has_null_for_nan_and_plain_values_for_numpy_and_tuples():
    report = {"a": float("nan"), "b": [1.0, float("inf")], "c": (1, 2),
              "d": {1: np.float32(0.5), "n": np.float64("nan")}, "e": np.int64(3),
              "p": Path("out/x.png")}
    text = report_json(report)
    assert text.startswith("{\n  \"a\": null")
    assert json.loads(text) == {"a": None, "b": [1.0, None], "c": [1, 2],
                                "d": {"1": 0.5, "n": None}, "e": 3, "p": "out/x.png"}


def test_a_data_uri_holds_the_png_of_the_pixels(tmp_path):
    rgb = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3) * 10
    uri = data_uri_png(rgb)
    assert uri.startswith("data:image/png;base64,")
    (tmp_path / "x.png").write_bytes(base64.b64decode(uri.split(",", 1)[1]))
    np.testing.assert_array_equal(decode_png(tmp_path / "x.png"), rgb)


def test_frequency_labels_are_the_lower_case_labels():
    assert FREQUENCY_LABELS == {"flat": "flat", "gouraud": "gouraud", "phong": "per pixel",
                                "flat_normal": "per pixel, flat normal"}


def report(**extra):
    return {"scene": {"file": "a<b>.blend", "objects": ["Cube"], "lights": ["Sun"],
                      "resolution": [64, 48]},
            "reference": {"samples": 16, "seconds": 2.5},
            "cells": [{"model": "<i>m</i>", "frequency": "phong", "rmse": float("nan"),
                       "max": 0.25, "pixels": 7, "seconds": None}], **extra}


def test_the_page_escapes_names_and_says_n_a_for_a_missing_number():
    text = report_html(report(), {})
    assert "<i>m</i>" not in text and "&lt;i&gt;m&lt;/i&gt;" in text
    assert "a&lt;b&gt;.blend" in text
    assert text.count('<td data-value="">n/a</td>') == 2  # the time and the RMSE
    assert '<td data-value="0.25">0.2500</td>' in text and '<td data-value="7">7</td>' in text
    assert '>per pixel</td>' in text
    assert 'id="colour"' not in text and "data:image/png" not in text


def test_the_page_says_which_view_the_images_are_shown_through():
    text = report_html(report(view={"label": "AgX", "source": "OCIO"},
                              heat_map_scale=0.05), {})
    assert ('<p class="muted" id="colour">Images are shown through AgX (OCIO), as Blender '
            'shows the render; errors stay linear. Difference maps: the largest channel of '
            '|cell &minus; reference| in linear values, black at 0 to white at 0.05.</p>') in text
