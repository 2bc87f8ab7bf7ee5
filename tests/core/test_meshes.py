"""The world-space Mesh: what it refuses (each message), how it stores what it is given,
and the normal each corner interpolates from."""

import numpy as np
import pytest

from addon.core.meshes import Mesh

# a unit square in z = 0, counter-clockwise seen from +Z, and a triangle on its right
POSITIONS = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0]], float)
CORNERS = [0, 1, 2, 3, 1, 4, 2]
OFFSETS = [0, 4, 7]


def test_a_mesh_keeps_its_arrays_with_integer_indices():
    mesh = Mesh(POSITIONS, np.array(CORNERS, np.int32), np.array(OFFSETS, np.int32), name="m")
    assert mesh.corner_verts.dtype == mesh.face_offsets.dtype == np.int64
    assert mesh.face_count == 2
    empty = Mesh(np.zeros((0, 3)), [], [])
    assert empty.face_offsets.tolist() == [0] and empty.face_count == 0


@pytest.mark.parametrize("change, message", [
    ({"positions": POSITIONS[:, :2]}, "mesh 'm': positions must be (v, 3); got (5, 2)"),
    ({"face_offsets": [1, 4, 7]}, "mesh 'm': face_offsets must start at 0, end at "
                                  "len(corner_verts) and give every face at least 3 corners"),
    ({"face_offsets": [0, 4, 6]}, "mesh 'm': face_offsets must start at 0, end at "
                                  "len(corner_verts) and give every face at least 3 corners"),
    ({"face_offsets": [0, 2, 7]}, "mesh 'm': face_offsets must start at 0, end at "
                                  "len(corner_verts) and give every face at least 3 corners"),
    ({"corner_verts": [0, 1, 2, 3, 1, 5, 2]},
     "mesh 'm': corner_verts has indices outside positions"),
    ({"corner_verts": [0, 1, 2, 3, 1, -1, 2]},
     "mesh 'm': corner_verts has indices outside positions"),
    ({"vertex_normals": np.zeros((4, 3))}, "mesh 'm': vertex_normals must be (5, 3); got (4, 3)"),
    ({"corner_normals": np.zeros((5, 3))}, "mesh 'm': corner_normals must be (7, 3); got (5, 3)"),
    ({"face_colors": np.zeros((2, 4))}, "mesh 'm': face_colors must be (2, 3); got (2, 4)"),
    ({"corner_colors": np.zeros(7)}, "mesh 'm': corner_colors must be (7, 3); got (7,)"),
    ({"vertex_colors": np.zeros((7, 3))}, "mesh 'm': vertex_colors must be (5, 3); got (7, 3)"),
])
def test_inconsistent_arrays_are_refused(change, message):
    arrays = {"positions": POSITIONS, "corner_verts": CORNERS, "face_offsets": OFFSETS,
              "name": "m", **change}
    with pytest.raises(ValueError) as error:
        Mesh(**arrays)
    assert str(error.value) == message


def test_corners_interpolate_split_normals_then_vertex_normals_then_computed_ones():
    split = np.tile([0.0, 0.6, 0.8], (7, 1))
    np.testing.assert_array_equal(
        Mesh(POSITIONS, CORNERS, OFFSETS, corner_normals=split).normals_at_corners(), split)
    per_vertex = np.eye(5, 3)  # vertex k's normal is axis k (zero for k >= 3)
    np.testing.assert_array_equal(
        Mesh(POSITIONS, CORNERS, OFFSETS, vertex_normals=per_vertex).normals_at_corners(),
        per_vertex[CORNERS])
    computed = Mesh(POSITIONS, CORNERS, OFFSETS).normals_at_corners()
    np.testing.assert_allclose(computed, np.tile([0.0, 0.0, 1.0], (7, 1)))  # a flat, +Z mesh
