"""The numpy backend's compiled program: lowered components scheduled into a flat program
of scalar array operations, its run-time uniforms, and its run over chunks of points.

A model's parameters are traced (``traced.Trace``) while lowering (``lowering.Lowering``):
the program remembers how each folded constant was computed from them and which of their
values its shape depends on (its ``guards``: a coefficient is zero, an exponent is 32, a
condition is true). A new value that passes the guards runs the same program with its
constants recomputed (``Program.admits``): what lowering would have built for it, so a
parameter change compiles nothing and gives the colors a new compile would, bit for bit.

The program's operations are run over cache-sized chunks of points (``chunks``), each into
a reused buffer, so temporaries stay in cache instead of streaming through memory.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import chunks
from .lowering import (REWRITE_SETS, REWRITES, Lowering, Node, Uniform, Var, never_negative,
                       reachable)
from .operations import walk
from .traced import Known, Trace
from .uniforms import equal_to_first, generate

#: What lowering and tracing give, named here too (callers import them from here)
__all__ = ["Known", "Lowering", "Node", "Program", "REWRITES", "REWRITE_SETS", "Trace",
           "Uniform", "Var", "compile_shortest", "reachable"]


def compile_shortest(lower, rewrite_sets=REWRITE_SETS, trace: Trace | None = None
                     ) -> "Program":
    """The shortest Program among ``lower(rewrites)`` for each rewrite set (``lower`` returns
    the output components lowered with a fresh Lowering of those rewrites). trace: the
    Trace those lowerings share: the program keeps the guards of all of them, so a value
    that passes them would also have chosen the same rewrite set."""
    best = None
    for rewrites in rewrite_sets:
        program = Program.compile(lower(rewrites), trace)
        if best is None or len(program.steps) < len(best.steps):
            best = program
    if trace is not None:
        best.bind_guards(trace)
        best._known_slots = {}  # ids of the trace's Knowns: not to outlive them
    return best


@dataclass
class Program:
    """A straight-line program computing ``outputs`` from varying inputs.

    steps: (op, arg slots, result slot) in order; a slot is a buffer index, a float
    constant, or ('var', name, component).
    outputs: per output component, a slot or a float.
    """

    steps: list = field(default_factory=list)
    outputs: list = field(default_factory=list)
    buffers: int = 0
    varying: tuple = ()
    #: uniform values (slot ('u', index)): ``uniforms`` of them, the inputs among them as
    #: (index, name, component), the rest computed once per run from those and constants
    #: by ``uniform_steps``: (op, arg slots, index) in order
    uniforms: int = 0
    uniform_inputs: tuple = ()
    uniform_steps: list = field(default_factory=list)
    #: indices of 'sqrt' steps whose argument cannot be negative (a sum of squares, ...):
    #: they skip the clamp at 0, which changes no result (NaN stays NaN either way)
    plain_sqrt: frozenset = frozenset()
    #: indices of 'div' steps whose divisor cannot be negative: the cheaper zero test of
    #: kernels.divide_nonnegative (same results)
    nonnegative_div: frozenset = frozenset()
    #: indices of 'pow' steps whose base cannot be negative: no mask for a negative base
    #: (kernels.power_nonnegative, same results)
    nonnegative_pow: frozenset = frozenset()
    #: indices of the outputs that cannot be negative (``_never_negative``: a clamp at 0
    #: changes nothing there)
    never_negative: frozenset = frozenset()
    #: what the program's shape assumed of its traced constants (:class:`Trace`): (op,
    #: slot, slot or float, outcome) each; see ``admits``
    guards: tuple = ()
    traced_slots: tuple = ()
    traced_equal: tuple = ()
    #: ``_evaluator``'s two functions, made on first use
    _generated: tuple | None = field(default=None, repr=False, compare=False)

    @classmethod
    def compile(cls, components, trace: Trace | None = None) -> "Program":
        """The program of the output components. trace: the Trace their Knowns came from
        (each Known becomes a uniform, computed once per run as folding computed it; the
        guards are bound too)."""
        nodes = reachable(components)
        last_use: dict[int, int] = {}
        for index, node in enumerate(nodes):
            for a in node.args:
                if isinstance(a, Node):
                    last_use[id(a)] = index
        for c in components:
            if isinstance(c, Node):
                last_use[id(c)] = len(nodes)  # outputs live to the end
        slot_of: dict[int, object] = {}
        free: list[int] = []
        program = cls()
        program._known_slots = {}
        varying = set()

        def slot(value):
            if isinstance(value, float):
                return program._known_slot(value) if isinstance(value, Known) else value
            return slot_of[id(value)]

        for index, node in enumerate(nodes):
            if isinstance(node, Uniform):
                slot_of[id(node)] = ("u", program.uniforms)
                program.uniform_inputs += ((program.uniforms, *node.args),)
                program.uniforms += 1
                continue
            if isinstance(node, Var):
                slot_of[id(node)] = ("var", *node.args)
                varying.add(node.args[0])
                continue
            args = tuple(slot(a) for a in node.args)
            if node.fixed:  # the same at every point: once per run
                slot_of[id(node)] = ("u", program.uniforms)
                program.uniform_steps.append((node.op, args, program.uniforms))
                program.uniforms += 1
                continue
            for a in {id(a): a for a in node.args}.values():  # mul(x, x) frees x once
                if (isinstance(a, Node) and isinstance(slot_of[id(a)], int)
                        and last_use[id(a)] == index):
                    free.append(slot_of[id(a)])  # its buffer can hold this step's result
            if free:
                target = free.pop()
            else:
                target, program.buffers = program.buffers, program.buffers + 1
            slot_of[id(node)] = target
            if node.op == "sqrt" and never_negative(node.args[0]):
                program.plain_sqrt = program.plain_sqrt | {len(program.steps)}
            if node.op == "div" and never_negative(node.args[1]):
                program.nonnegative_div = program.nonnegative_div | {len(program.steps)}
            if node.op == "pow" and never_negative(node.args[0]):
                program.nonnegative_pow = program.nonnegative_pow | {len(program.steps)}
            program.steps.append((node.op, args, target))
        program.outputs = [slot(c) for c in components]
        program.never_negative = frozenset(i for i, c in enumerate(components)
                                           if never_negative(c))
        program.varying = tuple(sorted(varying))
        if trace is not None:
            program.bind_guards(trace)
        return program

    def _known_slot(self, known: Known) -> tuple:
        """A Known's uniform slot ('u', index): an input, or a step computed from those
        before it (its recipe's arguments first)."""
        slots = self._known_slots
        found = slots.get(id(known))
        if found is not None:
            return found
        for k in walk([known], _recipe_operands):  # (a long sum's recipe is deep)
            if id(k) in slots:
                continue
            recipe = k.recipe
            if recipe[0] == "input":
                self.uniform_inputs += ((self.uniforms, recipe[1], recipe[2]),)
            else:
                args = tuple(slots[id(a)] if isinstance(a, Known) else a for a in recipe[2])
                self.uniform_steps.append((recipe[1], args, self.uniforms))
            slots[id(k)] = ("u", self.uniforms)
            self.uniforms += 1
        return slots[id(known)]

    def bind_guards(self, trace: Trace) -> None:
        """Take every guard of ``trace`` (its Knowns computed by the uniform steps too), and
        which components of each traced colour or vector were equal: lowering shares the
        work of equal values (a grey's three components intern as one), and a comparison
        that finds two values unequal is never made, so no guard records it; a program
        compiled for unequal ones, given equal ones, would round differently from a fresh
        one (1 ulp, measured on a shadowed Lambert)."""
        slot = lambda v: self._known_slot(v) if isinstance(v, Known) else float(v)  # noqa: E731
        self._generated = None  # the guards and uniform steps change here
        self.guards = tuple((op, slot(a), slot(b), outcome)
                            for op, a, b, outcome in trace.guards.values())
        # within one input (a colour's components): equal values of different inputs
        # meet far more rarely, and a guard on them would compile again on every
        # coincidence of a dragged slider
        by_input: dict = {}
        for index, name, component in self.uniform_inputs:
            value = trace.values.get(name)
            if isinstance(value, (tuple, list)):
                by_input.setdefault(name, []).append((index, float(value[component])))
        slots = tuple(tuple(i for i, _ in found) for found in by_input.values() if len(found) > 1)
        self.traced_slots = slots
        self.traced_equal = tuple(equal_to_first([v for _, v in found])
                                  for found in by_input.values() if len(found) > 1)

    def admits(self, values) -> bool:
        """True when ``values`` (``uniform_values``) pass every guard and each traced
        colour's components are equal where they were: the program is then what lowering
        would build for them."""
        return self._evaluator()[1](values)

    def uniform_values(self, uniforms: dict | None, dtype=None):
        """The program's uniform values (float64) for ``uniforms``: name -> a float or a
        tuple of components; the computed ones as folding computes constants. With
        ``dtype``, an array of that dtype: each rounded once, a value beyond its range
        becoming inf quietly, as that dtype's arithmetic would make it (an intermediate
        uniform such as 1/|L + V| of a sun facing the viewer can be 1e45)."""
        values = self._evaluator()[0](uniforms)
        if dtype is not None:
            with np.errstate(all="ignore"):
                return np.array(values, dtype)
        return values

    def _evaluator(self):
        """(values(uniforms), admits(values)): ``uniform_values`` and ``admits`` as two
        straight-line Python functions, generated once per program (``uniforms.generate``):
        a lookup of a traced program then costs a few microseconds, not one interpreted
        step per uniform and guard."""
        found = self._generated
        if found is None:
            found = self._generated = generate(self)
        return found

    def run(self, inputs: dict[str, np.ndarray], count: int, dtype=np.float32,
            chunk: int = 16384, *, out: np.ndarray | None = None,
            on_chunk=None, rows: bool = False, uniforms: dict | None = None,
            threads: int = 1, values: list | None = None, staged: bool = False) -> np.ndarray:
        """Evaluate over ``count`` points. inputs: name -> (count, k) arrays of ``dtype``,
        or with ``rows`` (k, count): one contiguous row per component.

        Returns (count, len(outputs)) of ``dtype``, or fills ``out`` (count, m): its m
        columns take the first m outputs. With ``on_chunk(start, stop, values)`` the caller
        takes each chunk's output values (arrays or floats, still in cache) and stores them
        itself; nothing is written to ``out``. Non-finite values are left as they are: the
        caller decides what a bad point becomes. staged: ``on_chunk`` also takes the
        chunk's staged inputs, ``on_chunk(start, stop, values, staging)``: name -> (k,
        chunk) rows of the program's varying inputs (``varying``), whose first stop - start
        columns are this chunk's points, contiguous and still in cache.

        Each chunk's inputs are first copied into contiguous per-component rows (one
        strided copy, then every use is a contiguous read), and the chunk's operations are
        bound to their buffers once per program, chunk size and dtype (kept across calls,
        see ``chunks.workspace``), so a chunk costs one ufunc call per step (about 0.9 us of
        Python and numpy each, with the output buffer passed positionally). Not re-entrant: the
        buffers are shared by every call of the same program.

        uniforms: the values of the program's :class:`Uniform` inputs (``uniform_values``),
        rounded once to ``dtype`` into the workspace, where the bound steps read them.
        values: ``uniform_values(uniforms)`` when the caller has it already (it checked
        the guards with it).

        threads: up to this many threads each run a contiguous share of the chunks, in a
        workspace of its own (numpy lets go of the GIL inside each operation); the results
        are the same bit for bit. ``on_chunk`` is then called from those threads, each time
        for its own rows.
        """
        dtype = np.dtype(dtype)
        if out is None and on_chunk is None:
            out = np.empty((count, len(self.outputs)), dtype)
        if count == 0:
            return out
        chunk = max(1, min(int(chunk), count))
        widths = tuple(np.shape(inputs[name])[0 if rows else 1] for name in self.varying)
        starts = range(0, count, chunk)
        lanes = max(1, min(int(threads), len(starts)))
        spaces = [chunks.workspace(self, chunk, dtype, widths, lane) for lane in range(lanes)]
        run = chunks.Run(self, inputs, count, chunk, rows, out, on_chunk, staged)
        # numpy's error state is per thread: this one's once for the uniforms' rounding
        # (a value beyond dtype's range becomes inf quietly) and its own chunks
        with np.errstate(all="ignore"):
            if self.uniforms:
                values = np.array(self.uniform_values(uniforms) if values is None else values,
                                  dtype)
                for space in spaces:
                    space.uniforms[:] = values
                run.uniform_outputs = [(column, float(spaces[0].uniforms[s[1]]))
                                       for column, s in enumerate(self.outputs)
                                       if isinstance(s, tuple) and s[0] == "u"]
            if lanes == 1:
                run.chunks(spaces[0], starts)
                return out
            # contiguous runs of chunks per lane; the calling thread takes the first
            parts = [starts[len(starts) * k // lanes:len(starts) * (k + 1) // lanes]
                     for k in range(lanes)]
            pending = [chunks.pool(lanes).submit(run.quiet_chunks, space, part)
                       for space, part in zip(spaces[1:], parts[1:])]
            try:
                run.chunks(spaces[0], parts[0])
            finally:
                for future in pending:
                    future.result()
        return out


def _recipe_operands(known: Known) -> tuple:
    """The Knowns a Known was computed from."""
    recipe = known.recipe
    return () if recipe[0] == "input" else tuple(a for a in recipe[2] if isinstance(a, Known))
