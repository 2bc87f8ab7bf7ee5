"""A model's parameters are traced constants (program.Trace): one compiled program per
structure, a new value runs it with its constants recomputed. It must be the program a
fresh compile with the values folded in would build (the same steps, the same colors bit
for bit), compile nothing when only values change, and still drop a term whose
coefficient is exactly zero."""

import math

import numpy as np
import pytest

from addon.core import Light, View, bundled, shading
from addon.core.looks import Look
from addon.core.program import Known, Lowering, Trace, compile_shortest

SCENES = {
    "point, spot, sun, area; perspective": (
        [Light("POINT", 900.0, position=(3.0, -2.0, 4.0), name="a"),
         Light("SPOT", 700.0, position=(-2.0, 1.0, 5.0), direction=(0.3, -0.1, -1.0),
               spot_size=1.2, name="b"),
         Light("SUN", 2.0, direction=(-0.4, 0.5, -1.0), name="c"),
         Light("AREA", 300.0, position=(0.5, 4.0, 2.0), direction=(0.0, -1.0, -0.2), name="d")],
        View(position=(1.0, -6.0, 2.0)), False),
    "axis-aligned sun and spot; orthographic": (
        [Light("SUN", 2.0, direction=(0.0, 0.0, -1.0)), Light("SPOT", 500.0, position=(0, 0, 4))],
        View(direction=(0.0, 0.0, -1.0), orthographic=True), False),
    "4 points, unit normals": (
        [Light("POINT", 1000.0, position=p) for p in
         [(4.0, 1.0, 6.0), (-4.0, 3.0, 2.0), (1.0, -5.0, 3.0), (0.0, 4.0, -4.0)]],
        View(position=(7.0, -7.0, 5.0)), True),
}
MODELS = sorted(m.id for m in bundled())


@pytest.fixture
def compiles(monkeypatch):
    """How many programs shading compiles from here on."""
    count = [0]
    original = shading.compile_shortest

    def counting(*args, **kwargs):
        count[0] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(shading, "compile_shortest", counting)
    shading._programs.clear()
    return count


def _points(count=2048, seed=3):
    rng = np.random.default_rng(seed)
    positions = rng.uniform(-2, 2, (count, 3)).astype(np.float32)
    normals = rng.normal(size=(count, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return positions, normals


def _nudged(model, factor: float) -> dict:
    """Every float and colour parameter a little off its default (same signs and zeros,
    not an integer where the default is one, never at a bound: a slider dragged)."""
    params = {}
    for name, spec in model.inputs.items():
        if spec.type == "float" and spec.default != 0:
            value = spec.default * factor + 1e-3 * factor
            params[name] = min(max(value, spec.min), 0.999 * spec.max)
        elif spec.type == "color" and any(spec.default):
            params[name] = tuple(min(c * factor, 0.999 * spec.max) if c else 0.0
                                 for c in spec.default)
    return params


def _folded(look, lights, view, unit_normals):
    """The program as compiled before parameters were traced: the look's values folded in
    as constants (substituted into the formula), the placement uniform, the shortest of
    the rewrite sets: what shading._program must be equal to."""
    uniforms = shading.placement(lights, view)
    zeros = {name: tuple(0.0 if c == 0 else None for c in value)
             for name, value in uniforms.items()}
    expression = shading.radiance_expression(look, lights, view, placed=False)
    program = compile_shortest(lambda rewrites: list(Lowering(
        varying=shading.VARYING, unit=("normal",) if unit_normals else (), rewrites=rewrites,
        uniform=zeros).lower(expression)))
    return program, uniforms


def _outputs(program, positions, normals, **values):
    return program.run({"P": positions, "normal": normals}, len(positions), np.float32,
                       **values)


@pytest.mark.parametrize("model_id", MODELS)
@pytest.mark.parametrize("scene", list(SCENES))
def test_a_parameter_change_compiles_nothing_and_gives_what_folding_gives(model_id, scene,
                                                                          compiles):
    model = bundled()[model_id]
    lights, view, unit = SCENES[scene]
    positions, normals = _points()
    shading._program(Look(model, _nudged(model, 1.01)), tuple(lights), view,
                     with_normal_length=False, unit_normals=unit)
    assert compiles[0] == 1
    for factor in (1.02, 1.05, 1.3):  # (below 1, Blender Internal's Minnaert exponent
        #                                 darkness - 1 turns negative: a shape of its own)
        look = Look(model, _nudged(model, factor))
        program, values = shading._program(look, tuple(lights), view,
                                           with_normal_length=False, unit_normals=unit)
        folded, uniforms = _folded(look, lights, view, unit)
        assert compiles[0] == 1, f"compiled again for {dict(look.params)}"
        assert [step[0] for step in program.steps] == [step[0] for step in folded.steps]
        np.testing.assert_array_equal(_outputs(program, positions, normals, values=values),
                                      _outputs(folded, positions, normals, uniforms=uniforms))


@pytest.mark.parametrize("model_id", MODELS)
def test_random_parameters_and_choices_give_what_folding_gives(model_id):
    """Values anywhere in the inputs' ranges, the choices (enums, bools) too: whatever the
    cache holds, the program is the folded one's, bit for bit."""
    model = bundled()[model_id]
    lights, view, unit = SCENES["point, spot, sun, area; perspective"]
    positions, normals = _points(1024, 8)
    rng = np.random.default_rng(29)
    for _ in range(6):
        params = {}
        for name, spec in model.inputs.items():
            top = spec.soft_max if getattr(spec, "soft_max", None) is not None else spec.max
            if spec.type == "float":
                params[name] = float(rng.uniform(spec.min, min(top, spec.min + 50)))
            elif spec.type == "int":
                params[name] = int(rng.integers(spec.min, min(top, spec.min + 40) + 1))
            elif spec.type == "color":
                params[name] = tuple(float(c) for c in rng.uniform(0, 1, 3))
            elif spec.type == "enum":
                params[name] = spec.choices[int(rng.integers(len(spec.choices)))]
            elif spec.type == "bool":
                params[name] = bool(rng.integers(2))
        look = Look(model, params)
        program, values = shading._program(look, tuple(lights), view,
                                           with_normal_length=False, unit_normals=unit)
        folded, uniforms = _folded(look, lights, view, unit)
        assert len(program.steps) == len(folded.steps)
        np.testing.assert_array_equal(_outputs(program, positions, normals, values=values),
                                      _outputs(folded, positions, normals, uniforms=uniforms))


def test_a_zero_coefficient_still_removes_its_term(compiles):
    """Blinn-Phong with a black specular colour is Lambert's program (no half vector),
    after the program with a specular term was compiled and while it stays cached; and a
    specular colour again finds the first program without compiling."""
    blinn, lambert = bundled()["blinn_phong"], bundled()["lambert"]
    lights, view, unit = SCENES["4 points, unit normals"]
    options = {"with_normal_length": True, "unit_normals": unit}
    full, _ = shading._program(Look(blinn, {"specular": (0.3, 0.2, 0.1)}), tuple(lights), view,
                               **options)
    dark, _ = shading._program(Look(blinn, {"specular": (0.0, 0.0, 0.0)}), tuple(lights), view,
                               **options)
    plain, _ = shading._program(Look(lambert), tuple(lights), view, **options)
    assert compiles[0] == 3
    assert len(dark.steps) == len(plain.steps) < len(full.steps)
    assert "sqrt" in [s[0] for s in full.steps]
    assert [s[0] for s in dark.steps].count("sqrt") == [s[0] for s in plain.steps].count("sqrt")
    again, _ = shading._program(Look(blinn, {"specular": (0.5, 0.4, 0.3)}), tuple(lights), view,
                                **options)
    assert again is full and compiles[0] == 3
    # a grey is a shape of its own (its equal components share their work: see
    # test_a_program_rebound_to_equal_components_is_bit_identical_to_a_fresh_one)
    grey, _ = shading._program(Look(blinn, {"specular": (0.5, 0.5, 0.5)}), tuple(lights), view,
                               **options)
    assert grey is not full and compiles[0] == 4
    # one zero channel is a shape of its own too (that channel's highlight is dropped)
    red, _ = shading._program(Look(blinn, {"specular": (0.5, 0.0, 0.5)}), tuple(lights), view,
                              **options)
    assert compiles[0] == 5 and len(red.steps) < len(full.steps)


def test_an_integer_exponent_is_its_own_shape(compiles):
    """shininess 32 is five multiplications; 33 another program; fractional exponents
    share one (np.power with the exponent a uniform); a fractional program is not reused
    for an integer."""
    model = bundled()["blinn_phong"]
    lights, view, unit = SCENES["4 points, unit normals"]
    positions, normals = _points()

    def program_of(shininess):
        look = Look(model, {"shininess": shininess})
        program, values = shading._program(look, tuple(lights), view, with_normal_length=False,
                                           unit_normals=unit)
        folded, uniforms = _folded(look, lights, view, unit)
        np.testing.assert_array_equal(_outputs(program, positions, normals, values=values),
                                      _outputs(folded, positions, normals, uniforms=uniforms))
        return program

    at32 = program_of(32.0)
    assert "pow" not in [s[0] for s in at32.steps]
    assert program_of(33.0) is not at32 and compiles[0] == 2
    fractional = program_of(32.5)
    assert "pow" in [s[0] for s in fractional.steps] and compiles[0] == 3
    assert program_of(40.25) is fractional and compiles[0] == 3
    assert program_of(40.0) is not fractional and compiles[0] == 4
    assert program_of(32.0) is at32 and compiles[0] == 4


def test_the_cache_is_bounded(compiles):
    """At most _VARIANTS programs per structure, _PROGRAM_CACHE_SIZE structures."""
    model = bundled()["blinn_phong"]
    lights, view, _ = SCENES["4 points, unit normals"]
    for shininess in range(1, 3 * shading._VARIANTS):  # every integer exponent a shape
        shading._program(Look(model, {"shininess": float(shininess)}), tuple(lights), view,
                         with_normal_length=False)
    assert all(len(v) <= shading._VARIANTS for v in shading._programs.values())
    for count in range(1, shading._PROGRAM_CACHE_SIZE + 10):  # every light count a structure
        shading._program(Look(model), tuple(lights[:1]) * count, view, with_normal_length=False)
    assert len(shading._programs) == shading._PROGRAM_CACHE_SIZE


def test_a_known_folds_as_its_value_and_records_what_was_asked_of_it():
    trace = Trace({"k": 2.0, "c": (0.0, 3.0, 4.0)})
    k, = trace.leaves("k")
    assert isinstance(k, float) and k == 2.0 and trace.leaves("k")[0] is k
    assert (k * 3.0) is trace.make("mul", (k, 3.0))  # hash-consed
    assert float(1.0 / k) == 0.5 and isinstance(1.0 / k, Known)
    outcomes = {g[0]: g[3] for g in trace.guards.values()}
    assert outcomes == {"eq": True}  # k == 2.0 above; arithmetic asks nothing
    with pytest.raises(TypeError):
        int(k)
    with pytest.raises(TypeError):
        math.floor(k)
    zero = trace.leaves("c")[0]
    assert not zero
    assert [g for g in trace.guards.values() if g[1] is zero] == [("ne", zero, 0.0, False)]


GLOWING = '''id = "glowing"
name = "Glowing"

[inputs.base]
type = "color"
default = [0.5, 0.5, 0.5]
min = 0.0
max = 1.0

[inputs.glow]
type = "float"
default = 0.0
min = 0.0
max = 1.0

[formula]
per_light = """
radiance = base * max(dot(N, L), 0) * E + glow
"""
'''


def test_whether_a_black_light_gives_nothing_follows_the_parameters_shape(tmp_path):
    """A glow added per light does not vanish without light; without the glow (exactly 0)
    it does. Checked per shape of the parameters, as the programs are: a new value of the
    same shape folds nothing again (the folded answer, per look, is the reference)."""
    (tmp_path / "glowing.toml").write_text(GLOWING)
    from addon.core.models import BUNDLED_MODELS, load_models
    model = load_models(BUNDLED_MODELS, tmp_path)["glowing"]
    shading._vanishes_without_light.clear()
    answers = [shading.radiance_vanishes_without_light(Look(model, {"glow": glow}))
               for glow in (0.0, 0.5, 0.25, 0.0)]
    assert answers == [True, False, False, True]
    assert len(shading._vanishes_without_light) == 1
    assert len(next(iter(shading._vanishes_without_light.values()))) == 2  # two shapes
    for model in bundled():
        assert shading.radiance_vanishes_without_light(Look(model, _nudged(model, 1.3)))


def test_a_program_rebound_to_equal_components_is_bit_identical_to_a_fresh_one():
    """A program compiled for a colour of unequal components is not reused for a grey one:
    a fresh compile shares the equal components' work, which rounded 1 ulp apart at a
    shadowed light before ``Program.admits`` checked which components are equal."""
    from addon.core import Light, View, bundled, primitives, shading

    positions, _, _, normals = primitives.uv_sphere(32, 16)
    positions, normals = positions.astype(np.float32), normals.astype(np.float32)
    model = bundled()["lambert"]
    lights = [Light("POINT", 1000.0, position=(4, -4, 5))]
    view = View(position=(0, -6, 2))
    visibility = {0: (np.random.default_rng(0).random(len(positions)) > 0.3)
                  .astype(np.float32)}

    def colors(diffuse):
        return shading.shade_points(model, positions, normals, lights, view,
                                    {"diffuse": diffuse}, visibility=visibility).colors.copy()

    shading._programs.clear()
    fresh = colors((0.8, 0.8, 0.8))
    shading._programs.clear()
    colors((0.25, 0.5, 0.5))
    rebound = colors((0.8, 0.8, 0.8))
    np.testing.assert_array_equal(rebound, fresh)
