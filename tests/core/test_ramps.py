"""Blender Internal's ramps against an independent float64 restatement of 2.79's C
(tests/core/bi_reference.py): the colour band (every interpolation, 1 and 32 stops, stops
at equal positions) and the 18 blend modes as IR operations, on floats (folding) and on
arrays (the numpy backend, float64 and float32); then the ``blender_internal`` model with
its ramps on, every input kind of the diffuse and the specular ramp, within 1e-5 of the
peak."""

import itertools

import numpy as np
import pytest

from addon.core import bundled, ir, operations, shade_points
from addon.core.program import Lowering, Program
from tests.core import bi_reference as bi
from tests.core import reference
from tests.core.test_blender_internal import LIGHTS, NORMALS, POSITIONS, VIEW, float32_of_peak

F32 = np.float32


def _f32(values):
    """Numbers float32 holds exactly, so a comparison with a stop's position cannot fall
    the other way in the float32 pass than in the float64 restatement."""
    return [float(F32(v)) for v in values]


def _band(positions, seed):
    rng = np.random.default_rng(seed)
    return tuple((p, tuple(_f32(rng.uniform(0, 1, 4)))) for p in sorted(_f32(positions)))


BANDS = {
    "one stop": _band([0.4], 1),
    "default": ((0.0, (0.0, 0.0, 0.0, 0.0)), (1.0, (1.0, 1.0, 1.0, 1.0))),
    "inside": _band([0.25, 0.7], 2),
    "equal positions": _band([0.2, 0.5, 0.5, 0.5, 0.85], 3),
    "ends equal": _band([0.0, 0.0, 0.6, 1.0, 1.0], 4),
    "32 stops": _band(np.random.default_rng(5).uniform(0, 1, 32), 5),
}
#: Where the band is read: beyond both ends, between and exactly at every stop position.
XS = sorted(set(_f32(np.linspace(-0.3, 1.3, 321))) | {p for b in BANDS.values() for p, _ in b})


def _stops(band):
    return tuple((p, *rgba) for p, rgba in band)


def _lowered(expr, varying):
    lowering = Lowering(varying=varying)
    return Program.compile(lowering.lower(expr))


@pytest.mark.parametrize("band", BANDS, ids=list(BANDS))
@pytest.mark.parametrize("interpolation", operations.COLORBAND_INTERPOLATIONS)
def test_colorband_matches_do_colorband(band, interpolation):
    stops = _stops(BANDS[band])
    want = np.array([bi.do_colorband(BANDS[band], interpolation, x) for x in XS])
    index = float(operations.COLORBAND_INTERPOLATIONS.index(interpolation))
    # on floats: what folding computes
    folded = np.array([operations.Components().colorband(stops, index, x) for x in XS])
    assert np.abs(folded - want).max() <= 1e-12
    # on arrays: the IR operations, lowered and run by the numpy backend
    band_expr = ir.const(stops, ir.COLORBAND)
    x = ir.inp("x", ir.SCALAR)
    exprs = [ir.make("colorband", band_expr, ir.const(index), x),
             ir.make("colorband_alpha", band_expr, ir.const(index), x)]
    combined = ir.make("combine", *(ir.make("mul", ir.const(1.0), e) for e in [exprs[1]] * 3))
    for dtype, tolerance in ((np.float64, 1e-12), (F32, 2e-6)):
        columns = []
        for expr in (exprs[0], combined):
            program = _lowered(expr, {"x": 1})
            columns.append(program.run({"x": np.array(XS, dtype)[:, None]}, len(XS), dtype))
        got = np.column_stack([columns[0], columns[1][:, 0]])
        assert np.abs(got - want).max() <= tolerance, (dtype.__name__, interpolation)


def test_colorband_with_a_varying_interpolation_selects_each():
    """The interpolation as a run-time value (a node socket, a slider): every branch is
    built and the index selects it, with the same values as when it is known."""
    stops = _stops(BANDS["equal positions"])
    band_expr = ir.const(stops, ir.COLORBAND)
    expr = ir.make("colorband", band_expr, ir.inp("k", ir.SCALAR), ir.inp("x", ir.SCALAR))
    program = _lowered(expr, {"k": 1, "x": 1})
    xs = np.array(XS)[:, None]
    for k, name in enumerate(operations.COLORBAND_INTERPOLATIONS):
        got = program.run({"k": np.full_like(xs, k), "x": xs}, len(xs), np.float64)
        want = np.array([bi.do_colorband(BANDS["equal positions"], name, x)[:3] for x in XS])
        assert np.abs(got - want).max() <= 1e-12, name


def _blend_cases():
    """(base, fac, colour): random colours with greys, zeros, ones and halves among them
    (each mode's branches: a zero channel for Divide and Dodge, grey for the HSV modes,
    0.5 for Overlay and Linear Light), every fac from 0 to 1."""
    rng = np.random.default_rng(11)
    special = [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (0.5, 0.5, 0.5), (0.3, 0.3, 0.3),
               (0.5, 0.2, 0.0), (0.0, 0.9, 0.4), (0.2, 0.2, 0.7), (0.8, 0.1, 0.8)]
    colours = special + [tuple(_f32(rng.uniform(0, 1, 3))) for _ in range(24)]
    facs = (0.0, 0.25, 0.7, 1.0)
    return [(b, f, c) for b, c in itertools.product(colours, colours[:16]) for f in facs]


BLEND_CASES = _blend_cases()


@pytest.mark.parametrize("mode", operations.RAMP_BLEND_MODES)
def test_ramp_blend_matches_2_79(mode):
    index = float(operations.RAMP_BLEND_MODES.index(mode))
    want = np.array([bi.ramp_blend(mode, b, f, c) for b, f, c in BLEND_CASES])
    folded = np.array([operations.Components().ramp_blend(index, b, f, c)
                       for b, f, c in BLEND_CASES])
    assert np.abs(folded - want).max() <= 1e-12 * max(1.0, np.abs(want).max())
    expr = ir.make("ramp_blend", ir.const(index), ir.inp("base", ir.COLOR),
                   ir.inp("fac", ir.SCALAR), ir.inp("col", ir.COLOR))
    program = _lowered(expr, {"base": 3, "fac": 1, "col": 3})
    for dtype, tolerance in ((np.float64, 1e-12), (F32, 1e-6)):
        inputs = {"base": np.array([b for b, _, _ in BLEND_CASES], dtype),
                  "fac": np.array([[f] for _, f, _ in BLEND_CASES], dtype),
                  "col": np.array([c for _, _, c in BLEND_CASES], dtype)}
        got = program.run(inputs, len(BLEND_CASES), dtype)
        error = np.abs(got - want) / np.maximum(1.0, np.abs(want))  # Divide: r / small c
        assert error.max() <= tolerance, (mode, dtype.__name__)


def test_ramp_blend_leaves_base_unchanged_at_fac_zero_except_lighten():
    """fac 0 is 'no change' for every mode but Lighten, which keeps max(0 * c, r) = r for
    r >= 0 too, and Value / Saturation, which round trip through HSV."""
    for mode in operations.RAMP_BLEND_MODES:
        index = float(operations.RAMP_BLEND_MODES.index(mode))
        for base, _, colour in BLEND_CASES[::4]:
            got = operations.Components().ramp_blend(index, base, 0.0, colour)
            assert got == pytest.approx(base, abs=1e-6), mode


def test_luminance_is_rec709():
    value = ir.make("luminance", ir.const((0.2, 0.5, 0.9), ir.COLOR))
    assert value.value == pytest.approx(bi.luminance((0.2, 0.5, 0.9)), rel=1e-15)


def test_choices_are_in_the_operations_order():
    """The model's choice inputs hand the operations an index: same order, both places."""
    model = bundled(colorbands=True)["blender_internal"]
    for which in ("diffuse", "specular"):
        assert model.inputs[f"{which}_ramp_interpolation"].choices == \
            operations.COLORBAND_INTERPOLATIONS
        assert model.inputs[f"{which}_ramp_blend"].choices == operations.RAMP_BLEND_MODES
        assert model.inputs[f"{which}_ramp_interpolation"].choices == bi.INTERPOLATIONS
        assert model.inputs[f"{which}_ramp_blend"].choices == bi.BLENDS


def test_a_band_is_validated_and_sorted():
    spec = bundled(colorbands=True)["blender_internal"].inputs["diffuse_ramp"]
    assert spec.validate([[0.7, [1, 0, 0, 1]], [0.2, [0, 1, 0, 1]], [0.7, [0, 0, 1, 1]]]) == (
        (0.2, (0.0, 1.0, 0.0, 1.0)), (0.7, (1.0, 0.0, 0.0, 1.0)), (0.7, (0.0, 0.0, 1.0, 1.0)))
    for bad in ([], [[0.5, [1, 1, 1]]], [[1.5, [1, 1, 1, 1]]], [[0.5, [1, 2, 1, 1]]],
                [[0.5, [1, 1, 1, 1]]] * 33, "red", [[0.5]]):
        with pytest.raises(ValueError):
            spec.validate(bad)


# --------------------------------------------------------------------------------------
# The model with its ramps
# --------------------------------------------------------------------------------------

def expected(params):
    """shade_lamp_loop of the restatement at every point, (n, 3) float64."""
    p = bundled(colorbands=True)["blender_internal"].resolve(params)
    V = reference.view_vector(VIEW, POSITIONS)
    incident = [reference.incident(light, POSITIONS) for light in LIGHTS]
    out = np.zeros((len(POSITIONS), 3))
    for i in range(len(POSITIONS)):
        lights = [(tuple(L[i]), tuple(E[i])) for L, E in incident]
        out[i] = bi.shade_lamp_loop(p, tuple(NORMALS[i]), lights, tuple(V[i]))
    return out


def _worst(params, dtype):
    want = expected(params)
    got = shade_points(bundled(colorbands=True)["blender_internal"], POSITIONS, NORMALS, LIGHTS, VIEW,
                       params, dtype=dtype)
    assert got.bad == 0
    peak = float(np.abs(want).max())
    return float(np.abs(got.colors.astype(np.float64) - want).max()) / peak, peak


TOON = {"diffuse_ramp": [[0.0, [0.05, 0.05, 0.2, 1.0]], [0.35, [0.3, 0.3, 0.8, 1.0]],
                         [0.7, [0.9, 0.9, 1.0, 1.0]]],
        "specular_ramp": [[0.0, [0.0, 0.0, 0.0, 0.0]], [0.6, [1.0, 1.0, 0.8, 1.0]]],
        "diffuse_color": (0.9, 0.6, 0.3), "specular_color": (0.7, 0.8, 1.0),
        "specular_hardness": 30, "world_ambient": (0.01, 0.02, 0.03)}

INPUTS = ("shader", "energy", "normal", "result")


@pytest.mark.parametrize("which", ["diffuse", "specular"])
@pytest.mark.parametrize("kind", INPUTS)
@pytest.mark.parametrize("interpolation", operations.COLORBAND_INTERPOLATIONS)
def test_each_input_and_interpolation(which, kind, interpolation):
    params = {**TOON, f"use_{which}_ramp": True, f"{which}_ramp_input": kind,
              f"{which}_ramp_interpolation": interpolation}
    without = dict(params, **{f"use_{which}_ramp": False})
    assert np.abs(expected(params) - expected(without)).max() > 1e-3  # the ramp matters
    for dtype in (np.float64, F32):
        worst, _ = _worst(params, dtype)
        limit = 1e-12 if dtype is np.float64 else float32_of_peak(params)
        assert worst <= limit, (dtype.__name__, worst)


@pytest.mark.parametrize("mode", operations.RAMP_BLEND_MODES)
def test_each_blend_mode_on_both_ramps(mode):
    params = {**TOON, "use_diffuse_ramp": True, "use_specular_ramp": True,
              "diffuse_ramp_blend": mode, "specular_ramp_blend": mode,
              "diffuse_ramp_input": "normal", "specular_ramp_input": "shader",
              "diffuse_ramp_factor": 0.6}
    for dtype in (np.float64, F32):
        worst, _ = _worst(params, dtype)
        limit = 1e-12 if dtype is np.float64 else float32_of_peak(params)
        assert worst <= limit, (mode, dtype.__name__, worst)


@pytest.mark.parametrize("band", ["one stop", "equal positions", "32 stops"])
def test_bands_of_one_and_32_stops_and_equal_positions(band):
    stops = [[p, list(rgba)] for p, rgba in BANDS[band]]
    for interpolation in ("linear", "constant", "b_spline"):
        params = {**TOON, "use_diffuse_ramp": True, "use_specular_ramp": True,
                  "diffuse_ramp": stops, "specular_ramp": stops,
                  "diffuse_ramp_interpolation": interpolation,
                  "specular_ramp_interpolation": interpolation, "diffuse_ramp_factor": 0.8,
                  "specular_ramp_input": "normal", "specular_ramp_blend": "add"}
        for dtype in (np.float64, F32):
            worst, _ = _worst(params, dtype)
            limit = 1e-12 if dtype is np.float64 else float32_of_peak(params)
            assert worst <= limit, (interpolation, dtype.__name__, worst)


def test_ramps_off_compute_no_band():
    """With the ramps off (the default) the program is the plain shaders' program."""
    from addon.core.looks import Look
    from addon.core.shading import compile_program

    model = bundled(colorbands=True)["blender_internal"]
    plain = compile_program(Look(model, {}), LIGHTS[:1], VIEW)
    band_unused = compile_program(Look(model, {"diffuse_ramp": TOON["diffuse_ramp"],
                                               "diffuse_ramp_blend": "hue"}), LIGHTS[:1], VIEW)
    ramped = compile_program(Look(model, {"use_diffuse_ramp": True}), LIGHTS[:1], VIEW)
    assert len(plain.steps) == len(band_unused.steps) < len(ramped.steps)


# --------------------------------------------------------------------------------------
# The JavaScript backend: the same operations, lowered by the numpy backend's Lowering
# --------------------------------------------------------------------------------------

def test_javascript_runs_the_band_and_every_blend_mode_as_2_79(tmp_path):
    """Every interpolation on a band with equal positions and every blend mode, emitted by
    js_backend and run by Node.js, against the C restatement (float64 both)."""
    import json
    import shutil
    import subprocess

    from addon.core.js_backend import JS_RUNTIME, emit

    node = shutil.which("node")
    if node is None:
        pytest.skip("Node.js is not installed")
    band = BANDS["equal positions"]
    band_expr = ir.const(_stops(band), ir.COLORBAND)
    x, base, fac = ir.inp("x", ir.SCALAR), ir.inp("base", ir.COLOR), ir.inp("fac", ir.SCALAR)
    outputs, wanted = [], []
    cases = [(xv, b, f) for xv in XS[::7] for b, f, _ in BLEND_CASES[::97]]
    for k, interpolation in enumerate(operations.COLORBAND_INTERPOLATIONS):
        for m, mode in enumerate(operations.RAMP_BLEND_MODES[k::5]):
            mode_index = operations.RAMP_BLEND_MODES.index(mode)
            colour = ir.make("colorband", band_expr, ir.const(float(k)), x)
            alpha = ir.make("colorband_alpha", band_expr, ir.const(float(k)), x)
            outputs.append(ir.make("ramp_blend", ir.const(float(mode_index)), base,
                                   ir.make("mul", alpha, fac), colour))
            wanted.append((interpolation, mode))
    code = emit(outputs, {}, {"x": ir.SCALAR, "base": ir.COLOR, "fac": ir.SCALAR})
    script = tmp_path / "ramps.js"
    script.write_text(JS_RUNTIME + f"""
const prepare = {code['prepare']};
const shade = {code['shade']};
const u = prepare([]);
const cases = {json.dumps(cases)};
const rows = cases.map(([x, b, f]) => {{
  const out = new Array({3 * len(outputs)}).fill(0);
  shade(u, [x, b[0], b[1], b[2], f], out);
  return out;
}});
console.log(JSON.stringify(rows));
""")
    rows = json.loads(subprocess.run([node, str(script)], capture_output=True, text=True,
                                     check=True).stdout)
    worst = 0.0
    for (xv, b, f), row in zip(cases, rows):
        for j, (interpolation, mode) in enumerate(wanted):
            col = bi.do_colorband(band, interpolation, xv)
            want = bi.ramp_blend(mode, b, col[3] * f, col)
            worst = max(worst, max(abs(g - w) for g, w in zip(row[3 * j:3 * j + 3], want)))
    assert worst <= 1e-12


def test_the_rasterizer_shades_each_pixel_with_the_ramps_as_2_79():
    """Per pixel: the rasterizer's image of a sphere with a three-band toon diffuse ramp
    (constant) and a Result specular ramp, against the restatement at each pixel's
    interpolated position and normal."""
    from addon.core.raster import render
    from tests.core.test_raster import sphere_scene

    mesh, camera, _, lights = sphere_scene()
    model = bundled(colorbands=True)["blender_internal"]
    params = {**TOON, "use_diffuse_ramp": True, "diffuse_ramp_interpolation": "constant",
              "use_specular_ramp": True, "specular_ramp_input": "result",
              "specular_ramp_blend": "multiply"}
    frame = render([mesh], camera, model, lights, params, frequency="phong", buffers=True)
    covered = frame.coverage
    positions, normals = frame.position[covered], frame.normal[covered]
    p = model.resolve(params)
    view = camera.view()
    V = reference.view_vector(view, positions.astype(np.float64))
    incident = [reference.incident(light, positions.astype(np.float64)) for light in lights]
    want = np.array([bi.shade_lamp_loop(p, tuple(reference.unit(normals[i:i + 1].astype(
        np.float64))[0]), [(tuple(L[i]), tuple(E[i])) for L, E in incident], tuple(V[i]))
        for i in range(len(positions))])
    got = frame.image[covered].astype(np.float64)
    peak = np.abs(want).max()
    # float32 positions and normals put a pixel whose diffuse shader lies within rounding
    # of a band's step on either side: those pixels are counted, not compared
    levels = np.array([0.35, 0.7])
    D = np.array([np.dot(reference.unit(normals[i:i + 1].astype(np.float64))[0], incident[0][0][i])
                  for i in range(len(positions))])
    near_step = (np.abs(D[:, None] - levels[None, :]) < 1e-5).any(axis=1)
    assert near_step.sum() <= 3 and len(positions) > 1000
    assert np.abs(got - want)[~near_step].max() <= 1e-5 * peak
    assert len({tuple(np.round(c, 3)) for c in want}) > 10  # bands and a highlight, not flat


def test_a_result_ramp_below_zero_is_clamped_by_the_pass():
    """A Result ramp blends the sum itself, after 2.79's clamp of the sums: Subtract can take
    the combined colour below 0, which 2.79 kept (and showed black); the pass's colours are
    >= 0 by contract, so there it is 0. Elsewhere the two agree."""
    params = {**TOON, "use_diffuse_ramp": True, "diffuse_ramp_input": "result",
              "diffuse_ramp_blend": "subtract", "diffuse_ramp_factor": 0.5,
              "diffuse_ramp": [[0.0, [1.0, 0.2, 0.0, 1.0]]]}
    want = expected(params)
    assert want.min() < -0.1
    model = bundled(colorbands=True)["blender_internal"]
    got = shade_points(model, POSITIONS, NORMALS, LIGHTS, VIEW, params, dtype=F32).colors
    assert np.abs(got - np.maximum(want, 0)).max() <= 1e-5 * np.abs(want).max()


def test_a_band_without_its_switch_is_refused_with_its_line():
    from addon.core.models import ModelError, parse_model

    text = '''id = "banded"
name = "Banded"

[inputs.tint]
type = "colorband"
default = [[0.0, [1.0, 1.0, 1.0, 1.0]]]

[inputs.tint_interpolation]
type = "enum"
choices = ["ease", "cardinal", "linear", "b_spline", "constant"]
default = "linear"

[formula]
per_light = "radiance = ramp(tint, tint_interpolation, dot(N, L)) * E"
'''
    with pytest.raises(ModelError, match="use_tint") as caught:
        parse_model(text, "banded.toml")
    assert caught.value.line == 4
    switch = '[inputs.use_tint]\ntype = "bool"\ndefault = true\n\n'
    switched = text.replace("[formula]", switch + "[formula]")
    from addon.core.models import without_colorbands

    with pytest.raises(ModelError, match="use_tint"):  # read whether or not it is on
        without_colorbands(parse_model(switched, "banded.toml"))
    gated = switched.replace("ramp(tint, tint_interpolation, dot(N, L)) * E",
                             "ramp(tint, tint_interpolation, dot(N, L)) * E if use_tint else E")
    offered = without_colorbands(parse_model(gated, "banded.toml"))
    assert not {"tint", "tint_interpolation", "use_tint"} & set(offered.inputs)
    assert not {n.op for n in ir.walk([offered.radiance])} & {"colorband", "colorband_alpha"}
