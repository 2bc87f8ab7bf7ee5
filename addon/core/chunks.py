"""Running a compiled program over chunks of points: the workspaces (buffers, staged
inputs and bound steps, kept across calls), the threads, and the chunk loop.
"""

from __future__ import annotations

from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .kernels import KERNELS, UFUNCS, divide_nonnegative, power_nonnegative


class Run:
    """One ``Program.run``: its chunks, lane by lane (a lane: a workspace and a contiguous
    share of the chunks)."""

    def __init__(self, program, inputs, count, chunk, rows, out, on_chunk, staged=False):
        self.program, self.inputs, self.count, self.chunk = program, inputs, count, chunk
        self.rows, self.out, self.on_chunk, self.staged = rows, out, on_chunk, staged
        self.columns = min(out.shape[1], len(program.outputs)) if out is not None else 0
        self.uniform_outputs = ()  # (column, float of dtype's rounding), set once per run

    def quiet_chunks(self, space, lane_starts):
        """``chunks`` on a thread of its own, with numpy's errors ignored there."""
        with np.errstate(all="ignore"):
            self.chunks(space, lane_starts)

    def chunks(self, space, lane_starts):
        """Stage each chunk's inputs into contiguous rows, run the bound steps, hand the
        output values on (``on_chunk``) or write them into ``out``."""
        program, inputs, rows, count, chunk = (self.program, self.inputs, self.rows,
                                               self.count, self.chunk)
        staging, uniform_outputs, on_chunk = space.staging, self.uniform_outputs, self.on_chunk
        for start in lane_starts:
            stop = min(start + chunk, count)
            n = stop - start
            steps, values = space.plan(program, n)
            if uniform_outputs:
                values = list(values)
                for column, value in uniform_outputs:
                    values[column] = value
            for name, staged in staging.items():
                source = inputs[name]
                np.copyto(staged[:, :n], source[:, start:stop] if rows
                          else source[start:stop].T, casting="unsafe")
            for function, args in steps:
                function(*args)
            if on_chunk is not None:
                if self.staged:
                    on_chunk(start, stop, values, staging)
                else:
                    on_chunk(start, stop, values)
                continue
            for column in range(self.columns):
                self.out[start:stop, column] = values[column]


#: numpy 2.4 deprecates a positional out for these two (a later numpy refuses it): they run
#: as their KERNELS, with out= (KERNELS["max"], ["min"]).
_KEYWORD_OUT = (np.maximum, np.minimum)


class Workspace:
    """A program's buffers for one chunk size and dtype, and its bound plans by chunk
    length (the full chunk and a few last, shorter ones)."""

    PLANS = 4
    #: Elements between rows, on top of the chunk: rows 64 KB apart (16k float32 chunks,
    #: and separately allocated arrays are page-aligned) put every step's operands at the
    #: same address modulo 4 KB, and a step then runs up to 3.5x slower (an add of two rows
    #: into a third, 16k float32: 7.2 us, against 2.1 us with rows 128 bytes further apart)
    PAD = 32

    def __init__(self, program, chunk: int, dtype, widths):
        self.dtype = dtype
        # one block for the buffers and the staged inputs, so every row is PAD apart
        block = np.empty((program.buffers + sum(widths), chunk + self.PAD), dtype)
        self.buffers = block[:program.buffers, :chunk]
        self.staging, row = {}, program.buffers
        for name, width in zip(program.varying, widths):
            self.staging[name], row = block[row:row + width, :chunk], row + width
        self.masks = np.empty(chunk, bool)
        self.uniforms = np.zeros(max(program.uniforms, 1), dtype)
        self.plans: "OrderedDict[int, tuple]" = OrderedDict()

    def plan(self, program, n: int):
        plan = self.plans.get(n)
        if plan is None:
            plan = self.plans[n] = bind(program, n, self.buffers, self.staging, self.masks,
                                                 self.dtype, self.uniforms)
            if len(self.plans) > self.PLANS:
                self.plans.popitem(last=False)
        return plan


#: The most recently used workspaces: (id(program), chunk, dtype, widths, lane) ->
#: (program, workspace). A few, since each holds its program's buffers (buffers x chunk
#: floats); one per lane of a threaded run.
_workspaces: "OrderedDict[tuple, tuple]" = OrderedDict()
_WORKSPACES = 8


_pools: dict = {}


def pool(lanes: int) -> ThreadPoolExecutor:
    """A pool of ``lanes - 1`` threads (the calling thread is the first lane), kept."""
    pool = _pools.get(lanes)
    if pool is None:
        pool = _pools[lanes] = ThreadPoolExecutor(lanes - 1, thread_name_prefix="sm-program")
    return pool


def workspace(program, chunk: int, dtype, widths, lane: int = 0) -> Workspace:
    key = (id(program), chunk, dtype, widths, lane)
    cached = _workspaces.get(key)
    if cached is not None and cached[0] is program:  # the key's id is this program's
        _workspaces.move_to_end(key)
        return cached[1]
    space = Workspace(program, chunk, dtype, widths)
    _workspaces[key] = (program, space)
    if len(_workspaces) > _WORKSPACES:
        _workspaces.popitem(last=False)
    return space


def bind(program, n, buffers, staging, masks, dtype, uniforms):
    """(steps, outputs) of ``program`` for chunks of n points in these buffers: each step a
    (callable, arguments)."""
    views = [b[:n] for b in buffers]
    mask = masks[:n]

    def get(s):
        if isinstance(s, tuple):
            if s[0] == "u":  # a 0-d view, set per run: a ufunc takes it as fast as a
                # scalar (a (1,) view: 1.4x slower per multiply of 32k on numpy 2.3)
                return uniforms[s[1]:s[1] + 1].reshape(())
            return staging[s[1]][s[2], :n]
        if isinstance(s, float):
            return dtype.type(s)
        return views[s]

    steps = []
    for index, (op, args, target) in enumerate(program.steps):
        values = tuple(map(get, args))
        ufunc = np.sqrt if index in program.plain_sqrt else UFUNCS.get(op)
        if ufunc is not None and ufunc not in _KEYWORD_OUT:
            # out positional: half the call's overhead of out=
            steps.append((ufunc, (*values, views[target])))
        else:
            kernel = (divide_nonnegative if index in program.nonnegative_div
                      else power_nonnegative if index in program.nonnegative_pow
                      else KERNELS[op])
            steps.append((kernel, (views[target], mask, *values)))
    return steps, [get(s) for s in program.outputs]
