"""light_rigs: one shared group per light, of the light's kind, driven by the light."""

import bpy
import pytest

from addon.blender.backends import light_rigs, nodes
from addon.blender.backends.light_rigs import RIG_OUTPUTS, ensure_light_rig


def _outputs(group):
    return {item.name: item.socket_type for item in group.interface.items_tree
            if item.item_type == "SOCKET" and item.in_out == "OUTPUT"}


def _default(group, name):
    return group.interface.items_tree[name].default_value


@pytest.mark.parametrize("kind, w, spot, area", [("POINT", 1, 0, 0), ("SUN", 0, 0, 0),
                                                 ("SPOT", 1, 1, 0), ("AREA", 1, 0, 1)])
def test_a_rig_has_the_prelude_outputs_and_the_light_kinds_constants(kind, w, spot, area):
    light = bpy.data.objects["Light"]
    light.data.type = kind
    group = ensure_light_rig(light)
    assert group.name == "SM Light Light" and group.bl_idname == "ShaderNodeTree"
    assert group[nodes.ID_PROP] == "Light" and group[nodes.KIND_PROP] == light_rigs.LIGHT_KIND
    assert _outputs(group) == RIG_OUTPUTS
    assert (_default(group, "light_w"), _default(group, "light_is_spot"),
            _default(group, "light_is_area")) == (w, spot, area)


def test_without_rebuild_the_rig_is_reused_until_the_light_changes_type():
    light = bpy.data.objects["Light"]
    group = ensure_light_rig(light)
    marker = group.nodes.new("NodeFrame")
    marker.name = "marker"
    assert ensure_light_rig(light, rebuild=False) == group and "marker" in group.nodes
    light.data.type = "SUN"
    assert ensure_light_rig(light, rebuild=False) == group  # rebuilt in place
    assert "marker" not in group.nodes and _default(group, "light_w") == 0
    assert len([g for g in bpy.data.node_groups if nodes.is_ours(g, light_rigs.LIGHT_KIND)]) == 1


def test_the_shader_rigs_drivers_read_the_lights_transform_power_colour_and_cone():
    light = bpy.data.objects["Light"]
    light.data.type = "SPOT"
    group = ensure_light_rig(light)
    targets = {}
    for fcurve in group.animation_data.drivers:
        node = fcurve.data_path.split('"')[1]
        target = fcurve.driver.variables[0].targets[0]
        targets[node] = (target.id, target.data_path or target.transform_type)
    assert targets["energy"] == (light.data, "energy")
    assert targets["color_g"] == (light.data, "color[1]")
    assert targets["spot_blend"] == (light.data, "spot_blend")
    assert targets["location_z"] == (light, "LOC_Z") and targets["rotation_x"] == (light, "ROT_X")
    assert len(targets) == 12  # 3 location, 3 rotation, energy, 3 colour, 2 cone


def test_a_geometry_nodes_rig_reads_the_light_through_object_info_and_shares_settings():
    light = bpy.data.objects["Light"]
    shader = ensure_light_rig(light)
    rig = ensure_light_rig(light, tree_type="GeometryNodeTree")
    assert rig != shader and rig.name == "SM GN Light Light"
    assert _outputs(rig) == RIG_OUTPUTS
    info = [n for n in rig.nodes if n.bl_idname == "GeometryNodeObjectInfo"]
    assert len(info) == 1 and info[0].inputs["Object"].default_value == light
    second = bpy.data.objects.new("Second", bpy.data.lights.new("Second", "SPOT"))
    other = ensure_light_rig(second, tree_type="GeometryNodeTree")
    settings = {n.node_tree for g in (rig, other) for n in g.nodes if n.bl_idname == "GeometryNodeGroup"}
    assert [g.name for g in settings] == ["SM GN Light Settings"]
