"""Mesh geometry in numpy: face normals (Newell), centroids, vertex normals.

A mesh is given as Blender stores it:
    positions    : (v, 3) float   vertex positions
    corner_verts : (c,) int       vertex index of each face corner, face after face
    face_offsets : (f + 1,) int   face i owns corners face_offsets[i]:face_offsets[i + 1]
Faces have at least 3 corners. Degenerate faces get zero normals and ``valid = False`` so
shapes always line up (as trimesh does).
"""

from __future__ import annotations

import math

import numpy as np

from .numerics import DEGENERATE_FACE_RELATIVE_AREA


def _check(positions, corner_verts, face_offsets):
    positions = np.asarray(positions)
    corner_verts = np.asarray(corner_verts, dtype=np.int64)
    face_offsets = np.asarray(face_offsets, dtype=np.int64)
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"positions must be (v, 3); got {positions.shape}")
    if face_offsets.ndim != 1 or face_offsets.size < 1 or face_offsets[0] != 0 \
            or face_offsets[-1] != corner_verts.size or np.any(np.diff(face_offsets) < 3):
        raise ValueError("face_offsets must start at 0, end at len(corner_verts) and give "
                         "every face at least 3 corners")
    if corner_verts.size and (corner_verts.min() < 0 or corner_verts.max() >= len(positions)):
        raise ValueError("corner_verts has indices outside positions")
    return positions, corner_verts, face_offsets


def face_sizes(face_offsets) -> np.ndarray:
    """(f,) int64: the number of corners of each face."""
    return np.diff(np.asarray(face_offsets, dtype=np.int64))


def face_of_corner(face_offsets) -> np.ndarray:
    """(c,) int64: the face each corner belongs to."""
    sizes = face_sizes(face_offsets)
    return np.repeat(np.arange(sizes.size), sizes)


def unitize(vectors, dtype=None):
    """Unit vectors and a validity mask: (n, 3), (n,) bool. Zero or non-finite -> zeros, False.

    Each vector is first divided by its largest component, so neither tiny (1e-30) nor
    huge (1e30) vectors underflow or overflow when squared.
    """
    vectors = np.asarray(vectors, dtype=dtype)
    with np.errstate(all="ignore"):
        scale = np.max(np.abs(vectors), axis=1, keepdims=True)
        scaled = vectors / scale
        length = np.sqrt(np.einsum("ij,ij->i", scaled, scaled))[:, None]
        unit = scaled / length
    valid = np.isfinite(unit).all(axis=1) & (scale[:, 0] > 0)
    unit[~valid] = 0
    return unit, valid


def newell_vectors(positions, corner_verts, face_offsets, dtype=None) -> np.ndarray:
    """(f, 3): each face's Newell vector, twice its area along its normal.

    Newell's method sums the cross products of consecutive corners, so n-gons and concave
    faces get the right normal. The corners are taken relative to the face's first corner,
    which keeps the sum accurate far from the origin.
    """
    positions, corner_verts, face_offsets = _check(positions, corner_verts, face_offsets)
    dtype = np.dtype(dtype or positions.dtype)
    if corner_verts.size == 0:
        return np.zeros((0, 3), dtype)
    starts = face_offsets[:-1]
    sizes = np.diff(face_offsets)
    following = np.arange(1, corner_verts.size + 1)
    following[face_offsets[1:] - 1] = starts  # the last corner wraps to the first
    first = np.repeat(starts, sizes)
    p = positions.astype(dtype, copy=False)
    origin = p[corner_verts[first]]
    with np.errstate(all="ignore"):
        a = p[corner_verts] - origin
        b = p[corner_verts[following]] - origin
        return np.add.reduceat(np.cross(a, b), starts, axis=0).astype(dtype, copy=False)


def face_normals(positions, corner_verts, face_offsets, dtype=None):
    """(f, 3) unit face normals by Newell's method and (f,) bool validity.

    A face whose area is below DEGENERATE_FACE_RELATIVE_AREA of its squared extent (zero
    area, collinear corners) or that has non-finite corners gets a zero normal, False.
    """
    positions, corner_verts, face_offsets = _check(positions, corner_verts, face_offsets)
    newell = newell_vectors(positions, corner_verts, face_offsets, dtype)
    unit, valid = unitize(newell)
    if corner_verts.size:
        with np.errstate(all="ignore"):
            p = positions[corner_verts].astype(newell.dtype, copy=False)
            starts = face_offsets[:-1]
            extent = np.maximum.reduceat(p, starts, axis=0) - np.minimum.reduceat(p, starts, axis=0)
            size = np.max(np.abs(extent), axis=1)
            area_scale = np.max(np.abs(newell), axis=1)
            valid &= area_scale > DEGENERATE_FACE_RELATIVE_AREA * size * size
    unit[~valid] = 0
    return unit, valid


def degenerate_faces(positions, corner_verts, face_offsets, areas) -> np.ndarray:
    """(f,) bool: the faces ``face_normals`` calls degenerate, found from ``areas`` (f,),
    each face's area as a host computed it (Blender's polygon area), without the cost of
    Newell's method over every face.

    A face is degenerate when its Newell extent |n|_max (between 2 area / sqrt(3) and
    2 area) is at most DEGENERATE_FACE_RELATIVE_AREA times its squared extent, which is at
    most the mesh's squared extent D^2. So only faces with 2 area / sqrt(3) <= eps D^2 can
    be degenerate; the exact test runs on those alone (usually none).
    """
    positions, corner_verts, face_offsets = _check(positions, corner_verts, face_offsets)
    areas = np.asarray(areas, np.float64)
    degenerate = ~np.isfinite(areas)
    if len(positions) == 0 or len(areas) == 0:
        return degenerate
    with np.errstate(all="ignore"):
        extent = float(np.max(np.nanmax(positions, axis=0) - np.nanmin(positions, axis=0)))
    bound = DEGENERATE_FACE_RELATIVE_AREA * extent * extent if math.isfinite(extent) else math.inf
    candidates = np.flatnonzero(degenerate | (areas * (2 / math.sqrt(3)) <= bound * 1.0001))
    if candidates.size == 0:
        return degenerate
    sizes = np.diff(face_offsets)[candidates]
    sub_offsets = np.concatenate([[0], np.cumsum(sizes)])
    # corner k of candidate j: face_offsets[candidates[j]] + k
    corners = (np.repeat(face_offsets[candidates], sizes)
               + np.arange(sub_offsets[-1]) - np.repeat(sub_offsets[:-1], sizes))
    _, valid = face_normals(positions, corner_verts[corners], sub_offsets)
    degenerate[candidates] = ~valid
    return degenerate


def face_centroids(positions, corner_verts, face_offsets, dtype=None) -> np.ndarray:
    """(f, 3): the mean of each face's corner positions (the vertex centroid), summed in
    float64, then divided by the corner count and rounded to ``dtype``.

    For triangles this is the area centroid; for other faces it differs slightly, which is
    the documented choice (OpenGL would use one provoking vertex instead). Faces are taken
    by size (a UV sphere has triangles and quads), each size as k gathers of (faces, 3): no
    (corners, 3) temporary; a mesh of many face sizes takes one reduction instead.
    """
    positions, corner_verts, face_offsets = _check(positions, corner_verts, face_offsets)
    dtype = np.dtype(dtype or positions.dtype)
    if corner_verts.size == 0:
        return np.zeros((0, 3), dtype)
    sizes = np.diff(face_offsets)
    kinds = np.unique(sizes)
    with np.errstate(all="ignore"):
        if len(kinds) > 8:
            p = positions[corner_verts].astype(np.float64)
            sums = np.add.reduceat(p, face_offsets[:-1], axis=0)
            return (sums / sizes[:, None]).astype(dtype)
        out = np.empty((len(sizes), 3), dtype)
        starts = face_offsets[:-1]
        for k in kinds.tolist():
            faces = np.flatnonzero(sizes == k) if len(kinds) > 1 else slice(None)
            first = starts[faces]
            # in reduceat's order (corners 1..k-1, then corner 0): both paths agree bit for
            # bit; np.take gathers rows faster than fancy indexing, and the float64 sums
            # are made in place (no float64 copy of each gather)
            total = np.add(np.take(positions, corner_verts[first + 1], axis=0),
                           np.take(positions, corner_verts[first + 2], axis=0),
                           dtype=np.float64)
            for j in range(3, k):
                np.add(total, np.take(positions, corner_verts[first + j], axis=0), out=total)
            np.add(total, np.take(positions, corner_verts[first], axis=0), out=total)
            total /= k
            out[faces] = total
        return out


def vertex_normals(positions, corner_verts, face_offsets, dtype=None):
    """(v, 3) unit vertex normals, area-weighted means of the face normals, and validity.

    Blender weights by corner angle instead; the Blender glue reads Blender's own normals,
    so this is only for meshes that come without them. Loose vertices get zero, False.
    """
    positions, corner_verts, face_offsets = _check(positions, corner_verts, face_offsets)
    newell = newell_vectors(positions, corner_verts, face_offsets, dtype)
    _, face_valid = face_normals(positions, corner_verts, face_offsets, dtype)
    newell = np.where(face_valid[:, None], newell, 0)
    per_corner = newell[face_of_corner(face_offsets)]
    sums = np.stack([np.bincount(corner_verts, weights=per_corner[:, k], minlength=len(positions))
                     for k in range(3)], axis=1)
    return unitize(sums.astype(newell.dtype))
