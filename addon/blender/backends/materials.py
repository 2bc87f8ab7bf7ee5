"""Building a shading model as a node material: the generated material of one slot and the
shared groups it uses.

``build_material(model, frequency, resolved, lights, name)`` makes an Emission shader of
``ambient + sum over the lights of the model's group`` (``nodes.ensure_group``), each light
read by its rig (``light_rigs``: driven by the light object, no Python expression, so moving
a light updates the viewport and a farm renders the file with script auto-run off), times
its visibility where it casts shadows (``pixel_shadows``); for ``flat`` / ``gouraud`` the
software pass's colour attribute through the ``SM Software Pass`` group. Whitted's and
Hall's traced terms add Cycles' own mirror and refraction BSDFs. Applying materials to
objects, and reverting them, is ``applying``; this module never imports the modifier code.

Starting parameters come from the slot's own material, through ``core.looks`` (the one
mapping, shared with the comparison sheet): a Principled BSDF's Base Color is ``diffuse``,
its Roughness r becomes ``shininess`` (Blinn-Phong exponent 2/r^4 - 2, the Beckmann-matched
exponent of Walter et al. 2007; a quarter of that for Phong's mirror lobe) or ``roughness``
(Beckmann m = r^2), and its IOR is ``ior``; Blender Internal gets its 2.79 inputs (Base
Color, Specular IOR Level, Specular Tint, hardness from Roughness). Explicit ``params`` win.
"""

from __future__ import annotations

import math

import bpy

from ...core import frequencies, ir, lighting, looks, models as model_files
from ...core.models import Model
from . import nodes, pixel_shadows
from ..reading import colour_bands, versions
from .light_rigs import LIGHT_KIND, ensure_light_rig  # noqa: F401  (LIGHT_KIND: tests)
from .node_build import math_node
from ..reading.sockets import XYZ, socket_in, socket_out

ATTRIBUTES = frequencies.ATTRIBUTES

GENERATED_PROP = "sm_generated"
FREQUENCY_PROP = "sm_frequency"
ORIGINAL_PROP = "sm_original"
ADDED_SLOTS_PROP = "sm_added_slots"  # files of earlier versions; no longer read

SOFTWARE_KIND = "software_pass"
TRACED_KIND = "traced"


def ensure_nodes(material) -> None:
    """Give a material its node tree (Blender before 5.0 makes one when asked)."""
    if not versions.has("nodes_always") and not material.use_nodes:
        material.use_nodes = True


def _is_generated(material) -> bool:
    """The material carries our model id: information for the user (and the tests), never
    ownership (a copy carries it too): ownership is ``_ours``."""
    return material is not None and material.get(GENERATED_PROP) is not None


# --------------------------------------------------------------------------------------

def ensure_software_pass_group():
    """``SM Software Pass``: the color attribute the software pass wrote, as emission.
    Input ``gouraud``: 0 shows ``sm_flat`` (per face), 1 ``sm_gouraud`` (per vertex)."""
    version = f"{nodes.EMITTER_VERSION}:software"
    def build(group):
        sockets = nodes.sync_interface(group, [("OUTPUT", "Shader", "NodeSocketShader"),
                                                ("INPUT", "gouraud", "NodeSocketFloat")])
        sockets[("INPUT", "gouraud")].min_value = 0.0
        sockets[("INPUT", "gouraud")].max_value = 1.0
        sockets[("INPUT", "gouraud")].description = "0: per face (sm_flat); 1: per vertex (sm_gouraud)"
        group.nodes.clear()
        tree = group
        inputs = tree.nodes.new("NodeGroupInput")
        inputs.location = (0, 150)
        attrs = []
        for i, name in enumerate(ATTRIBUTES.values()):
            attr = tree.nodes.new("ShaderNodeAttribute")
            attr.attribute_type = "GEOMETRY"
            attr.attribute_name = name
            attr.label = name
            attr.location = (0, -150 * i)
            attrs.append(attr)
        mix = tree.nodes.new("ShaderNodeMix")
        mix.data_type = "RGBA"
        mix.location = (250, 0)
        tree.links.new(inputs.outputs["gouraud"], socket_in(mix, "Factor_Float"))
        tree.links.new(attrs[0].outputs["Color"], socket_in(mix, "A_Color"))
        tree.links.new(attrs[1].outputs["Color"], socket_in(mix, "B_Color"))
        emission = tree.nodes.new("ShaderNodeEmission")
        emission.location = (450, 0)
        tree.links.new(socket_out(mix, "Result_Color"), emission.inputs["Color"])
        output = tree.nodes.new("NodeGroupOutput")
        output.location = (650, 0)
        tree.links.new(socket_out(emission, "Emission"), output.inputs["Shader"])

    return nodes.versioned_group("software_pass", SOFTWARE_KIND, "SM Software Pass", version,
                                 build)


# --------------------------------------------------------------------------------------
# Starting parameters from the user's material
# --------------------------------------------------------------------------------------

def principled_node(material):
    """The material's first Principled BSDF node, or None (no material, no node tree, or
    before Blender 5 a material with Use Nodes off, which renders its viewport colour)."""
    if material is None or material.node_tree is None:
        return None
    if not versions.has("nodes_always") and not material.use_nodes:
        return None
    return next((n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED"), None)


def principled_look(bsdf) -> dict:
    """A Principled BSDF node's look (core.looks): its Base Color, Roughness, IOR,
    Specular IOR Level and Specular Tint (the last two when the node has them)."""
    look = {"base_color": tuple(float(c) for c in bsdf.inputs["Base Color"].default_value)[:3],
            "roughness": float(bsdf.inputs["Roughness"].default_value),
            "ior": float(bsdf.inputs["IOR"].default_value), "specular": None,
            "specular_tint": None}
    if "Specular IOR Level" in bsdf.inputs:
        look["specular"] = float(bsdf.inputs["Specular IOR Level"].default_value)
    tint = bsdf.inputs.get("Specular Tint")
    if tint is not None and tint.type == "RGBA":
        look["specular_tint"] = tuple(float(c) for c in tint.default_value)[:3]
    return look


#: A look's values and the Principled BSDF inputs they are read from (for messages).
LOOK_INPUTS = {"base_color": "Base Color", "roughness": "Roughness", "ior": "IOR",
               "specular": "Specular IOR Level", "specular_tint": "Specular Tint"}


def look_problem(look) -> str:
    """What is wrong with a look read from a material (a NaN or infinite input, named as
    the Principled BSDF names it), or "": the real cause, before a model's range check
    reports it as, say, a shininess of nan."""
    for key, label in LOOK_INPUTS.items():
        value = (look or {}).get(key)
        values = value if isinstance(value, (tuple, list)) else (value,)
        if value is not None and not all(isinstance(v, (int, float)) and math.isfinite(v)
                                         for v in values):
            return f"its Principled BSDF's {label} is not finite ({value!r})"
    return ""


def material_look(material) -> dict | None:
    """A material's look (``core.looks``): its Principled BSDF's, or for a material without
    one its viewport colour and roughness (IOR and specular then stay the model's); None
    when there is no material. Apply, the comparison sheet and the fit all read it here."""
    bsdf = principled_node(material)
    if bsdf is not None:
        return principled_look(bsdf)
    if material is None:
        return None
    return {"base_color": tuple(material.diffuse_color)[:3],
            "roughness": float(material.roughness), "ior": None, "specular": None,
            "specular_tint": None}


def params_from_material(model: Model, material) -> dict:
    """Parameters of ``model`` taken from ``material`` (its look, see ``material_look``)
    through the one mapping ``core.looks.params_from_look``; {} (the model's defaults)
    without a material."""
    look = material_look(material)
    return {} if look is None else looks.params_from_look(model, look)


# --------------------------------------------------------------------------------------
# Building one generated material
# --------------------------------------------------------------------------------------

def _parameter_node(tree, name, spec, value, location):
    if spec.type == "color":
        node = tree.nodes.new("ShaderNodeRGB")
        socket_out(node, "Color").default_value = (*value, 1.0)
    else:
        node = tree.nodes.new("ShaderNodeValue")
        socket_out(node, "Value").default_value = float(spec.binding(value))
    node.name = node.label = name
    node.location = location
    return node


def _parameter_output(node):
    """The one output of a parameter node (``_parameter_node``: an RGB or a Value node)."""
    return socket_out(node, "Color" if node.bl_idname == "ShaderNodeRGB" else "Value")


def build_material(model: Model, frequency: str, resolved: dict, light_objects, name: str,
                   shadowed=frozenset()):
    """A new material showing ``model`` at ``frequency`` under ``light_objects``; the
    lights named in ``shadowed`` get an OSL shadow node (``osl_shadows``)."""
    material = bpy.data.materials.new(name)
    ensure_nodes(material)
    tree = material.node_tree
    tree.nodes.clear()
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    if frequency in ATTRIBUTES:
        node = tree.nodes.new("ShaderNodeGroup")
        node.node_tree = ensure_software_pass_group()
        node.inputs["gouraud"].default_value = 1.0 if frequency == "gouraud" else 0.0
        output.location = (300, 0)
        tree.links.new(socket_out(node, "Shader"), output.inputs["Surface"])
        return material

    group = nodes.ensure_group(model, resolved)
    result_group = nodes.ensure_result_group(model, resolved)
    built, _ = nodes.banded(model, resolved)
    summed = nodes.summed_terms(built)
    geometry = tree.nodes.new("ShaderNodeNewGeometry")
    geometry.location = (-300, 300)
    normal = geometry.outputs["Normal" if frequency == "phong" else "True Normal"]
    params = tree.nodes.new("NodeFrame")
    params.label = f"{model.name} parameters"
    param_nodes = {}
    for i, (key, spec) in enumerate(built.inputs.items()):  # a band is in the group
        node = _parameter_node(tree, key, spec, resolved[key], (-600, -120 * i))
        node.parent = params
        param_nodes[key] = node
    outputs = summed or ["Radiance"]  # the terms the result group sums, or the radiance
    totals, first = {}, None
    for index, light in enumerate(list(light_objects) or [None]):
        node = tree.nodes.new("ShaderNodeGroup")
        node.node_tree = group
        node.location = (0, -700 * index)
        node.label = f"{model.name}: {light.name}" if light else f"{model.name}: no light"
        for key, param in param_nodes.items():
            tree.links.new(_parameter_output(param), node.inputs[key])
        _link_geometry(tree, node, geometry, normal)
        if light is None:
            node.inputs["light_color"].default_value = (0.0, 0.0, 0.0, 1.0)
        else:
            rig = tree.nodes.new("ShaderNodeGroup")
            rig.node_tree = ensure_light_rig(light, rebuild=False)
            rig.label = light.name
            rig.location = (-300, -700 * index - 300)
            for socket in rig.outputs:
                tree.links.new(socket, node.inputs[socket.name])
        visibility = None
        if light is not None and light.name in shadowed:  # this light's terms x visibility
            visibility = pixel_shadows.visibility_socket(tree, rig, (150, -700 * index - 200))
        first = first or node
        for number, name in enumerate(outputs):
            term = node.outputs[name]
            if visibility is not None:
                term = pixel_shadows.times(tree, term, visibility,
                                           (350, -700 * index - 200 - 120 * number))
            if name not in totals:
                totals[name] = term
                continue
            add = tree.nodes.new("ShaderNodeVectorMath")
            add.operation = "ADD"
            add.location = (250, -700 * index - 120 * number)
            tree.links.new(totals[name], socket_in(add, "Vector"))
            tree.links.new(term, socket_in(add, "Vector_001"))
            totals[name] = socket_out(add, "Vector")
    colour = _summed_colour(tree, model, result_group, summed, totals, first, param_nodes,
                            geometry, normal)
    emission = tree.nodes.new("ShaderNodeEmission")
    emission.location = (650, 0)
    emission.inputs["Strength"].default_value = 1.0
    tree.links.new(colour, emission.inputs["Color"])
    surface = socket_out(emission, "Emission")
    traced = model.traced
    if traced:
        weights = _traced_node(tree, model, param_nodes, geometry, normal, (300, 500))
        surface = _add_traced(tree, weights, normal, surface, traced)
        if "filter" in traced:
            _add_absorption(tree, model, weights, output)
    output.location = (1500, 0)
    tree.links.new(surface, output.inputs["Surface"])
    return material


def _summed_colour(tree, model, result_group, summed, totals, first, param_nodes, geometry,
                   normal):
    """The material's colour socket from the lights' summed terms: radiance plus ambient, or
    the model's result formula on the sums (Blender Internal's ramps), clamped at 0."""
    if result_group is None:
        add = tree.nodes.new("ShaderNodeVectorMath")
        add.operation = "ADD"
        add.label = "+ ambient"
        add.location = (450, 0)
        tree.links.new(totals["Radiance"], socket_in(add, "Vector"))
        tree.links.new(first.outputs["Ambient"], socket_in(add, "Vector_001"))
        return socket_out(add, "Vector")
    else:  # the model's result formula on the sums (Blender Internal's ramps)
        result = tree.nodes.new("ShaderNodeGroup")
        result.node_tree = result_group
        result.label = f"{model.name}: result"
        result.location = (450, 0)
        sums = {model_files.summed_input(name): name for name in summed}
        for socket in result.inputs:
            if socket.name in param_nodes:
                tree.links.new(_parameter_output(param_nodes[socket.name]), socket)
            elif socket.name == model_files.AMBIENT_LIGHT:
                tree.links.new(first.outputs["Ambient"], socket)
            elif socket.name in sums:
                tree.links.new(totals[sums[socket.name]], socket)
        _link_geometry(tree, result, geometry, normal)
        # clamped at 0 as the numpy pass clamps every colour (a ramp's blend, Subtract say,
        # can make it negative; without a result formula no term is negative)
        clamp = tree.nodes.new("ShaderNodeVectorMath")
        clamp.operation = "MAXIMUM"
        clamp.label = "max(colour, 0)"
        clamp.location = (600, 0)
        tree.links.new(socket_out(result, "Radiance"), socket_in(clamp, "Vector"))
        socket_in(clamp, "Vector_001").default_value = (0.0, 0.0, 0.0)
        return socket_out(clamp, "Vector")


def store_bands(material, model: Model, resolved: dict) -> list:
    """The look's colour bands that are switched on, stored in ``material``'s node tree: a
    ColorRamp node each, named after its input (``diffuse_ramp``), in a frame of its own,
    holding the band and its interpolation as applied (``colour_bands``), so the generated
    material says which band it shows and a file keeps it. Returns the nodes."""
    bands = model_files.switched_bands(model, resolved)
    if not bands:
        return []
    tree = material.node_tree
    frame = tree.nodes.new("NodeFrame")
    frame.label = f"{model.name} colour bands (as applied)"
    made = []
    for i, name in enumerate(bands):
        node = tree.nodes.new(colour_bands.NODE_IDNAME)
        node.name = node.label = name
        node.location = (-900, 300 - 250 * i)
        node.parent = frame
        interpolation = colour_bands.interpolation_input(model, name)
        colour_bands.write(node.color_ramp, resolved[name],
                           resolved[interpolation] if interpolation else None)
        made.append(node)
    return made


def _link_geometry(tree, node, geometry, normal) -> None:
    """A group node's prelude inputs from the Geometry node, where it has them."""
    for name, source in (("P", geometry.outputs["Position"]), ("normal", normal),
                         ("view_vector", geometry.outputs["Incoming"])):
        if name in node.inputs:
            tree.links.new(source, node.inputs[name])
    if "view_w" in node.inputs:
        node.inputs["view_w"].default_value = 0.0


def ensure_traced_group(model: Model):
    """``SM <model> Traced``: the weights of the traced terms (outputs ``reflection``,
    ``transmission``, ``ior``, ``filter`` as the model defines them), emitted from the
    model's ``[formula.traced]`` by the same emitter as the model group."""
    version = nodes.model_version(model)
    def build(group):
        outputs = model.traced
        formula = model.traced_terms
        wanted = [("OUTPUT", key, nodes.SOCKET_TYPES[expr.type]) for key, expr in outputs.items()]
        used = ir.inputs_of(list(outputs.values()))
        ordered = [n for n in list(model.inputs) + list(nodes.PRELUDE_SOCKETS) if n in used]
        for name in ordered:
            spec = model.inputs.get(name)
            socket_type = nodes.socket_type(spec) if spec else nodes.SOCKET_TYPES[used[name]]
            wanted.append(("INPUT", name, socket_type))
        sockets = nodes.sync_interface(group, wanted)
        for name in ordered:
            if name in model.inputs:
                nodes.configure_input(sockets[("INPUT", name)], model.inputs[name])
            else:
                sockets[("INPUT", name)].description = nodes.PRELUDE_SOCKETS.get(name, "")
                if name in ("P", "normal"):
                    sockets[("INPUT", name)].hide_value = True
        group.nodes.clear()
        terms = []
        prelude = {"N": "N = normalize(normal)", "V": "V = normalize(view_vector - view_w * P)"}
        names = lighting_names()
        for name in ("N", "V"):
            terms.append((name, names[name], prelude[name]))
        for name, expr in (formula.names.items() if formula else ()):
            terms.append((name, expr, f"{name} = {expr!r}"[:63]))
        for key, expr in outputs.items():
            terms.append((key, expr, f"{key} = {expr!r}"[:63]))
        nodes.TreeEmitter(group, nodes.GroupPlan(outputs, terms)).emit()

    return nodes.versioned_group(model.id, TRACED_KIND, f"SM {model.name} Traced", version,
                                 build)


def lighting_names():
    return lighting.prelude().names


def _traced_node(tree, model, param_nodes, geometry, normal, location):
    group = ensure_traced_group(model)
    node = tree.nodes.new("ShaderNodeGroup")
    node.node_tree = group
    node.location = location
    node.label = f"{model.name}: traced weights"
    for socket in node.inputs:
        if socket.name in param_nodes:
            tree.links.new(_parameter_output(param_nodes[socket.name]), socket)
        elif socket.name == "P":
            tree.links.new(geometry.outputs["Position"], socket)
        elif socket.name == "normal":
            tree.links.new(normal, socket)
        elif socket.name == "view_vector":
            tree.links.new(geometry.outputs["Incoming"], socket)
        elif socket.name == "view_w":
            socket.default_value = 0.0
    return node


def _sharp_bsdf(tree, idname, label, location, frame, color, normal):
    """A Glossy or Refraction BSDF of roughness 0 (a perfect mirror or a sharp refraction)."""
    bsdf = tree.nodes.new(idname)  # (Glossy's idname is ...Anisotropic in 4.x)
    names = [e.identifier for e in bsdf.bl_rna.properties["distribution"].enum_items]
    bsdf.distribution = "SHARP" if "SHARP" in names else "GGX"  # GGX at roughness 0 is sharp
    bsdf.inputs["Roughness"].default_value = 0.0
    bsdf.location, bsdf.label, bsdf.parent = location, label, frame
    tree.links.new(color, bsdf.inputs["Color"])
    tree.links.new(normal, bsdf.inputs["Normal"])
    return bsdf


def _add_shader(tree, surface, bsdf, location):
    """surface + bsdf, through an Add Shader node; returns its output."""
    add = tree.nodes.new("ShaderNodeAddShader")
    add.location = location
    tree.links.new(surface, socket_in(add, "Shader"))
    tree.links.new(socket_out(bsdf, "BSDF"), socket_in(add, "Shader_001"))
    return socket_out(add, "Shader")


def _add_traced(tree, weights, normal, surface, traced):
    """Emission + k_r x perfect mirror + k_t x refraction, from Cycles' own BSDFs."""
    frame = tree.nodes.new("NodeFrame")
    frame.label = "traced: perfect mirror and refraction (Cycles traces the rays)"
    y = 500
    if "reflection" in traced:
        glossy = _sharp_bsdf(tree, "ShaderNodeBsdfGlossy", "perfect mirror", (650, y), frame,
                             weights.outputs["reflection"], normal)
        surface = _add_shader(tree, surface, glossy, (900, 200))
        y += 250
    if "transmission" in traced:
        refraction = _sharp_bsdf(tree, "ShaderNodeBsdfRefraction", "refraction", (650, y),
                                 frame, weights.outputs["transmission"], normal)
        if "ior" in traced:
            tree.links.new(weights.outputs["ior"], refraction.inputs["IOR"])
        surface = _add_shader(tree, surface, refraction, (950, 350))
    return surface


def _add_absorption(tree, model, weights, output):
    """The medium's filter: a Volume Absorption of coefficient sigma = -ln(T) per metre, so
    light crossing d metres inside is multiplied by T^d (Hall's T_t^d_t). Cycles' node
    takes sigma = density (1 - color): density = max(sigma), color = 1 - sigma / density."""
    frame = tree.nodes.new("NodeFrame")
    frame.label = "filter: T^d inside the medium (sigma = -ln T)"
    split = tree.nodes.new("ShaderNodeSeparateXYZ")
    split.location = (450, -450)
    tree.links.new(weights.outputs["filter"], socket_in(split, "Vector"))
    sigma = []
    for i in range(3):
        log = math_node(tree, "LOGARITHM", socket_out(split, XYZ[i]), math.e, (600, -400 - 120 * i))
        sigma.append(math_node(tree, "MULTIPLY", log, -1.0, (750, -400 - 120 * i)))
    density = math_node(tree, "MAXIMUM", math_node(tree, "MAXIMUM", sigma[0], sigma[1], (900, -400)),
                    sigma[2], (1050, -400), "density = max sigma")
    combined = tree.nodes.new("ShaderNodeCombineXYZ")
    combined.location = (900, -600)
    for i in range(3):
        tree.links.new(sigma[i], socket_in(combined, XYZ[i]))
    ratio = tree.nodes.new("ShaderNodeVectorMath")
    ratio.operation = "DIVIDE"
    ratio.location = (1050, -600)
    tree.links.new(socket_out(combined, "Vector"), socket_in(ratio, "Vector"))
    tree.links.new(density, socket_in(ratio, "Vector_001"))
    color = tree.nodes.new("ShaderNodeVectorMath")
    color.operation = "SUBTRACT"
    socket_in(color, "Vector").default_value = (1.0, 1.0, 1.0)
    color.location = (1200, -600)
    tree.links.new(socket_out(ratio, "Vector"), socket_in(color, "Vector_001"))
    absorption = tree.nodes.new("ShaderNodeVolumeAbsorption")
    absorption.location = (1350, -450)
    tree.links.new(socket_out(color, "Vector"), absorption.inputs["Color"])
    tree.links.new(density, absorption.inputs["Density"])
    tree.links.new(socket_out(absorption, "Volume"), output.inputs["Volume"])
    for node in (split, combined, ratio, color, absorption, density.node,
                 *(s.node for s in sigma), *(socket_in(s.node, "Value").links[0].from_node for s in sigma)):
        node.parent = frame
