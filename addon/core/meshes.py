"""A mesh in world space in Blender's layout (positions, corner_verts, face_offsets), with
the normals and precomputed colours it may bring: what the rasterizer and tracer take."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import geometry


@dataclass
class Mesh:
    """One mesh in world space, in Blender's layout (see ``geometry``).

    positions (v, 3), corner_verts (c,), face_offsets (f + 1,). Normals: corner_normals
    (c, 3) if given (split normals), else vertex_normals (v, 3), else computed with
    ``geometry.vertex_normals``. Optional precomputed colors (linear, (.., 3)): face_colors
    (f, 3) are used at the flat frequency, corner_colors (c, 3) or vertex_colors (v, 3) at
    the Gouraud one, instead of shading the mesh; per pixel always shades.
    """

    positions: np.ndarray
    corner_verts: np.ndarray
    face_offsets: np.ndarray
    vertex_normals: np.ndarray | None = None
    corner_normals: np.ndarray | None = None
    vertex_colors: np.ndarray | None = None
    corner_colors: np.ndarray | None = None
    face_colors: np.ndarray | None = None
    name: str = ""

    def __post_init__(self):
        self.positions = np.asarray(self.positions)
        self.corner_verts = np.asarray(self.corner_verts, dtype=np.int64)
        self.face_offsets = np.asarray(self.face_offsets, dtype=np.int64)
        if self.face_offsets.size == 0:
            self.face_offsets = np.zeros(1, np.int64)
        v, c, f = len(self.positions), len(self.corner_verts), len(self.face_offsets) - 1
        if self.positions.ndim != 2 or self.positions.shape[1] != 3:
            raise ValueError(f"mesh {self.name!r}: positions must be (v, 3); got {self.positions.shape}")
        if self.face_offsets[0] != 0 or self.face_offsets[-1] != c \
                or np.any(np.diff(self.face_offsets) < 3):
            raise ValueError(f"mesh {self.name!r}: face_offsets must start at 0, end at "
                             "len(corner_verts) and give every face at least 3 corners")
        if c and (self.corner_verts.min() < 0 or self.corner_verts.max() >= v):
            raise ValueError(f"mesh {self.name!r}: corner_verts has indices outside positions")
        for name, rows in (("vertex_normals", v), ("corner_normals", c), ("vertex_colors", v),
                           ("corner_colors", c), ("face_colors", f)):
            value = getattr(self, name)
            if value is not None:
                value = np.asarray(value)
                if value.shape != (rows, 3):
                    raise ValueError(f"mesh {self.name!r}: {name} must be ({rows}, 3); "
                                     f"got {value.shape}")
                setattr(self, name, value)

    @property
    def face_count(self) -> int:
        return len(self.face_offsets) - 1

    def normals_at_corners(self) -> np.ndarray:
        """(c, 3) the normal each corner interpolates from."""
        if self.corner_normals is not None:
            return self.corner_normals
        normals = self.vertex_normals
        if normals is None:
            normals, _ = geometry.vertex_normals(self.positions, self.corner_verts,
                                                 self.face_offsets, np.float64)
        return np.asarray(normals)[self.corner_verts]
