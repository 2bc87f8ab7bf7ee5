"""node_emitter: a GroupPlan as nodes (one node per interned IR node, terms in frames, the
layout written in one foreach_set), and its hook for the ramp operations' sub-groups
(``nodes.TreeEmitter``: a blend whose mode is a socket a group node)."""

import bpy
import pytest

from addon.blender.backends import node_emitter, nodes
from addon.core import ir, node_plans


@pytest.fixture(params=["ShaderNodeTree", "GeometryNodeTree"])
def tree(request):
    group = bpy.data.node_groups.new("EmitterProbe", request.param)
    yield group
    bpy.data.node_groups.remove(group)


def _plan():
    a, b = ir.inp("a", ir.SCALAR), ir.inp("b", ir.SCALAR)
    shared = ir.make("mul", a, b)
    out = ir.make("add", shared, ir.make("sub", shared, ir.const(2.0)))
    return node_plans.GroupPlan({"Out": out}, [("shared", shared, "shared = a * b"),
                                               ("out", out, "out")], {"a": ir.SCALAR,
                                                                      "b": ir.SCALAR})


def test_one_node_per_ir_node_in_frames_laid_out_left_to_right(tree):
    nodes.sync_interface(tree, [("OUTPUT", "Out", "NodeSocketFloat"),
                                ("INPUT", "a", "NodeSocketFloat"),
                                ("INPUT", "b", "NodeSocketFloat")])
    node_emitter.TreeEmitter(tree, _plan()).emit()
    assert nodes.node_count(tree) == 3  # the product once, the difference, the sum
    assert {n.label for n in tree.nodes if n.bl_idname == "NodeFrame"} == {"shared = a * b",
                                                                          "out"}
    where = "location_absolute" if hasattr(tree.nodes[0], "location_absolute") else "location"
    for link in tree.links:
        assert getattr(link.from_node, where).x <= getattr(link.to_node, where).x, link
    output = next(n for n in tree.nodes if n.bl_idname == "NodeGroupOutput")
    assert getattr(output, where).x > 0  # placed by the one foreach_set


def test_a_blend_whose_mode_is_a_socket_is_one_group_node(tree):
    mode, base = ir.inp("m", ir.SCALAR), ir.inp("base", ir.COLOR)
    blend = ir.make("ramp_blend", mode, base, ir.const(0.5), ir.const((1.0, 0.0, 0.0), ir.COLOR))
    (lowered,) = node_plans.for_nodes([blend])
    assert lowered is blend  # left for the emitter
    plan = node_plans.GroupPlan({"Out": lowered}, [("out", lowered, "out")],
                                {"m": ir.SCALAR, "base": ir.COLOR})
    nodes.sync_interface(tree, [("OUTPUT", "Out", "NodeSocketColor"),
                                ("INPUT", "m", "NodeSocketFloat"),
                                ("INPUT", "base", "NodeSocketColor")])
    nodes.TreeEmitter(tree, plan).emit()
    groups = [n for n in tree.nodes if hasattr(n, "node_tree")]
    assert len(groups) == 1 and nodes.node_count(tree) == 1
    assert groups[0].node_tree is nodes.ensure_blend_group(tree.bl_idname)
    assert nodes.node_count(groups[0].node_tree) == len(
        [n for n in ir.walk(list(node_plans.blend_plan().outputs.values()))
         if n.op not in ("const", "input")])
    with pytest.raises(Exception):  # the plain emitter has no sub-groups: a Mix needs a mode
        node_emitter.TreeEmitter(bpy.data.node_groups.new("Plain", tree.bl_idname), plan).emit()
