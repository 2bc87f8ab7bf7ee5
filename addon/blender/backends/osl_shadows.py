"""Per-pixel shadows for the node groups in Cycles: an OSL script node per light.

    radiance = pixel_shadows.times_visibility(tree, rig_node, radiance_socket, location)

One shared node group (``SM Shadow Visibility``) holds the script node, compiled once per
file; each material has one group node per casting light. The script traces one ray from
the shading point towards the light's centre (or the sun)
with ``trace(P, dir, "mindist", MIN_DISTANCE, "maxdist", d)`` and outputs 0 where anything
is hit, 1 elsewhere; the light's term is multiplied by it (ambient is not). Its text is a
text datablock in the file and Cycles stores the compiled bytecode in the node, so a saved
file renders on a farm without the extension and with Python scripts off (OSL is not
Python). OSL runs on the CPU only: with GPU rendering or without Open Shading Language
enabled (Render Properties > Shading System), and in EEVEE, the group gives 1 everywhere,
so ``apply`` says so (docs/shadows.md has the engine table).

The Cycles add-on creates a script node's sockets when the script is assigned, and only
while the scene's engine is Cycles; in Blender 5.0 it needs the ``oslquery`` Python module,
which the ``bpy`` wheel ships under ``bpy/<version>/python/lib/python3.X/site-packages``
without putting it on ``sys.path`` (``ensure_oslquery`` does; Blender itself has it).
"""

from __future__ import annotations

import os
import sys

import bpy

from ..reading.sockets import socket_in, socket_out

TEXT_NAME = "SM shadow visibility.osl"

#: The distance along the ray below which OSL's trace() ignores hits (metres): without it
#: a plane's shared triangle edges shadow themselves (measured, docs/blender-notes.md).
MIN_DISTANCE = 1e-4

OSL_TEXT = f"""// Shading Models: 1 where something hides the light's centre from the shading point,
// else 0. light_vector / light_w: the light's position with w = 1, or the way to the sun
// with w = 0. (Occlusion rather than visibility: where OSL does not run, the node gives 0,
// and the group's 1 - Occlusion leaves the light unshadowed, never black.)
shader sm_shadow_occlusion(
    vector LightVector = 0,
    float LightW = 1,
    float MinDistance = {MIN_DISTANCE},
    output float Occlusion = 0)
{{
    vector to_light = LightVector - LightW * P;
    float reach = LightW > 0.5 ? length(to_light) : 1e30;
    Occlusion = trace(P, normalize(to_light), "mindist", MinDistance,
                      "maxdist", reach) ? 1.0 : 0.0;
}}
"""


def ensure_oslquery() -> bool:
    """Make the Cycles add-on's ``oslquery`` importable (the bpy wheel keeps it off
    sys.path); True if it is. Blender 4.2 does not use it (its C++ side reads scripts)."""
    try:
        import oslquery  # noqa: F401
        return True
    except ImportError:
        pass
    folder = os.path.join(bpy.utils.resource_path("LOCAL"), "python", "lib",
                          f"python{sys.version_info.major}.{sys.version_info.minor}",
                          "site-packages")
    if not os.path.isdir(os.path.join(folder, "oslquery")):
        return False
    # first on the path: its OpenImageIO must be the one oslquery was built against
    sys.path.insert(0, folder)
    try:
        import oslquery  # noqa: F401, F811
        return True
    except ImportError:
        sys.path.remove(folder)
        return False


def ensure_script():
    text = bpy.data.texts.get(TEXT_NAME)
    if text is None:
        text = bpy.data.texts.new(TEXT_NAME)
    if text.as_string().strip() != OSL_TEXT.strip():
        text.clear()
        text.write(OSL_TEXT)
    return text


#: The shared group holding the script node (one compile per file, not per material).
GROUP_NAME = "SM Shadow Visibility"
GROUP_KIND = "shadow_visibility"


def ensure_group():
    """``SM Shadow Visibility``: inputs light_vector, light_w; output Visibility; the script
    node inside, compiled once. None if Cycles could not give the script its sockets."""
    from . import nodes

    group = nodes.find_group(GROUP_NAME, GROUP_KIND)
    text = ensure_script()
    if group is not None and group.get(nodes.VERSION_PROP) == text.as_string():
        return group
    if group is None:
        group = bpy.data.node_groups.new(GROUP_NAME, "ShaderNodeTree")
        group[nodes.ID_PROP] = GROUP_NAME
        group[nodes.KIND_PROP] = GROUP_KIND
    group.nodes.clear()
    nodes.sync_interface(group, [("OUTPUT", "Visibility", "NodeSocketFloat"),
                                  ("INPUT", "light_vector", "NodeSocketVector"),
                                  ("INPUT", "light_w", "NodeSocketFloat")])
    ensure_oslquery()
    script = group.nodes.new("ShaderNodeScript")
    script.mode = "INTERNAL"
    render = bpy.context.scene.render
    engine = render.engine
    try:
        render.engine = "CYCLES"  # the add-on compiles the script only for its own engine
        script.script = text
    finally:
        render.engine = engine
    if "Occlusion" not in script.outputs or "LightVector" not in script.inputs:
        bpy.data.node_groups.remove(group)
        return None
    script.inputs["MinDistance"].default_value = MIN_DISTANCE
    inputs, outputs = group.nodes.new("NodeGroupInput"), group.nodes.new("NodeGroupOutput")
    inputs.location, outputs.location = (-300, 0), (450, 0)
    group.links.new(inputs.outputs["light_vector"], script.inputs["LightVector"])
    group.links.new(inputs.outputs["light_w"], script.inputs["LightW"])
    visible = group.nodes.new("ShaderNodeMath")
    visible.operation = "SUBTRACT"
    visible.label = "visibility = 1 - occlusion"
    visible.location = (250, 0)
    one, occlusion = socket_in(visible, "Value"), socket_in(visible, "Value_001")
    one.default_value = 1.0
    occlusion.default_value = 0.0  # what a link from a script that does not run gives
    group.links.new(script.outputs["Occlusion"], occlusion)
    group.links.new(socket_out(visible, "Value"), outputs.inputs["Visibility"])
    group[nodes.VERSION_PROP] = text.as_string()
    return group


def uses_osl(scene) -> bool:
    """The scene renders its script nodes: Cycles, on the CPU, with OSL on."""
    cycles = getattr(scene, "cycles", None)
    return (scene.render.engine == "CYCLES" and cycles is not None
            and bool(cycles.shading_system) and cycles.device == "CPU")


def warning(scene) -> str:
    """What a user who asked for per-pixel shadows must know in this scene, or ''."""
    if uses_osl(scene):
        return ""
    return ("shadows per pixel need Cycles on the CPU with Open Shading Language (Render "
            "Properties > Shading System); without it the shadow nodes give no shadow. "
            "Use 'Enable Shadows' in the Shading Models panel to switch")


def enable(scene) -> None:
    """Switch the scene to what the shadow nodes need: Cycles, CPU, OSL."""
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.shading_system = True
