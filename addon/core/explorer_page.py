"""The explorer page's fixed text: the HTML template, its style sheet and its script (the
controls, the plots and the lit sphere), into which ``explorer`` puts the models' data."""

CSS = """
body { background: #111215; color: #ddd; font-family: sans-serif; margin: 16px; font-size: 13px; }
h1 { font-size: 18px; margin: 0 0 8px 0; } h2 { font-size: 14px; margin: 4px 0; }
.row { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
.card { background: #1a1c20; border: 1px solid #2c2f36; padding: 10px; border-radius: 4px; }
.muted { color: #888; } .warning { color: #f0a040; } canvas { display: block; background: #181a1e; }
label { display: block; margin: 3px 0; } .param input[type=range] { width: 150px; }
.param span.value { display: inline-block; width: 56px; text-align: right; color: #aaa; }
.param { margin-top: 5px; } .param .name { display: inline-block; width: 140px; }
.param .channel .name { width: 24px; padding-left: 12px; color: #999; }
.swatch { display: inline-block; width: 12px; height: 12px; margin-right: 4px; vertical-align: middle; }
#models label { display: inline-block; margin-right: 12px; }
"""

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>Shading Models: model explorer</title>
<style>/*CSS*//*BAND_CSS*/</style></head><body>
<h1>Shading Models: model explorer</h1>
<p class="muted">Every number on this page is computed in your browser by JavaScript emitted
from each model file's formula (the same IR as the numpy software pass). Drag on the lobe plot
to set the incidence angle, on a sphere to move the light. The URL keeps the settings.</p>
<!--NOTICE-->
<div id="models" class="card"></div>
<div class="row" style="margin-top:12px">
  <div class="card"><h2>Lobes in the plane of incidence</h2>
    <canvas id="lobe" width="480" height="300"></canvas>
    <label>Incidence <input id="theta" type="range" min="0" max="89" step="1">
      <span id="theta_value"></span>&#176;</label></div>
  <div class="card"><h2>Directional albedo &#961;(&#952;<sub>i</sub>)</h2>
    <canvas id="albedo" width="480" height="300"></canvas>
    <p class="muted">Luminance of &#8747; f cos &#952;<sub>o</sub> d&#969; over the hemisphere; dashed: 1 (energy conservation).</p></div>
</div>
<div class="card" style="margin-top:12px">
  <label style="display:inline-block">Frequency <select id="freq">
    <option value="flat">flat (per face)</option><option value="gouraud">Gouraud (per vertex)</option>
    <option value="phong">per pixel</option></select></label>
  <label style="display:inline-block; margin-left:16px">Sphere segments <select id="res"></select></label>
  <label style="display:inline-block; margin-left:16px">Light irradiance E
    <input id="irradiance" type="range" min="0" max="10" step="0.01"> <span id="irradiance_value"></span> W/m&#178;</label>
  <span id="light_value" class="muted" style="margin-left:16px"></span>
</div>
<div id="spheres" class="row" style="margin-top:12px"></div>
<script>
/*RUNTIME*/
/*BANDS*/
var SM_CODE = {
/*CODE*/
};
var SM_MODELS = /*MODELS*/;
var SM_DATA = /*DATA*/;
/*UI*/
</script>
</body></html>
"""

UI_JS = r"""
(function () {
  "use strict";
  var byId = Object.create(null);  // model ids are user data: no inherited names
  SM_MODELS.forEach(function (m) { byId[m.id] = m; });

  // ---------------------------------------------------------------- evaluation
  function model(id) {
    var m = byId[id];
    if (!m) { throw new Error("unknown model '" + id + "' (models: " + Object.keys(byId).join(", ") + ")"); }
    return m;
  }
  function resolve(m, params) {
    var out = {};
    params = params || {};
    Object.keys(params).forEach(function (name) {
      if (!m.inputs.some(function (i) { return i.name === name; })) {
        throw new Error("model '" + m.id + "' has no parameter '" + name + "'");
      }
    });
    m.inputs.forEach(function (i) {
      var v = (i.name in params) ? params[i.name] : i.default;
      var bad = i.type === "enum" ? i.choices.indexOf(v) < 0 && !(v >= 0 && v < i.choices.length && v === Math.floor(v))
        : i.type === "color" ? !(v && v.length === 3 && Array.prototype.every.call(v, isFinite))
        : i.type === "colorband" ? !smBands.valid(v)
        : i.type === "bool" ? false : !isFinite(v);
      if (bad) {
        throw new Error("model '" + m.id + "': '" + i.name + "' must be " + (i.type === "enum" ?
          "one of " + i.choices.join(", ") : i.type === "color" ? "three numbers" :
          i.type === "colorband" ? smBands.RULE : "a number") + "; got " + JSON.stringify(v));
      }
      out[i.name] = v;
    });
    return out;
  }
  function pack(m, params) {
    var values = resolve(m, params), spec = {};
    m.inputs.forEach(function (i) { spec[i.name] = i; });
    return m.layout.map(function (slot) {
      var i = spec[slot[0]], v = values[slot[0]];
      if (i.type === "enum") { return typeof v === "number" ? v : i.choices.indexOf(v); }
      if (i.type === "bool") { return v ? 1 : 0; }
      if (i.type === "color") { return Number(v[slot[1]]); }
      if (i.type === "colorband") { return smBands.table(v); }
      return Number(v);
    });
  }
  function prepared(id, params) {
    var values = pack(model(id), params);  // checks the id and the parameters first
    return SM_CODE[id].prepare(values);
  }
  function three(x) { return (typeof x === "number") ? [x, x, x] : x; }

  function evaluate(id, params, N, L, V, E) {
    var u = prepared(id, params), d = new Float64Array(12), out = new Float64Array(6);
    var parts = [N, L, V, three(E)];
    for (var k = 0; k < 4; k++) { for (var c = 0; c < 3; c++) { d[3 * k + c] = parts[k][c]; } }
    SM_CODE[id].shade(u, d, out);
    return [out[0], out[1], out[2]];
  }

  // rho(theta_i) with the page's quadrature: f = radiance / cos(theta_i), E = 1, N = +Z.
  function albedo(id, params, thetas) {
    var u = prepared(id, params), shade = SM_CODE[id].shade, q = SM_DATA.quadrature;
    var d = new Float64Array(12), out = new Float64Array(6), n = q.weights.length;
    d[2] = 1; d[9] = d[10] = d[11] = 1;
    return (thetas || SM_DATA.albedo_angles).map(function (theta) {
      var t = theta * Math.PI / 180, ci = Math.cos(t), sum = [0, 0, 0];
      d[3] = -Math.sin(t); d[4] = 0; d[5] = ci;
      for (var k = 0; k < n; k++) {
        d[6] = q.directions[3 * k]; d[7] = q.directions[3 * k + 1]; d[8] = q.directions[3 * k + 2];
        shade(u, d, out);
        var w = q.weights[k] / ci;
        sum[0] += w * out[0]; sum[1] += w * out[1]; sum[2] += w * out[2];
      }
      return ci > 0 ? sum : [0, 0, 0];
    });
  }

  function luminance(c) {
    var w = SM_DATA.luminance;
    return w[0] * c[0] + w[1] * c[1] + w[2] * c[2];
  }

  // ---------------------------------------------------------------- state and the URL hash
  var state = {models: SM_DATA.default_models.slice(), params: {}, theta: 45,
               light: [-0.5, 0.5, Math.SQRT1_2], freq: "phong", res: SM_DATA.default_segments,
               irradiance: 2};
  SM_MODELS.forEach(function (m) { state.params[m.id] = resolve(m, {}); });

  function parseValue(i, text) {
    if (i.type === "bool") { return text === "1" || text === "true"; }
    if (i.type === "enum") { return text; }
    if (i.type === "color") { return text.split(",").map(Number); }
    if (i.type === "colorband") { return smBands.parse(text); }
    return Number(text);
  }
  function formatValue(i, v) {
    if (i.type === "bool") { return v ? "1" : "0"; }
    if (i.type === "color") { return v.map(function (x) { return +x.toFixed(4); }).join(","); }
    if (i.type === "colorband") { return smBands.format(v); }
    return String(v);
  }
  function readHash() {
    var text = location.hash.replace(/^#/, "");
    if (!text) { return; }
    text.split("&").forEach(function (pair) {
      var eq = pair.indexOf("="), key = decodeURIComponent(pair.slice(0, eq)),
          value = decodeURIComponent(pair.slice(eq + 1));
      if (key === "models") {
        state.models = value.split(",").filter(function (id) { return id in byId; });
      } else if (key === "theta") { state.theta = Math.min(89, Math.max(0, Number(value))); }
      else if (key === "light") {
        var l = value.split(",").map(Number), n = Math.hypot(l[0], l[1], l[2]);
        if (n > 0) { state.light = [l[0] / n, l[1] / n, l[2] / n]; }
      } else if (key === "freq") { state.freq = value; }
      else if (key === "res") { state.res = Number(value); }
      else if (key === "E") { state.irradiance = Number(value); }
      else if (key.indexOf(".") > 0) {
        var id = key.slice(0, key.indexOf(".")), name = key.slice(key.indexOf(".") + 1);
        var m = byId[id];
        var i = m && m.inputs.filter(function (x) { return x.name === name; })[0];
        var v = i && parseValue(i, value);
        if (i && (i.type !== "colorband" || smBands.valid(v))) { state.params[id][name] = v; }
      }
    });
  }
  function writeHash() {
    var parts = ["models=" + state.models.join(","), "theta=" + state.theta,
                 "light=" + state.light.map(function (x) { return +x.toFixed(4); }).join(","),
                 "freq=" + state.freq, "res=" + state.res, "E=" + (+state.irradiance.toFixed(4))];
    state.models.forEach(function (id) {
      model(id).inputs.forEach(function (i) {
        var v = state.params[id][i.name];
        if (formatValue(i, v) !== formatValue(i, i.default)) {
          parts.push(encodeURIComponent(id + "." + i.name) + "=" + encodeURIComponent(formatValue(i, v)));
        }
      });
    });
    history.replaceState(null, "", "#" + parts.join("&"));
  }

  // ---------------------------------------------------------------- drawing helpers
  function srgb(x) {
    x = x > 0 ? (x < 1 ? x : 1) : 0;
    return Math.round(255 * (x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055));
  }
  function color(id) { return SM_DATA.palette[state.models.indexOf(id) % SM_DATA.palette.length]; }
  function line(ctx, xs, ys, style, width, dash) {
    ctx.beginPath(); ctx.strokeStyle = style; ctx.lineWidth = width || 1;
    ctx.setLineDash(dash || []);
    for (var k = 0; k < xs.length; k++) { if (k) { ctx.lineTo(xs[k], ys[k]); } else { ctx.moveTo(xs[k], ys[k]); } }
    ctx.stroke(); ctx.setLineDash([]);
  }

  // The lobe: luminance of one light's radiance per unit irradiance towards each outgoing
  // angle of the plane of incidence, as compare.lobe_curves draws it.
  function lobeCurve(id) {
    var u = prepared(id, state.params[id]), shade = SM_CODE[id].shade;
    var d = new Float64Array(12), out = new Float64Array(6), t = state.theta * Math.PI / 180;
    d[2] = 1; d[3] = -Math.sin(t); d[5] = Math.cos(t); d[9] = d[10] = d[11] = 1;
    return SM_DATA.lobe_angles.map(function (a) {
      a = a * Math.PI / 180;
      d[6] = Math.sin(a); d[7] = 0; d[8] = Math.cos(a);
      shade(u, d, out);
      return luminance(out);
    });
  }
  var lobeGeometry = {};
  function drawLobes() {
    var canvas = document.getElementById("lobe"), ctx = canvas.getContext("2d");
    var w = canvas.width, h = canvas.height, cx = w / 2, cy = h - 50, radius = Math.min(w / 2, cy) - 12;
    lobeGeometry = {cx: cx, cy: cy};
    ctx.fillStyle = "#181a1e"; ctx.fillRect(0, 0, w, h);
    for (var f = 1; f <= 4; f++) {
      ctx.beginPath(); ctx.strokeStyle = "#464a52"; ctx.arc(cx, cy, f / 4 * radius, Math.PI, 2 * Math.PI); ctx.stroke();
    }
    for (var deg = -90; deg <= 90; deg += 30) {
      var r = deg * Math.PI / 180;
      line(ctx, [cx, cx + radius * Math.sin(r)], [cy, cy - radius * Math.cos(r)], "#464a52");
    }
    var t = state.theta * Math.PI / 180;
    line(ctx, [cx, cx - radius * Math.sin(t)], [cy, cy - radius * Math.cos(t)], "#fadc5a", 2, [6, 6]);
    var curves = state.models.map(lobeCurve), peak = 0;
    curves.forEach(function (c) { c.forEach(function (v) { if (v > peak && isFinite(v)) { peak = v; } }); });
    if (!(peak > 0)) { peak = 1; }
    curves.forEach(function (c, k) {
      var xs = [], ys = [];
      c.forEach(function (v, j) {
        var a = SM_DATA.lobe_angles[j] * Math.PI / 180, rr = Math.min(Math.max(v / peak, 0), 1.05) * radius;
        xs.push(cx + rr * Math.sin(a)); ys.push(cy - rr * Math.cos(a));
      });
      line(ctx, xs, ys, color(state.models[k]), 2);
    });
    ctx.fillStyle = "#aaa"; ctx.font = "12px sans-serif";
    ctx.fillText("radius: radiance / irradiance E (f cos \u03b8i), peak " + peak.toPrecision(3) +
                 " 1/sr: BRDF f = " + (peak / Math.cos(t)).toPrecision(3) + " 1/sr", 8, cy + 20);
    state.models.forEach(function (id, k) {
      ctx.fillStyle = color(id); ctx.fillRect(8 + 150 * k, cy + 32, 12, 4);
      ctx.fillStyle = "#ddd"; ctx.fillText(model(id).name, 24 + 150 * k, cy + 38);
    });
    document.getElementById("theta_value").textContent = state.theta;
  }

  var albedoCache = Object.create(null);
  function drawAlbedo() {
    var canvas = document.getElementById("albedo"), ctx = canvas.getContext("2d");
    var w = canvas.width, h = canvas.height, left = 44, right = w - 12, top = 12, bottom = h - 40;
    ctx.fillStyle = "#181a1e"; ctx.fillRect(0, 0, w, h);
    var curves = state.models.map(function (id) {  // the light and the sphere do not change it
      var key = JSON.stringify(state.params[id]);
      if (!albedoCache[id] || albedoCache[id].key !== key) {
        albedoCache[id] = {key: key, curve: albedo(id, state.params[id]).map(luminance)};
      }
      return albedoCache[id].curve;
    });
    var hi = 1.2;
    curves.forEach(function (c) { c.forEach(function (v) { if (isFinite(v) && v * 1.1 > hi) { hi = v * 1.1; } }); });
    function px(theta) { return left + theta / 90 * (right - left); }
    function py(v) { return bottom - v / hi * (bottom - top); }
    ctx.fillStyle = "#aaa"; ctx.font = "11px sans-serif";
    for (var t = 0; t <= 90; t += 15) {
      line(ctx, [px(t), px(t)], [top, bottom], "#2c2f36"); ctx.fillText(t + "\u00b0", px(t) - 8, bottom + 14);
    }
    var step = hi > 3 ? 1 : 0.25;
    for (var v = 0; v <= hi; v += step) {
      line(ctx, [left, right], [py(v), py(v)], "#2c2f36"); ctx.fillText(v.toFixed(2), 4, py(v) + 4);
    }
    line(ctx, [left, right], [py(1), py(1)], "#888", 1, [5, 5]);
    line(ctx, [px(state.theta), px(state.theta)], [top, bottom], "#fadc5a", 1, [3, 3]);
    curves.forEach(function (c, k) {
      line(ctx, SM_DATA.albedo_angles.map(px), c.map(py), color(state.models[k]), 2);
      var peak = Math.max.apply(null, c), at = SM_DATA.albedo_angles[c.indexOf(peak)];
      ctx.fillStyle = color(state.models[k]);
      ctx.fillText(model(state.models[k]).name + ": max " + peak.toFixed(3) + " at " + at + "\u00b0",
                   left + 8, top + 14 + 14 * k);
    });
    ctx.fillStyle = "#aaa";
    ctx.fillText("angle of incidence \u03b8i", (left + right) / 2 - 50, bottom + 30);
  }

  // The lit sphere, orthographic, seen along -Z, under one sun towards state.light.
  function renderSphere(id, canvas) {
    var size = canvas.width, ctx = canvas.getContext("2d"), image = ctx.createImageData(size, size);
    var pixels = image.data, half = size / 2, radius = half - 4;
    var u = prepared(id, state.params[id]), shade = SM_CODE[id].shade;
    var d = new Float64Array(12), out = new Float64Array(6), E = state.irradiance;
    d[3] = state.light[0]; d[4] = state.light[1]; d[5] = state.light[2];
    d[8] = 1; d[9] = d[10] = d[11] = E;
    for (var k = 0; k < pixels.length; k += 4) { pixels[k] = 24; pixels[k + 1] = 26; pixels[k + 2] = 30; pixels[k + 3] = 255; }
    function put(k, r, g, b) { pixels[k] = srgb(r); pixels[k + 1] = srgb(g); pixels[k + 2] = srgb(b); }
    if (state.freq === "phong") {
      for (var y = 0; y < size; y++) {
        var ny = (half - y - 0.5) / radius;
        for (var x = 0; x < size; x++) {
          var nx = (x + 0.5 - half) / radius, rr = nx * nx + ny * ny;
          if (rr > 1) { continue; }
          d[0] = nx; d[1] = ny; d[2] = Math.sqrt(1 - rr);
          shade(u, d, out);
          put(4 * (y * size + x), out[3], out[4], out[5]);
        }
      }
    } else {
      var mesh = SM_DATA.spheres[state.res] || SM_DATA.spheres[SM_DATA.default_segments];
      var flat = state.freq === "flat", normals = flat ? mesh.face_normals : mesh.positions;
      var count = normals.length / 3, colors = new Float64Array(3 * count);
      for (var i = 0; i < count; i++) {
        d[0] = normals[3 * i]; d[1] = normals[3 * i + 1]; d[2] = normals[3 * i + 2];
        shade(u, d, out);
        colors[3 * i] = out[3]; colors[3 * i + 1] = out[4]; colors[3 * i + 2] = out[5];
      }
      var p = mesh.positions, tri = mesh.triangles;
      for (var t = 0; t < tri.length; t += 3) {
        var a = tri[t], b = tri[t + 1], c = tri[t + 2];
        var ax = p[3 * a], ay = p[3 * a + 1], bx = p[3 * b], by = p[3 * b + 1], cx = p[3 * c], cy = p[3 * c + 1];
        var area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
        if (!(area > 0)) { continue; }  // back-facing (or degenerate): the sphere is convex
        var x0 = Math.max(0, Math.floor(half + radius * Math.min(ax, bx, cx))),
            x1 = Math.min(size - 1, Math.ceil(half + radius * Math.max(ax, bx, cx))),
            y0 = Math.max(0, Math.floor(half - radius * Math.max(ay, by, cy))),
            y1 = Math.min(size - 1, Math.ceil(half - radius * Math.min(ay, by, cy)));
        var face = mesh.faces[t / 3];
        for (var yy = y0; yy <= y1; yy++) {
          var sy = (half - yy - 0.5) / radius;
          for (var xx = x0; xx <= x1; xx++) {
            var sx = (xx + 0.5 - half) / radius;
            var w0 = ((bx - sx) * (cy - sy) - (by - sy) * (cx - sx)) / area,
                w1 = ((cx - sx) * (ay - sy) - (cy - sy) * (ax - sx)) / area, w2 = 1 - w0 - w1;
            if (w0 < 0 || w1 < 0 || w2 < 0) { continue; }
            var k4 = 4 * (yy * size + xx);
            if (flat) { put(k4, colors[3 * face], colors[3 * face + 1], colors[3 * face + 2]); }
            else {
              put(k4, w0 * colors[3 * a] + w1 * colors[3 * b] + w2 * colors[3 * c],
                  w0 * colors[3 * a + 1] + w1 * colors[3 * b + 1] + w2 * colors[3 * c + 1],
                  w0 * colors[3 * a + 2] + w1 * colors[3 * b + 2] + w2 * colors[3 * c + 2]);
            }
          }
        }
      }
    }
    ctx.putImageData(image, 0, 0);
  }

  // ---------------------------------------------------------------- the controls
  function sliderRange(i) {
    var lo = i.min !== null ? i.min : Math.min(0, -2 * Math.abs(Number(i.default) || 1));
    var hi = i.soft_max !== null ? i.soft_max : (i.max !== null ? i.max : Math.max(1, 2 * Math.abs(Number(i.default))));
    return [lo, hi];
  }
  function paramControl(id, i, onChange) {
    var row = document.createElement("div"), label = document.createElement("span");
    row.className = "param"; row.title = i.description || i.name;
    label.className = "name"; label.textContent = i.name;
    row.appendChild(label);
    var value = state.params[id][i.name];
    function control(kind) {
      var input = document.createElement(kind);
      input.id = "p-" + id + "-" + i.name; input.setAttribute("data-param", i.name);
      return input;
    }
    if (i.type === "colorband") {
      var interpolation = model(id).inputs.filter(function (x) { return x.name === i.name + "_interpolation"; })[0];
      row.appendChild(smBands.editor({
        band: function () { return state.params[id][i.name]; },
        set: function (band) { state.params[id][i.name] = band; onChange(); },
        interpolation: interpolation && function () { return interpolation.choices.indexOf(state.params[id][interpolation.name]); },
        interpolationControl: interpolation && paramControl(id, interpolation, onChange),
        srgb: srgb, id: "band-" + id + "-" + i.name}));
    } else if (i.type === "enum") {
      var select = control("select");
      i.choices.forEach(function (c) { var o = document.createElement("option"); o.value = o.textContent = c; select.appendChild(o); });
      select.value = value;
      select.addEventListener("input", function () { state.params[id][i.name] = select.value; onChange(); });
      row.appendChild(select);
    } else if (i.type === "bool") {
      var box = control("input");
      box.type = "checkbox"; box.checked = !!value;
      box.addEventListener("input", function () { state.params[id][i.name] = box.checked; onChange(); });
      row.appendChild(box);
    } else {
      var range = sliderRange(i), channels = i.type === "color" ? 3 : 1, swatch = null;
      if (channels === 3) {
        swatch = document.createElement("span"); swatch.className = "swatch"; row.appendChild(swatch);
      }
      var paint = function () {
        if (swatch) { var v = state.params[id][i.name]; swatch.style.background = "rgb(" + v.map(srgb).join(",") + ")"; }
      };
      paint();
      for (var c = 0; c < channels; c++) {
        (function (c) {
          var slider = control("input"), shown = document.createElement("span");
          if (channels === 3) { slider.id += "-" + c; }
          slider.type = "range"; slider.min = range[0]; slider.max = range[1];
          slider.step = i.type === "int" ? 1 : (range[1] - range[0]) / 1000;
          slider.value = channels === 3 ? value[c] : value;
          shown.className = "value";
          function show() { var v = state.params[id][i.name]; shown.textContent = (+(channels === 3 ? v[c] : v)).toPrecision(3); }
          slider.addEventListener("input", function () {
            if (channels === 3) { state.params[id][i.name] = state.params[id][i.name].slice(); state.params[id][i.name][c] = Number(slider.value); }
            else { state.params[id][i.name] = Number(slider.value); }
            show(); paint(); onChange();
          });
          show();
          var line = row;
          if (channels === 3) {
            line = document.createElement("div"); line.className = "channel";
            var ch = document.createElement("span"); ch.className = "name"; ch.textContent = "RGB"[c];
            line.appendChild(ch); row.appendChild(line);
          }
          line.appendChild(slider); line.appendChild(shown);
        })(c);
      }
    }
    return row;
  }

  // A change redraws at the next frame. While parameters keep changing (a slider or a band
  // stop dragged), the albedo curve, thousands of evaluations per angle, waits until they
  // rest for ALBEDO_REST ms; the lobes and the spheres follow every change.
  var pending = false, albedoTimer = null, ALBEDO_REST = 150;
  function changed() {
    writeHash();
    if (!pending) { pending = true; requestAnimationFrame(function () { pending = false; draw(true); }); }
  }
  function albedoStale() {
    return state.models.some(function (id) {
      return !albedoCache[id] || albedoCache[id].key !== JSON.stringify(state.params[id]);
    });
  }

  function lightFromCanvas(canvas, event) {
    var box = canvas.getBoundingClientRect(), half = canvas.width / 2, radius = half - 4;
    var x = (event.clientX - box.left - half) / radius, y = (half - (event.clientY - box.top)) / radius;
    var rr = x * x + y * y;
    if (rr > 1) { var s = 1 / Math.sqrt(rr); x *= s; y *= s; rr = 1; }
    state.light = [x, y, Math.sqrt(Math.max(0, 1 - rr))];
    changed();
  }
  function dragging(canvas, onMove) {
    var down = false;
    canvas.addEventListener("pointerdown", function (e) {
      down = true;
      try { canvas.setPointerCapture(e.pointerId); } catch (err) { /* a synthetic pointer */ }
      onMove(e);
    });
    canvas.addEventListener("pointermove", function (e) { if (down) { onMove(e); } });
    canvas.addEventListener("pointerup", function () { down = false; });
  }

  function buildSpheres() {
    var holder = document.getElementById("spheres");
    holder.innerHTML = "";
    state.models.forEach(function (id) {
      var m = model(id), card = document.createElement("div"), title = document.createElement("h2");
      card.className = "card"; card.id = "model-" + id;
      var swatch = document.createElement("span"); swatch.className = "swatch"; swatch.style.background = color(id);
      title.appendChild(swatch); title.appendChild(document.createTextNode(m.name + (m.year ? " (" + m.year + ")" : "")));
      title.title = m.summary;
      var canvas = document.createElement("canvas");
      canvas.width = canvas.height = SM_DATA.sphere_size; canvas.id = "sphere-" + id; canvas.className = "sphere";
      dragging(canvas, function (e) { lightFromCanvas(canvas, e); });
      card.appendChild(title); card.appendChild(canvas);
      var inEditor = {};  // a band's interpolation is a drop-down of its editor
      m.inputs.forEach(function (i) { if (i.type === "colorband") { inEditor[i.name + "_interpolation"] = true; } });
      m.inputs.forEach(function (i) { if (!inEditor[i.name]) { card.appendChild(paramControl(id, i, changed)); } });
      holder.appendChild(card);
    });
  }
  function buildModelPicker() {
    var holder = document.getElementById("models");
    holder.innerHTML = "<b>Models:</b> ";
    SM_MODELS.forEach(function (m) {
      var label = document.createElement("label"), box = document.createElement("input");
      box.type = "checkbox"; box.id = "show-" + m.id; box.checked = state.models.indexOf(m.id) >= 0;
      box.addEventListener("input", function () {
        state.models = SM_MODELS.map(function (x) { return x.id; }).filter(function (x) {
          return document.getElementById("show-" + x).checked;
        });
        buildSpheres(); changed();
      });
      label.title = m.summary; label.appendChild(box); label.appendChild(document.createTextNode(" " + m.name));
      holder.appendChild(label);
    });
  }

  function draw(live) {
    drawLobes();
    clearTimeout(albedoTimer);
    if (live && albedoStale()) { albedoTimer = setTimeout(drawAlbedo, ALBEDO_REST); } else { drawAlbedo(); }
    state.models.forEach(function (id) {
      var canvas = document.getElementById("sphere-" + id);
      if (canvas) { renderSphere(id, canvas); }
    });
    document.getElementById("irradiance_value").textContent = state.irradiance.toFixed(2);
    document.getElementById("light_value").textContent = "light towards (" +
      state.light.map(function (x) { return x.toFixed(2); }).join(", ") + ")";
  }

  function setup() {
    readHash();
    buildModelPicker();
    buildSpheres();
    var theta = document.getElementById("theta");
    theta.value = state.theta;
    theta.addEventListener("input", function () { state.theta = Number(theta.value); changed(); });
    var lobe = document.getElementById("lobe");
    dragging(lobe, function (e) {
      var box = lobe.getBoundingClientRect(), x = e.clientX - box.left, y = e.clientY - box.top;
      var t = Math.atan2(lobeGeometry.cx - x, lobeGeometry.cy - y) * 180 / Math.PI;
      state.theta = Math.round(Math.min(89, Math.max(0, t))); theta.value = state.theta; changed();
    });
    var freq = document.getElementById("freq");
    freq.value = state.freq;
    freq.addEventListener("input", function () { state.freq = freq.value; changed(); });
    var res = document.getElementById("res");
    Object.keys(SM_DATA.spheres).forEach(function (s) {
      var o = document.createElement("option"); o.value = s; o.textContent = s + " x " + Math.max(2, Math.floor(s / 2));
      res.appendChild(o);
    });
    res.value = String(state.res);
    res.addEventListener("input", function () { state.res = Number(res.value); changed(); });
    var irradiance = document.getElementById("irradiance");
    irradiance.value = state.irradiance;
    irradiance.addEventListener("input", function () { state.irradiance = Number(irradiance.value); changed(); });
    draw();
  }

  window.shadingModels = {
    lobe: lobeCurve,  // the lobe plot's values of a shown model
    models: SM_MODELS.map(function (m) { return {id: m.id, name: m.name, year: m.year, summary: m.summary, inputs: m.inputs}; }),
    evaluate: evaluate,
    albedo: albedo,
    renderSphere: renderSphere,
    state: state,
    draw: draw
  };
  setup();
})();
"""
