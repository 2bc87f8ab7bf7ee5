"""geometry_nodes.primitives: matrix columns and products in Vector Math, the rigid test and
its Switch, and the normal source, evaluated by Blender on the factory cube."""

import bpy
import numpy as np
import pytest

from addon.blender.backends.geometry_nodes import primitives
from addon.blender.reading import mesh_io
from addon.blender.reading.sockets import matrix_output, socket_out

#: A non-rigid matrix with a translation (column-major: column c is MATRIX[:, c]).
MATRIX = np.array([[1.0, 0.5, 0.0, 3.0], [0.0, 2.0, -1.0, -2.0], [0.25, 0.0, 1.5, 1.0],
                   [0.0, 0.0, 0.0, 1.0]])


def _rotation(mirror=1.0):
    c, s = np.cos(0.7), np.sin(0.7)
    m = np.eye(4)
    m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, mirror]]
    return m


def _columns(tree, matrix):
    combine = primitives.new_node(tree, "FunctionNodeCombineMatrix", (0, 0))
    for column in range(4):
        for row in range(4):
            combine.inputs[matrix_output(column, row)].default_value = matrix[row, column]
    return primitives.matrix_columns(tree, socket_out(combine, "Matrix"), (200, 0), None)


def _position(tree):
    return socket_out(primitives.new_node(tree, "GeometryNodeInputPosition", (0, 300)), "Position")


@pytest.mark.parametrize("translate", [True, False])
def test_matrix_times_is_the_matrix_product_with_or_without_translation(evaluate, cube, translate):
    got = evaluate(cube, lambda tree: primitives.matrix_times(
        tree, _columns(tree, MATRIX), _position(tree), translate, (600, 0), "world", None))
    points = mesh_io.read_positions(cube.data).astype(np.float64)
    expected = points @ MATRIX[:3, :3].T + (MATRIX[:3, 3] if translate else 0.0)
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("matrix, rigid", [(_rotation(), 1.0), (_rotation(-1.0), 1.0),
                                           (MATRIX, 0.0), (np.diag([1, 1, 1 + 1e-4, 1]), 0.0)])
def test_is_rigid_says_whether_the_three_by_three_part_is_orthonormal(evaluate, cube, matrix,
                                                                     rigid):
    got = evaluate(cube, lambda tree: primitives.is_rigid(tree, _columns(tree, matrix),
                                                          (600, 0), None), "FLOAT")
    assert got.tolist() == [rigid] * 8


@pytest.mark.parametrize("matrix, picked", [(_rotation(), "local"), (MATRIX, "world")])
def test_rigid_switch_takes_the_local_branch_only_when_rigid(evaluate, cube, matrix, picked):
    def build(tree):
        rigid = primitives.is_rigid(tree, _columns(tree, matrix), (600, 0), None)
        world = primitives.vector_math(tree, "SCALE", _position(tree), 2.0, (0, 600))
        return primitives.rigid_switch(tree, rigid, world, _position(tree), (900, 0), "pick")
    points = mesh_io.read_positions(cube.data)
    got = evaluate(cube, build)
    np.testing.assert_allclose(got, points * (2.0 if picked == "world" else 1.0))


def test_normal_source_gives_the_corner_normals_the_numpy_pass_reads(evaluate, cube):
    cube.data.shade_flat()
    got = evaluate(cube, primitives.normal_source, domain="CORNER")
    np.testing.assert_allclose(got, mesh_io.read_corner_normals(cube.data), atol=1e-6)
    tree = bpy.data.node_groups.new("sm normals", primitives.TREE)
    primitives.normal_source(tree)
    assert not tree.nodes[0].legacy_corner_normals
