"""The JavaScript backend (core/js_backend.py) run by Node.js, against the numpy backend:
a colour band known only at run time (the explorer's band editor) looked up by the
runtime's ``colorband`` as the numpy backend lowers a constant band, for every
interpolation, 1 and 32 stops, stops at equal positions and x beyond the ends, at the stops
and NaN; and a whole model with its bands as parameters. Without Node.js these skip; what
the generator emits is also checked as text (no JavaScript needed), and the page in
Chromium by tests/core/test_explorer*.py."""

import json
import math
import shutil
import subprocess

import numpy as np
import pytest

from addon.core import brdf, bundled, ir, js_backend, operations
from addon.core.looks import Look
from addon.core.program import Lowering, Program

NODE = shutil.which("node")
needs_node = pytest.mark.skipif(NODE is None, reason="Node.js is not installed: the emitted "
                                                     "JavaScript is not run")
#: As the explorer's evaluate test: the same lowering on both sides, so only the
#: rounding of the JavaScript engine's libm (and a division's order) may differ.
RELATIVE = 1e-9


def _band(rng, positions):
    return tuple((float(p), *(float(v) for v in rng.uniform(0, 1, 4))) for p in sorted(positions))


def bands():
    rng = np.random.default_rng(7)
    return {
        "one stop": _band(rng, [0.4]),
        "default": ((0.0, 0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 1.0, 1.0, 1.0)),
        "inside": _band(rng, [0.25, 0.7]),
        "equal positions": _band(rng, [0.2, 0.5, 0.5, 0.5, 0.85]),
        "ends equal": _band(rng, [0.0, 0.0, 0.6, 1.0, 1.0]),
        "32 stops": _band(rng, rng.uniform(0, 1, 32)),
    }


def run_node(script: str):
    result = subprocess.run([NODE], input=script, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def numbers(rows):
    return np.array([[float(v) for v in row] for row in rows])


def out(expr):
    return "JSON.stringify(" + expr + ", (k, v) => (typeof v === 'number' && !isFinite(v)) ? String(v) : v)"


# ------------------------------------------------------------------ no JavaScript engine

def test_a_band_takes_one_slot_and_a_constant_band_no_call():
    assert js_backend.input_layout({"a": ir.SCALAR, "band": ir.COLORBAND, "c": ir.COLOR}) == [
        ("a", 0), ("band", 0), ("c", 0), ("c", 1), ("c", 2)]
    x = ir.inp("x", ir.SCALAR)
    run_time = js_backend.emit([ir.make("colorband", ir.inp("band", ir.COLORBAND), ir.const(2.0), x)],
                               {"band": ir.COLORBAND}, {"x": ir.SCALAR})
    # the band is read once per parameter change and handed to shade through u
    assert "q[0]" in run_time["prepare"] and "colorband(u[0], 2.0, " in run_time["shade"]
    assert run_time["shade"].count("colorband(") == 1  # one lookup, read per channel
    constant = js_backend.emit([ir.make("colorband", ir.const(bands()["inside"], ir.COLORBAND),
                                        ir.const(2.0), x)], {}, {"x": ir.SCALAR})
    assert "colorband(" not in constant["shade"]  # lowered as the numpy backend lowers it
    assert "function colorband(band, interpolation, x)" in js_backend.JS_RUNTIME


def test_the_runtime_interpolations_are_the_operations_order():
    """The runtime compares the interpolation with each choice's index, as the lowering's
    select chain does: the indices are operations.COLORBAND_INTERPOLATIONS' order."""
    for k, kind in enumerate(operations.COLORBAND_INTERPOLATIONS):
        if kind != operations.COLORBAND_INTERPOLATIONS[-1]:
            assert f'interpolation === {float(k)} ? "{kind}"' in js_backend.JS_COLORBAND
    assert repr(operations.CARDINAL_TENSION) in js_backend.JS_COLORBAND


# ------------------------------------------------------------------ Node.js

XS = sorted(set(np.linspace(-0.3, 1.3, 161).tolist()) | {p for b in bands().values() for p, *_ in b})


@needs_node
def test_the_runtime_colorband_is_the_lowered_band():
    """For every band, every interpolation (and an index of none: the last, as the select
    chain gives) and every x: the runtime's colorband on the band as data equals the numpy
    backend's lowering of the same band as constants."""
    x = ir.inp("x", ir.SCALAR)
    indices = [float(k) for k in range(len(operations.COLORBAND_INTERPOLATIONS))] + [7.0, 1.5]
    xs = XS + [math.nan, math.inf, -math.inf]
    cases = {name: [list(stop) for stop in band] for name, band in bands().items()}
    got = run_node(js_backend.JS_RUNTIME + f"""
const bands = {json.dumps(cases)}, xs = {json.dumps(xs)};
const rows = {{}};
for (const name of Object.keys(bands)) {{
  rows[name] = {json.dumps(indices)}.map(i => xs.map(x => colorband(bands[name], i, x)));
}}
console.log({out('rows')});
""")
    worst = 0.0
    for name, band in bands().items():
        band_expr = ir.const(band, ir.COLORBAND)
        for k, index in enumerate(indices):
            exprs = [ir.make(op, band_expr, ir.const(index), x)
                     for op in ("colorband", "colorband_alpha")]
            lowering = Lowering(varying={"x": 1})
            program = Program.compile([c for e in exprs for c in lowering.lower(e)])
            want = program.run({"x": np.array(xs)[:, None]}, len(xs), np.float64)
            js = numbers(got[name][k])
            assert js.shape == want.shape
            assert np.array_equal(np.isnan(js), np.isnan(want)), (name, index)
            finite = ~np.isnan(want)
            worst = max(worst, float(np.abs(js[finite] - want[finite]).max()))
    assert worst <= 1e-12, worst


def random_band(rng, count):
    positions = np.sort(rng.uniform(0, 1, count))
    if count > 2:
        positions[1] = positions[2]  # stops at equal positions: a step
    return [[float(p), [float(v) for v in rng.uniform(0, 1, 4)]] for p in positions]


@needs_node
def test_a_model_with_run_time_bands_is_the_numpy_pass():
    """blender_internal with both ramps on, every input kind and random bands, blend modes,
    interpolations and factors, emitted with its bands as parameters (as the explorer does)
    and run by Node.js, against the numpy backend with the same parameters bound."""
    model = bundled(colorbands=True)["blender_internal"]
    alone, lit = brdf.one_light(model)
    names = brdf.parameter_inputs(model)
    assert "diffuse_ramp" in names and "specular_ramp" in names
    parameters = {n: model.inputs[n].ir_type for n in names}
    code = js_backend.emit([alone, lit], parameters, brdf.DIRECTION_INPUTS)
    rng = np.random.default_rng(3)
    cases, expected = [], []
    for k in range(24):
        which = ("diffuse", "specular")
        params = {f"use_{w}_ramp": True for w in which}
        for w in which:
            spec = model.inputs
            params[f"{w}_ramp"] = random_band(rng, (1, 2, 5, 32)[k % 4])
            for suffix in ("interpolation", "input", "blend"):
                choices = spec[f"{w}_ramp_{suffix}"].choices
                params[f"{w}_ramp_{suffix}"] = choices[rng.integers(len(choices))]
            params[f"{w}_ramp_factor"] = float(rng.uniform(0.3, 1.0))
        params["diffuse_ramp_input"] = ("shader", "energy", "normal", "result")[k % 4]
        params["specular_ramp_input"] = ("result", "normal", "energy", "shader")[k % 4]
        params["world_ambient"] = (0.05, 0.03, 0.02)
        look = Look(model, params)
        values = look.bindings()
        q = []
        for name, component in js_backend.input_layout(parameters):
            v = values[name]
            q.append([list(s) for s in v] if parameters[name] == ir.COLORBAND
                     else (v if parameters[name] == ir.SCALAR else v[component]))
        n = rng.normal(size=(20, 3))
        N = n / np.linalg.norm(n, axis=1, keepdims=True)
        L = rng.normal(size=(20, 3))
        L /= np.linalg.norm(L, axis=1, keepdims=True)
        V = np.tile([0.0, 0.0, 1.0], (20, 1))
        E = rng.uniform(0.5, 4.0, (20, 3))
        lowering = Lowering(values, {d: 3 for d in brdf.DIRECTION_INPUTS})
        program = Program.compile([c for e in (alone, lit) for c in lowering.lower(e)])
        expected.append(program.run({"N": N, "L": L, "V": V, "E": E}, 20, np.float64))
        cases.append({"q": q, "d": np.hstack([N, L, V, E]).tolist()})
    got = run_node(js_backend.JS_RUNTIME + f"""
const prepare = {code['prepare']};
const shade = {code['shade']};
const cases = {json.dumps(cases)};
console.log({out('cases.map(c => { const u = prepare(c.q); return c.d.map(d => { const o = new Array(6).fill(0); shade(u, d, o); return o; }); })')});
""")
    js = np.concatenate([numbers(rows) for rows in got])
    want = np.concatenate(expected)
    assert np.array_equal(np.isnan(js), np.isnan(want))
    both = np.isfinite(want)
    scale = np.maximum(np.abs(js), np.abs(want))[both]
    assert np.all(np.abs(js - want)[both] <= RELATIVE * np.maximum(scale, 1e-300) + 1e-15)
    assert np.count_nonzero(want) > want.size // 2  # not a black page
