"""World transforms: an object's ``matrix_world`` applied to its positions and normals, the
one place the software pass and the rasterizer's meshes go to world space.

    t = Transform(matrix)                    # (4, 4) or (3, 4) array-like
    world = t.points(positions)              # (n, 3) -> (n, 3)
    t.points(positions, rows, rows=True)     # (n, 3) -> (3, n) rows (the pass's batch layout)
    normals = t.normals(vertex_normals)      # the inverse transpose (not renormalized)
    mesh = t.mesh(positions, corner_verts, face_offsets, corner_normals, vertex_normals)

Points: p' = A p + b (A the 3x3 linear part, b the translation). Normals: n' = A^-T n, which
keeps them perpendicular to the surface under non-uniform scale and shear, and outward under
a negative scale (det A < 0). A mirroring transform also turns counter-clockwise faces
clockwise: ``mesh`` reverses each face's corners so its front stays its front.

Shapes and dtypes: positions, normals (n, 3) of any float dtype in; out in ``dtype``
(float32 unless asked), (n, 3), or with ``rows`` (3, n): one contiguous row per component.
The matrices are kept as float64 and rounded once to ``dtype``. The 3x3 work is per object: a caller that
has A^-1 and det A cheaper hands them in (Blender's mathutils: under 1 us an object; numpy's
``linalg.inv`` of one 3x3 takes 10-30 us here), else numpy computes them; the flags are
worked out on Python floats (numpy's per-call overhead on a 3x3 costs more than the sums).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

#: Rows per block of a transform. One BLAS product of 1M rows was 2-3x slower than blocks
#: of 16k (its threads, and the (n, 3) result leaving the cache).
TRANSFORM_CHUNK = 16384

#: |A^T A - I| below this in every entry: A is a rotation, unit normals stay unit.
UNIT_TOLERANCE = 1e-6

#: |det A| below this (or not finite): the transform flattens the object.
DEGENERATE_DETERMINANT = 1e-30

_IDENTITY3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


#: The largest float32: Blender's matrices are float32, so a transform whose determinant
#: is beyond this (a scale of about 7e12 on every axis) overflows in Blender's own maths.
FLOAT32_MAX = float(np.finfo(np.float32).max)


def degenerate_reason(matrix) -> str:
    """Why an object with this world matrix ((4, 4) or (3, 3)) cannot be shaded or
    rendered, or "" when it can: not finite, too large for single precision, or a zero
    scale on some axis. The one wording for every command and the API."""
    linear = np.asarray(matrix, np.float64)[:3, :3]
    if not np.all(np.isfinite(linear)):
        return "its transform is not finite (NaN or infinity in its matrix)"
    with np.errstate(over="ignore", invalid="ignore"):
        det = abs(float(np.linalg.det(linear)))
    if not math.isfinite(det) or det > FLOAT32_MAX:
        scale = float(np.max(np.linalg.norm(linear, axis=0)))
        return (f"its transform is too large for single precision (scale {scale:.3g}; "
                "Blender's float32 maths overflows)")
    if det < DEGENERATE_DETERMINANT:
        return "its transform has zero scale on some axis (nothing to shade)"
    return ""


class Transform:
    """One world transform. Attributes:

    linear (3, 3), translation (3,) float64: A and b.
    determinant: det A (float). degenerate: det A is 0 (below DEGENERATE_DETERMINANT) or
        not finite. negative: det A < 0 (a mirror).
    pure_translation: A is exactly the identity (normals pass unchanged); identity: b is
        zero too. keeps_unit_normals: A is a rotation (within UNIT_TOLERANCE), so unit
        normals stay unit and a model's normalize(N) can be skipped.

    inverse: optionally A^-1 (3, 3) array-like; determinant: optionally det A. Both are
    computed with numpy when not given. A transform with det A == 0 has no inverse: its
    normals are taken through A itself (they are meaningless; what a caller that cannot
    skip the object does).
    """

    __slots__ = ("linear", "translation", "determinant", "degenerate", "negative",
                 "pure_translation", "identity", "keeps_unit_normals", "_point_matrix",
                 "_normal_matrix", "_cast")

    def __init__(self, matrix, *, inverse=None, determinant=None):
        m = np.asarray(matrix, np.float64)
        if m.shape not in ((4, 4), (3, 4)):
            raise ValueError(f"a transform is a (4, 4) or (3, 4) matrix; got {m.shape}")
        self.linear, self.translation = m[:3, :3], m[:3, 3]
        rows = self.linear.tolist()
        if determinant is None:
            with np.errstate(invalid="ignore"):  # a NaN matrix: degenerate, said below
                determinant = np.linalg.det(self.linear)
        self.determinant = det = float(determinant)
        self.degenerate = not math.isfinite(det) or abs(det) < DEGENERATE_DETERMINANT
        self.negative = det < 0
        self.pure_translation = rows == _IDENTITY3
        self.identity = self.pure_translation and not any(self.translation.tolist())
        # A^T A = I: the columns are unit and orthogonal (written out: 0.5 us, not 3)
        (a, b, c), (d, e, f), (g, h, i) = rows
        tol = UNIT_TOLERANCE
        self.keeps_unit_normals = (
            abs(a * a + d * d + g * g - 1) <= tol and abs(b * b + e * e + h * h - 1) <= tol
            and abs(c * c + f * f + i * i - 1) <= tol and abs(a * b + d * e + g * h) <= tol
            and abs(a * c + d * f + g * i) <= tol and abs(b * c + e * f + h * i) <= tol)
        # As rows: p' = p @ A^T + b and n' = n @ A^-1 (the transpose of A^-T n).
        self._point_matrix = self.linear.T
        if inverse is not None:  # kept as given, rounded to a dtype once (_matrices)
            self._normal_matrix = inverse
        elif det != 0:
            self._normal_matrix = np.linalg.inv(self.linear)
        else:
            self._normal_matrix = self._point_matrix
        self._cast = {}

    @property
    def rigid(self) -> bool:
        """A is a rotation (within UNIT_TOLERANCE), no mirror: lengths, angles and handedness
        are kept, so shading an object's own points under its lights and viewer brought
        into its space (``local_light``, ``local_view``) is shading it in world space."""
        return self.keeps_unit_normals and not self.negative

    def _local(self, placed):
        """A light or a viewer (anything with a world ``position`` and ``direction``) with
        both in object space: A^-1 (p - b) and A^-1 d, in float64."""
        inverse = np.asarray(self._normal_matrix, np.float64)
        position = inverse @ (np.asarray(placed.position, np.float64) - self.translation)
        direction = inverse @ np.asarray(placed.direction, np.float64)
        return dataclasses.replace(placed, position=tuple(position.tolist()),
                                   direction=tuple(direction.tolist()))

    def local_light(self, light):
        """A light (``lighting.Light``) with its position and direction in object space."""
        return self._local(light)

    def local_view(self, view):
        """A viewer (``lighting.View``) in object space."""
        return self._local(view)

    def _matrices(self, dtype):
        """(point rows matrix, normal rows matrix, offset) rounded to ``dtype``, once."""
        cast = self._cast.get(dtype)
        if cast is None:
            cast = self._cast[dtype] = (np.ascontiguousarray(self._point_matrix, dtype),
                                        np.ascontiguousarray(self._normal_matrix, dtype),
                                        self.translation.astype(dtype))
        return cast

    def points(self, positions, out=None, *, rows=False, dtype=np.float32) -> np.ndarray:
        """World positions of (n, 3) ``positions``: (n, 3) of ``dtype`` (with ``rows``
        (3, n)), into ``out`` if given (an array of that shape and dtype)."""
        matrix, _, offset = self._matrices(dtype)
        return _affine(positions, None if self.pure_translation else matrix,
                       None if self.identity else offset, out, rows, dtype)

    def normals(self, normals, out=None, *, rows=False, dtype=np.float32,
                unit=False) -> np.ndarray:
        """World normals of (n, 3) ``normals`` (the inverse transpose), shaped as for
        ``points``. unit: renormalized (zero stays zero); else as they come out (every
        model normalizes its normal first, or they are unit and stay so, see
        ``keeps_unit_normals``)."""
        _, matrix, _ = self._matrices(dtype)
        out = _affine(normals, None if self.pure_translation else matrix, None, out, rows,
                      dtype)
        if unit:
            length = np.linalg.norm(out, axis=0 if rows else 1, keepdims=True)
            out = np.divide(out, length, out=np.zeros_like(out), where=length > 0)
        return out

    def corner_order(self, face_offsets) -> np.ndarray | None:
        """(c,) int64: each face's corners in reverse order when the transform mirrors
        (so a face's front stays its front), else None (keep the order)."""
        if not self.negative:
            return None
        face_offsets = np.asarray(face_offsets)
        sizes = np.diff(face_offsets)
        start = np.repeat(face_offsets[:-1], sizes)
        end = np.repeat(face_offsets[1:], sizes)
        return start + end - 1 - np.arange(int(face_offsets[-1]))

    def mesh(self, positions, corner_verts, face_offsets, corner_normals=None,
             vertex_normals=None, dtype=np.float64):
        """A mesh in Blender's layout (``geometry``) in world space: (positions (v, 3),
        corner_verts (c,), face_offsets (f + 1,), corner_normals (c, 3) or None,
        vertex_normals (v, 3) or None), positions and unit normals of ``dtype``; the
        corners of each face reversed under a mirror (``corner_order``)."""
        world = self.points(positions, dtype=dtype)
        corner_normals = (None if corner_normals is None
                          else self.normals(corner_normals, dtype=dtype, unit=True))
        vertex_normals = (None if vertex_normals is None
                          else self.normals(vertex_normals, dtype=dtype, unit=True))
        order = self.corner_order(face_offsets)
        if order is not None:
            corner_verts = corner_verts[order]
            if corner_normals is not None:
                corner_normals = corner_normals[order]
        return world, corner_verts, face_offsets, corner_normals, vertex_normals


def _affine(p, matrix, offset, out, rows, dtype):
    """p @ matrix + offset of (n, 3) ``p`` into ``out`` ((n, 3), or (3, n) with ``rows``,
    of ``dtype``; made when None); ``matrix`` (3, 3) or ``offset`` (3,) may be None. Block
    by block: a BLAS product into a small buffer, then one copy (or add) into ``out`` while
    it is in cache."""
    n = len(p)
    if out is None:
        out = np.empty((3, n) if rows else (n, 3), dtype)
    target = out if rows else out.T
    block = None
    if matrix is not None and not rows:
        block = np.empty((min(n, TRANSFORM_CHUNK), 3), dtype)
    for start in range(0, n, TRANSFORM_CHUNK):
        stop = min(start + TRANSFORM_CHUNK, n)
        source = p[start:stop]
        if matrix is not None and rows:
            # rows = (p A^T)^T = A p^T straight into the rows: the same products, 20-30 %
            # faster than through the (n, 3) block (measured at 10k and 1M points)
            source = np.matmul(matrix.T, source.T, out=target[:, start:stop])
            if offset is not None:
                source += offset[:, None]
            continue
        if matrix is not None:
            source = np.matmul(source, matrix, out=block[:stop - start])
        if offset is None:
            np.copyto(target[:, start:stop], source.T)
        else:
            np.add(source.T, offset[:, None], out=target[:, start:stop])
    return out
