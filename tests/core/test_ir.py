"""The formula IR: parsing, typing, folding, sharing, Blender-node semantics, and model
files as untrusted data (clear errors with file and line, never executed)."""

import math
import textwrap

import numpy as np
import pytest

from addon.core import Light, ModelError, View, bundled, load_models, parse_model, shade_points
from addon.core import ir
from addon.core.program import Lowering, Program
from addon.core.looks import Look
from addon.core.shading import compile_program

X = ir.inp("x", ir.SCALAR)
VEC = ir.inp("v", ir.VECTOR)
COL = ir.inp("c", ir.COLOR)


def parse(text, scope=None):
    scope = scope or {"x": X, "v": VEC, "c": COL}
    return ir.FormulaParser(scope).parse(textwrap.dedent(text))


def run(expr, **values):
    """Evaluate one expression with the numpy backend on 1-point inputs."""
    varying = {k: np.atleast_1d(np.asarray(v, np.float64)).reshape(1, -1) for k, v in values.items()}
    lowering = Lowering(varying={k: a.shape[1] for k, a in varying.items()})
    program = Program.compile(list(lowering.lower(expr)))
    return program.run(varying, 1, np.float64)[0]


class TestParsing:
    def test_types_flow_through(self):
        f = parse("""
            s = dot(v, v) * x
            w = normalize(v) * s
            k = c * max(s, 0)
        """)
        assert (f["s"].type, f["w"].type, f["k"].type) == (ir.SCALAR, ir.VECTOR, ir.COLOR)

    @pytest.mark.parametrize("text, message", [
        ("y = v + c", "cannot combine a vector with a color"),
        ("y = dot(v, x)", "takes vector arguments"),
        ("y = x ** v", "takes scalar arguments"),
        ("y = z + 1", "unknown name 'z'"),
        ("y = open('f')", "unknown function 'open'"),
        ("y = x.real", "is not allowed"),
        ("y = [x]", "is not allowed"),
        ("y = (lambda: 1)()", "unknown function"),
        ("y = __import__('os')", "unknown function '__import__'"),
        ("y = 1 < x < 2", "compare two values at a time"),
        ("y = dot(v)", "takes 2 arguments"),
        ("y = max(x, 1, 2)", "takes 2 arguments"),
        ("y = normalize(v=v)", "positional arguments only"),
        ("x = 1", "already defined"),
        ("y = 1\ny = 2", "already defined"),
        ("import os", "each line must be"),
        ("y = (", "syntax error"),
    ])
    def test_rejected_with_a_reason(self, text, message):
        with pytest.raises(ir.FormulaError, match=message):
            parse(text)

    def test_error_names_the_line(self):
        with pytest.raises(ir.FormulaError) as info:
            ir.FormulaParser({"x": X}, source="m.toml", line_offset=10).parse("a = x\nb = q\n")
        assert info.value.line == 12 and str(info.value).startswith("m.toml:12:")

    def test_enum_choices_compare_by_index(self):
        mode = ir.inp("mode", ir.SCALAR)
        f = ir.FormulaParser({"mode": mode}, {"mode": ["a", "b"]}).parse("y = 2 if mode == 'b' else 3")
        assert run(f["y"], mode=[1.0]) == 2 and run(f["y"], mode=[0.0]) == 3
        with pytest.raises(ir.FormulaError, match="not a choice"):
            ir.FormulaParser({"mode": mode}, {"mode": ["a", "b"]}).parse("y = mode == 'c'")


class TestFolding:
    def test_constants_fold_at_parse_time(self):
        f = parse("y = 4 * pi / 2 + 1")
        assert f["y"].is_const and f["y"].value == pytest.approx(2 * math.pi + 1)

    def test_a_constant_choice_keeps_only_its_branch(self):
        f = parse("""
            a = v * 2 if 1 else v * 3
            b = x if 0 > 1 else dot(v, v)
            k = x if 1 else c
        """)
        assert f["a"] is parse("a = v * 2")["a"] and f["b"].op == "dot"
        assert f["k"].op == "select"  # the scalar branch of a color select keeps its type

    def test_shared_subexpressions_are_one_node(self):
        f = parse("""
            a = dot(v, v) + x
            b = dot(v, v) * x
        """)
        assert f["a"].args[0] is f["b"].args[0]

    def test_integer_powers_become_multiplications(self):
        program = Program.compile(list(Lowering(varying={"x": 1}).lower(parse("y = x ** 5")["y"])))
        assert [op for op, *_ in program.steps] == ["mul", "mul", "mul"]  # x2, x4, x4*x

    def test_zero_specular_computes_no_half_vector(self):
        """Blinn-Phong with k_s = 0 compiles to exactly Lambert's program."""
        light = (Light("POINT", 100.0, position=(1, 2, 3)),)
        view = View(position=(0, -5, 1))
        blinn = bundled()["blinn_phong"]
        lambert = bundled()["lambert"]
        dark = compile_program(Look(blinn, {"specular": (0, 0, 0)}), light, view)
        plain = compile_program(Look(lambert), light, view)
        full = compile_program(Look(blinn), light, view)
        assert len(dark.steps) == len(plain.steps) < len(full.steps)

    def test_sun_and_orthographic_view_fold_to_constants(self):
        """With a sun and an orthographic camera, L, V and H are the same at every point:
        computed once per run (uniform steps), so the only per-point work left is
        normalizing N and the dot products with it; the exact zeros of the axis-aligned
        directions still fold."""
        model = bundled()["blinn_phong"]
        sun = (Light("SUN", 2.0, direction=(0, 0, -1)),)
        ortho = View(direction=(0, 0, -1), orthographic=True)
        program = compile_program(Look(model), sun, ortho)
        assert "sqrt" in [op for op, *_ in program.steps]  # normalize(N) is still there
        assert len(program.steps) < 25
        assert program.varying == ("normal",)  # P is not read at all
        assert program.uniform_steps  # L, V, H: once per run
        for _, args, _ in program.steps:  # every per-point step reads a per-point value
            assert any(isinstance(a, int) or (isinstance(a, tuple) and a[0] == "var")
                       for a in args)


class TestBlenderSemantics:
    """Each operation behaves as the Blender node it maps onto."""

    def test_divide_by_zero_is_zero(self):
        assert run(parse("y = 1 / x")["y"], x=[0.0]) == 0.0

    def test_normalize_zero_is_zero(self):
        assert list(run(parse("y = normalize(v)")["y"], v=[0, 0, 0])) == [0, 0, 0]

    def test_sqrt_and_log_of_negative_are_zero(self):
        assert run(parse("y = sqrt(x)")["y"], x=[-4.0]) == 0.0
        assert run(parse("y = log(x)")["y"], x=[-4.0]) == 0.0

    def test_fractional_power_of_negative_is_zero(self):
        assert run(parse("y = x ** 0.5")["y"], x=[-4.0]) == 0.0
        assert run(parse("y = x ** 3")["y"], x=[-2.0]) == -8.0

    @pytest.mark.parametrize("text, x, expected", [
        ("y = floor(x)", -1.5, -2.0),
        ("y = floor(x)", 2.0, 2.0),
        ("y = floor(x)", 2.999, 2.0),
        ("y = fmod(x, 2)", 5.0, 1.0),
        ("y = fmod(x, 2)", -5.0, -1.0),  # C fmod: the sign of the dividend, not floored
        ("y = fmod(x, 2.5)", 6.0, 1.0),
        ("y = fmod(x, 0)", 5.0, 0.0),  # Math > Modulo: x mod 0 = 0
        ("y = acos(x)", 0.5, math.acos(0.5)),
        ("y = acos(x)", 1.5, 0.0),  # clamped to [-1, 1], as Cycles' safe_acosf
        ("y = acos(x)", -7.0, math.pi),
        ("y = sin(x)", 0.5, math.sin(0.5)),
        ("y = cos(x)", 0.5, math.cos(0.5)),
        ("y = tan(x)", 0.5, math.tan(0.5)),
    ])
    def test_new_scalar_operations(self, text, x, expected):
        """Run on arrays and folded as constants, the same answer (Blender's)."""
        assert run(parse(text)["y"], x=[x]) == pytest.approx(expected, abs=1e-15)
        folded = parse(text.replace("x", repr(float(x))).replace("y = ", "y = 0 + ", 1))["y"]
        assert folded.is_const and folded.value == pytest.approx(expected, abs=1e-15)

    def test_integer_bits_by_floor_and_fmod(self):
        """Bit k of an integer h is fmod(floor(h / 2^k), 2): how a formula reads
        Blender Internal's hardness bits."""
        bits = parse("y = fmod(floor(x / 8), 2)")["y"]
        for h in range(0, 512, 7):
            assert run(bits, x=[float(h)]) == (h >> 3) & 1

    def test_new_operations_take_scalars_only(self):
        with pytest.raises(ir.FormulaError, match="takes scalar arguments"):
            parse("y = floor(v)")
        with pytest.raises(ir.FormulaError, match="takes scalar arguments"):
            parse("y = fmod(x, c)")

    def test_reflect_normalizes_the_normal(self):
        y = run(parse("y = reflect(v, vec3(0, 0, 2))")["y"], v=[1, 0, -1])
        assert list(y) == [1, 0, 1]


MINIMAL = '''
id = "toon"
name = "Toon"

[inputs.base]
type = "color"
default = [0.5, 0.5, 0.5]
min = 0.0
max = 1.0

[formula]
per_light = """
band = 1 if dot(N, L) > 0.5 else 0.3
radiance = base * band * E
"""
'''


class TestModelFiles:
    def test_a_minimal_user_model_loads_and_shades(self):
        model = parse_model(MINIMAL, "toon.toml")
        result = shade_points(model, np.zeros((1, 3)), [[0, 0, 1]],
                              [Light("SUN", 1.0, direction=(0, 0, -1))], View())
        assert result.colors[0] == pytest.approx([0.5, 0.5, 0.5])

    @pytest.mark.parametrize("edit, line, message", [
        (("band = 1 if", "band = 1 iff"), 13, "syntax error"),
        (("base * band", "base * bandx"), 14, "unknown name 'bandx'"),
        (("base * band * E", "dot(N, L)"), 14, "'radiance' must be a color"),
        (('default = [0.5, 0.5, 0.5]', 'default = [0.5, 0.5]'), 5, "three numbers"),
        (('type = "color"', 'type = "texture"'), 5, "type must be one of"),
        (('id = "toon"', 'id = "Toon Model"'), 2, "lower_case"),
        (('[formula]', '[formula\n'), 11, "not valid TOML"),
        (("radiance = base", "colour = base"), None, "must assign 'radiance'"),
    ])
    def test_broken_file_names_file_line_and_problem(self, edit, line, message):
        with pytest.raises(ModelError, match=message) as info:
            parse_model(MINIMAL.replace(*edit), "toon.toml")
        if line is not None:
            assert info.value.line == line, str(info.value)
        assert str(info.value).startswith("toon.toml")

    def test_int_inputs_hold_whole_numbers(self):
        text = MINIMAL.replace('[formula]', '[inputs.steps]\ntype = "int"\ndefault = 3\n'
                                            'min = 1\nmax = 511\n\n[formula]')
        model = parse_model(text, "toon.toml")
        spec = model.inputs["steps"]
        assert spec.default == 3 and spec.ir_type == ir.SCALAR
        assert model.resolve({"steps": 50.0})["steps"] == 50  # an integral float is accepted
        assert model.bindings(model.resolve({"steps": 7}))["steps"] == 7.0
        with pytest.raises(ValueError, match="whole number"):
            model.resolve({"steps": 2.5})
        with pytest.raises(ValueError, match=r"within \[1.0, 511.0\]"):
            model.resolve({"steps": 512})
        with pytest.raises(ModelError, match="whole number"):
            parse_model(text.replace("default = 3", "default = 3.5"), "toon.toml")

    def test_formula_text_is_never_executed(self, tmp_path):
        marker = tmp_path / "pwned"
        evil = MINIMAL.replace("radiance = base * band * E",
                               f"radiance = __import__('os').system('touch {marker}')")
        with pytest.raises(ModelError, match="unknown function '__import__"):
            parse_model(evil, "evil.toml")
        assert not marker.exists()

    def test_broken_file_does_not_stop_the_others(self, tmp_path):
        (tmp_path / "a_good.toml").write_text(MINIMAL)
        (tmp_path / "b_bad.toml").write_text(MINIMAL.replace('id = "toon"', 'id = "bad"')
                                             .replace("* E", "* F"))
        (tmp_path / "c_dup.toml").write_text(MINIMAL)
        registry = load_models(tmp_path)
        assert list(registry.models) == ["toon"]
        assert [e.path.rsplit("/", 1)[1] for e in registry.errors] == ["b_bad.toml", "c_dup.toml"]
        assert "unknown name 'F'" in str(registry.errors[0])
        assert "already used" in str(registry.errors[1])

    def test_parameters_are_validated(self):
        model = bundled()["blinn_phong"]
        with pytest.raises(ValueError, match="no parameter 'shinyness'"):
            model.resolve({"shinyness": 3})
        with pytest.raises(ValueError, match=r"'shininess' must be within \[0.0, 1000000.0\]"):
            model.resolve({"shininess": -1})
        with pytest.raises(ValueError, match="'diffuse' must be within"):
            model.resolve({"diffuse": (2, 0, 0)})
        with pytest.raises(ValueError, match="'falloff' must be one of"):
            model.resolve({"falloff": "cubic"})
        with pytest.raises(ValueError, match="got nan"):
            model.resolve({"shininess": float("nan")})


def test_make_simplifies_what_a_constant_operand_switches_off():
    """Binding an input as a constant (a light's kind) removes what it switches off, in the
    IR itself, as the numpy lowering does: every backend gets the smaller expression."""
    x, v = ir.inp("x", ir.SCALAR), ir.inp("v", ir.VECTOR)
    zero, one = ir.const(0.0), ir.const(1.0)
    assert ir.make("add", x, zero) is x and ir.make("add", zero, x) is x
    assert ir.make("sub", x, zero) is x
    assert ir.make("mul", x, one) is x and ir.make("mul", one, v) is v
    assert ir.make("mul", v, zero) is ir.const((0.0, 0.0, 0.0), ir.VECTOR)
    assert ir.make("div", zero, x) is zero and ir.make("div", x, zero) is zero
    assert ir.make("div", x, one) is x
    assert ir.make("select", one, x, ir.make("sqrt", x)) is x
    assert ir.make("select", zero, x, ir.make("sqrt", x)).op == "sqrt"
    # an operand of another type than the node's is never returned: x + (0, 0, 0) is a vector
    assert ir.make("add", x, ir.const((0.0, 0.0, 0.0), ir.VECTOR)).type == ir.VECTOR
    assert ir.make("select", one, x, v).type == ir.VECTOR
    # the numpy pass computes the same with the simplified expression
    light = ir.replace_inputs([ir.make("mul", ir.inp("light_is_spot", ir.SCALAR), v)],
                              {"light_is_spot": zero})[0]
    assert light.is_const and light.value == (0.0, 0.0, 0.0)


def test_the_ir_and_the_numpy_backend_do_not_import_each_other():
    """Both read the operations and their semantics from core.operations."""
    import ast
    from pathlib import Path

    from addon.core import program

    for module, other in ((ir, "program"), (program, "ir")):
        tree = ast.parse(Path(module.__file__).read_text())
        names = {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        names |= {a.name for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))
                  for a in n.names}
        assert other not in names and f"addon.core.{other}" not in names, module.__name__
