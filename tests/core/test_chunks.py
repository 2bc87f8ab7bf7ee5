"""Running a program in chunks (core/chunks.py): the workspaces kept per program, chunk
size, dtype and lane; rows padded apart; the steps bound to their buffers once."""

import numpy as np

from addon.core import ir
from addon.core.chunks import Workspace, bind, workspace
from addon.core.lowering import Lowering
from addon.core.program import Program


def _program():
    """x / (x * x + u) for a varying x and a uniform u: one safe division, two steps more."""
    lowering = Lowering(varying={"x": 1}, uniform={"u": 1})
    x, u = ir.inp("x", ir.SCALAR), ir.inp("u", ir.SCALAR)
    (value,) = lowering.lower(ir.make("div", x, ir.make("add", ir.make("mul", x, x), u)))
    return Program.compile([value])


def test_a_workspace_is_kept_per_program_chunk_dtype_and_lane():
    program = _program()
    first = workspace(program, 64, np.dtype(np.float32), (1,))
    assert workspace(program, 64, np.dtype(np.float32), (1,)) is first
    assert workspace(program, 32, np.dtype(np.float32), (1,)) is not first
    assert workspace(program, 64, np.dtype(np.float64), (1,)) is not first
    assert workspace(program, 64, np.dtype(np.float32), (1,), lane=1) is not first
    assert workspace(_program(), 64, np.dtype(np.float32), (1,)) is not first


def test_rows_are_padded_apart_in_one_block():
    program = _program()
    space = Workspace(program, 1024, np.dtype(np.float32), (1,))
    assert space.buffers.shape == (program.buffers, 1024)
    assert space.buffers.strides[0] == (1024 + Workspace.PAD) * 4
    staged = space.staging["x"]
    assert staged.shape == (1, 1024) and np.shares_memory(staged.base, space.buffers.base)


def test_bound_steps_compute_the_program():
    program = _program()
    space = Workspace(program, 8, np.dtype(np.float32), (1,))
    space.uniforms[:] = 1.0
    space.staging["x"][0, :4] = [0.0, 1.0, 2.0, 3.0]
    steps, outputs = bind(program, 4, space.buffers, space.staging, space.masks,
                          np.dtype(np.float32), space.uniforms)
    assert len(steps) == len(program.steps) == 3
    for function, args in steps:
        function(*args)
    expected = np.float32([0.0, 1.0, 2.0, 3.0]) / np.float32([1.0, 2.0, 5.0, 10.0])
    assert outputs[0].tolist() == expected.tolist()
    assert space.plan(program, 4)[0] is space.plan(program, 4)[0]  # bound once per length
