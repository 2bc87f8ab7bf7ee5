"""Shadow rays per pixel for the node groups: one visibility group per file, by the path
the running Blender has.

- From 5.1 on: the shader Raycast node (``ShaderNodeRaycast``). No OSL, any Cycles device:
  exact in Cycles; EEVEE traces it in screen space (only what the view shows can cast).
- Before: OSL's ``trace()`` (``osl_shadows``), which needs Cycles on the CPU with Open
  Shading Language on; elsewhere the group gives 1 (no shadow, never black).

Both take the light as the rigs give it (light_vector with light_w 1 for a position, 0 for
the way to a sun) and ignore hits nearer than ``MIN_DISTANCE`` to the point, as the OSL
script's ``mindist``: without it a plane's shared triangle edges shadow themselves.
``support`` says what a scene gets (the panel shows it; docs/shadows.md has the table).
"""

from __future__ import annotations

from ...core import frequencies
from . import nodes, osl_shadows
from ..reading import versions
from ..reading.sockets import socket_in, socket_out

MIN_DISTANCE = osl_shadows.MIN_DISTANCE
#: A sun's ray length (world units): beyond any scene, as the OSL script's 1e30.
SUN_RAY_LENGTH = 1e30

RAYCAST_GROUP_NAME = "SM Shadow Visibility (Raycast)"
RAYCAST_GROUP_KIND = "shadow_visibility_raycast"
#: Bumped when the Raycast group's nodes change, so an older file's group is rebuilt.
RAYCAST_VERSION = "1"


def uses_raycast() -> bool:
    """This Blender traces per-pixel shadows with the shader Raycast node (5.1+)."""
    return versions.has("shader_raycast")


def support(scene) -> tuple:
    """(kind, text): the per-pixel shadows this scene's engine gives: kind 'exact',
    'screen-space' (EEVEE's Raycast) or 'none'."""
    engine = scene.render.engine
    if uses_raycast():
        if engine == "CYCLES":
            return "exact", "Shadows: exact (Cycles, Raycast node)"
        if engine == versions.eevee_engine():
            return "screen-space", "Shadows: screen space only (EEVEE's Raycast; exact in Cycles)"
        return "none", "Shadows: none per pixel in this engine (Cycles or EEVEE)"
    cycles = getattr(scene, "cycles", None)
    if engine == "CYCLES" and cycles is not None:
        if osl_shadows.uses_osl(scene):
            return "exact", "Shadows: exact (Cycles, OSL shadow rays)"
        return "none", "Shadows: none (needs OSL on the CPU)"
    return "none", "Shadows: none per pixel in this engine (Cycles with OSL only)"


def warning(scene) -> str:
    """What a user who asked for per-pixel shadows must know in this scene, or ''."""
    kind, _ = support(scene)
    if kind == "exact":
        return ""
    if uses_raycast():
        if kind == "screen-space":
            return ("shadows per pixel in EEVEE come from its screen-space Raycast: only what "
                    "the view shows casts them; Cycles gives them exactly")
        return ("shadows per pixel need Cycles or EEVEE (the Raycast node); this engine "
                "gives none. Use 'Enable Shadows' in the Shading Models panel to switch")
    return osl_shadows.warning(scene)


def enable(scene) -> str:
    """Switch the scene to the engine the shadow nodes need; returns what was done."""
    if uses_raycast():
        scene.render.engine = "CYCLES"
        return "Cycles: per-pixel shadows on (Raycast node)"
    osl_shadows.enable(scene)
    return "Cycles, CPU, Open Shading Language: per-pixel shadows on"


#: Lights whose shadow node could not be made since ``failures.clear()`` (apply reports it).
failures: list = []
#: What apply says of them: only OSL's group can fail to be made.
NO_SOCKETS = ("Cycles could not compile the OSL shadow script (no sockets; in the bpy "
              "module the oslquery module must be importable, see docs/shadows.md): no "
              "shadows per pixel for {}")


def times_visibility(tree, rig_node, radiance, location):
    """``radiance`` (a vector socket) times the visibility of the light whose rig is
    ``rig_node``. Returns (socket, ok); ok False (and ``radiance`` unchanged) if the
    visibility group could not be made (OSL without sockets)."""
    visibility = visibility_socket(tree, rig_node, location)
    if visibility is None:
        return radiance, False
    return times(tree, radiance, visibility, (location[0] + 200, location[1])), True


def visibility_socket(tree, rig_node, location):
    """The visibility (a float socket: 1 lit, 0 in shadow) of the light whose rig is
    ``rig_node``, or None (recorded in ``failures``) if its group could not be made."""
    group = ensure_raycast_group() if uses_raycast() else osl_shadows.ensure_group()
    if group is None:
        failures.append(rig_node.label)
        return None
    node = tree.nodes.new("ShaderNodeGroup")
    node.node_tree = group
    node.label = f"shadow: {rig_node.label}"
    node.location = location
    tree.links.new(rig_node.outputs["light_vector"], node.inputs["light_vector"])
    tree.links.new(rig_node.outputs["light_w"], node.inputs["light_w"])
    return node.outputs["Visibility"]


def times(tree, radiance, visibility, location):
    """``radiance`` (a vector socket) times ``visibility``."""
    scale = tree.nodes.new("ShaderNodeVectorMath")
    scale.operation = "SCALE"
    scale.label = "x visibility"
    scale.location = location
    tree.links.new(radiance, socket_in(scale, "Vector"))
    tree.links.new(visibility, socket_in(scale, "Scale"))
    return socket_out(scale, "Vector")


def ensure_raycast_group():
    """``SM Shadow Visibility (Raycast)``: inputs light_vector, light_w; output Visibility,
    1 - Is Hit of a ray from the point towards the light: it starts MIN_DISTANCE along the
    ray and ends at the light (a position) or SUN_RAY_LENGTH on (a sun)."""
    def build(group):
        group.nodes.clear()
        nodes.sync_interface(group, [("OUTPUT", "Visibility", "NodeSocketFloat"),
                                     ("INPUT", "light_vector", "NodeSocketVector"),
                                     ("INPUT", "light_w", "NodeSocketFloat")])
        _RaycastBuilder(group).build()

    return nodes.versioned_group(RAYCAST_GROUP_NAME, RAYCAST_GROUP_KIND, RAYCAST_GROUP_NAME,
                                 RAYCAST_VERSION, build)


class _RaycastBuilder:
    """The nodes of the Raycast group, left to right."""

    def __init__(self, group):
        self.tree, self.x = group, -600

    def node(self, idname, **props):
        node = self.tree.nodes.new(idname)
        for name, value in props.items():
            setattr(node, name, value)
        node.location = (self.x, 0)
        self.x += 180
        return node

    def link(self, a, b):
        self.tree.links.new(a, b)

    def math(self, operation, a, b):
        node = self.node("ShaderNodeMath", operation=operation)
        for key, value in zip(("Value", "Value_001"), (a, b)):
            if isinstance(value, float):
                socket_in(node, key).default_value = value
            else:
                self.link(value, socket_in(node, key))
        return socket_out(node, "Value")

    def vector(self, operation, a, b=None, scale=None, out="Vector"):
        node = self.node("ShaderNodeVectorMath", operation=operation)
        self.link(a, socket_in(node, "Vector"))
        if b is not None:
            self.link(b, socket_in(node, "Vector_001"))
        if scale is not None:
            self.link(scale, socket_in(node, "Scale"))
        return socket_out(node, out)

    def build(self):
        given = self.node("NodeGroupInput")
        light_vector, light_w = given.outputs["light_vector"], given.outputs["light_w"]
        point = socket_out(self.node("ShaderNodeNewGeometry"), "Position")
        # to_light = light_vector - light_w P: the offset to a light, the way to a sun
        to_light = self.vector("SUBTRACT", light_vector,
                               self.vector("SCALE", point, scale=light_w))
        direction = self.vector("NORMALIZE", to_light)
        distance = self.vector("LENGTH", to_light, out="Value")
        # length = light_w (|to_light| - MIN_DISTANCE) + (1 - light_w) SUN_RAY_LENGTH
        near = self.math("MULTIPLY", light_w,
                         self.math("SUBTRACT", distance, float(MIN_DISTANCE)))
        far = self.math("MULTIPLY", self.math("SUBTRACT", 1.0, light_w), SUN_RAY_LENGTH)
        length = self.math("ADD", near, far)
        step = self.node("ShaderNodeVectorMath", operation="SCALE")
        self.link(direction, socket_in(step, "Vector"))
        socket_in(step, "Scale").default_value = MIN_DISTANCE
        start = self.vector("ADD", point, socket_out(step, "Vector"))
        ray = self.node("ShaderNodeRaycast")
        self.link(start, socket_in(ray, "Position"))
        self.link(direction, socket_in(ray, "Direction"))
        self.link(length, socket_in(ray, "Length"))
        visible = self.math("SUBTRACT", 1.0, socket_out(ray, "Is Hit"))
        self.link(visible, self.node("NodeGroupOutput").inputs["Visibility"])


def shadow_support(scene, frequency: str):
    """(kind, text): the shadows a user gets from this add-on at ``frequency`` in the
    scene's render engine: kind is 'exact' or 'none' (the table in docs/shadows.md)."""
    if frequency in frequencies.SOFTWARE:
        return "exact", "Shadows: exact (software pass, any engine)"
    return support(scene)

