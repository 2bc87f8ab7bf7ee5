"""The compiled program (core/program.py): scheduling onto reused buffers, uniforms once
per run, chunks, threads, the shortest of the rewrite sets, and a traced program's guards
and recomputed constants."""

import numpy as np
import pytest

from addon.core import ir
from addon.core.lowering import Lowering
from addon.core.program import Program, compile_shortest
from addon.core.traced import Trace

X = ir.inp("x", ir.SCALAR)
U = ir.inp("u", ir.SCALAR)


def _compile(*exprs, **options):
    lowering = Lowering(varying={"x": 1}, **options)
    components = []
    for expr in exprs:
        components += lowering.lower(expr)
    return Program.compile(components)


def test_a_chain_reuses_its_buffers():
    # (((x * x + 1) * x) * x + 2) * x: six steps, each result the only live value
    expr = X
    for c in (1.0, 2.0):
        expr = ir.make("mul", ir.make("add", ir.make("mul", expr, X), ir.const(c)), X)
    program = _compile(expr)
    assert [op for op, _, _ in program.steps] == ["mul", "add", "mul", "mul", "add", "mul"]
    assert program.buffers == 1
    x = np.array([[0.0], [1.0], [2.0]], np.float32)
    assert program.run({"x": x}, 3).ravel().tolist() == [0.0, 4.0, 44.0]


def test_uniforms_are_computed_once_per_run_and_outputs_may_be_constants():
    program = _compile(ir.make("mul", X, ir.make("add", U, ir.const(1.0))), ir.const(7.0), U,
                       uniform={"u": 1})
    assert [op for op, _, _ in program.steps] == ["mul"]  # u + 1 is no step per point
    assert program.uniforms == 2 and program.uniform_inputs == ((0, "u", 0),)
    out = program.run({"x": np.float32([[1.0], [2.0]])}, 2, uniforms={"u": 0.5})
    assert out.tolist() == [[1.5, 7.0, 0.5], [3.0, 7.0, 0.5]]
    with pytest.raises(KeyError, match="'u'"):
        program.run({"x": np.float32([[1.0]])}, 1)


def test_chunks_rows_out_and_on_chunk():
    program = _compile(ir.make("add", X, ir.const(0.5)), ir.make("neg", X))
    x = np.arange(10, dtype=np.float32)
    full = program.run({"x": x[:, None]}, 10, chunk=3)
    assert full[:, 0].tolist() == (x + 0.5).tolist() and full[:, 1].tolist() == (-x).tolist()
    out = np.full((10, 1), -1.0, np.float32)  # one column: the first output only
    assert program.run({"x": x[None, :]}, 10, chunk=4, rows=True, out=out) is out
    assert out[:, 0].tolist() == (x + 0.5).tolist()
    seen = []
    program.run({"x": x[:, None]}, 10, chunk=4,
                on_chunk=lambda start, stop, values: seen.append((start, stop,
                                                                  values[1].tolist())))
    assert seen == [(0, 4, [-0.0, -1.0, -2.0, -3.0]), (4, 8, [-4.0, -5.0, -6.0, -7.0]),
                    (8, 10, [-8.0, -9.0])]
    assert program.run({"x": x[:0, None]}, 0).shape == (0, 2)
    staged = []
    program.run({"x": x[:, None]}, 10, chunk=4, staged=True,
                on_chunk=lambda start, stop, values, staging: staged.append(
                    staging["x"][0, :stop - start].tolist()))
    assert staged == [[0.0, 1.0, 2.0, 3.0], [4.0, 5.0, 6.0, 7.0], [8.0, 9.0]]


def test_threads_give_the_same_values_bit_for_bit():
    expr = ir.make("div", ir.const(1.0), ir.make("add", ir.make("mul", X, X), ir.const(3.0)))
    program = _compile(expr)
    x = np.random.default_rng(1).normal(size=(50_000, 1)).astype(np.float32)
    one = program.run({"x": x}, len(x), chunk=4096)
    two = program.run({"x": x}, len(x), chunk=4096, threads=2)
    assert np.array_equal(one, two)
    assert np.array_equal(one[:, 0], np.float32(1.0) / (x[:, 0] * x[:, 0] + np.float32(3.0)))


def test_compile_shortest_keeps_the_shortest_and_the_first_of_equals():
    calls = []

    def lower(rewrites):
        calls.append(rewrites)
        lowering = Lowering(varying={"x": 1}, rewrites=rewrites)
        # three steps with the numerator rewrite, fewer without any
        expr = X if not rewrites else ir.make("mul", ir.make("add", X, ir.const(1.0)), X)
        return list(lowering.lower(expr))

    program = compile_shortest(lower, rewrite_sets=(frozenset({"gather"}), frozenset()))
    assert calls == [frozenset({"gather"}), frozenset()] and program.steps == []
    same = compile_shortest(lambda rewrites: list(Lowering(varying={"x": 1}).lower(
        ir.make("mul", X, X))), rewrite_sets=(frozenset(), frozenset({"gather"})))
    assert len(same.steps) == 1


def _traced(k: float, c: float):
    trace = Trace({"k": k, "c": c})
    k_in, c_in = ir.inp("k", ir.SCALAR), ir.inp("c", ir.SCALAR)

    def lower(rewrites):
        lowering = Lowering(varying={"x": 1}, rewrites=rewrites, trace=trace)
        return list(lowering.lower(ir.make("add", ir.make("mul", X, k_in), c_in)))

    return compile_shortest(lower, trace=trace)


def test_a_traced_program_admits_the_values_of_its_shape_and_recomputes_its_constants():
    program = _traced(2.0, 0.5)  # x * k + c
    assert [op for op, _, _ in program.steps] == ["mul", "add"]
    values = program.uniform_values({"k": 3.0, "c": 0.25})
    assert program.admits(values)
    out = program.run({"x": np.float32([[1.0], [2.0]])}, 2, values=values)
    assert out.ravel().tolist() == [3.25, 6.25]
    assert not program.admits(program.uniform_values({"k": 0.0, "c": 0.25}))  # k = 0: a term less
    assert not program.admits(program.uniform_values({"k": 1.0, "c": 0.25}))  # x * 1 folds
    assert not program.admits(program.uniform_values({"k": 3.0, "c": 0.0}))  # + 0 folds
    zero = _traced(0.0, 0.5)
    assert zero.steps == [] and zero.outputs == [("u", zero.outputs[0][1])]
    assert zero.run({"x": np.float32([[5.0]])}, 1, uniforms={"k": 0.0, "c": 0.75})[0, 0] == 0.75
