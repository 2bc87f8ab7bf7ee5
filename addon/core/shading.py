"""The software pass: evaluate a model at points, per face (flat) or per vertex (Gouraud).

Shapes and dtypes (n points, v vertices, c corners, f faces; float is float32 by default,
float64 on request through ``dtype``):
    positions (n|v, 3) float, normals (n|v, 3) float, corner_normals (c, 3) float,
    corner_verts (c,) int, face_offsets (f + 1,) int  ->  ShadeResult.colors (n|v|c|f, 3)

Every model's formula is specialised for the given parameters, lights and view (constants
folded, zero terms dropped), compiled once into a :class:`~.program.Program` and run over
all points in chunks. Output colors are linear radiance, always finite and >= 0: a point
with a non-finite position or normal, a zero normal, or a non-finite result is black and
counted in ``ShadeResult.bad``.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from . import geometry, ir, lighting
from .lighting import Light, View
from .models import Model
from .numerics import DEFAULT_CHUNK
from .program import Lowering, Program, compile_shortest

VARYING = {"P": 3, "normal": 3}
_PROGRAM_CACHE_SIZE = 64


@dataclass
class ShadeResult:
    """colors: (n, 3) linear radiance. bad: how many points were made black (see module doc).
    lights_used / lights_skipped: names of lights that took part or could not contribute.
    operations: array operations per point in the compiled program (what folding left).
    bad_rows: (bad,) int64, the rows that were made black, in order.
    """

    colors: np.ndarray
    bad: int = 0
    lights_used: list = field(default_factory=list)
    lights_skipped: list = field(default_factory=list)
    operations: int = 0
    bad_rows: np.ndarray = field(default_factory=lambda: np.empty(0, np.int64))


def substitute(expr: ir.Expr, values: dict) -> ir.Expr:
    """``expr`` with the named inputs replaced by constants (folding what becomes constant)."""
    types = ir.inputs_of([expr])
    constants = {name: ir.const(value, types[name]) for name, value in values.items()
                 if name in types}
    return ir.replace_inputs([expr], constants)[0]


def radiance_expression(model: Model, resolved: dict, lights, view: View) -> ir.Expr:
    """The whole shading of one point as one color expression: ambient + sum over lights."""
    shared = {**model.bindings(resolved), **lighting.view_bindings(view)}
    total = substitute(model.ambient, shared)
    for light in lights:
        values = {**shared, **lighting.light_bindings(light)}
        total = ir.make("add", total, substitute(model.radiance, values))
    return total


_programs: "OrderedDict[tuple, tuple[Model, Program]]" = OrderedDict()


def _frozen(value):
    if isinstance(value, dict):
        return tuple(sorted((k, _frozen(v)) for k, v in value.items()))
    if isinstance(value, (list, tuple)):
        return tuple(_frozen(v) for v in value)
    return value


def compile_program(model: Model, resolved: dict, lights, view: View) -> Program:
    """The specialised program for these parameters, lights and view (cached)."""
    return _cached_program(model, resolved, tuple(lights), view, with_normal_length=False)


def _cached_program(model, resolved, lights, view, *, with_normal_length,
                    unit_normals=False) -> Program:
    """compile_program, optionally with one more output: the normal's squared length
    (already computed by normalize, so it costs no operation), which is how shade_points
    finds zero normals without another pass over the points."""
    key = (model.id, model.path, _frozen(resolved), lights, view, with_normal_length,
           unit_normals)
    cached = _programs.get(key)
    if cached is not None and cached[0] is model:  # not a reloaded model of the same id
        _programs.move_to_end(key)
        return cached[1]
    expression = radiance_expression(model, resolved, lights, view)

    def lower(rewrites):
        lowering = Lowering(varying=VARYING, unit=("normal",) if unit_normals else (),
                            rewrites=rewrites)
        components = list(lowering.lower(expression))
        if with_normal_length:
            normal = ir.inp("normal", ir.VECTOR)
            components += lowering.lower(ir.make("dot", normal, normal))
        return components

    program = compile_shortest(lower)
    _programs[key] = (model, program)
    if len(_programs) > _PROGRAM_CACHE_SIZE:
        _programs.popitem(last=False)
    return program


def _as_points(name: str, array, dtype, rows: bool = False) -> np.ndarray:
    """(n, 3) points of ``dtype``, or with ``rows`` (3, n): one contiguous row per component."""
    array = np.ascontiguousarray(array, dtype=dtype)
    if array.ndim != 2 or array.shape[1 - rows] != 3:
        raise ValueError(f"{name} must be {'(3, n)' if rows else '(n, 3)'}; got {array.shape}")
    return array


def _all_finite(array) -> bool:
    """True only if every element is finite: a finite sum cannot hold a NaN or an inf
    (an overflowing sum of finite values just sends the caller to the exact check)."""
    return bool(np.isfinite(np.add.reduce(array, axis=None)))


def shade_points(model: Model, positions, normals, lights=(), view: View = View(),
                 params: dict | None = None, *, dtype=np.float32,
                 chunk: int = DEFAULT_CHUNK, out: np.ndarray | None = None,
                 unit_normals: bool = False, rows: bool = False) -> ShadeResult:
    """Shade n points with their normals: (n, 3), (n, 3) -> colors (n, 3) of ``dtype``.

    rows: positions and normals are given as (3, n) instead, one contiguous row per
    component (how the Blender pass assembles a batch of objects: it costs no more than
    the (n, 3) copy it replaces, and the program reads contiguous rows).

    unit_normals: the normals are unit length already (Blender's, untransformed or rotated),
    so the formulas' normalize(N) is skipped. A zero normal is still black and counted.

    out: optionally an (n, k >= 3) array of ``dtype`` to write the colors into (columns 0-2;
    e.g. an RGBA buffer for Blender); ``colors`` is then a view of it.
    """
    positions = _as_points("positions", positions, dtype, rows)
    normals = _as_points("normals", normals, dtype, rows)
    count = positions.shape[1] if rows else len(positions)
    if normals.shape != positions.shape:
        raise ValueError(f"{count} positions but {normals.shape[rows]} normals")
    resolved = model.resolve(params)
    used = [light for light in lights if light.contributes]
    skipped = [light.name for light in lights if not light.contributes]
    program = _cached_program(model, resolved, tuple(used), view, with_normal_length=True,
                              unit_normals=unit_normals)
    if out is None:
        colors = np.empty((count, 3), dtype)
    else:
        if out.ndim != 2 or out.shape[0] != count or out.shape[1] < 3 \
                or out.dtype != np.dtype(dtype):
            raise ValueError(f"out must be ({count}, >= 3) {np.dtype(dtype)}; got "
                             f"{out.shape} {out.dtype}")
        colors = out[:, :3]
    bad_rows = []

    def store(start, stop, values):
        """Per chunk, in cache: clamp at 0, store, and make bad points black."""
        rgb = values[:3]
        distinct = {id(v): v for v in rgb if isinstance(v, np.ndarray)}.values()
        finite = all(np.isfinite(v) for v in rgb if not isinstance(v, np.ndarray))
        for v in distinct:
            np.maximum(v, 0, out=v)  # NaN stays NaN, and is caught below
            finite = finite and _all_finite(v)
        chunk_colors = colors[start:stop]
        for column, v in enumerate(rgb):  # column by column: 6x faster than a broadcast
            chunk_colors[:, column] = v if isinstance(v, np.ndarray) else max(v, 0.0)
        length2 = values[3]  # n.n: finite and non-zero for every good normal
        zero = isinstance(length2, np.ndarray) and not np.all(length2)
        p, n = ((positions[:, start:stop].T, normals[:, start:stop].T) if rows
                else (positions[start:stop], normals[start:stop]))
        if (zero or not finite or not _all_finite(p)
                or not _all_finite(length2 if isinstance(length2, np.ndarray) else n)):
            good = (np.isfinite(p).all(axis=1) & np.isfinite(n).all(axis=1)
                    & np.any(n != 0, axis=1) & np.isfinite(chunk_colors).all(axis=1))
            chunk_colors[~good] = 0
            bad_rows.append(np.flatnonzero(~good) + start)

    program.run({"P": positions, "normal": normals}, count, dtype, chunk,
                on_chunk=store, rows=rows)
    bad = np.concatenate(bad_rows) if bad_rows else np.empty(0, np.int64)
    return ShadeResult(colors, len(bad), [light.name for light in used], skipped,
                       len(program.steps), bad)


def shade_gouraud(model: Model, positions, vertex_normals, lights=(), view: View = View(),
                  params: dict | None = None, **options) -> ShadeResult:
    """Gouraud: one color per vertex, (v, 3), from the vertex normals."""
    return shade_points(model, positions, vertex_normals, lights, view, params, **options)


def shade_corners(model: Model, positions, corner_verts, corner_normals, lights=(),
                  view: View = View(), params: dict | None = None, **options) -> ShadeResult:
    """Gouraud for meshes with split normals: one color per face corner, (c, 3).

    Each corner is shaded at its vertex's position with its own normal, so a sharp edge
    keeps two colors along it.
    """
    positions = np.asarray(positions)
    corner_positions = positions[np.asarray(corner_verts, dtype=np.int64)]
    return shade_points(model, corner_positions, corner_normals, lights, view, params, **options)


def shade_flat(model: Model, positions, corner_verts, face_offsets, lights=(),
               view: View = View(), params: dict | None = None, *, dtype=np.float32,
               **options) -> ShadeResult:
    """Flat: one color per face, (f, 3), from its Newell normal at its vertex centroid."""
    normals, _ = geometry.face_normals(positions, corner_verts, face_offsets, dtype)
    centroids = geometry.face_centroids(positions, corner_verts, face_offsets, dtype)
    return shade_points(model, centroids, normals, lights, view, params, dtype=dtype, **options)
