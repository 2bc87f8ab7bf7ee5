"""geometry_nodes.groups: the versioned shading and helper groups, found by their key and
built once until what they are built from changes."""

import bpy

from addon.blender.backends import nodes
from addon.blender.backends.geometry_nodes import groups
from addon.core import bundled


def _inputs(group):
    return {item.name: item for item in group.interface.items_tree
            if item.item_type == "SOCKET" and item.in_out == "INPUT"}


def test_a_shared_group_is_found_again_by_its_key_whatever_the_order_of_kinds():
    model = bundled()["lambert"]
    group = groups.ensure_shared_group(model, ("SUN", "POINT"), 1.0)
    assert group.name == "SM GN Lambert shared" and group.bl_idname == "GeometryNodeTree"
    assert group[groups.KEY_PROP] == "lambert|shared|POINT,SUN|1"
    assert groups.ensure_shared_group(model, ["POINT", "SUN", "POINT"], 1.0) == group
    unit = groups.ensure_shared_group(model, ("POINT", "SUN"), 1.0, unit_normals=True)
    assert unit != group and unit.name == "SM GN Lambert shared (unit normals)"
    assert groups.find_tree(groups.SHARED_KIND, "lambert|shared|POINT,SUN|1") == group


def test_a_light_group_has_the_models_inputs_with_their_defaults():
    model = bundled()["blinn_phong"]
    group = groups.ensure_light_group(model, "SPOT", 1.0)
    assert group.name == "SM GN Blinn-Phong (spot light)"
    inputs = _inputs(group)
    for name, spec in model.inputs.items():
        if name in inputs:
            assert inputs[name].socket_type == nodes.socket_type(spec)
    used = set(model.inputs) & set(inputs)
    assert "shininess" in used
    assert inputs["shininess"].default_value == model.inputs["shininess"].default


def test_a_group_of_the_same_key_that_is_not_ours_is_never_taken():
    key = "lambert|shared|POINT|1"
    user = bpy.data.node_groups.new("SM GN Lambert shared", "GeometryNodeTree")
    user[groups.KEY_PROP] = key  # a key, but no identity: the user's
    group = groups.ensure_shared_group(bundled()["lambert"], ("POINT",), 1.0)
    assert group != user and len(user.nodes) == 0
    assert groups.find_tree(groups.SHARED_KIND, key) == group


def test_an_outdated_tree_is_rebuilt_in_place_and_a_current_one_is_not_touched():
    model = bundled()["lambert"]
    group = groups.ensure_light_group(model, "POINT", 1.0)
    count = len(group.nodes)
    marker = group.nodes.new("NodeFrame")
    assert groups.ensure_light_group(model, "POINT", 1.0) == group and marker.name in group.nodes
    group[nodes.VERSION_PROP] = "old"
    assert groups.ensure_light_group(model, "POINT", 1.0) == group
    assert len(group.nodes) == count
    assert groups.tree_version(model, "a") != groups.tree_version(model, "b")
    assert groups.tree_version(model, "a") != groups.tree_version(bundled()["phong"], "a")


def test_a_static_group_is_built_once_per_file():
    built = []

    def build(group, given, out):
        built.append(group)
        group.links.new(given["x"], out["y"])

    sockets = [("INPUT", "x", "NodeSocketFloat"), ("OUTPUT", "y", "NodeSocketFloat")]
    first = groups.ensure_static_group("sm_test_static", "SM test static", sockets, build)
    again = groups.ensure_static_group("sm_test_static", "SM test static", sockets, build)
    assert first == again and built == [first]
    assert first[groups.KEY_PROP] == "sm_test_static" and set(_inputs(first)) == {"x"}


def test_lights_key_names_each_light_and_its_type():
    light = bpy.data.objects["Light"]
    assert groups.lights_key([light]) == "Light:POINT"
    light.data.type = "SUN"
    assert groups.lights_key([light, light]) == "Light:SUN;Light:SUN"
