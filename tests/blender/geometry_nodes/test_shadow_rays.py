"""geometry_nodes.shadow_rays: the shadow-ray groups, evaluated by Blender itself."""

import numpy as np
import pytest

from addon.blender.backends.geometry_nodes import primitives, shadow_rays
from addon.blender.reading.sockets import socket_in, socket_out


def _group_node(tree, group):
    node = tree.nodes.new("GeometryNodeGroup")
    node.node_tree = group
    return node


def test_each_group_is_built_once_with_its_sockets():
    ray = shadow_rays.ensure_shadow_ray_group()
    assert shadow_rays.ensure_shadow_ray_group() == ray
    names = {(item.in_out, item.name) for item in ray.interface.items_tree
             if item.item_type == "SOCKET"}
    assert names == {("OUTPUT", "Blocked"), ("INPUT", "Geometry"), ("INPUT", "Transform"),
                     ("INPUT", "Start"), ("INPUT", "Direction"), ("INPUT", "Reach"),
                     ("INPUT", "Min Distance"), ("INPUT", "Own Face"), ("INPUT", "Own Vertex")}
    assert shadow_rays.ensure_caster_size_group() == shadow_rays.ensure_caster_size_group()


@pytest.fixture
def caster(add_cube):
    """A 2 m cube at the origin, read by the probe's Object Info (the probe runs on the
    scene's Cube: an object cannot read its own geometry)."""
    return add_cube("Caster")


def test_the_caster_size_is_the_largest_absolute_world_coordinate(evaluate, cube, caster):

    def build(tree):
        size = _group_node(tree, shadow_rays.ensure_caster_size_group())
        info = tree.nodes.new("GeometryNodeObjectInfo")
        info.inputs["Object"].default_value = caster
        info.transform_space = "RELATIVE"
        tree.links.new(socket_out(info, "Geometry"), socket_in(size, "Geometry"))
        translate = tree.nodes.new("FunctionNodeCombineTransform")
        socket_in(translate, "Translation").default_value = (0.0, -3.0, 0.5)
        tree.links.new(socket_out(translate, "Transform"), socket_in(size, "Transform"))
        return socket_out(size, "Size")

    values = evaluate(cube, build, "FLOAT")
    # the 2 m cube's corners moved by (0, -3, 0.5): |y| reaches 4
    assert np.allclose(values, 4.0)


@pytest.mark.parametrize("start, blocked", [((0.0, 0.0, 5.0), 1.0), ((5.0, 5.0, 5.0), 0.0)])
def test_a_ray_down_through_the_cube_is_blocked_and_one_beside_it_is_not(evaluate, cube,
                                                                          caster, start,
                                                                          blocked):
    def build(tree):
        ray = _group_node(tree, shadow_rays.ensure_shadow_ray_group())
        info = tree.nodes.new("GeometryNodeObjectInfo")
        info.inputs["Object"].default_value = caster
        tree.links.new(socket_out(info, "Geometry"), socket_in(ray, "Geometry"))
        tree.links.new(socket_out(info, "Transform"), socket_in(ray, "Transform"))
        socket_in(ray, "Start").default_value = start
        socket_in(ray, "Direction").default_value = (0.0, 0.0, -1.0)
        socket_in(ray, "Reach").default_value = 20.0
        socket_in(ray, "Min Distance").default_value = 1e-4
        socket_in(ray, "Own Face").default_value = -1.0
        socket_in(ray, "Own Vertex").default_value = -1.0
        return socket_out(ray, "Blocked")

    assert primitives.TREE == "GeometryNodeTree"
    assert np.all(evaluate(cube, build, "FLOAT") == blocked)
