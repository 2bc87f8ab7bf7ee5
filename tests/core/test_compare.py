"""The comparison sheet's pure parts: metrics, files, font, lobes, plots, the HTML report."""

import json
import math
import zlib

import numpy as np
import pytest

from addon.core import bundled
from addon.core import compare as cmp


def test_error_metrics_over_the_mask_only():
    ref = np.zeros((4, 5, 3), np.float32)
    img = ref.copy()
    img[0, 0] = (0.3, 0.0, 0.0)
    img[3, 4] = 100.0  # outside the mask: ignored
    mask = np.ones((4, 5), bool)
    mask[3, 4] = False
    e = cmp.error_metrics(img, ref, mask)
    assert e["pixels"] == 19
    assert e["max"] == pytest.approx(0.3)
    assert e["rmse"] == pytest.approx(math.sqrt(0.09 / (19 * 3)))
    none = cmp.error_metrics(img, ref, np.zeros((4, 5), bool))
    assert none["pixels"] == 0 and math.isnan(none["rmse"])
    assert json.loads(cmp.report_json({"e": none}))["e"]["rmse"] is None
    with pytest.raises(ValueError, match="differ"):
        cmp.error_metrics(img, ref[:2])


def test_png_round_trip_and_structure(tmp_path):
    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 256, (7, 11, 3), dtype=np.uint8)
    path = cmp.write_png(tmp_path / "a.png", rgb)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    assert int.from_bytes(data[16:20], "big") == 11 and int.from_bytes(data[20:24], "big") == 7
    crc = int.from_bytes(data[29:33], "big")
    assert crc == zlib.crc32(data[12:29]) & 0xFFFFFFFF
    assert np.array_equal(cmp.read_png(path), rgb)
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]  # no temporary left


def test_png_readers_agree_on_filtered_files(tmp_path):
    """read_png (OpenImageIO) and decode_png (numpy + zlib) on PNGs whose rows use the
    Sub, Up, Average and Paeth filters (written by OpenImageIO's libpng), RGB and RGBA."""
    oiio = pytest.importorskip("OpenImageIO", reason="pip install -r requirements/colour.txt")
    from addon.core import imageio

    rng = np.random.default_rng(4)
    y, x = np.mgrid[0:40, 0:50]
    for channels in (3, 4):
        ramp = np.stack([x * 5, y * 6, (x + y) * 2, 255 - x * 3][:channels], -1)
        image = np.clip(ramp + rng.integers(0, 4, ramp.shape), 0, 255).astype(np.uint8)
        path = tmp_path / f"f{channels}.png"
        spec = oiio.ImageSpec(50, 40, channels, oiio.UINT8)
        spec.attribute("oiio:UnassociatedAlpha", 1)
        out = oiio.ImageOutput.create(str(path))
        assert out.open(str(path), spec) and out.write_image(image) and out.close()
        data = path.read_bytes()
        idat, pos = b"", 8
        while pos < len(data):
            length = int.from_bytes(data[pos:pos + 4], "big")
            if data[pos + 4:pos + 8] == b"IDAT":
                idat += data[pos + 8:pos + 8 + length]
            pos += 12 + length
        filters = set(np.frombuffer(zlib.decompress(idat), np.uint8)[::1 + 50 * channels])
        assert len(filters - {0}) >= 2, filters  # the filtered paths are exercised
        assert np.array_equal(imageio.decode_png(path), image)
        assert np.array_equal(cmp.read_png(path), image)


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    with pytest.raises(OSError):
        cmp.write_png(tmp_path / "missing" / "a.png", np.zeros((2, 2, 3), np.uint8))
    target = tmp_path / "keep.png"
    target.write_bytes(b"old")

    with pytest.raises(TypeError):
        cmp.atomic_write(target, None)  # writing fails after the temporary exists
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.png"]


def test_exr_round_trip_keeps_linear_floats(tmp_path):
    rng = np.random.default_rng(2)
    image = (rng.random((5, 9, 4)) * 10 - 1).astype(np.float32)
    image[0, 0, 0] = 1e-30
    cmp.write_exr(tmp_path / "a.exr", image)
    channels = cmp.read_exr(tmp_path / "a.exr")
    assert sorted(channels) == ["A", "B", "G", "R"]
    rgb, alpha = cmp.exr_rgba(channels)
    assert np.array_equal(rgb, image[..., :3]) and np.array_equal(alpha, image[..., 3])


def test_font_draws_known_glyphs_and_clips():
    canvas = np.zeros((12, 40, 3), np.uint8)
    end = cmp.draw_text(canvas, 1, 1, "Hi", (255, 0, 0))
    assert end == 1 + 2 * cmp.ADVANCE
    h = canvas[1:8, 1:6, 0] > 0
    assert h[:, 0].all() and h[:, 4].all() and h[3].all() and not h[0, 2]   # an H
    assert cmp.text_width("abc") == 17
    cmp.draw_text(canvas, 35, 8, "~~~", (0, 255, 0), scale=2)  # clipped, unknown glyphs: '?'
    assert set(cmp._GLYPHS) >= set("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789./-_:()% ")


def test_lobe_curves_equal_an_orthographic_view_per_direction():
    registry = bundled()
    models = {m.id: (m, {}) for m in registry if m.id in ("lambert", "phong", "cook_torrance")}
    curves = cmp.lobe_curves(models, 40.0, angles=[-60.0, -10.0, 0.0, 40.0, 75.0])
    for mid, (model, params) in models.items():
        angles, values = curves[mid]
        for a, v in zip(angles, values):
            assert v == pytest.approx(cmp.lobe_orthographic(model, params, 40.0, a), rel=1e-9,
                                      abs=1e-12)
    # Lambert is flat: rho/pi * cos(incidence), whatever the outgoing direction.
    lam = curves["lambert"][1]
    assert np.allclose(lam, 0.8 / math.pi * math.cos(math.radians(40)), rtol=1e-9)
    # Phong peaks at the mirror direction, which leans towards +X.
    full = cmp.lobe_curves({"phong": models["phong"]}, 40.0)["phong"]
    assert full[0][np.argmax(full[1])] == pytest.approx(40.0, abs=1.0)


def test_polar_plot_image_and_svg():
    registry = bundled()
    curves = cmp.lobe_curves({"lambert": (registry["lambert"], {}),
                              "blinn_phong": (registry["blinn_phong"], {})}, 30.0)
    image = cmp.polar_plot_image(curves, 30.0, 300)
    assert image.dtype == np.uint8 and image.shape[1] == 300
    colors = {tuple(c) for c in image.reshape(-1, 3)}
    assert cmp.PALETTE[0] in colors and cmp.PALETTE[1] in colors
    svg = cmp.polar_svg(curves, 30.0)
    assert svg.startswith("<svg") and svg.count("<polyline") == 2 and "blinn_phong" in svg


def test_pareto_front_and_plot():
    points = [(1.0, 0.5), (2.0, 0.6), (3.0, 0.1), (0.5, 0.9), (4.0, 0.1), (5.0, 0.01)]
    assert cmp.pareto_front(points) == [3, 0, 2, 5]
    image = cmp.error_time_plot({"flat": [(0.01, 0.1, 0), (0.02, 0.05, 1)],
                                 "phong": [(0.05, 0.001, 0), (0.1, 0.0, 1)]}, "TEST")
    assert image.shape == (380, 560, 3) and (image != 255).any()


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
                                         **cmp.error_metrics(image, ref)}
    heat = {k: cmp.heat_map(c["image"], ref, np.ones((h, w), bool), 0.02) for k, c in cells.items()}
    curves = cmp.lobe_curves({"lambert": (registry["lambert"], {})}, 45.0)
    polar = cmp.polar_plot_image(curves, 45.0, w)
    sheet = cmp.compose_sheet(cells, ref, models=["lambert", "phong"], frequencies=["flat", "phong"],
                              title="T", reference_label=("CYCLES", "16 SPP"), polar=polar,
                              heat_maps=heat)
    assert sheet.dtype == np.uint8 and sheet.shape[1] == 8 + 5 * (w + 8)
    report = {"scene": {"file": "x.blend", "objects": ["A"], "lights": ["L"],
                        "resolution": [w, h]},
              "reference": {"samples": 16, "seconds": 1.0},
              "cells": [{k: v for k, v in c.items() if k != "image"} for c in cells.values()]}
    images = {"sheet": sheet, "reference": cmp.to_display(ref)}
    images.update({k: cmp.to_display(c["image"]) for k, c in cells.items()})
    images.update({("heat", *k): v for k, v in heat.items()})
    text = cmp.report_html(report, images, cmp.polar_svg(curves, 45.0))
    assert text.count("data:image/png;base64,") == 1 + 1 + 4 + 4
    assert "<svg" in text and "addEventListener('click'" in text
    assert "http://" not in text.replace("http://www.w3.org/2000/svg", "")  # self-contained
    assert 'data-value="0.01"' in text or 'data-value="0.0100000' in text
    assert "explorer.html" not in text  # no explorer written, no link
    report["files"] = {"explorer": str(tmp_path / "explorer.html")}
    linked = cmp.report_html(report, images, cmp.polar_svg(curves, 45.0))
    models = ",".join(dict.fromkeys(c["model"] for c in report["cells"]))
    assert f'<a href="explorer.html#models={models}">Open the model explorer</a>' in linked


def test_a_failed_cell_and_a_failed_reference_are_shown_as_failed():
    h, w = 24, 64
    ref = np.zeros((h, w, 3), np.float32)
    good = {"model": "lambert", "frequency": "flat", "image": ref + 0.1, "seconds": 0.01,
            **cmp.error_metrics(ref + 0.1, ref)}
    failed = {"model": "lambert", "frequency": "phong", "seconds": None, "bad": 0,
              "rmse": None, "max": None, "pixels": 0, "error": "its worker died 3 times"}
    cells = {("lambert", "flat"): good, ("lambert", "phong"): failed}
    sheet = cmp.compose_sheet(cells, ref, models=["lambert"], frequencies=["flat", "phong"],
                              title="T", reference_label=("CYCLES", "FAILED: X"))
    x, y = cmp.SHEET_PAD + w + cmp.SHEET_PAD, cmp.SHEET_HEAD
    tile = sheet[y:y + h, x:x + w]
    assert (tile == cmp.FAILED_CELL).all(-1).mean() > 0.5  # the red square...
    assert (tile == cmp.FAILED_TEXT).all(-1).any()  # ...saying FAILED
    assert cmp.cell_label(failed) == ("lambert / per pixel", "FAILED: its worker died 3 times")
    report = {"scene": {"file": "x.blend", "objects": ["A"], "lights": ["L"],
                        "resolution": [w, h]},
              "reference": {"samples": 4, "seconds": None, "error": "no Cycles"},
              "cells": [{k: v for k, v in c.items() if k != "image"} for c in cells.values()]}
    images = {"sheet": sheet, "reference": cmp.to_display(ref),
              ("lambert", "flat"): cmp.to_display(good["image"])}
    text = cmp.report_html(report, images)
    assert "FAILED: its worker died 3 times" in text and "FAILED: no Cycles" in text
    assert text.count("data:image/png;base64,") == 3
