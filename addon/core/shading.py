"""The software pass: evaluate a model at points, per face (flat) or per vertex (Gouraud).

Shapes and dtypes (n points, v vertices, c corners, f faces; float is float32 by default,
float64 on request through ``dtype``):
    positions (n|v, 3) float, normals (n|v, 3) float, corner_normals (c, 3) float,
    corner_verts (c,) int, face_offsets (f + 1,) int  ->  ShadeResult.colors (n|v|c|f, 3)

The model and its parameters come bound as a :class:`~.looks.Look` (validated once, where
it is made); the public entry points also take a model and a ``params`` dict and bind them
there. Every model's formula is specialised for the look, lights and view
(``expressions``; constants folded, zero terms dropped), compiled into a
:class:`~.program.Program` and run over all points in chunks. A program is kept per *structure* (model, lights' kinds, the view's
kind, the placement's exact zeros) with the parameters and the lights' settings traced
(``program.Trace``): a new value that keeps the program's shape (the same zero coefficients, the same
integer exponent, the same branches) runs it again with its constants recomputed, and
compiles nothing. Output colors are linear radiance, always finite and >= 0: a point
with a non-finite position or normal, a zero normal, or a non-finite result is black and
counted in ``ShadeResult.bad``.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from . import geometry, ir, lighting
from .lighting import Light, View
from .looks import Look, bind
from .numerics import DEFAULT_CHUNK
from .expressions import (VARYING, colour_bands, frame_invariant, light_settings,
                          light_term_expression, placement, placement_input,
                          radiance_expression, shared_bindings, substitute, visibility_input)
from .program import Lowering, Program, Trace, compile_shortest

#: The expressions' names, named here too (shading's callers import them from here)
__all__ = ["ShadeResult", "VARYING", "compile_program", "evaluate_expressions",
           "frame_invariant", "inside_cone", "light_settings", "light_term_expression",
           "light_term_nonzero", "placement", "placement_input", "radiance_expression",
           "radiance_vanishes_without_light", "shade_corners", "shade_flat", "shade_gouraud",
           "shade_points", "spot_groups", "substitute", "visibility_input"]

#: Structures kept (model, lights, the view's kind, the normals' options, ...), the least
#: recently used evicted first: a scene has a few (the pass's, each spot group's, the
#: shadows' per-light terms); 64 is what the cache held before structures, of programs of
#: at most a few thousand steps each.
_PROGRAM_CACHE_SIZE = 64
#: Programs kept per structure, one per shape its parameters' values gave (a zero
#: coefficient or not, an integer exponent, a branch): a slider dragged through a few
#: shapes finds each again; a fifth evicts the least recently used.
_VARIANTS = 4


@dataclass
class ShadeResult:
    """colors: (n, 3) linear radiance. bad: how many points were made black (see module doc).
    lights_used / lights_skipped: names of lights that took part or could not contribute.
    operations: array operations per point in the compiled program (what folding left).
    bad_rows: (bad,) int64, the rows that were made black (in order within each group).
    groups: ((m,) int64 rows, or None for all, operations) per program that shaded points.
    outside: {index into lights: (n,) bool} the points outside each spot's cone, left out
    of its light (``shade_points(cull_spots=True)``; else empty).
    timings: seconds of 'compile' (finding or compiling the program and its uniform
    values), 'formula' (the program's steps and staging) and 'store' (clamp, the bad-point
    checks, the write into the output buffer), summed over groups.
    """

    colors: np.ndarray
    bad: int = 0
    lights_used: list = field(default_factory=list)
    lights_skipped: list = field(default_factory=list)
    operations: int = 0
    bad_rows: np.ndarray = field(default_factory=lambda: np.empty(0, np.int64))
    groups: list = field(default_factory=list)
    outside: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)


#: structure key -> [(the Model its programs were made for, a program), ...] (its variants,
#: most recently used last); see _PROGRAM_CACHE_SIZE and _VARIANTS
_programs: "OrderedDict[tuple, list]" = OrderedDict()


def compile_program(look: Look, lights, view: View) -> Program:
    """The specialised program for this look, lights and view (cached)."""
    return _cached_program(look, tuple(lights), view, with_normal_length=False)


def _cached_program(look: Look, lights, view, **options) -> Program:
    """The program of ``_program`` (tests and benchmarks count its steps)."""
    return _program(look, lights, view, **options)[0]


def _program(look: Look, lights, view, *, with_normal_length, unit_normals=False,
             shadowed=(), term_of=None, uniforms=None) -> tuple:
    """(program, its uniform values): compile_program, optionally with one more output:
    the normal's squared length (already computed by normalize, so it costs no
    operation), which is how shade_points finds zero normals that are not unit length
    without another pass over the points. shadowed: see radiance_expression. term_of: a light index: the program of
    that light's term alone. view None: the view direction is the varying
    ``view_vector``. uniforms: ``placement`` of these lights (or of ``lights[term_of]``)
    and view, when the caller has it already.

    The look's parameters are traced (``program.Trace``): a program compiled for other
    values of this structure is reused when the new values pass its guards, its
    constants computed from them (the values returned, for ``Program.run``)."""
    shadowed = tuple(sorted(shadowed))
    if uniforms is None:
        uniforms = placement(lights if term_of is None else lights[term_of:term_of + 1], view)
    # placed at run time, but for the exact zeros of each value (an axis-aligned sun, spot
    # or orthographic view), which fold as constants
    zeros = {name: tuple(0.0 if c == 0 else None for c in value)
             for name, value in uniforms.items()}
    model = look.model
    bands = colour_bands(look)
    key = (model.id, model.path, model.radiance, model.ambient,
           tuple(light.kind for light in lights), None if view is None else view.orthographic,
           with_normal_length, unit_normals, shadowed, term_of, tuple(zeros.values()),
           tuple(bands.items()))
    parameters = {n: v for n, v in look.bindings().items() if n not in bands}
    parameters.update(light_settings(lights if term_of is None
                                     else lights[term_of:term_of + 1]))
    inputs = {**uniforms, **parameters}
    variants = _programs.get(key)
    if variants is not None:
        _programs.move_to_end(key)
        for index in range(len(variants) - 1, -1, -1):
            made_for, program = variants[index]
            if made_for is not model:  # a reloaded model of the same id and formula
                continue
            values = program.uniform_values(inputs)
            if program.admits(values):
                variants.append(variants.pop(index))
                return program, values
    if term_of is None:
        expression = radiance_expression(look, lights, view, shadowed, placed=False, traced=True)
    else:
        expression = light_term_expression(look, lights[term_of], view, 0, placed=False,
                                           traced=True)
    varying = {**VARYING, **{visibility_input(i): 1 for i in shadowed},
               **({"view_vector": 3} if view is None else {})}
    trace = Trace(parameters)

    def lower(rewrites):
        lowering = Lowering(varying=varying, unit=("normal",) if unit_normals else (),
                            rewrites=rewrites, uniform=zeros, trace=trace)
        components = list(lowering.lower(expression))
        if with_normal_length:
            normal = ir.inp("normal", ir.VECTOR)
            components += lowering.lower(ir.make("dot", normal, normal))
        return components

    program = compile_shortest(lower, trace=trace)
    if variants is None:
        variants = _programs[key] = []
        if len(_programs) > _PROGRAM_CACHE_SIZE:
            _programs.popitem(last=False)
    variants.append((model, program))
    if len(variants) > _VARIANTS:
        del variants[0]
    return program, program.uniform_values(inputs)


def _as_points(name: str, array, dtype, rows: bool = False) -> np.ndarray:
    """(n, 3) points of ``dtype``, or with ``rows`` (3, n): one contiguous row per component."""
    array = np.ascontiguousarray(array, dtype=dtype)
    if array.ndim != 2 or array.shape[1 - rows] != 3:
        raise ValueError(f"{name} must be {'(3, n)' if rows else '(n, 3)'}; got {array.shape}")
    return array


def _finite(array) -> bool:
    """True only if every element is finite: its maximum and minimum are (a NaN is
    either, as numpy's maximum and minimum pass it on). Two min/max reductions are 3x
    faster than the one sum that would tell the same (4 against 12.6 us for 3 x 32k)."""
    return bool(np.maximum.reduce(array, axis=None) < np.inf
                and np.minimum.reduce(array, axis=None) > -np.inf)


def _finite_nonnegative(array) -> bool:
    """``_finite`` for values that are >= 0 or NaN (a clamped colour, a squared length):
    the maximum alone."""
    return bool(np.maximum.reduce(array, axis=None) < np.inf)


def _no_zero_normal(rows) -> bool:
    """True when no normal of ``rows`` ((3, n): x, y, z) is zero in all three components:
    at once when no component is zero at all (8 us for 32k points), else by the three
    rows' or (8 us more; a mesh's normals often have exact zero components)."""
    return bool(rows.all()) or bool(np.any(rows != 0, axis=0).all())


class _Store:
    """``shade_points``' store, per chunk while its values are in cache: clamp the colours
    at 0 (but for the outputs that cannot be negative), write them into ``colors`` column
    by column, and make bad points black (``bad_rows``). The checks read each value once,
    by min/max reductions: a chunk whose colours, positions and squared normal lengths are
    all finite and whose normals are non-zero (nearly every one) is done; another takes
    the exact per-point test."""

    def __init__(self, colors, positions, normals, rows: bool, never_negative):
        self.colors, self.positions, self.normals, self.rows = colors, positions, normals, rows
        self.never_negative = never_negative
        self.bad_rows: list = []
        self.seconds = 0.0  # with threads: summed over them (for a profile only)

    def __call__(self, start, stop, values, staging):
        begun = time.perf_counter()
        self._store(start, stop, values, staging)
        self.seconds += time.perf_counter() - begun

    def _store(self, start, stop, values, staging):
        rgb = values[:3]
        finite, seen = True, set()
        for column, v in enumerate(rgb):
            if not isinstance(v, np.ndarray):
                finite = finite and math.isfinite(v)
            elif id(v) not in seen:  # a grey's three columns are one buffer
                seen.add(id(v))
                if column not in self.never_negative:  # NaN stays NaN, caught below
                    np.maximum(v, 0, out=v)
                finite = finite and _finite_nonnegative(v)
        chunk_colors = self.colors[start:stop]
        for column, v in enumerate(rgb):  # column by column: 6x faster than a broadcast
            chunk_colors[:, column] = v if isinstance(v, np.ndarray) else max(v, 0.0)
        # n.n, when the program gives it: finite and non-zero for every good normal
        length2 = values[3] if len(values) > 3 else None
        p, n = ((self.positions[:, start:stop].T, self.normals[:, start:stop].T) if self.rows
                else (self.positions[start:stop], self.normals[start:stop]))
        # the checks read the program's staged rows where it has them (contiguous, in
        # cache); a model that reads no P or no normal has none of them
        count = stop - start
        p_rows = staging["P"][:, :count] if "P" in staging else p
        if isinstance(length2, np.ndarray):  # >= 0 or NaN: its minimum > 0 has no zero
            normals_good = (bool(np.minimum.reduce(length2) > 0)
                            and _finite_nonnegative(length2))
        elif length2 is None and "normal" in staging:  # unit normals: from their rows
            n_rows = staging["normal"][:, :count]
            normals_good = _finite(n_rows) and _no_zero_normal(n_rows)
        elif length2 is None:
            normals_good = _finite(n) and bool(np.any(n != 0, axis=1).all())
        else:
            normals_good = _finite(n)
        if not (finite and normals_good and _finite(p_rows)):
            good = (np.isfinite(p).all(axis=1) & np.isfinite(n).all(axis=1)
                    & np.any(n != 0, axis=1) & np.isfinite(chunk_colors).all(axis=1))
            chunk_colors[~good] = 0
            self.bad_rows.append(np.flatnonzero(~good) + start)


def _varying_inputs(positions, normals, view, view_directions, dtype, rows=False):
    """(inputs, view): the program's varying arrays; view None when it varies per point."""
    inputs = {"P": _as_points("positions", positions, dtype, rows),
              "normal": _as_points("normals", normals, dtype, rows)}
    if view_directions is not None:
        inputs["view_vector"] = _as_points("view_directions", view_directions, dtype, rows)
        if inputs["view_vector"].shape != inputs["P"].shape:
            raise ValueError(f"view directions {inputs['view_vector'].shape} for points "
                             f"{inputs['P'].shape}")
        view = None
    return inputs, view


def light_term_nonzero(look, positions, normals, light: Light, view: View = View(),
                       params: dict | None = None, *, dtype=np.float32,
                       chunk: int = DEFAULT_CHUNK, unit_normals: bool = False,
                       view_directions=None) -> np.ndarray:
    """(n,) bool: the points ((n, 3) arrays) where ``light``'s term is not exactly 0 (or
    not finite). Only these points need a shadow ray: where the term is 0 (a surface facing
    away from the light, outside a spot's cone) a visibility factor changes nothing.
    look: a Look, or a model with its ``params`` (as for ``shade_points``)."""
    look = bind(look, params)
    inputs, view = _varying_inputs(positions, normals, view, view_directions, dtype)
    count = len(inputs["P"])
    program, values = _program(look, (light,), view, with_normal_length=False,
                               unit_normals=unit_normals, term_of=0)
    needed = np.empty(count, bool)

    def store(start, stop, values):
        part = needed[start:stop]
        part[...] = False
        for v in values:
            part |= (v != 0) if isinstance(v, np.ndarray) else bool(v != 0)

    program.run(inputs, count, dtype, chunk, on_chunk=store, values=values)
    return needed


def shade_points(look, positions, normals, lights=(), view: View = View(),
                 params: dict | None = None, *, dtype=np.float32,
                 chunk: int = DEFAULT_CHUNK, out: np.ndarray | None = None,
                 unit_normals: bool = False, rows: bool = False,
                 visibility: dict | None = None, view_directions=None,
                 cull_spots: bool = False, threads: int = 1) -> ShadeResult:
    """Shade n points with their normals: (n, 3), (n, 3) -> colors (n, 3) of ``dtype``.

    look: a :class:`~.looks.Look`, or a model with its ``params`` ({name: value}, the rest
    defaults; validated here: ValueError). With a look, ``params`` stays None.

    rows: positions and normals are given as (3, n) instead, one contiguous row per
    component (how the Blender pass assembles a batch of objects: it costs no more than
    the (n, 3) copy it replaces, and the program reads contiguous rows).

    unit_normals: the normals are unit length already (Blender's, untransformed or rotated),
    so the formulas' normalize(N) is skipped. A zero normal is still black and counted.

    out: optionally an (n, k >= 3) array of ``dtype`` to write the colors into (columns 0-2;
    e.g. an RGBA buffer for Blender); ``colors`` is then a view of it.

    visibility: {index into ``lights``: (n,) array, 0 where the light is blocked, 1 where
    it is not} (``core.shadows.visibility``): that light's term is multiplied by it, point
    by point. Lights not in it, and ``None``, are the classic formula, bit for bit.

    view_directions: optionally (n, 3) (rows: (3, n)) unit vectors from each point towards
    its viewer, instead of ``view`` (the hits of traced rays are each seen from the ray).

    cull_spots: each spot light is left out at the points outside its cone, where its term
    is exactly 0 (``spot_groups``): the points are shaded in groups, each with only the
    lights that can reach it (fewer operations); ``outside`` and ``groups`` of the result
    say where. Not with view_directions.

    threads: run the program's chunks on up to this many threads (``Program.run``); the
    colors are the same bit for bit.
    """
    look = bind(look, params)
    if cull_spots and view_directions is None:
        groups, outside = spot_groups(look, positions, lights, rows=rows)
        if groups is not None:
            return _shade_groups(look, positions, normals, lights, view, groups, outside,
                                 dtype=dtype, chunk=chunk, out=out, unit_normals=unit_normals,
                                 rows=rows, visibility=visibility, threads=threads)
    inputs, view = _varying_inputs(positions, normals, view, view_directions, dtype, rows)
    positions, normals = inputs["P"], inputs["normal"]
    count = positions.shape[1] if rows else len(positions)
    if normals.shape != positions.shape:
        raise ValueError(f"{count} positions but {normals.shape[rows]} normals")
    used = [light for light in lights if light.contributes]
    skipped = [light.name for light in lights if not light.contributes]
    shadowed = []
    for index, values in (visibility or {}).items():
        if not lights[index].contributes:
            continue
        values = np.asarray(values, dtype).reshape((1, -1) if rows else (-1, 1))
        if values.size != count:
            raise ValueError(f"visibility of light {index} has {values.size} values for "
                             f"{count} points")
        new_index = sum(1 for light in lights[:index] if light.contributes)
        shadowed.append(new_index)
        inputs[visibility_input(new_index)] = values
    started = time.perf_counter()
    # normals not unit: normalize computes n.n, its output costs no operation; unit ones
    # are checked by the store from their staged rows instead of 5 operations a point
    program, values = _program(look, tuple(used), view, with_normal_length=not unit_normals,
                               unit_normals=unit_normals, shadowed=shadowed)
    compiled = time.perf_counter()
    if out is None:
        colors = np.empty((count, 3), dtype)
    else:
        if out.ndim != 2 or out.shape[0] != count or out.shape[1] < 3 \
                or out.dtype != np.dtype(dtype):
            raise ValueError(f"out must be ({count}, >= 3) {np.dtype(dtype)}; got "
                             f"{out.shape} {out.dtype}")
        colors = out[:, :3]
    store = _Store(colors, positions, normals, rows, program.never_negative)
    program.run(inputs, count, dtype, chunk, on_chunk=store, rows=rows, values=values,
                threads=threads, staged=True)
    finished = time.perf_counter()
    bad = np.concatenate(store.bad_rows) if store.bad_rows else np.empty(0, np.int64)
    operations = len(program.steps)
    timings = {"compile": compiled - started,
               "formula": max(finished - compiled - store.seconds, 0.0), "store": store.seconds}
    return ShadeResult(colors, len(bad), [light.name for light in used], skipped,
                       operations, bad, groups=[(None, operations)], timings=timings)


# -- spot lights, point by point -------------------------------------------------------

#: Up to this many spots are culled point by point (2^k groups at most).
MAX_CULLED_SPOTS = 16

#: model key -> [(model, guards, bool), ...]: as _programs, at most _PROGRAM_CACHE_SIZE
#: models and _VARIANTS shapes each (it was keyed by look, one entry per value, unbounded)
_vanishes_without_light: "OrderedDict[tuple, list]" = OrderedDict()


def radiance_vanishes_without_light(look: Look) -> bool:
    """True when a light of zero color contributes exactly zero (it does for every bundled
    model: radiance is a multiple of E), so a light can be left out where it gives no
    light. Checked by folding, the parameters traced: once per model and shape of its
    parameters (``program.Trace``), not per value."""
    model = look.model
    bands = colour_bands(look)
    key = (model.id, model.path, model.radiance, model.ambient, tuple(bands.items()))
    parameters = {n: v for n, v in look.bindings().items() if n not in bands}
    variants = _vanishes_without_light.get(key)
    if variants is not None:
        _vanishes_without_light.move_to_end(key)
        for made_for, check, found in variants:
            if made_for is model and check.admits(check.uniform_values(parameters)):
                return found
    probe = Light("POINT", 1.0, position=(0.0, 0.0, 1.0))
    values = {**lighting.view_bindings(View()), **lighting.light_bindings(probe),
              "light_color": (0.0, 0.0, 0.0)}
    trace = Trace(parameters)
    components = Lowering(varying=VARYING, trace=trace).lower(
        substitute(model.radiance, values))
    found = all(isinstance(c, float) and c == 0.0 for c in components)
    # a program of no steps that holds the guards: what the answer assumed of the values
    check = Program()
    check._known_slots = {}
    check.bind_guards(trace)
    if variants is None:
        variants = _vanishes_without_light[key] = []
        if len(_vanishes_without_light) > _PROGRAM_CACHE_SIZE:
            _vanishes_without_light.popitem(last=False)
    variants.append((model, check, found))
    if len(variants) > _VARIANTS:
        del variants[0]
    return found


def inside_cone(positions, light: Light) -> np.ndarray:
    """(n,) bool: the (n, 3) float32 points strictly inside the spot's cone (outside it,
    Blender's spot and the core's prelude give exactly zero)."""
    axis = np.asarray(light.direction, np.float64)
    axis = (axis / np.linalg.norm(axis)).astype(np.float32)
    d = positions - np.asarray(light.position, np.float32)
    along = d @ axis
    cos_half = math.cos(min(max(light.spot_size, 0.0), math.pi) / 2.0)
    squared = np.einsum("ij,ij->i", d, d)
    inside = along > 0
    inside &= along * along > np.float32(cos_half * cos_half) * squared
    return inside


def spot_groups(look: Look, positions, lights, *, rows: bool = False):
    """Which lights can reach which points: (groups, outside), groups a list of ((m,)
    int64 rows or None for every point, [indices into lights]) that covers every point
    once, outside {spot index: (n,) bool}; (None, {}) when nothing is culled (no spot,
    more than MAX_CULLED_SPOTS, or a model whose radiance does not vanish without light).
    positions: (n, 3) float32, or (3, n) with ``rows``."""
    spots = [i for i, light in enumerate(lights) if light.kind == "SPOT"]
    if not spots or len(spots) > MAX_CULLED_SPOTS or not radiance_vanishes_without_light(look):
        return None, {}
    points = np.asarray(positions, np.float32)
    points = points.T if rows else points
    code = np.zeros(len(points), np.uint32)
    outside = {}
    for bit, index in enumerate(spots):
        inside = inside_cone(points, lights[index])
        outside[index] = ~inside
        code |= inside.astype(np.uint32) << np.uint32(bit)
    values = np.unique(code)
    groups = []
    for value in values:
        subset = [i for i in range(len(lights))
                  if i not in spots or value >> spots.index(i) & 1]
        groups.append((None if len(values) == 1 else np.flatnonzero(code == value), subset))
    return groups, outside


def _shade_groups(look, positions, normals, lights, view, groups, outside, *, dtype, chunk,
                  out, unit_normals, rows, visibility, threads=1) -> ShadeResult:
    """shade_points group by group (``spot_groups``), into one (n, 3) result."""
    positions, normals, visibility = np.asarray(positions), np.asarray(normals), visibility or {}
    options = {"dtype": dtype, "chunk": chunk, "unit_normals": unit_normals, "rows": rows,
               "threads": threads}
    count = np.shape(positions)[1 if rows else 0]
    colors = None
    bad_rows, ran, timings = [], [], {}
    for points, subset in groups:
        chosen = [lights[i] for i in subset]
        if points is None:
            seen = {new: visibility[i] for new, i in enumerate(subset) if i in visibility}
            result = shade_points(look, positions, normals, chosen, view, out=out,
                                  visibility=seen, **options)
            colors, bad = result.colors, result.bad_rows
        else:
            seen = {new: np.asarray(visibility[i])[points] for new, i in enumerate(subset)
                    if i in visibility}
            taken = ((positions[:, points], normals[:, points]) if rows
                     else (positions[points], normals[points]))
            result = shade_points(look, *taken, chosen, view, visibility=seen, **options)
            if colors is None:
                colors = out[:, :3] if out is not None else np.empty((count, 3), dtype)
            colors[points] = result.colors
            bad = points[result.bad_rows]
        bad_rows.append(bad)
        ran.append((points, result.operations))
        for step, seconds in result.timings.items():
            timings[step] = timings.get(step, 0.0) + seconds
    bad = np.concatenate(bad_rows) if bad_rows else np.empty(0, np.int64)
    used = [light for light in lights if light.contributes]
    return ShadeResult(colors, len(bad), [light.name for light in used],
                       [light.name for light in lights if not light.contributes],
                       max(ops for _, ops in ran), bad, groups=ran, outside=outside,
                       timings=timings)


def shade_gouraud(look, positions, vertex_normals, lights=(), view: View = View(),
                  params: dict | None = None, **options) -> ShadeResult:
    """Gouraud: one color per vertex, (v, 3), from the vertex normals."""
    return shade_points(bind(look, params), positions, vertex_normals, lights, view,
                        **options)


def shade_corners(look, positions, corner_verts, corner_normals, lights=(),
                  view: View = View(), params: dict | None = None, **options) -> ShadeResult:
    """Gouraud for meshes with split normals: one color per face corner, (c, 3).

    Each corner is shaded at its vertex's position with its own normal, so a sharp edge
    keeps two colors along it.
    """
    positions = np.asarray(positions)
    corner_positions = positions[np.asarray(corner_verts, dtype=np.int64)]
    return shade_points(bind(look, params), corner_positions, corner_normals, lights, view,
                        **options)


def shade_flat(look, positions, corner_verts, face_offsets, lights=(),
               view: View = View(), params: dict | None = None, *, dtype=np.float32,
               **options) -> ShadeResult:
    """Flat: one color per face, (f, 3), from its Newell normal at its vertex centroid."""
    look = bind(look, params)
    normals, _ = geometry.face_normals(positions, corner_verts, face_offsets, dtype)
    centroids = geometry.face_centroids(positions, corner_verts, face_offsets, dtype)
    return shade_points(look, centroids, normals, lights, view, dtype=dtype, **options)


#: (look, expressions) -> (the Model, (program, widths)): the traced rays' weights, most
#: recently used last, at most _PROGRAM_CACHE_SIZE
_expression_programs: "OrderedDict[tuple, tuple]" = OrderedDict()


def evaluate_expressions(look, exprs, positions, normals, view_directions,
                         params: dict | None = None, *, dtype=np.float32) -> list:
    """Model expressions without lights (e.g. the weights of ``[formula.traced]``) at n
    points seen along ``view_directions``: one (n, 1 or 3) array of ``dtype`` each.
    look: a Look, or a model with its ``params``."""
    look = bind(look, params)
    inputs, _ = _varying_inputs(positions, normals, None, view_directions, dtype)
    key = (look, tuple(exprs))
    cached = _expression_programs.get(key)
    if cached is not None:
        _expression_programs.move_to_end(key)
    if cached is None or cached[0] is not look.model:
        shared = shared_bindings(look, None)
        lowering = Lowering(varying={**VARYING, "view_vector": 3})
        components, widths = [], []
        for expr in exprs:
            lowered = lowering.lower(substitute(expr, shared))
            components += lowered
            widths.append(len(lowered))
        cached = _expression_programs[key] = (look.model, (Program.compile(components), widths))
        if len(_expression_programs) > _PROGRAM_CACHE_SIZE:
            _expression_programs.popitem(last=False)
    program, widths = cached[1]
    out = program.run(inputs, len(inputs["P"]), dtype)
    split = np.cumsum([0, *widths])
    return [out[:, a:b] for a, b in zip(split[:-1], split[1:])]
