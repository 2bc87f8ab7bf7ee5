"""The modifier's tree: world-space positions and normals (or object space for a rigid
transform), the viewer, the light rigs, the shading groups, shadows, their sum and the store
of the colour attribute; degenerate and non-finite points black as in the numpy pass."""

from __future__ import annotations



from ....core import frequencies
from ....core.models import Model
from ....core.numerics import DEGENERATE_FACE_RELATIVE_AREA, SELF_HIT_RELATIVE_DISTANCE
from .. import light_rigs, nodes
from ..node_build import math_node
from ...reading.sockets import XYZ, socket_in, socket_out
from .casters import Caster, Shadows, object_info, split_casters
from .groups import (banded_key, banded_name, ensure_light_group, ensure_result_group,
                     ensure_shared_group, ensure_tree, lights_key, parameter_sockets)
from .ours import FREQUENCY_LABELS, MODIFIER_KIND
from ....core import models
from ....core.node_plans import (FAST_FALLOFF, LIGHT_SOCKETS, reads_view, shared_plan,
                                 summed_terms, variants)
from .primitives import (SWITCH_TYPES, TREE, is_rigid, link, matrix_columns, matrix_times,
                         new_node, normal_source, rigid_switch, vector_math)
from .shadow_rays import scene_scale, visibility


ATTRIBUTES = frequencies.ATTRIBUTES



#: What the viewer is, for models that read V: (view_w, how the tree finds view_vector).
VIEW_MODES = {"perspective": 1.0, "orthographic": 0.0, "fixed": 1.0}

def modifier_key(model: Model, frequency: str, domain: str, light_objects, view_mode: str,
                 camera_position=(0.0, 0.0, 10.0), shadows: Shadows | None = None,
                 bands: str = "") -> str:
    """What a modifier tree is built for: a tree of another key is another tree (the
    shadows part names the casting lights and the casters: toggling a light's Cast Shadow
    or an object's shadow visibility, adding or removing a caster changes it; ``bands``:
    the look's colour bands, ``node_plans.banded``)."""
    uses_view = reads_view(model)
    return (f"{banded_key(model, bands)}|{frequency}|{domain}|{lights_key(light_objects)}|"
            f"{view_mode if uses_view else '-'}|{tuple(camera_position) if uses_view else ''}"
            f"{shadows.key() if shadows is not None else ''}")

def ensure_modifier_tree(model: Model, frequency: str, domain: str, light_objects,
                         view_mode: str, camera_position=(0.0, 0.0, 10.0),
                         shadows: Shadows | None = None, bands: str = ""):
    """The modifier's tree: world-space geometry, rigs, the shading group, shadow rays,
    the store (``_TreeBuilder``, one method per stage). ``model``: as ``node_plans.banded``
    gives it for the look, ``bands`` its key."""
    light_objects = list(light_objects)
    shadows = shadows if shadows is not None and shadows.any else None
    key = modifier_key(model, frequency, domain, light_objects, view_mode, camera_position,
                       shadows, bands)
    builder = _TreeBuilder(model, frequency, domain, light_objects, view_mode,
                           camera_position, shadows, bands)
    names = ", ".join(o.name for o in light_objects) or "no lights"
    name = banded_name(f"SM GN Modifier {model.name} {FREQUENCY_LABELS[frequency]}", bands)
    name = f"{name} ({names})"[:63]
    return ensure_tree(MODIFIER_KIND, key, name, model, builder.build)


class _TreeBuilder:
    """Builds one modifier tree; each stage leaves the sockets the next ones read."""

    def __init__(self, model, frequency, domain, light_objects, view_mode, camera_position,
                 shadows, bands=""):
        self.model, self.frequency, self.domain = model, frequency, domain
        self.bands = bands
        self.summed = summed_terms(model)  # the result formula's sums, or [] (Radiance)
        self.light_objects, self.view_mode = light_objects, view_mode
        self.camera_position, self.shadows = camera_position, shadows
        self.kinds = [lighting_kind(o) for o in light_objects]
        self.view_w = VIEW_MODES[view_mode] if reads_view(model) else 1.0

    def build(self, tree):
        self.tree = tree
        self.interface()
        self.world_space()
        self.sources()
        ambient = self.shared()
        self.shadow_casters()
        # without a result formula the sum starts at the ambient term, as the numpy pass's
        totals = {n: None for n in self.summed} if self.summed else {"Radiance": ambient}
        for index, light in enumerate(self.light_objects):
            totals = self.add_light(index, light, totals)
        self.store(self.result(totals, ambient) if self.summed else totals["Radiance"])

    def result(self, totals, ambient):
        """The model's result formula on the lights' sums (a sum no light made is 0)."""
        node = new_node(self.tree, "GeometryNodeGroup", (50, 150), f"{self.model.name}: result")
        node.node_tree = ensure_result_group(self.model, self.bands)
        sums = {models.summed_input(n): totals[n] for n in self.summed}
        self.feed(node, {**{k: v for k, v in sums.items() if v is not None},
                         models.AMBIENT_LIGHT: ambient})
        return node.outputs["Radiance"]

    def interface(self):
        tree, model = self.tree, self.model
        wanted = [("OUTPUT", "Geometry", "NodeSocketGeometry"),
                  ("INPUT", "Geometry", "NodeSocketGeometry")] + parameter_sockets(model)
        sockets = nodes.sync_interface(tree, wanted)
        for name, spec in model.inputs.items():
            nodes.configure_input(sockets[("INPUT", name)], spec)
        if tree.animation_data:
            tree.animation_data_clear()
        tree.nodes.clear()
        self.group_in = new_node(tree, "NodeGroupInput", (-1700, 300))
        self.group_out = new_node(tree, "NodeGroupOutput", (900, 300))

    def world_space(self):
        """Positions and normals in world space as the numpy pass (the inverse transpose
        for normals), the object's matrix columns and whether it is rigid."""
        tree = self.tree
        frame = self.frame = new_node(tree, "NodeFrame", (0, 0), "world space: positions and "
                                      "normals as the numpy pass (inverse transpose for normals)")
        self_object = new_node(tree, "GeometryNodeSelfObject", (-1900, -100))
        info = new_node(tree, "GeometryNodeObjectInfo", (-1750, -100), transform_space="ORIGINAL")
        link(tree, socket_out(self_object, "Self Object"), info.inputs["Object"])
        position = new_node(tree, "GeometryNodeInputPosition", (-1600, 0))
        invert = new_node(tree, "FunctionNodeInvertMatrix", (-1750, -400))
        transpose = new_node(tree, "FunctionNodeTransposeMatrix", (-1600, -400))
        link(tree, info.outputs["Transform"], socket_in(invert, "Matrix"))
        link(tree, socket_out(invert, "Matrix"), socket_in(transpose, "Matrix"))
        for node in (self_object, info, position, invert, transpose):
            node.parent = frame
        self.transform = info.outputs["Transform"]
        self.position = socket_out(position, "Position")
        world = matrix_columns(tree, self.transform, (-1600, 300), frame)
        normal_columns = matrix_columns(tree, socket_out(transpose, "Matrix"), (-1600, -600),
                                        frame, 3)
        self.local = matrix_columns(tree, invert.outputs["Matrix"], (-1600, -1000), frame)
        self.normal = normal_source(tree)
        self.rigid = is_rigid(tree, world, (-1200, 800), frame)
        self.world_p = matrix_times(tree, world, self.position, True, (-1200, 200),
                                    "P (world)", frame)
        self.world_n = matrix_times(tree, normal_columns, self.normal, False, (-1200, -300),
                                    "normal (world)", frame)

    def object_space(self, socket, translate, label, y):
        """A single value in world space, in object space (for the rigid branch)."""
        return matrix_times(self.tree, self.local, socket, translate, (-900, y), label,
                            self.frame)

    def sources(self):
        """What the shading groups read: P, the normal and the viewer (object space where
        the transform is rigid), and the model's parameters."""
        tree, rigid = self.tree, self.rigid
        view_socket = view_vector_socket(tree, self.view_mode, self.camera_position)
        self.inputs = {"P": rigid_switch(tree, rigid, self.world_p, self.position,
                                         (-700, 100), "P"),
                       "normal": rigid_switch(tree, rigid, self.world_n, self.normal,
                                              (-700, -100), "normal")}
        if view_socket is not None:
            self.inputs["view_vector"] = rigid_switch(
                tree, rigid, view_socket,
                self.object_space(view_socket, self.view_mode != "orthographic",
                                  "viewer (object)", 600),
                (-700, 400), "view_vector")
        self.inputs.update({n: self.group_in.outputs[n] for n in self.model.inputs})

    def light_sources(self, rig, kind, y, used):
        """The rig's outputs, position and directions in object space when rigid."""
        found = {n: rig.outputs[n] for n in LIGHT_SOCKETS}
        for name, translate in (("light_vector", kind != "SUN"), ("spot_direction", False)):
            if name not in used:
                continue
            found[name] = rigid_switch(self.tree, self.rigid, rig.outputs[name],
                                       self.object_space(rig.outputs[name], translate,
                                                         f"{name} (object)", y),
                                       (-400, y), name)
        return found

    def feed(self, node, extra):
        for socket in node.inputs:
            source = extra.get(socket.name, self.inputs.get(socket.name))
            if source is not None:
                link(self.tree, source, socket)
            elif socket.name == "view_vector":
                socket.default_value = tuple(self.camera_position)

    def shared(self):
        """The shared group (what no light reads), and for a rigid transform its unit-normal
        variant where it differs; returns the ambient term, the sum's start."""
        tree, model, kinds, view_w = self.tree, self.model, self.kinds, self.view_w
        shared = new_node(tree, "GeometryNodeGroup", (-500, 200), f"{model.name}: shared")
        shared.node_tree = ensure_shared_group(model, kinds, view_w, bands=self.bands)
        self.feed(shared, {})
        self.shared_out = {s.name: s for s in shared.outputs}
        # rigid: the normals are unit, N = normalize(normal) is skipped (3.7 ms per million
        # points); only the outputs that differ are switched
        general = shared_plan(model, kinds, view_w).outputs
        unit = shared_plan(model, kinds, view_w, unit_normals=True).outputs
        if any(unit[n] is not general[n] for n in general):
            unit_shared = new_node(tree, "GeometryNodeGroup", (-500, 500),
                                   f"{model.name}: shared (unit normals)")
            unit_shared.node_tree = ensure_shared_group(model, kinds, view_w, True, self.bands)
            self.feed(unit_shared, {})
            for number, name in enumerate(n for n in general if unit[n] is not general[n]):
                self.shared_out[name] = rigid_switch(
                    tree, self.rigid, self.shared_out[name], unit_shared.outputs[name],
                    (-300, 500 - 100 * number), name, SWITCH_TYPES[self.shared_out[name].type])
        return self.shared_out["Ambient"]

    def shadow_casters(self):
        """The casters' geometry (the mesh itself, the others separate or joined), the
        self-hit distance and the own-face rule's index; nothing without shadows."""
        shadows, tree = self.shadows, self.tree
        if shadows is None:
            return
        frame = self.shadow_frame = new_node(tree, "NodeFrame", (0, 0), "shadows: one Raycast "
                                             "per light per caster, the numpy pass's self-hit rule")
        casters = self.casters = []
        if shadows.self_casts:  # its own evaluated geometry: no Object Info of itself
            casters.append(Caster(self.group_in.outputs["Geometry"], self.transform))
        separate, joined = split_casters(shadows.occluders)
        for number, (occluder, proxy) in enumerate(separate):
            other = object_info(tree, occluder, proxy, "ORIGINAL",
                                (-1700, -2600 - 600 * number), frame)
            casters.append(Caster(other.outputs["Geometry"], other.outputs["Transform"]))
        if joined:  # in this object's space (Relative), so its transform is this one's
            join = new_node(tree, "GeometryNodeJoinGeometry", (-1500, -2600 - 600 * len(
                separate)), f"{len(joined)} small casters, joined")
            join.parent = frame
            for number, (occluder, proxy) in enumerate(joined):
                other = object_info(tree, occluder, proxy, "RELATIVE",
                                    (-1700, -2600 - 600 * len(separate) - 200 * number), frame)
                link(tree, other.outputs["Geometry"], socket_in(join, "Geometry"))
            casters.append(Caster(socket_out(join, "Geometry"), self.transform))
        scale = scene_scale(tree, casters, (-1500, -1500), frame)
        # the own-face rule on the shaded mesh itself: flat, a face never shadows its
        # centroid (the Index there is the face's: the colour is evaluated on the face
        # domain, Field on Domain below); Gouraud, no face around a vertex shadows it
        # (the Index is the vertex's, or on the corner domain the corner's, whose
        # vertex Vertex of Corner gives)
        self.own_face = self.own_vertex = None
        if shadows.self_casts:
            index = new_node(tree, "GeometryNodeInputIndex", (-1500, -1800), "own index")
            index.parent = frame
            if self.frequency == "flat":
                self.own_face = socket_out(index, "Index")
            elif self.domain == "POINT":
                self.own_vertex = socket_out(index, "Index")
            else:
                of = new_node(tree, "GeometryNodeVertexOfCorner", (-1300, -1800), "own vertex")
                of.parent = frame
                link(tree, socket_out(index, "Index"), of.inputs["Corner Index"])
                self.own_vertex = of.outputs["Vertex Index"]
        self.min_distance = math_node(tree, "MULTIPLY", scale, SELF_HIT_RELATIVE_DISTANCE,
                                      (-100, -1500), "self-hit distance", frame)

    def add_light(self, index, light, totals):
        """``totals`` (per output of the light groups, ``light_outputs``) plus this light's:
        its rig, its shading group (per falloff variant), times its visibility where it
        casts shadows."""
        tree, model, kind = self.tree, self.model, self.kinds[index]
        y = -250 - 300 * index
        rig = new_node(tree, "GeometryNodeGroup", (-500, y), light.name)
        rig.node_tree = light_rigs.ensure_light_rig(light, rebuild=False, tree_type=TREE)
        instances = {name: [] for name in totals}
        for number, falloff in enumerate(variants(model, kind)):
            one = new_node(tree, "GeometryNodeGroup", (-250, y - 150 * number),
                           f"{model.name}: {light.name}" + (f" ({falloff})" if falloff else ""))
            one.node_tree = ensure_light_group(model, kind, self.view_w, falloff, self.bands)
            one.width = 220
            moved = self.light_sources(rig, kind, y, {s.name for s in one.inputs})
            self.feed(one, {**self.shared_out, **moved})
            for name in totals:
                instances[name].append(one.outputs[name])
        visible = None
        if self.shadows is not None and self.shadows.casting[index]:
            visible = visibility(tree, self.casters, rig.outputs["light_vector"], kind,
                                 self.world_p, self.min_distance, (100, -2000 - 1500 * index),
                                 self.shadow_frame, self.own_face, self.own_vertex)
        summed = {}
        for number, (name, total) in enumerate(totals.items()):
            radiance = instances[name][0]
            if len(instances[name]) > 1:
                radiance = falloff_switch(tree, self.group_in.outputs["falloff"], model,
                                          instances[name], (-50, y - 60 * number))
            if visible is not None:
                radiance = vector_math(tree, "SCALE", radiance, visible, (-50, y - 100),
                                       f"{light.name} x visibility")
            if total is None:
                summed[name] = radiance
                continue
            add = new_node(tree, "ShaderNodeVectorMath", (0, y - 60 * number),
                           f"+ {light.name}", operation="ADD")
            link(tree, total, socket_in(add, "Vector"))
            link(tree, radiance, socket_in(add, "Vector_001"))
            summed[name] = socket_out(add, "Vector")
        return summed

    def store(self, total):
        """max(total, 0), black where the numpy pass is, into the colour attribute."""
        tree, frequency = self.tree, self.frequency
        clamp = new_node(tree, "ShaderNodeVectorMath", (150, 0), "max(colour, 0)",
                         operation="MAXIMUM")
        link(tree, total, socket_in(clamp, "Vector"))
        socket_in(clamp, "Vector_001").default_value = (0.0, 0.0, 0.0)
        color = black_where_bad(tree, socket_out(clamp, "Vector"), self.position, self.normal,
                                self.group_in.outputs["Geometry"], frequency, (300, 0))
        if frequency == "flat":
            on_faces = new_node(tree, "GeometryNodeFieldOnDomain", (150, 0),
                                "per face: centroid, true normal", domain="FACE",
                                data_type="FLOAT_COLOR")
            link(tree, color, socket_in(on_faces, "Value"))
            color = socket_out(on_faces, "Value")
        # flat: one colour per face, stored per corner as the numpy pass stores it (a FACE
        # attribute is not a colour attribute: Workbench and the viewport could not show it)
        store = new_node(tree, "GeometryNodeStoreNamedAttribute", (450, 300),
                         data_type="FLOAT_COLOR",
                         domain="CORNER" if frequency == "flat" else self.domain)
        store.inputs["Name"].default_value = ATTRIBUTES[frequency]
        link(tree, self.group_in.outputs["Geometry"], store.inputs["Geometry"])
        link(tree, color, socket_in(store, "Value"))
        link(tree, socket_out(store, "Geometry"), self.group_out.inputs["Geometry"])


def black_where_bad(tree, color, position, normal, geometry, frequency, location):
    """``color``, black where the numpy pass makes a point black (``shading.shade_points``):
    a zero normal, a non-finite position, normal or colour (x . 0 is NaN exactly for
    those), and for flat a degenerate face: ``geometry.degenerate_faces``'s bound, twice
    the face's area times its normal's largest component (Newell's |n|_max) at most
    DEGENERATE_FACE_RELATIVE_AREA times the mesh's squared extent (the numpy pass tests
    the face's own extent: a superset, see docs/geometry-nodes.md)."""
    x, y = location
    frame = new_node(tree, "NodeFrame", (x, y), "black where the numpy pass is: zero normal, "
                                             "non-finite, degenerate face")
    made = []

    def vector(operation, a, b, dy):
        node = new_node(tree, "ShaderNodeVectorMath", (x, y - dy), operation=operation)
        link(tree, a, socket_in(node, "Vector"))
        if isinstance(b, tuple):
            socket_in(node, "Vector_001").default_value = b
        elif b is not None:
            link(tree, b, socket_in(node, "Vector_001"))
        made.append(node)
        return socket_out(node, "Value" if operation in ("DOT_PRODUCT", "LENGTH") else "Vector")

    def math(operation, a, b, dy):
        out = math_node(tree, operation, a, b, (x + 200, y - dy), frame=frame)
        return out

    zero = (0.0, 0.0, 0.0)
    # position + normal is finite exactly where both are: the normal (object space,
    # Blender's) is unit or zero, too small to overflow any finite position. A float3 add
    # costs 0.5 ms per million points here, a dot product 1.3, an absolute value 2.
    nan_if_bad = math("ADD", vector("DOT_PRODUCT", color, zero, 0),
                      vector("DOT_PRODUCT", vector("ADD", position, normal, 60), zero, 120), 60)
    good = math("COMPARE", nan_if_bad, 0.0, 120)  # NaN compares false
    socket_in(good.node, "Value_002").default_value = 0.0
    nonzero = new_node(tree, "FunctionNodeCompare", (x, y - 180), "normal != 0",
                    data_type="VECTOR", mode="ELEMENT", operation="NOT_EQUAL")
    link(tree, normal, socket_in(nonzero, "A"))  # the enabled (vector) A and B
    socket_in(nonzero, "B").default_value = zero
    socket_in(nonzero, "Epsilon").default_value = 0.0
    made.append(nonzero)
    good = math("MULTIPLY", good, socket_out(nonzero, "Result"), 240)
    if frequency == "flat":
        area = new_node(tree, "GeometryNodeInputMeshFaceArea", (x, y - 300))
        box = new_node(tree, "GeometryNodeBoundBox", (x, y - 400))
        made += [area, box]
        link(tree, geometry, box.inputs["Geometry"])
        extent = new_node(tree, "ShaderNodeSeparateXYZ", (x, y - 500))
        made.append(extent)
        link(tree, vector("SUBTRACT", box.outputs["Max"], box.outputs["Min"], 450),
              socket_in(extent, "Vector"))
        size = math("MAXIMUM", math("MAXIMUM", socket_out(extent, "X"),
                                     socket_out(extent, "Y"), 450),
                    socket_out(extent, "Z"), 500)
        bound = math("MULTIPLY", math("MULTIPLY", size, size, 550),
                     DEGENERATE_FACE_RELATIVE_AREA, 600)
        bound = math("MAXIMUM", bound, 0.0, 620)  # a NaN extent (NaN corners) gives 0
        largest = new_node(tree, "ShaderNodeSeparateXYZ", (x, y - 650))
        made.append(largest)
        link(tree, vector("ABSOLUTE", normal, None, 650), socket_in(largest, "Vector"))
        component = math("MAXIMUM", math("MAXIMUM", socket_out(largest, "X"),
                                         socket_out(largest, "Y"), 650),
                         socket_out(largest, "Z"), 700)
        newell = math("MULTIPLY", math("MULTIPLY", socket_out(area, "Area"), 2.0, 750),
                      component, 800)
        good = math("MULTIPLY", good, math("GREATER_THAN", newell, bound, 850), 850)
    for node in made:
        node.parent = frame
    switch = new_node(tree, "GeometryNodeSwitch", (x + 400, y), "black where bad",
                   input_type="VECTOR")
    link(tree, good, switch.inputs["Switch"])
    switch.inputs["False"].default_value = zero
    link(tree, color, switch.inputs["True"])
    return socket_out(switch, "Output")

def falloff_switch(tree, falloff, model, instances, location):
    """The specialized light group's radiance when the falloff input is FAST_FALLOFF, the
    general one's otherwise."""
    x, y = location
    index = model.inputs["falloff"].choices.index(FAST_FALLOFF)
    same = new_node(tree, "FunctionNodeCompare", (x - 150, y - 100), f"falloff is {FAST_FALLOFF}",
                 data_type="INT", operation="EQUAL")
    link(tree, falloff, socket_in(same, "A"))  # the enabled (integer) A and B
    socket_in(same, "B").default_value = index
    switch = new_node(tree, "GeometryNodeSwitch", (x, y), "falloff", input_type="VECTOR")
    link(tree, socket_out(same, "Result"), switch.inputs["Switch"])
    link(tree, instances[0], switch.inputs["False"])
    link(tree, instances[1], switch.inputs["True"])
    return socket_out(switch, "Output")

def view_vector_socket(tree, view_mode, camera_position):
    """view_vector from the Active Camera: its position (perspective) or the unit vector
    towards it (orthographic), as ``scene.view_from_camera``; without a camera the numpy
    pass's fixed viewer, a constant."""
    if view_mode == "fixed":
        fixed = new_node(tree, "ShaderNodeCombineXYZ", (-800, 400), "viewer: no camera")
        for axis, value in zip(XYZ, camera_position):
            socket_in(fixed, axis).default_value = value
        return socket_out(fixed, "Vector")
    camera = new_node(tree, "GeometryNodeInputActiveCamera", (-1000, 400))
    info = new_node(tree, "GeometryNodeObjectInfo", (-800, 400), "viewer",
                 transform_space="ORIGINAL")
    link(tree, socket_out(camera, "Active Camera"), info.inputs["Object"])
    if view_mode == "perspective":
        return info.outputs["Location"]
    direction = new_node(tree, "FunctionNodeTransformDirection", (-600, 400))
    direction.inputs["Direction"].default_value = (0.0, 0.0, 1.0)  # minus the -Z axis
    link(tree, info.outputs["Transform"], direction.inputs["Transform"])
    unit = new_node(tree, "ShaderNodeVectorMath", (-400, 400), "towards the camera",
                 operation="NORMALIZE")
    link(tree, socket_out(direction, "Direction"), socket_in(unit, "Vector"))
    return socket_out(unit, "Vector")

def lighting_kind(light_obj) -> str:
    from ...reading.scene import LIGHT_KINDS

    return LIGHT_KINDS[light_obj.data.type]
