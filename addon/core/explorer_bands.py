"""The explorer page's colour-band editor (a 2.79 / Blender ColorRamp: add, move, delete
stops, each stop's colour and alpha, the interpolation), as the page's script and styles."""

from .operations import COLORBAND_INTERPOLATIONS, MAX_COLORBAND_STOPS

BAND_CSS = """
.band { margin: 4px 0 6px 0; } .band canvas { background: none; cursor: pointer; touch-action: none; }
.band > .param .name { width: auto; margin-right: 8px; } .band .tools { margin: 3px 0; } .band .tools button { padding: 0 6px; margin-right: 4px; }
.band .tools input[type=number] { width: 64px; } .band .tools input[type=color] { width: 32px; height: 18px; padding: 0; border: 0; vertical-align: middle; }
"""

#: ``smBands``: the band's form on the page (the model file's [[position, [r, g, b, a]],
#: ...]), its check, its table for the emitted code (``table``: [position, r, g, b, a]
#: sorted stably by position, as ``inputs.Input`` sorts a band), its text in the URL, and
#: ``editor(options)``: the editor's element. The preview is drawn by the runtime's own
#: ``colorband`` (js_backend.JS_COLORBAND), so it shows what the shading reads.
BAND_JS = r"""
var smBands = (function () {
  "use strict";
  var MAX = %(max)d, LINEAR = %(linear)d, WIDTH = 256, PAD = 6, STRIP = 20, MARKS = 12;
  var RULE = "1 to " + MAX + " stops [position, [r, g, b, a]], each number within [0, 1]";
  function unit(x) { return typeof x === "number" && x >= 0 && x <= 1; }
  function valid(band) {
    return Array.isArray(band) && band.length >= 1 && band.length <= MAX && band.every(function (s) {
      return Array.isArray(s) && s.length === 2 && unit(s[0]) && Array.isArray(s[1]) &&
        s[1].length === 4 && s[1].every(unit);
    });
  }
  function sorted(band) {  // stable: stops at equal positions keep their order
    return band.map(function (s, k) { return [s, k]; })
      .sort(function (a, b) { return a[0][0] - b[0][0] || a[1] - b[1]; })
      .map(function (p) { return p[0]; });
  }
  function table(band) { return sorted(band).map(function (s) { return [s[0]].concat(s[1]); }); }
  function format(band) {
    return band.map(function (s) {
      return [s[0]].concat(s[1]).map(function (x) { return +x.toFixed(4); }).join(",");
    }).join(";");
  }
  function parse(text) {
    return text.split(";").map(function (t) { var n = t.split(",").map(Number); return [n[0], n.slice(1)]; });
  }
  function copy(band) { return band.map(function (s) { return [s[0], s[1].slice()]; }); }
  function hex(rgb, srgb) {
    return "#" + rgb.map(function (x) { return (256 + srgb(x)).toString(16).slice(1); }).join("");
  }
  function linear(text) {  // "#rrggbb" (sRGB) -> linear RGB
    return [1, 3, 5].map(function (k) {
      var v = parseInt(text.slice(k, k + 2), 16) / 255;
      return v <= 0.04045 ? v / 12.92 : Math.pow((v + 0.055) / 1.055, 2.4);
    });
  }

  // options: band() and set(band) (the state), interpolation() (an index, or absent:
  // linear), interpolationControl (an element, its drop-down), srgb(x) (0-255), id.
  function editor(o) {
    var root = document.createElement("div"), canvas = document.createElement("canvas");
    root.className = "band"; root.id = o.id;
    canvas.width = WIDTH; canvas.height = STRIP + MARKS; canvas.id = o.id + "-canvas";
    root.appendChild(canvas);
    var tools = document.createElement("div"), channels = document.createElement("div");
    tools.className = "tools";
    function button(name, text, title, onClick) {
      var b = document.createElement("button");
      b.id = o.id + "-" + name; b.textContent = text; b.title = title; b.type = "button";
      b.addEventListener("click", onClick); tools.appendChild(b); return b;
    }
    var selected = 0, shown = document.createElement("span");
    var add = button("add", "+", "Add a stop halfway to the next (as Blender's Add)", function () {
      var band = o.band(), k = selected, next = k + 1 < band.length ? k + 1 : k - 1;
      var at = next < 0 ? 0.5 : (band[k][0] + band[next][0]) / 2;
      insert(at);
    });
    var remove = button("delete", "\u2212", "Delete the selected stop", function () {
      var band = copy(o.band());
      if (band.length < 2) { return; }
      band.splice(selected, 1); selected = Math.max(0, selected - 1); o.set(band); refresh();
    });
    shown.className = "muted"; tools.appendChild(shown);
    var position = document.createElement("input");
    position.type = "number"; position.min = 0; position.max = 1; position.step = 0.001;
    position.id = o.id + "-position"; position.title = "Position of the selected stop";
    var picker = document.createElement("input");
    picker.type = "color"; picker.id = o.id + "-picker"; picker.title = "Colour of the selected stop (the sliders below are linear RGB)";
    tools.appendChild(document.createTextNode(" at ")); tools.appendChild(position); tools.appendChild(picker);
    root.appendChild(tools);
    var sliders = ["r", "g", "b", "a"].map(function (name, c) {
      var line = document.createElement("div"), label = document.createElement("span");
      var slider = document.createElement("input"), value = document.createElement("span");
      line.className = "channel"; label.className = "name"; label.textContent = name.toUpperCase();
      slider.type = "range"; slider.min = 0; slider.max = 1; slider.step = 0.001; slider.id = o.id + "-" + name;
      value.className = "value";
      slider.addEventListener("input", function () { setColour(c, Number(slider.value)); });
      line.appendChild(label); line.appendChild(slider); line.appendChild(value); channels.appendChild(line);
      return {slider: slider, value: value};
    });
    channels.className = "param"; root.appendChild(channels);
    if (o.interpolationControl) { root.appendChild(o.interpolationControl); }

    function insert(at) {
      var band = copy(o.band()), x = Math.round(Math.min(Math.max(at, 0), 1) * 1000) / 1000;
      if (band.length >= MAX) { return; }
      var rgba = colorband(table(band), o.interpolation ? o.interpolation() : LINEAR, x);
      band.push([x, rgba.map(function (v) { return Math.min(Math.max(v, 0), 1); })]);
      selected = band.length - 1;
      commit(band);
    }
    function commit(band) {  // sorted as the shading sorts it, the selection kept
      var stop = band[selected];
      band = sorted(band); selected = band.indexOf(stop); o.set(band); refresh();
    }
    function setColour(c, v) {
      var band = copy(o.band()); band[selected][1][c] = v; o.set(band); refresh();
    }
    function move(at) {
      var band = copy(o.band());
      band[selected][0] = Math.round(Math.min(Math.max(at, 0), 1) * 1000) / 1000;
      commit(band);
    }
    // a typed position applies when it is entered (not at each keystroke: "0." is not 0)
    position.addEventListener("change", function () { if (position.value !== "") { move(Number(position.value)); } });
    picker.addEventListener("input", function () {
      var band = copy(o.band()), rgb = linear(picker.value);
      band[selected][1] = rgb.concat([band[selected][1][3]]); o.set(band); refresh();
    });

    function xOf(p) { return PAD + p * (WIDTH - 2 * PAD); }
    function atOf(event) {
      var box = canvas.getBoundingClientRect();
      return (event.clientX - box.left - PAD) / (WIDTH - 2 * PAD);
    }
    var dragging = false;
    canvas.addEventListener("pointerdown", function (e) {
      var band = o.band(), best = -1, near = 8, x = e.clientX - canvas.getBoundingClientRect().left;
      band.forEach(function (s, k) { var dx = Math.abs(xOf(s[0]) - x); if (dx <= near) { near = dx; best = k; } });
      dragging = true;
      try { canvas.setPointerCapture(e.pointerId); } catch (err) { /* a synthetic pointer */ }
      if (best >= 0) { selected = best; refresh(); } else { insert(atOf(e)); }
    });
    canvas.addEventListener("pointermove", function (e) { if (dragging) { move(atOf(e)); } });
    canvas.addEventListener("pointerup", function () { dragging = false; });
    root.addEventListener("input", function (e) { if (e.target.tagName === "SELECT") { paint(); } });

    function paint() {
      var band = o.band(), rows = table(band), ctx = canvas.getContext("2d");
      var image = ctx.createImageData(WIDTH, STRIP), px = image.data;
      var kind = o.interpolation ? o.interpolation() : LINEAR;
      for (var x = 0; x < WIDTH; x++) {
        var rgba = colorband(rows, kind, (x + 0.5 - PAD) / (WIDTH - 2 * PAD));
        for (var y = 0; y < STRIP; y++) {
          var checker = ((x >> 2) + (y >> 2)) & 1 ? 0.35 : 0.2, k = 4 * (y * WIDTH + x);
          for (var c = 0; c < 3; c++) { px[k + c] = o.srgb(rgba[3] * rgba[c] + (1 - rgba[3]) * checker); }
          px[k + 3] = 255;
        }
      }
      ctx.clearRect(0, 0, WIDTH, STRIP + MARKS);
      ctx.putImageData(image, 0, 0);
      band.forEach(function (s, k) {
        var x = xOf(s[0]);
        ctx.beginPath(); ctx.moveTo(x, STRIP); ctx.lineTo(x - 5, STRIP + MARKS - 1); ctx.lineTo(x + 5, STRIP + MARKS - 1); ctx.closePath();
        ctx.fillStyle = hex(s[1].slice(0, 3), o.srgb); ctx.fill();
        ctx.strokeStyle = k === selected ? "#fadc5a" : "#888"; ctx.lineWidth = k === selected ? 2 : 1; ctx.stroke();
      });
    }
    function refresh() {
      var band = o.band();
      selected = Math.min(selected, band.length - 1);
      var stop = band[selected];
      shown.textContent = " stop " + (selected + 1) + " of " + band.length;
      remove.disabled = band.length < 2; add.disabled = band.length >= MAX;
      if (document.activeElement !== position) { position.value = stop[0]; }
      picker.value = hex(stop[1].slice(0, 3), o.srgb);
      sliders.forEach(function (s, c) { s.slider.value = stop[1][c]; s.value.textContent = (+stop[1][c]).toPrecision(3); });
      paint();
    }
    refresh();
    return root;
  }
  return {RULE: RULE, valid: valid, table: table, format: format, parse: parse, editor: editor};
})();
""" % {"max": MAX_COLORBAND_STOPS, "linear": COLORBAND_INTERPOLATIONS.index("linear")}
