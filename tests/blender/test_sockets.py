"""sockets: a node's socket by identifier, else the one enabled socket of that name, else a
hidden one by identifier; a miss names what the node has."""

import bpy
import pytest

from addon.blender.reading import sockets


@pytest.fixture
def tree():
    return bpy.data.node_groups.new("sm test sockets", "GeometryNodeTree")


def test_a_name_finds_the_enabled_socket_of_the_compare_nodes_mode(tree):
    compare = tree.nodes.new("FunctionNodeCompare")
    compare.data_type = "INT"  # 4.5: the identifier is A_INT and a disabled float A exists
    socket = sockets.socket_in(compare, "A")
    assert socket.enabled and socket.type == "INT" and socket.name == "A"


def test_an_identifier_wins_and_reaches_a_disabled_socket(tree):
    math = tree.nodes.new("ShaderNodeMath")
    math.operation = "SQRT"  # one operand: Value_001 and Value_002 are off
    assert sockets.socket_in(math, "Value") == next(s for s in math.inputs if s.identifier == "Value")
    second = sockets.socket_in(math, sockets.MATH_INPUTS[1])
    assert second.identifier == "Value_001" and not second.enabled


def test_two_enabled_sockets_of_one_name_are_an_error_not_a_guess(tree):
    tree.interface.new_socket("X", in_out="INPUT", socket_type="NodeSocketFloat")
    tree.interface.new_socket("X", in_out="INPUT", socket_type="NodeSocketFloat")
    outer = bpy.data.node_groups.new("sm test outer", "GeometryNodeTree")
    group = outer.nodes.new("GeometryNodeGroup")
    group.node_tree = tree
    with pytest.raises(LookupError, match="2 enabled sockets are named 'X'"):
        sockets.socket_in(group, "X")


def test_a_miss_names_the_node_its_type_the_key_and_what_it_has(tree):
    compare = tree.nodes.new("FunctionNodeCompare")
    with pytest.raises(LookupError) as error:
        sockets.socket_out(compare, "Nope")
    message = str(error.value)
    assert "'Compare' (FunctionNodeCompare) has no output socket 'Nope'" in message
    assert "'Result'" in message


def test_matrix_output_names_separate_matrix_outputs_by_column_then_row(tree):
    node = tree.nodes.new("FunctionNodeSeparateMatrix")
    assert sockets.matrix_output(1, 2) == "Column 2 Row 3"
    outputs = [s.identifier for s in node.outputs]
    assert [sockets.matrix_output(c, r) for c in range(4) for r in range(4)] == outputs
