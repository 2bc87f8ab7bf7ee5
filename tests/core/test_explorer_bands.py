"""The explorer's colour-band editor (core/explorer_bands.py) in a real headless Chromium:
a band edited through the page, as a user's events (a press on the band adds a stop and a
drag moves it, the RGBA sliders and the colour picker, the Add and Delete buttons, the
interpolation's drop-down), then the per-pixel sphere against the numpy pass and the lobe
against the numpy backend with the band the page ended with; the URL reopens that band.
Skips without Chromium, as the explorer's other browser tests."""

import html
import json
import math
import subprocess
import sys
import urllib.parse

import numpy as np
import pytest

from addon.core import brdf, bundled, shade_points
from addon.core.colour import to_display
from addon.core.explorer import explorer_html
from addon.core.lighting import Light, View
from addon.core.lobes import LOBE_ANGLES, LUMINANCE
from addon.core.looks import Look
from addon.core.program import Lowering, Program
from tests import browser
from tests.core.test_explorer import REPO, WINDOW, pre

MODEL = "blender_internal"
BAND = f"band-{MODEL}-diffuse_ramp"
LIGHT = [-0.48, 0.6, 0.64]
E = 1.5
THETA = 30
PAD, WIDTH = 6, 256  # the editor's canvas: a stop at p is drawn at PAD + p (WIDTH - 2 PAD)

EDIT = """
<script>
(function () {
  var sm = window.shadingModels, out = {}, band = "%(band)s", model = "%(model)s";
  function x(p) { return %(pad)s + p * (%(width)s - 2 * %(pad)s); }
  function press(element, kinds, xs) {
    var box = element.getBoundingClientRect();
    kinds.forEach(function (kind, k) {
      element.dispatchEvent(new PointerEvent(kind, {clientX: box.left + xs[k], clientY: box.top + 10,
                                                    pointerId: 1, bubbles: true}));
    });
  }
  function set(id, value, kind) {
    var e = document.getElementById(id); e.value = value; e.dispatchEvent(new Event(kind || "input", {bubbles: true}));
  }
  out.lobe_before = sm.lobe(model);
  var on = document.getElementById("p-" + model + "-use_diffuse_ramp");
  on.checked = true; on.dispatchEvent(new Event("input"));
  var canvas = document.getElementById(band + "-canvas");
  // a press between the stops adds one there; dragging moves it
  press(canvas, ["pointerdown", "pointermove", "pointerup"], [x(0.5), x(0.35), x(0.35)]);
  out.after_drag = JSON.parse(JSON.stringify(sm.state.params[model].diffuse_ramp));
  set(band + "-r", 0.9); set(band + "-g", 0.2); set(band + "-b", 0.1); set(band + "-a", 1);
  // Add: halfway from the selected stop to the next; its colour from the picker (sRGB)
  document.getElementById(band + "-add").click();
  set(band + "-picker", "#3366ff");
  out.after_add = JSON.parse(JSON.stringify(sm.state.params[model].diffuse_ramp));
  // select the last stop (a press on its marker) and delete it
  press(canvas, ["pointerdown", "pointerup"], [x(1), x(1)]);
  document.getElementById(band + "-delete").click();
  set("p-" + model + "-diffuse_ramp_interpolation", "constant");
  set(band + "-position", 0.3, "change");  // the selected stop (the one before the deleted) typed in
  out.band = sm.state.params[model].diffuse_ramp;
  out.params = sm.state.params[model];
  out.lobe = sm.lobe(model);
  out.hash = location.hash;
  var sphere = document.createElement("canvas");
  sphere.width = sphere.height = 256;
  sm.state.freq = "phong"; sm.state.light = %(light)s; sm.state.irradiance = %(E)s;
  sm.renderSphere(model, sphere);
  var data = sphere.getContext("2d").getImageData(0, 0, 256, 256).data, rgb = [];
  for (var k = 0; k < data.length; k += 4) { rgb.push(data[k], data[k + 1], data[k + 2]); }
  out.sphere = rgb;
  out.preview = Array.from(canvas.getContext("2d").getImageData(0, 10, 256, 1).data);
  var p = document.createElement("pre"); p.id = "sm-bands"; p.textContent = JSON.stringify(out);
  document.body.appendChild(p);
})();
</script>
""" % {"band": BAND, "model": MODEL, "pad": PAD, "width": WIDTH, "light": json.dumps(LIGHT), "E": E}

READ = """
<script>
(function () {
  var sm = window.shadingModels, p = document.createElement("pre"); p.id = "sm-bands";
  p.textContent = JSON.stringify({params: sm.state.params["%s"],
    editor: document.getElementById("%s") !== null});
  document.body.appendChild(p);
})();
</script>
""" % (MODEL, BAND)


def page(tmp_path, script, name):
    text = explorer_html(bundled(colorbands=True)).replace("</body>", script + "</body>")
    path = tmp_path / f"{name}.html"
    path.write_text(text, encoding="utf-8")
    return path


def linear(byte):
    v = byte / 255
    return v / 12.92 if v <= 0.04045 else ((v + 0.055) / 1.055) ** 2.4


@pytest.fixture(scope="module")
def edited(tmp_path_factory):
    path = page(tmp_path_factory.mktemp("bands"), EDIT, "edit")
    dom, console = browser.dump_dom(f"{path.as_uri()}#models={MODEL}&theta={THETA}",
                                    f"--window-size={WINDOW[0]},{WINDOW[1]}")
    return {"console": console, **pre(dom, "sm-bands"), "path": path}


@browser.needs_chromium
def test_the_editor_adds_moves_colours_and_deletes_stops(edited):
    assert edited["console"] == []
    black = [0.0, 0.0, 0.0, 0.0]
    # the press at 0.5 added a stop with the band's colour there (linear: grey, alpha 0.5),
    # the drag took it to 0.35
    (p0, c0), (p1, c1), (p2, c2) = edited["after_drag"]
    assert (p0, c0, p2, c2) == (0.0, black, 1.0, [1.0, 1.0, 1.0, 1.0])
    assert p1 == pytest.approx(0.35, abs=1e-9) and c1 == pytest.approx([0.5] * 4, abs=1e-9)
    # Add put a stop halfway to the next (0.675), coloured by the picker in linear RGB
    positions = [s[0] for s in edited["after_add"]]
    assert positions == pytest.approx([0.0, 0.35, 0.675, 1.0], abs=1e-9)
    assert edited["after_add"][1][1] == pytest.approx([0.9, 0.2, 0.1, 1.0], abs=1e-9)
    assert edited["after_add"][2][1] == pytest.approx(
        [linear(0x33), linear(0x66), linear(0xff), 1.0], abs=1e-9)
    # the stop at 1 deleted; the one selected after it (the blue) typed to 0.3, so the band
    # is sorted again: black, blue, red
    (q0, d0), (q1, d1), (q2, d2) = edited["band"]
    assert [q0, q1, q2] == pytest.approx([0.0, 0.3, 0.35], abs=1e-9)
    assert d0 == black and d1 == edited["after_add"][2][1] and d2 == edited["after_add"][1][1]
    assert edited["params"]["diffuse_ramp_interpolation"] == "constant"
    assert edited["params"]["use_diffuse_ramp"] is True


def numpy_params(edited):
    """The page's parameters of the model, as the numpy pass takes them."""
    model = bundled(colorbands=True)[MODEL]
    return model, model.resolve(edited["params"])


@browser.needs_chromium
def test_the_sphere_follows_the_edited_band_as_the_numpy_pass(edited):
    """Every pixel of the per-pixel sphere is the numpy pass's colour (one sun, an
    orthographic view) with the band the page ended with, sRGB-encoded as the comparison
    sheet encodes it: within 1/255 (the last rounding), as the explorer's sphere test."""
    model, params = numpy_params(edited)
    pixels = np.array(edited["sphere"], np.uint8).reshape(256, 256, 3)
    centre = (np.arange(256) + 0.5 - 128) / 124
    x, y = np.meshgrid(centre, -centre)
    inside = x * x + y * y <= 1
    normals = np.stack([x, y, np.sqrt(np.maximum(0, 1 - x * x - y * y))], -1)[inside]
    light = np.array(LIGHT) / np.linalg.norm(LIGHT)
    sun = Light("SUN", E, direction=tuple(-light))
    colors = shade_points(model, normals, normals, [sun], View(direction=(0, 0, -1), orthographic=True),
                          params, dtype=np.float64).colors
    want = to_display(colors[None])[0].astype(int)
    got = pixels[inside].astype(int)
    assert np.abs(got - want).max() <= 1
    assert np.mean(got == want) > 0.99
    # the band shows: the same sphere with the ramp off is another picture
    off = shade_points(model, normals, normals, [sun], View(direction=(0, 0, -1), orthographic=True),
                       {**params, "use_diffuse_ramp": False}, dtype=np.float64).colors
    assert np.mean(np.any(to_display(off[None])[0].astype(int) != got, axis=-1)) > 0.5


@browser.needs_chromium
def test_the_lobe_and_the_preview_follow_the_band(edited):
    """The lobe's values after the edits are the numpy backend's for that band (luminance
    of one light's colour per unit irradiance, the page's incidence angle); before them
    (ramp off) another curve. The editor's preview is the band: constant, so black (alpha
    0: the checkerboard) up to 0.3, then the blue stop, then the red."""
    model, params = numpy_params(edited)
    alone, _ = brdf.one_light(model)
    lowering = Lowering(Look(model, params).bindings(), {d: 3 for d in brdf.DIRECTION_INPUTS})
    program = Program.compile(list(lowering.lower(alone)))
    t, angles = math.radians(THETA), np.radians(LOBE_ANGLES)
    count = len(angles)
    inputs = {"N": np.tile([0.0, 0.0, 1.0], (count, 1)),
              "L": np.tile([-math.sin(t), 0.0, math.cos(t)], (count, 1)),
              "V": np.stack([np.sin(angles), np.zeros(count), np.cos(angles)], -1),
              "E": np.ones((count, 3))}
    want = program.run(inputs, count, np.float64) @ np.array(LUMINANCE)
    np.testing.assert_allclose(edited["lobe"], want, rtol=1e-9, atol=1e-15)
    assert np.abs(np.array(edited["lobe_before"]) - want).max() > 0.01 * want.max()
    row = np.array(edited["preview"]).reshape(256, 4)[:, :3]

    def at(p):
        return row[int(PAD + p * (WIDTH - 2 * PAD))]

    blue = [0x33, 0x66, 0xff]  # the picker's colour, shown as it was picked
    checker = {int(v) for v in to_display(np.array([[[0.2] * 3, [0.35] * 3]]))[0, :, 0]}
    assert np.ptp(at(0.2)) == 0 and int(at(0.2)[0]) in checker  # alpha 0: the checkerboard
    assert np.abs(at(0.32) - blue).max() <= 1
    red = to_display(np.array([[[0.9, 0.2, 0.1]]]))[0, 0].astype(int)
    assert np.abs(at(0.8) - red).max() <= 1


@browser.needs_chromium
def test_the_url_reopens_the_edited_band(edited, tmp_path):
    path = page(tmp_path, READ, "read")
    link = html.unescape(edited["hash"])  # the DOM dump escapes the pre's text
    assert "blender_internal.diffuse_ramp=0,0,0,0,0;0.3," in urllib.parse.unquote(link)
    dom, console = browser.dump_dom(path.as_uri() + link)
    assert console == []
    reopened = pre(dom, "sm-bands")
    assert reopened["editor"]

    def flat(band):
        return [v for position, rgba in band for v in (position, *rgba)]

    # the URL keeps 4 decimals, as for the colours
    assert flat(reopened["params"]["diffuse_ramp"]) == pytest.approx(flat(edited["band"]), abs=5e-5)
    assert reopened["params"]["diffuse_ramp_interpolation"] == "constant"


def test_explore_gives_the_page_the_models_bands(tmp_path):
    """``addon explore`` shows the model as its file declares it: the registry's form has
    no band (the Blender side cannot carry one yet), the page does."""
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "addon", "explore", "--models", MODEL,
                             "--out", str(out)], cwd=REPO, capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    text = (out / "explorer.html").read_text(encoding="utf-8")
    assert '"name":"diffuse_ramp","type":"colorband"' in text
    assert '"name":"specular_ramp","type":"colorband"' in text
    assert "diffuse_ramp" not in bundled()[MODEL].inputs  # the registry's default form
    assert "diffuse_ramp" in bundled(colorbands=True)[MODEL].inputs  # what explore gives
