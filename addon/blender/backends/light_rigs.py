"""Light rigs: one shared node group per light, driven by the light object itself, that
gives every model group its prelude inputs (light_vector, light_w, light_color and the
spot's cone). Shader rigs read the light's transform through drivers, Geometry Nodes rigs
through Object Info; both share the power, colour and cone part, emitted from
``lighting.LIGHT_SETTINGS_TEXT``. Used by the materials and by the Geometry Nodes backend."""

from __future__ import annotations

import hashlib

import bpy

from ...core import lighting
from . import nodes
from ..reading.sockets import XYZ, socket_in, socket_out

#: The kind of a light rig group (``nodes.KIND_PROP``).
LIGHT_KIND = "light"


RIG_OUTPUTS = {"light_vector": "NodeSocketVector", "light_w": "NodeSocketFloat",
               "light_color": "NodeSocketColor", "spot_direction": "NodeSocketVector",
               "spot_cos_half_angle": "NodeSocketFloat", "spot_smooth": "NodeSocketFloat",
               "light_is_spot": "NodeSocketFloat", "light_is_area": "NodeSocketFloat"}


def _driven_value(tree, name, location, driver_target):
    """A Value node named ``name`` whose value is a SUM driver of one variable."""
    node = tree.nodes.new("ShaderNodeValue")
    node.name = node.label = name
    node.location = location
    fcurve = socket_out(node, "Value").driver_add("default_value")
    driver = fcurve.driver
    driver.type = "SUM"
    while driver.variables:
        driver.variables.remove(driver.variables[0])
    for modifier in list(fcurve.modifiers):
        fcurve.modifiers.remove(modifier)
    variable = driver.variables.new()
    variable.name = "v"
    kind, id_data, what = driver_target
    target = variable.targets[0]
    if kind == "TRANSFORMS":
        variable.type = "TRANSFORMS"
        target.id = id_data
        target.transform_type = what
        target.transform_space = "WORLD_SPACE"
        target.rotation_mode = "XYZ"
    else:
        variable.type = "SINGLE_PROP"
        target.id_type = "LIGHT"
        target.id = id_data
        target.data_path = what
    return node


def _light_transform(tree, light_obj):
    """Shader rigs: the light's world location and -Z axis from TRANSFORMS drivers.
    Returns (position, axis) output sockets."""
    frame_transform = tree.nodes.new("NodeFrame")
    frame_transform.label = f"{light_obj.name}: world location and -Z axis"
    loc = [_driven_value(tree, f"location_{a}", (0, -80 * i), ("TRANSFORMS", light_obj, f"LOC_{a.upper()}"))
           for i, a in enumerate("xyz")]
    rot = [_driven_value(tree, f"rotation_{a}", (0, -300 - 80 * i), ("TRANSFORMS", light_obj, f"ROT_{a.upper()}"))
           for i, a in enumerate("xyz")]
    position = tree.nodes.new("ShaderNodeCombineXYZ")
    position.location = (200, 0)
    euler = tree.nodes.new("ShaderNodeCombineXYZ")
    euler.location = (200, -300)
    for i in range(3):
        tree.links.new(socket_out(loc[i], "Value"), socket_in(position, XYZ[i]))
        tree.links.new(socket_out(rot[i], "Value"), socket_in(euler, XYZ[i]))
    rotate = tree.nodes.new("ShaderNodeVectorRotate")
    rotate.rotation_type = "EULER_XYZ"
    rotate.location = (400, -300)
    rotate.inputs["Vector"].default_value = (0.0, 0.0, -1.0)
    tree.links.new(socket_out(euler, "Vector"), rotate.inputs["Rotation"])
    axis = tree.nodes.new("ShaderNodeVectorMath")
    axis.operation = "NORMALIZE"
    axis.location = (600, -300)
    tree.links.new(socket_out(rotate, "Vector"), socket_in(axis, "Vector"))
    for node in (*loc, *rot, position, euler, rotate, axis):
        node.parent = frame_transform
    return socket_out(position, "Vector"), socket_out(axis, "Vector")


def _light_transform_geometry_nodes(tree, light_obj):
    """Geometry Nodes rigs: the light's world location and normalized -Z axis of its world
    matrix from an Object Info node (as ``scene.light_from_object`` reads them), so scale
    and shear from parents are followed exactly. Returns (position, axis) sockets."""
    frame_transform = tree.nodes.new("NodeFrame")
    frame_transform.label = f"{light_obj.name}: world location and -Z axis (Object Info)"
    info = tree.nodes.new("GeometryNodeObjectInfo")
    info.transform_space = "ORIGINAL"
    info.inputs["Object"].default_value = light_obj
    info.location = (0, -100)
    direction = tree.nodes.new("FunctionNodeTransformDirection")
    direction.location = (250, -300)
    direction.inputs["Direction"].default_value = (0.0, 0.0, -1.0)
    tree.links.new(info.outputs["Transform"], direction.inputs["Transform"])
    axis = tree.nodes.new("ShaderNodeVectorMath")
    axis.operation = "NORMALIZE"
    axis.location = (450, -300)
    tree.links.new(socket_out(direction, "Direction"), socket_in(axis, "Vector"))
    for node in (info, direction, axis):
        node.parent = frame_transform
    return info.outputs["Location"], socket_out(axis, "Vector")


LIGHT_SETTINGS_KIND = "light_settings"


def ensure_light_settings_group(tree_type="ShaderNodeTree"):
    """``SM Light Settings`` (``SM GN Light Settings`` for Geometry Nodes): a light's
    power, colour and cone as the prelude's inputs, emitted from
    ``lighting.LIGHT_SETTINGS_TEXT`` by the models' emitter; one group per node system,
    shared by every light rig."""
    version = f"{nodes.EMITTER_VERSION}:{hashlib.sha256(lighting.LIGHT_SETTINGS_TEXT.encode()).hexdigest()[:16]}"
    def build(group):
        formula = lighting.light_settings()
        outputs = {name: formula.names[name] for name in lighting.LIGHT_SETTINGS_OUTPUTS}
        lines = lighting.LIGHT_SETTINGS_TEXT.splitlines()
        terms = [(name, expr, (lines[formula.lines[name] - 1].strip() if formula.lines.get(name)
                               else name)[:63]) for name, expr in formula.names.items()]
        plan = nodes.GroupPlan(outputs, terms, dict(lighting.LIGHT_SETTINGS_INPUTS))
        wanted = [("OUTPUT", name, nodes.SOCKET_TYPES[expr.type]) for name, expr in outputs.items()]
        wanted += [("INPUT", name, nodes.SOCKET_TYPES[t])
                   for name, t in lighting.LIGHT_SETTINGS_INPUTS.items()]
        nodes.sync_interface(group, wanted)
        group.nodes.clear()
        nodes.TreeEmitter(group, plan).emit()

    prefix = "SM GN" if tree_type == "GeometryNodeTree" else "SM"
    return nodes.versioned_group("lighting", LIGHT_SETTINGS_KIND, f"{prefix} Light Settings",
                                 version, build, tree_type)


#: Light rigs per node system: (tree type, name prefix, transform builder).
RIG_TREES = {"ShaderNodeTree": ("SM Light", _light_transform),
             "GeometryNodeTree": ("SM GN Light", _light_transform_geometry_nodes)}


def ensure_light_rig(light_obj, rebuild=True, tree_type="ShaderNodeTree"):
    """The shared group that gives ``light_obj``'s prelude inputs. ``rebuild``: build it
    anew (``apply`` does so once per call, so a changed light type or a light re-created
    under the same name is picked up); otherwise an existing group of the light's type is
    reused, so that many materials share one rig at the cost of one. ``tree_type``: a
    shader rig (drivers on the transform) or a Geometry Nodes rig (Object Info); the
    power, colour and cone part is the same nodes in both."""
    prefix, transform = RIG_TREES[tree_type]
    group = nodes.find_group(light_obj.name, LIGHT_KIND, tree_type)
    version = f"{nodes.EMITTER_VERSION}:{light_obj.data.type}"
    if group is not None and not rebuild and group.get(nodes.VERSION_PROP) == version:
        return group
    if group is None:
        group = bpy.data.node_groups.new(f"{prefix} {light_obj.name}", tree_type)
        group[nodes.ID_PROP] = light_obj.name
        group[nodes.KIND_PROP] = LIGHT_KIND
    group[nodes.VERSION_PROP] = version
    if group.animation_data:
        group.animation_data_clear()
    group.nodes.clear()
    nodes.sync_interface(group, [("OUTPUT", n, t) for n, t in RIG_OUTPUTS.items()])
    tree, data, kind = group, light_obj.data, light_obj.data.type
    out = tree.nodes.new("NodeGroupOutput")
    out.location = (900, 0)

    position, axis = transform(tree, light_obj)

    tree.links.new(axis, out.inputs["spot_direction"])
    if kind == "SUN":
        towards = tree.nodes.new("ShaderNodeVectorMath")
        towards.operation = "SCALE"
        socket_in(towards, "Scale").default_value = -1.0
        towards.location = (750, -200)
        towards.label = "towards the sun"
        tree.links.new(axis, socket_in(towards, "Vector"))
        tree.links.new(socket_out(towards, "Vector"), out.inputs["light_vector"])
        out.inputs["light_w"].default_value = 0.0
    else:
        tree.links.new(position, out.inputs["light_vector"])
        out.inputs["light_w"].default_value = 1.0
    group.interface.items_tree["light_w"].default_value = out.inputs["light_w"].default_value

    out.inputs["light_is_spot"].default_value = 1.0 if kind == "SPOT" else 0.0
    out.inputs["light_is_area"].default_value = 1.0 if kind == "AREA" else 0.0
    group.interface.items_tree["light_is_spot"].default_value = out.inputs["light_is_spot"].default_value
    group.interface.items_tree["light_is_area"].default_value = out.inputs["light_is_area"].default_value

    # Power, colour and cone: lighting.LIGHT_SETTINGS_TEXT emitted as a group, fed by
    # drivers on the light's settings (the numpy pass folds the same formula).
    frame_settings = tree.nodes.new("NodeFrame")
    frame_settings.label = f"{light_obj.name}: power, colour and cone (lighting.LIGHT_SETTINGS)"
    settings = tree.nodes.new("GeometryNodeGroup" if tree_type == "GeometryNodeTree"
                              else "ShaderNodeGroup")
    settings.node_tree = ensure_light_settings_group(tree_type)
    settings.location = (500, -700)
    settings.inputs["intensity_per_unit"].default_value = lighting.INTENSITY_PER_UNIT[kind]
    energy = _driven_value(tree, "energy", (0, -600), ("SINGLE_PROP", data, "energy"))
    color = [_driven_value(tree, f"color_{c}", (0, -700 - 80 * i), ("SINGLE_PROP", data, f"color[{i}]"))
             for i, c in enumerate("rgb")]
    rgb = tree.nodes.new("ShaderNodeCombineXYZ")
    rgb.location = (250, -700)
    for i in range(3):
        tree.links.new(socket_out(color[i], "Value"), socket_in(rgb, XYZ[i]))
    tree.links.new(socket_out(energy, "Value"), settings.inputs["energy"])
    tree.links.new(socket_out(rgb, "Vector"), settings.inputs["color"])
    tree.links.new(settings.outputs["light_color"], out.inputs["light_color"])
    driven = [energy, *color, rgb]
    if kind == "SPOT":
        for k, name in enumerate(("spot_size", "spot_blend")):
            value = _driven_value(tree, name, (250, -1000 - 80 * k), ("SINGLE_PROP", data, name))
            tree.links.new(socket_out(value, "Value"), settings.inputs[name])
            driven.append(value)
        for name in ("spot_cos_half_angle", "spot_smooth"):
            tree.links.new(settings.outputs[name], out.inputs[name])
    for node in (*driven, settings):
        node.parent = frame_settings
    return group


# --------------------------------------------------------------------------------------
# The software pass group and the traced group
