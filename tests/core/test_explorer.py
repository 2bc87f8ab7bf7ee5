"""The model explorer: the JavaScript backend emitted from the IR, and the page in a real
headless Chromium (no console errors; evaluate equals the numpy backend in float64; the
controls change the plots they should and only those; a user's model gets its sliders)."""

import json
import math
import subprocess
import sys
import textwrap
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from addon.core import brdf, bundled, js_backend, operations, program
from addon.core.colour import to_display
from addon.core.imageio import read_png
from addon.core.explorer import PAGE_ALBEDO_NODES, explorer_html
from tests import browser

REPO = Path(__file__).resolve().parents[2]
#: Every scalar operation the numpy backend runs (a ufunc, or a function with a mask).
NUMPY_OPERATIONS = set(operations.KERNELS) | set(operations.UFUNCS)
SAMPLES_PER_MODEL = 1000
PARAMETER_SETS = 50  # x 20 directions each: one numpy program per parameter set
RELATIVE = 1e-9


# ------------------------------------------------------------------ the backend, no browser

def test_every_numpy_operation_has_javascript():
    """The table covers every scalar operation the numpy backend runs: an operation added
    to operations.py without its JavaScript fails here, not as a NaN in the page."""
    assert NUMPY_OPERATIONS == set(js_backend.JS_OPERATIONS)


def test_an_operation_without_javascript_raises_when_emitted(monkeypatch):
    monkeypatch.delitem(js_backend.JS_OPERATIONS, "exp")
    model = bundled()["cook_torrance"]  # its Beckmann D has an exp
    parameters = {n: model.inputs[n].ir_type for n in brdf.parameter_inputs(model)}
    with pytest.raises(js_backend.JsBackendError, match="no operation 'exp'"):
        js_backend.emit(list(brdf.directional(model)), parameters, brdf.DIRECTION_INPUTS)


def test_a_model_the_backend_cannot_emit_is_left_out_and_the_page_says_why(monkeypatch):
    monkeypatch.delitem(js_backend.JS_OPERATIONS, "exp")
    messages = []
    page = explorer_html(bundled(), messages.append)
    assert "explorer: left out cook_torrance: the JavaScript backend has no operation 'exp'" \
        in [m[:len("explorer: left out cook_torrance: the JavaScript backend has no operation 'exp'")]
            for m in messages]
    assert not any("lambert" in m for m in messages)
    assert "Not shown: cook_torrance: the JavaScript backend has no operation &#x27;exp&#x27;" in page
    assert '"lambert": {prepare:' in page and '"cook_torrance": {prepare:' not in page


def test_literals_parse_back_to_the_same_double():
    assert js_backend.literal(0.1) == "0.1"
    assert js_backend.literal(-2.5) == "(-2.5)"  # so that '-{0}' never makes '--2.5'
    assert js_backend.literal(math.inf) == "Infinity"
    assert js_backend.literal(-math.inf) == "(-Infinity)"
    assert js_backend.literal(math.nan) == "NaN"
    assert float(js_backend.literal(1 / 3)) == 1 / 3


def test_parameter_only_work_is_hoisted_out_of_the_per_direction_code():
    model = bundled()["cook_torrance"]
    parameters = {n: model.inputs[n].ir_type for n in brdf.parameter_inputs(model)}
    code = js_backend.emit(list(brdf.directional(model)), parameters, brdf.DIRECTION_INPUTS)
    # F0 = ((ior - 1) / (ior + 1))^2 and roughness^2 depend on parameters only.
    assert "q[" not in code["shade"] and "d[" not in code["prepare"]
    assert code["prepare"].count("const") > 5


# ------------------------------------------------------------------ in Chromium

def random_params(model, rng):
    """A valid parameter set anywhere in the sliders' ranges."""
    params = {}
    for name in brdf.parameter_inputs(model):
        spec = model.inputs[name]
        lo = spec.min if math.isfinite(spec.min) else -2.0
        hi = spec.soft_max if spec.soft_max is not None else (
            spec.max if math.isfinite(spec.max) else lo + 10.0)
        if spec.type == "enum":
            params[name] = spec.choices[rng.integers(len(spec.choices))]
        elif spec.type == "bool":
            params[name] = bool(rng.integers(2))
        elif spec.type == "int":
            params[name] = int(rng.integers(math.ceil(lo), math.floor(hi) + 1))
        elif spec.type == "color":
            params[name] = tuple(float(v) for v in rng.uniform(lo, hi, 3))
        else:
            params[name] = float(rng.uniform(lo, hi))
    return params


def unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def vectors(model, seed):
    """SAMPLES_PER_MODEL cases: random parameters, directions over the whole sphere (so
    gates and negative cosines are crossed), a few degenerate ones (V = -L: a zero half
    vector, normalize(0) = 0; L = V; L = N), and the numpy float64 radiance of each."""
    rng = np.random.default_rng(seed)
    per_set = SAMPLES_PER_MODEL // PARAMETER_SETS
    cases, expected = [], []
    for k in range(PARAMETER_SETS):
        params = random_params(model, rng)
        N, L, V = unit(rng, per_set), unit(rng, per_set), unit(rng, per_set)
        if k == 0:
            V[0], V[1], L[2] = -L[0], L[1], N[2]
        E = rng.uniform(0.0, 5.0, (per_set, 3))
        expected.append(brdf.evaluate(model, params, N, L, V, E))
        cases += [{"params": params, "N": n.tolist(), "L": l.tolist(), "V": v.tolist(),
                   "E": e.tolist()} for n, l, v, e in zip(N, L, V, E)]
    return cases, np.concatenate(expected)


RUNNER = """
<script>
(function () {
  function out(x) { return isFinite(x) ? x : String(x); }
  var results = {};
  Object.keys(SM_TESTS.cases).forEach(function (id) {
    results[id] = SM_TESTS.cases[id].map(function (c) {
      return window.shadingModels.evaluate(id, c.params, c.N, c.L, c.V, c.E).map(out);
    });
  });
  var albedo = {};
  Object.keys(SM_TESTS.albedo).forEach(function (id) {
    albedo[id] = window.shadingModels.albedo(id, SM_TESTS.albedo[id].params, SM_TESTS.albedo[id].thetas);
  });
  var pre = document.createElement("pre");
  pre.id = "sm-results";
  pre.textContent = JSON.stringify({evaluate: results, albedo: albedo,
    models: window.shadingModels.models, hash: location.hash});
  document.body.appendChild(pre);
})();
</script>
"""


def results_of(dom: str) -> dict:
    start = dom.index('<pre id="sm-results">') + len('<pre id="sm-results">')
    text = dom[start:dom.index("</pre>", start)]
    return json.loads(text.replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">"))


def make_page(tmp_path, models, cases=None, albedo=None, extra="") -> Path:
    """explorer.html for ``models`` plus a script that runs ``cases`` and writes the
    results into the DOM (dump_dom reads them back)."""
    page = explorer_html(models)
    data = json.dumps({"cases": cases or {}, "albedo": albedo or {}}).replace("</", "<\\/")
    page = page.replace("</body>", f"<script>var SM_TESTS = {data};</script>{RUNNER}{extra}"
                                   "</body>")
    path = tmp_path / "test.html"
    path.write_text(page, encoding="utf-8")
    return path


SPHERE_LIGHT = [-0.48, 0.6, 0.64]
SPHERE_E = 1.5
SPHERE_PARAMS = {"shininess": 12.0, "ambient": [0.02, 0.01, 0.0], "diffuse": [0.6, 0.3, 0.1]}
WINDOW = (1300, 1500)


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    """One load of the page for the checks that only read it back: the evaluate and albedo
    cases (RUNNER), then the per-pixel sphere (SPHERE), then the interactions (INTERACT),
    each script writing its own results into the DOM."""
    registry = bundled()
    cases, expected = {}, {}
    for seed, model in enumerate(registry):
        cases[model.id], expected[model.id] = vectors(model, seed)
    thetas = [0.0, 30.0, 60.0, 85.0]
    albedo = {m.id: {"params": random_params(m, np.random.default_rng(99)), "thetas": thetas}
              for m in registry}
    extra = SPHERE % {"light": json.dumps(SPHERE_LIGHT), "E": SPHERE_E,
                      "params": json.dumps(SPHERE_PARAMS)} + INTERACT
    path = make_page(tmp_path_factory.mktemp("page"), registry, cases, albedo, extra)
    dom, console = browser.dump_dom(f"{path.as_uri()}#models=phong&theta=10",
                                    f"--window-size={WINDOW[0]},{WINDOW[1]}")
    return {"dom": dom, "console": console, "expected": expected, "albedo": albedo,
            "path": path}


def pre(dom: str, name: str):
    start = dom.index(f'<pre id="{name}">') + len(f'<pre id="{name}">')
    return json.loads(dom[start:dom.index("</pre>", start)])


@browser.needs_chromium
def test_page_loads_without_console_errors_and_lists_the_models(loaded):
    assert loaded["console"] == []
    listed = {m["id"]: [i["name"] for i in m["inputs"]]
              for m in results_of(loaded["dom"])["models"]}
    assert listed == {m.id: brdf.parameter_inputs(m) for m in bundled()}
    assert "cook_torrance" in listed and "fresnel" in listed["cook_torrance"]
    # The page needs nothing from the network: no external script, style or image.
    text = loaded["path"].read_text()
    assert "http://" not in text.replace("http://www.w3.org", "") and "https://" not in text
    assert "<script src" not in text and "<link" not in text


@browser.needs_chromium
def test_evaluate_equals_the_numpy_backend_in_float64(loaded):
    results, expected, albedo = results_of(loaded["dom"]), loaded["expected"], loaded["albedo"]
    assert loaded["console"] == []
    for model in bundled():
        got = np.array([[float(x) for x in row] for row in results["evaluate"][model.id]])
        want = expected[model.id]
        assert got.shape == (SAMPLES_PER_MODEL, 3)
        both = np.isfinite(got) & np.isfinite(want)
        assert np.array_equal(np.isnan(got), np.isnan(want)), model.id
        assert both.mean() > 0.99, model.id
        scale = np.maximum(np.abs(got), np.abs(want))[both]
        error = np.abs(got - want)[both]
        assert np.all(error <= RELATIVE * scale), (model.id, float((error / np.maximum(scale, 1e-300)).max()))
        assert np.count_nonzero(want) > SAMPLES_PER_MODEL, model.id  # not all zero
        # The page's albedo (its coarser nodes) is numpy's at the same nodes.
        spec = albedo[model.id]
        numpy_rho = brdf.directional_albedo(model, spec["params"], spec["thetas"],
                                            PAGE_ALBEDO_NODES)
        np.testing.assert_allclose(results["albedo"][model.id], numpy_rho, rtol=RELATIVE,
                                   atol=1e-15)


EDGES = [0.0, -0.0, 1.0, -1.0, 2.0, -2.5, 0.5, math.inf, -math.inf, math.nan, 1e-300, 1e300]
#: Operations both sides leave to their C library (V8's fdlibm port, glibc): not always
#: the same rounding of the last bit.
LIBM = ("exp", "log", "pow", "sin", "cos", "tan", "acos")


@browser.needs_chromium
def test_every_operation_has_the_numpy_edge_semantics_in_chromium(tmp_path):
    """Each scalar operation on every pair of edge values (0, -0, +-1, inf, NaN, tiny,
    huge, ...), emitted as JavaScript and run by numpy: the same number, or both NaN (the
    sign of a zero is not compared). The LIBM operations are C library calls in both, each
    within an ulp or so of the true value but not always the same one: a few ulps apart."""
    from addon.core import ir

    x, y, z = (ir.inp(n, ir.SCALAR) for n in "xyz")
    exprs = {op: ir.Expr(op, ir.SCALAR, (x, y, z)[:ir.OPERATIONS[op].arity])
             for op in NUMPY_OPERATIONS}
    pairs = np.array([(a, b, c) for a in EDGES for b in EDGES for c in (2.0, math.nan)])
    code = {op: js_backend.emit([e], {}, {"x": ir.SCALAR, "y": ir.SCALAR, "z": ir.SCALAR})
            for op, e in exprs.items()}
    functions = ",".join(f"{json.dumps(op)}: {c['shade']}" for op, c in code.items())
    values = json.dumps([[js_backend.literal(v) for v in row] for row in pairs.tolist()])
    page = tmp_path / "ops.html"
    page.write_text(f"""<!DOCTYPE html><html><body><script>{js_backend.JS_RUNTIME}
var F = {{{functions}}}, rows = {values.replace('"', '')}, results = {{}};
Object.keys(F).forEach(function (op) {{
  results[op] = rows.map(function (r) {{ var out = [0]; F[op]([], r, out);
    return isFinite(out[0]) ? out[0] : String(out[0]); }});
}});
var pre = document.createElement("pre"); pre.id = "sm-results";
pre.textContent = JSON.stringify({{evaluate: results}}); document.body.appendChild(pre);
</script></body></html>""")
    dom, console = browser.dump_dom(page.as_uri())
    assert console == []
    got = results_of(dom)["evaluate"]
    inputs = {n: np.ascontiguousarray(pairs[:, k:k + 1]) for k, n in enumerate("xyz")}
    for op, expr in exprs.items():
        lowering = program.Lowering(varying={"x": 1, "y": 1, "z": 1})
        want = program.Program.compile(list(lowering.lower(expr))).run(
            inputs, len(pairs), np.float64)[:, 0]
        js = np.array([float(v) for v in got[op]])
        ulps = 4 * np.finfo(np.float64).eps if op in LIBM else 0.0
        with np.errstate(invalid="ignore"):
            same = ((js == want) | (np.isnan(js) & np.isnan(want))
                    | (np.abs(js - want) <= ulps * np.abs(want)))
        assert same.all(), (op, pairs[~same][:4].tolist(), js[~same][:4], want[~same][:4])


SPHERE = """
<script>
(function () {
  var sm = window.shadingModels, canvas = document.createElement("canvas");
  canvas.width = canvas.height = 256;
  sm.state.freq = "phong"; sm.state.light = %(light)s; sm.state.irradiance = %(E)s;
  sm.state.params.phong = Object.assign(sm.state.params.phong, %(params)s);
  sm.renderSphere("phong", canvas);
  var data = canvas.getContext("2d").getImageData(0, 0, 256, 256).data, rgb = [];
  for (var k = 0; k < data.length; k += 4) { rgb.push(data[k], data[k + 1], data[k + 2]); }
  var pre = document.createElement("pre"); pre.id = "sm-sphere"; pre.textContent = JSON.stringify(rgb);
  document.body.appendChild(pre);
})();
</script>
"""


@browser.needs_chromium
def test_the_per_pixel_sphere_shows_the_models_radiance(loaded):
    """Every pixel of the 256 x 256 per-pixel sphere is the numpy backend's radiance (plus
    ambient) at that pixel's normal, sRGB-encoded as the comparison sheet encodes it."""
    light, params = SPHERE_LIGHT, SPHERE_PARAMS
    assert loaded["console"] == []
    pixels = np.array(pre(loaded["dom"], "sm-sphere"), np.uint8).reshape(256, 256, 3)
    centre = (np.arange(256) + 0.5 - 128) / 124  # the page's radius: half the size - 4
    x, y = np.meshgrid(centre, -centre)
    inside = x * x + y * y <= 1
    normals = np.stack([x, y, np.sqrt(np.maximum(0, 1 - x * x - y * y))], -1)[inside]
    expected = brdf.evaluate(bundled()["phong"], {**params, "ambient": tuple(params["ambient"]),
                                                  "diffuse": tuple(params["diffuse"])},
                             normals, [light], [[0, 0, 1]], [[SPHERE_E] * 3], with_ambient=True)
    want = to_display(expected[None])[0].astype(int)
    got = pixels[inside].astype(int)
    assert np.abs(got - want).max() <= 1  # rounding of the last 8-bit step
    assert np.mean(got == want) > 0.99
    assert (pixels[~inside] == [24, 26, 30]).all()  # the background, nothing drawn outside
    assert len({tuple(c) for c in got}) > 1000  # a shaded sphere, not a flat disk


RECTS = """
<script>
(function () {
  var rects = {};
  ["lobe", "albedo"].concat(window.shadingModels.state.models.map(function (id) { return "sphere-" + id; }))
    .forEach(function (id) { var r = document.getElementById(id).getBoundingClientRect();
      rects[id] = [Math.round(r.left), Math.round(r.top), Math.round(r.width), Math.round(r.height)]; });
  var pre = document.createElement("pre"); pre.id = "sm-rects"; pre.textContent = JSON.stringify(rects);
  document.body.appendChild(pre);
})();
</script>
"""

def shot(page_path, hash_, tmp_path, name):
    """The page at ``hash_``: its pixels and where its plots are ({id: (x, y, w, h)})."""
    path = tmp_path / f"{name}.png"
    dom, console = browser.capture(f"{page_path.as_uri()}#{hash_}", path, WINDOW)
    assert console == []
    start = dom.index('<pre id="sm-rects">') + len('<pre id="sm-rects">')
    return (read_png(path)[..., :3].astype(int),
            json.loads(dom[start:dom.index("</pre>", start)]))


def changed(a, b, rect) -> float:
    x, y, w, h = rect
    return float(np.mean(np.any(a[y:y + h, x:x + w] != b[y:y + h, x:x + w], axis=-1)))


@browser.needs_chromium
def test_controls_change_the_plots_they_should_and_only_those(tmp_path):
    path = make_page(tmp_path, bundled(), extra=RECTS)
    base = "models=phong&theta=45&freq=phong"
    hashes = {"before": base, "sharper": base + "&phong.shininess=200",
              "ambient": base + "&phong.ambient=0.2,0.1,0.0",
              "gouraud": "models=phong&theta=45&freq=gouraud&res=8"}
    with ThreadPoolExecutor(2) as pool:  # one Chromium each, side by side
        shots = {k: pool.submit(shot, path, h, tmp_path, k) for k, h in hashes.items()}
        (before, rects), sharper, ambient, gouraud = (
            shots["before"].result(), *(shots[k].result()[0] for k in list(hashes)[1:]))
    # The exponent changes the lobe, the albedo curve and the sphere's highlight.
    for key in ("lobe", "albedo", "sphere-phong"):
        assert changed(before, sharper, rects[key]) > 0.005, key
    # Ambient light is not one light's reflection: only the sphere changes.
    assert changed(before, ambient, rects["sphere-phong"]) > 0.3
    assert changed(before, ambient, rects["lobe"]) == 0
    assert changed(before, ambient, rects["albedo"]) == 0
    # A coarse Gouraud sphere is not the per-pixel one; the plots stay as they were.
    assert changed(before, gouraud, rects["sphere-phong"]) > 0.05
    assert changed(before, gouraud, rects["lobe"]) == 0


INTERACT = """
<script>
(function () {
  var sm = window.shadingModels, out = {};
  function at(element, x, y) {  // a press and a drag to (x, y) inside element, in its pixels
    var box = element.getBoundingClientRect();
    ["pointerdown", "pointermove", "pointerup"].forEach(function (kind) {
      element.dispatchEvent(new PointerEvent(kind, {clientX: box.left + x, clientY: box.top + y,
                                                    pointerId: 1, bubbles: true}));
    });
  }
  at(document.getElementById("sphere-phong"), 128 + 62, 128 - 62);  // upper right
  out.light = sm.state.light.slice();
  var lobe = document.getElementById("lobe");
  at(lobe, lobe.width / 2 - 100, lobe.height - 50 - 100);  // 45 degrees up-left of the centre
  out.theta = sm.state.theta;
  var slider = document.getElementById("p-phong-shininess");
  slider.value = 100; slider.dispatchEvent(new Event("input"));
  var box = document.getElementById("show-lambert");
  box.checked = true; box.dispatchEvent(new Event("input"));
  out.shininess = sm.state.params.phong.shininess;
  out.models = sm.state.models.slice();
  out.cards = Array.from(document.querySelectorAll("#spheres .card")).map(function (c) { return c.id; });
  out.hash = location.hash;
  out.errors = [[], {nope: 1}, {fresnel: "bogus"}, {specular: [1, 1]}, {roughness: "x"}].map(function (p, k) {
    try { sm.evaluate(k ? "cook_torrance" : "nope", p, [0, 0, 1], [0, 0, 1], [0, 0, 1], 1); return null; }
    catch (e) { return e.message; }
  });
  var pre = document.createElement("pre"); pre.id = "sm-interact"; pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
})();
</script>
"""


@browser.needs_chromium
def test_dragging_and_sliders_move_the_state_and_the_url(loaded):
    """The page opened at #models=phong&theta=10; a press on the sphere, a drag on the lobe
    plot, the shininess slider and the Lambert box, as a user's events."""
    assert loaded["console"] == []
    state = pre(loaded["dom"], "sm-interact")
    x, y, z = state["light"]
    assert x == pytest.approx(0.5, abs=0.01) and y == pytest.approx(0.5, abs=0.01)
    assert z == pytest.approx(math.sqrt(0.5), abs=0.02)  # on the sphere, towards the viewer
    assert state["theta"] == 45
    assert state["shininess"] == 100
    assert state["models"] == ["lambert", "phong"] and state["cards"] == ["model-lambert",
                                                                          "model-phong"]
    assert "theta=45" in state["hash"] and "phong.shininess=100" in state["hash"]
    assert "models=lambert,phong" in state["hash"]
    # evaluate() refuses what the model does not have, saying what it expected.
    unknown, name, choice, color, number = state["errors"]
    assert unknown.startswith("unknown model 'nope' (models: ") and "blinn_phong, " in unknown
    assert name == "model 'cook_torrance' has no parameter 'nope'"
    assert choice == ("model 'cook_torrance': 'fresnel' must be one of exact, schlick; "
                      'got "bogus"')
    assert color == "model 'cook_torrance': 'specular' must be three numbers; got [1,1]"
    assert number == "model 'cook_torrance': 'roughness' must be a number; got \"x\""


USER_MODEL = textwrap.dedent('''
    id = "wrapped"
    name = "Wrapped Diffuse"
    summary = "Diffuse light wrapped past the terminator."

    [inputs.diffuse]
    type = "color"
    default = [0.7, 0.5, 0.3]
    min = 0.0
    max = 1.0
    description = "Albedo"

    [inputs.wrap]
    type = "float"
    default = 0.5
    min = 0.0
    max = 1.0
    description = "How far the light wraps around the terminator"

    [inputs.style]
    type = "enum"
    default = "soft"
    choices = ["soft", "hard"]
    description = "Soft or hard wrap"

    [formula]
    per_light = \'\'\'
    w = wrap * 0.5 if style == "soft" else wrap
    radiance = diffuse / pi * max((dot(N, L) + w) / (1 + w), 0) * E
    \'\'\'
''')


@browser.needs_chromium
def test_a_user_model_from_a_models_folder_gets_its_own_sliders(tmp_path):
    folder = tmp_path / "my_models"
    folder.mkdir()
    (folder / "wrapped.toml").write_text(USER_MODEL)
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "addon", "--models-dir",
                             str(folder), "explore", "--out", str(out)], cwd=REPO, capture_output=True,
                            text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    dom, console = browser.dump_dom((out / "explorer.html").as_uri() + "#models=wrapped,lambert")
    assert console == []
    assert 'id="model-wrapped"' in dom and 'id="sphere-wrapped"' in dom
    for control in ('id="p-wrapped-wrap"', 'id="p-wrapped-diffuse-0"', 'id="p-wrapped-style"',
                    'title="How far the light wraps around the terminator"',
                    '<option value="hard">hard</option>'):
        assert control in dom, control
