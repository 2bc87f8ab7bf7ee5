"""Array operations per point of every bundled model's compiled program, pinned: a change
to the lowering that costs (or saves) operations shows here. And the rewrites that make
the programs short change no value beyond float32 rounding."""

from dataclasses import replace

import numpy as np
import pytest

from addon.core import Light, View, bundled, ir, shading
from addon.core.looks import Look
from addon.core.program import REWRITE_SETS, REWRITES, Lowering, Program, compile_shortest

POSITIONS = [(4.0, 1.0, 6.0), (-4.0, 3.0, 2.0), (1.0, -5.0, 3.0), (0.0, 4.0, -4.0)]
POINTS = [Light("POINT", 1000.0, position=p, name=f"point{i}") for i, p in enumerate(POSITIONS)]
SUN = Light("SUN", 3.0, direction=(0.2, 0.3, -1.0), name="sun")
PERSPECTIVE = View(position=(7.0, -7.0, 5.0))
ORTHOGRAPHIC = View(direction=(0.0, 0.0, -1.0), orthographic=True)

SCENES = {  # name -> (lights, view, unit normals)
    "1 point": (POINTS[:1], PERSPECTIVE, False),
    "1 point, unit normals": (POINTS[:1], PERSPECTIVE, True),
    "4 points, unit normals": (POINTS, PERSPECTIVE, True),
    "sun, orthographic, unit normals": ([SUN], ORTHOGRAPHIC, True),
}

#: model -> operations per point in each scene of SCENES, in order (default parameters;
#: with the squared normal length the pass reads to find zero normals: 2 mul + 2 add + 1
#: mul). Before the rewrites of program.REWRITE_SETS: lambert 33 / 28 / 100 / 13. With
#: gather, reciprocals and clamp (before "numerator"): lambert 32 / 27 / 96 / 12, phong
#: 76 / 71 / 233 / 31, blinn_phong 74 / 69 / 225 / 28, cook_torrance 130 / 125 / 431 / 55,
#: whitted 75 / 70 / 229 / 29, hall 150 / 145 / 529 / 24, blender_internal 90 / 85 / 268 /
#: 39. With the "dot" rewrite too (not used by default): lambert 25 / 23 / 80 / 12 (the
#: others as below). Since the lights' and viewer's placement became run-time uniforms
#: (one program for every position of the lights and camera), the per-point counts of a
#: placement are the same as when it was folded as constants, except where a placement's
#: value made a term fold that now only knows the value's exact zeros: with the sun and
#: the orthographic view both fixed, phong 30 -> 31, cook_torrance 55 -> 56,
#: blender_internal 38 -> 39, and hall 24 -> 35 (its transmitted highlight, zero for this
#: sun and view, is now computed and multiplied by that zero).
OPERATIONS = {
    "lambert": (31, 26, 92, 12),
    "phong": (76, 71, 233, 31),
    "blinn_phong": (72, 67, 217, 27),
    "cook_torrance": (130, 125, 431, 56),
    "whitted": (73, 68, 221, 28),
    "hall": (150, 145, 529, 35),
    "blender_internal": (88, 83, 260, 39),  # Lambert diffuse, CookTorr specular (2.79's default)
}


def _program(model, lights, view, unit):
    return shading._cached_program(Look(model), tuple(lights), view,
                                   with_normal_length=True, unit_normals=unit)


def test_every_bundled_model_is_pinned():
    assert sorted(OPERATIONS) == sorted(m.id for m in bundled())


@pytest.mark.parametrize("model_id", sorted(OPERATIONS))
def test_operations_per_model(model_id):
    model = bundled()[model_id]
    counts = tuple(len(_program(model, *scene).steps) for scene in SCENES.values())
    assert counts == OPERATIONS[model_id], dict(zip(SCENES, counts))


def test_sun_and_orthographic_view_fold_the_light_and_view_vectors_to_constants():
    program = _program(bundled()["lambert"], *SCENES["sun, orthographic, unit normals"])
    ops = [step[0] for step in program.steps]
    assert "sqrt" not in ops and "div" not in ops and "sub" not in ops  # no r, no 1/r
    assert all(arg[1] != "P" for step in program.steps for arg in step[1]
               if isinstance(arg, tuple))  # P is never read


def _run(components, positions, normals):
    program = Program.compile(components)
    return program.run({"P": positions, "normal": normals}, len(positions), np.float32)


@pytest.mark.parametrize("model_id", sorted(OPERATIONS))
def test_rewrites_change_values_only_by_float32_rounding(model_id):
    """Every rewrite, "dot" (not used by default) included, against none: within float32
    rounding of the terms (an absolute floor relative to the largest value, for the sums
    that cancel)."""
    model = bundled()[model_id]
    rng = np.random.default_rng(14)
    positions = rng.uniform(-2, 2, (4096, 3)).astype(np.float32)
    normals = rng.normal(size=(4096, 3)).astype(np.float32)
    expression = shading.radiance_expression(Look(model), POINTS, PERSPECTIVE)
    results = [_run(list(Lowering(varying=shading.VARYING, rewrites=rewrites).lower(expression)),
                    positions, normals) for rewrites in (REWRITES, *REWRITE_SETS)]
    plain = results[-1].astype(np.float64)  # REWRITE_SETS ends with no rewrites
    scale = np.abs(plain).max()
    for rewritten in results[:-1]:
        np.testing.assert_allclose(rewritten, plain, rtol=2e-5, atol=2e-6 * scale)


def test_a_division_by_a_never_negative_divisor_keeps_x_over_0_is_0():
    """Such divisions take the cheaper zero test (program.nonnegative_div); a chunk with a
    zero (or NaN) divisor still gives 0 (NaN) there, as Blender's Divide does."""
    lowering = Lowering(varying={"P": 3})
    p = lowering.lower(ir.inp("P", ir.VECTOR))
    squared = lowering.op("add", lowering.op("mul", p[0], p[0]), lowering.op("mul", p[1], p[1]))
    program = Program.compile([lowering.op("div", p[2], squared)])
    assert program.nonnegative_div == {len(program.steps) - 1}
    points = np.array([[1, 1, 4], [0, 0, 5], [2, 0, 8], [np.nan, 0, 1], [0, -0.0, 3]],
                      np.float32)
    for chunk in (1, 2, 5):  # chunks with and without a zero divisor
        values = program.run({"P": points}, len(points), np.float32, chunk)[:, 0]
        np.testing.assert_array_equal(values, [2, 0, 2, np.nan, 0])


# -- the lights' and viewer's placement as run-time uniforms ------------------------------

PLACEMENTS = [
    ([Light("POINT", 900.0, position=(3.0, -2.0, 4.0), name="a"),
      Light("SPOT", 700.0, position=(-2.0, 1.0, 5.0), direction=(0.3, -0.1, -1.0),
            spot_size=1.2, name="b"),
      Light("SUN", 2.0, direction=(-0.4, 0.5, -1.0), name="c"),
      Light("AREA", 300.0, position=(0.5, 4.0, 2.0), direction=(0.0, -1.0, -0.2), name="d")],
     View(position=(1.0, -6.0, 2.0))),
    ([Light("SUN", 2.0, direction=(0.0, 0.0, -1.0)), Light("SPOT", 500.0, position=(0, 0, 4))],
     View(direction=(0.0, 0.0, -1.0), orthographic=True)),  # axis-aligned: zeros fold
]


def _moved(lights, view, offset):
    """The same lights and view, moved and turned; exact zeros stay zeros (they fold)."""
    def shift(values, by):
        return tuple(c + by if c != 0 else 0.0 for c in values)
    return ([replace(light, position=shift(light.position, offset),
                     direction=shift(light.direction, 0.5 * offset)) for light in lights],
            replace(view, position=shift(view.position, offset)))


def _folded(model, lights, view, positions, normals):
    """The colors of the program that folds the placement as constants (as before it was
    uniform), lowered the same way (the shortest of the rewrite sets), clamped at 0."""
    expression = shading.radiance_expression(Look(model), lights, view)
    program = compile_shortest(
        lambda rewrites: list(Lowering(varying=shading.VARYING, rewrites=rewrites).lower(expression)))
    values = program.run({"P": positions, "normal": normals}, len(positions), np.float32)
    return np.maximum(values, 0)


@pytest.mark.parametrize("model_id", sorted(OPERATIONS))
@pytest.mark.parametrize("scene", range(len(PLACEMENTS)))
def test_the_placement_is_uniform_and_agrees_with_folding_it(model_id, scene):
    """One program serves the lights and view wherever they are; its colors agree with
    the program that folds their positions and axes as constants, and with float64: bit
    for bit where a placement only enters a subtraction (point lights, a perspective view,
    also the next test), else within the 1e-4 the node backends are held to (the two
    programs may take different rewrites: measured, Hall's sum of 4 lights is 4.7e-5
    from the folded program's, and the uniform one is the closer to float64)."""
    model = bundled()[model_id]
    lights, view = PLACEMENTS[scene]
    rng = np.random.default_rng(3)
    positions = rng.uniform(-2, 2, (2048, 3)).astype(np.float32)
    normals = rng.normal(size=(2048, 3)).astype(np.float32)
    program = shading._cached_program(Look(model), tuple(lights), view, with_normal_length=False)
    moved_lights, moved_view = _moved(lights, view, 0.25)
    assert shading._cached_program(Look(model), tuple(moved_lights), moved_view,
                                   with_normal_length=False) is program
    for placed_lights, placed_view in ((lights, view), (moved_lights, moved_view)):
        ours = shading.shade_points(Look(model), positions, normals, placed_lights,
                                    placed_view).colors
        folded = _folded(model, placed_lights, placed_view, positions, normals)
        exact = shading.shade_points(Look(model), positions.astype(np.float64),
                                     normals.astype(np.float64), placed_lights, placed_view,
                                     dtype=np.float64).colors
        atol = 1e-6 * np.abs(exact).max()
        np.testing.assert_allclose(ours, folded, rtol=1e-4, atol=atol)
        np.testing.assert_allclose(ours, exact, rtol=1e-4, atol=atol)


def test_point_lights_and_a_perspective_view_are_bit_identical_to_folding():
    model = bundled()["blinn_phong"]
    rng = np.random.default_rng(5)
    positions = rng.uniform(-2, 2, (4096, 3)).astype(np.float32)
    normals = rng.normal(size=(4096, 3)).astype(np.float32)
    ours = shading.shade_points(Look(model), positions, normals, POINTS, PERSPECTIVE).colors
    np.testing.assert_array_equal(ours, _folded(model, POINTS, PERSPECTIVE, positions, normals))


def test_a_missing_uniform_is_named():
    program = shading._cached_program(Look(bundled()["lambert"]), POINTS[:1], PERSPECTIVE,
                                      with_normal_length=False)
    with pytest.raises(KeyError, match="light_vector_0"):
        program.run({"P": np.zeros((4, 3), np.float32), "normal": np.ones((4, 3), np.float32)},
                    4)


@pytest.mark.parametrize("model_id", ["lambert", "cook_torrance", "hall"])
def test_threads_give_the_same_colors_bit_for_bit(model_id):
    """Chunks run on two threads, each in its own workspace: the same colors, bad rows and
    culled spots as one thread (small chunks, so each thread runs many)."""
    model = bundled()[model_id]
    lights, view = PLACEMENTS[0]
    rng = np.random.default_rng(11)
    positions = rng.uniform(-2, 2, (5000, 3)).astype(np.float32)
    normals = rng.normal(size=(5000, 3)).astype(np.float32)
    positions[17] = np.nan
    normals[4000] = 0
    results = [shading.shade_points(Look(model), positions, normals, lights, view, chunk=256,
                                    cull_spots=True, threads=threads) for threads in (1, 2)]
    np.testing.assert_array_equal(results[0].colors, results[1].colors)
    np.testing.assert_array_equal(np.sort(results[0].bad_rows), np.sort(results[1].bad_rows))
    assert results[0].bad == results[1].bad == 2


def test_outputs_that_cannot_be_negative_skip_the_clamp_and_others_keep_it():
    lowering = Lowering(varying={"x": 1})
    (x,) = lowering.lower(ir.inp("x", ir.SCALAR))
    program = Program.compile([lowering.op("mul", x, x), lowering.op("sub", x, 1.0)])
    assert program.never_negative == {0}
    lambert = _program(bundled()["lambert"], *SCENES["1 point, unit normals"])
    assert {0, 1, 2} <= lambert.never_negative
