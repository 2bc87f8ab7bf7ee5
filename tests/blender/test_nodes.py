"""The node groups against the software pass, pixel for pixel, in real Cycles renders.

Each render shows a smooth sphere above a plane through a small orthographic camera, one
sample per pixel (point lights and emission are then exact), no denoising, written as a
32-bit float multilayer EXR with the Position and Normal passes. The numpy backend is
evaluated at every pixel's own position and normal and must agree within
``RELATIVE_TOLERANCE`` wherever the reference is above ``FLOOR``.
"""

from __future__ import annotations

import math
import struct
import time
from pathlib import Path

import bpy
import numpy as np
import pytest
from addon.blender.backends import applying
from addon.blender.backends import materials, nodes
from addon.blender.reading import scene as sm_scene, versions
from addon.blender.reading.sockets import socket_in, socket_out
from addon.core import Light, bundled, lighting, shade_points

RELATIVE_TOLERANCE = 1e-4
#: Radiance below this (W/(m^2 sr)) is compared in absolute terms: relative error means
#: nothing near zero, where a float32 rounding is the whole value.
FLOOR = 1e-3
RESOLUTION = 64

# --------------------------------------------------------------------------------------
# A minimal reader for the EXR files Blender writes uncompressed (scanline, NONE codec)
# --------------------------------------------------------------------------------------


def read_exr(path) -> dict:
    """Channels of an uncompressed scanline EXR, single- or multi-part (Blender writes a
    part per pass): name -> (height, width) float32, top row first."""
    data = Path(path).read_bytes()
    assert data[:4] == b"\x76\x2f\x31\x01", "not an EXR file"
    (flags,) = struct.unpack_from("<i", data, 4)
    multipart = bool(flags & 0x1000)
    pos, parts = 8, []
    while True:  # one header per part; an empty header ends the list (multipart)
        header = {}
        while data[pos] != 0:
            end = data.index(b"\0", pos)
            name = data[pos:end].decode()
            end2 = data.index(b"\0", end + 1)
            kind = data[end + 1:end2].decode()
            (size,) = struct.unpack_from("<i", data, end2 + 1)
            header[name] = (kind, data[end2 + 5:end2 + 5 + size])
            pos = end2 + 5 + size
        pos += 1
        if not header:
            break
        parts.append(header)
        if not multipart:
            break
    out = {}
    tables = []
    for header in parts:
        assert header["compression"][1][0] == 0, "write the EXR with exr_codec = 'NONE'"
        x0, y0, x1, y1 = struct.unpack("<4i", header["dataWindow"][1])
        count = (struct.unpack("<i", header["chunkCount"][1])[0] if "chunkCount" in header
                 else y1 - y0 + 1)
        tables.append(struct.unpack_from(f"<{count}Q", data, pos))
        pos += 8 * count
    sizes = {0: 4, 1: 2, 2: 4}
    dtypes = {0: "<u4", 1: "<f2", 2: "<f4"}
    for header, offsets in zip(parts, tables):
        channels, raw, i = [], header["channels"][1], 0
        while raw[i] != 0:
            end = raw.index(b"\0", i)
            (pixel_type,) = struct.unpack_from("<i", raw, end + 1)
            channels.append((raw[i:end].decode(), pixel_type))
            i = end + 1 + 16
        x0, y0, x1, y1 = struct.unpack("<4i", header["dataWindow"][1])
        width, height = x1 - x0 + 1, y1 - y0 + 1
        for name, _ in channels:
            out[name] = np.zeros((height, width), np.float32)
        for offset in offsets:
            at = offset + (4 if multipart else 0)
            (y,) = struct.unpack_from("<i", data, at)
            at += 8
            for name, pixel_type in channels:
                out[name][y - y0] = np.frombuffer(data, dtypes[pixel_type], width, at)
                at += width * sizes[pixel_type]
    return out


# --------------------------------------------------------------------------------------
# The test scene
# --------------------------------------------------------------------------------------

def _look_at(obj, target=(0.0, 0.0, 0.0)):
    from mathutils import Vector

    direction = Vector(target) - obj.location
    obj.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()


def build_scene(resolution=RESOLUTION, *, plane=True):
    """Sphere (smooth, radius 1 at the origin) on a plane (z = -1), orthographic camera.
    Returns the list of shaded objects."""
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    mesh = bpy.data.meshes.new("sm_sphere")
    import bmesh

    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=32, v_segments=16, radius=1.0)
    bm.to_mesh(mesh)
    bm.free()
    mesh.shade_smooth() if hasattr(mesh, "shade_smooth") else None
    for poly in mesh.polygons:
        poly.use_smooth = True
    sphere = bpy.data.objects.new("Sphere", mesh)
    scene.collection.objects.link(sphere)
    objects = [sphere]
    if plane:
        pmesh = bpy.data.meshes.new("sm_plane")
        s = 4.0
        pmesh.from_pydata([(-s, -s, -1), (s, -s, -1), (s, s, -1), (-s, s, -1)], [],
                          [(0, 1, 2, 3)])
        ground = bpy.data.objects.new("Plane", pmesh)
        scene.collection.objects.link(ground)
        objects.append(ground)
    cam_data = bpy.data.cameras.new("sm_camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = 5.0
    camera = bpy.data.objects.new("Camera", cam_data)
    scene.collection.objects.link(camera)
    camera.location = (0.0, -5.0, 4.0)
    _look_at(camera)
    scene.camera = camera

    render = scene.render
    render.engine = "CYCLES"
    render.resolution_x = render.resolution_y = resolution
    render.resolution_percentage = 100
    render.film_transparent = True
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.cycles.seed = 0
    if hasattr(scene.cycles, "use_adaptive_sampling"):
        scene.cycles.use_adaptive_sampling = False
    scene.cycles.max_bounces = 0
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    layer = scene.view_layers[0]
    layer.use_pass_position = True
    layer.use_pass_normal = True
    settings = render.image_settings
    if hasattr(settings, "media_type"):
        settings.media_type = "MULTI_LAYER_IMAGE"
    settings.file_format = "OPEN_EXR_MULTILAYER"
    settings.color_depth = "32"
    settings.exr_codec = "NONE"
    if scene.world is None:
        scene.world = bpy.data.worlds.new("World")
    if not versions.has("nodes_always"):
        scene.world.use_nodes = True
    background = next(n for n in scene.world.node_tree.nodes if n.type == "BACKGROUND")
    background.inputs["Color"].default_value = (0, 0, 0, 1)
    return objects


def add_light(kind, power, *, location=(0, 0, 0), target=None, color=(1, 1, 1), name=None,
              **settings):
    data = bpy.data.lights.new(name or kind.lower(), kind)
    data.energy = power
    data.color = color
    if hasattr(data, "shadow_soft_size"):
        data.shadow_soft_size = 0.0
    for key, value in settings.items():
        setattr(data, key, value)
    obj = bpy.data.objects.new(name or kind.lower(), data)
    bpy.context.scene.collection.objects.link(obj)
    obj.location = location
    if target is not None:
        _look_at(obj, target)
    return obj


def render(path) -> dict:
    """Render the scene to ``path`` (EXR) and read it: {'rgb', 'alpha', 'P', 'N'}, each
    (pixels, k) float32 rows of covered pixels, and 'mask' (h, w)."""
    scene = bpy.context.scene
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    channels = read_exr(path)
    layer = scene.view_layers[0].name

    def get(pass_name, letters):
        names = [f"{layer}.{pass_name}.{c}" for c in letters]
        missing = [n for n in names if n not in channels]
        assert not missing, f"missing {missing}; have {sorted(channels)}"
        return np.stack([channels[n] for n in names], axis=-1)

    rgb = get("Combined", "RGB")
    alpha = get("Combined", "A")[..., 0]
    mask = alpha >= 1.0
    return {"rgb": rgb[mask], "P": get("Position", "XYZ")[mask],
            "N": get("Normal", "XYZ")[mask], "mask": mask, "alpha": alpha}


# --------------------------------------------------------------------------------------
# A material that shows one group per light with constant light inputs
# --------------------------------------------------------------------------------------

def _set_input(node, name, value):
    socket = node.inputs[name]
    if socket.type == "RGBA":
        value = (*value, 1.0)
    socket.default_value = value


def constant_material(model, lights, params=None, name="sm_test", normal_output="Normal"):
    """Emission(ambient + sum of the model group per light), light inputs as constants."""
    group = nodes.ensure_group(model)
    resolved = model.resolve(params)
    material = bpy.data.materials.new(name)
    materials.ensure_nodes(material)
    tree = material.node_tree
    tree.nodes.clear()
    geometry = tree.nodes.new("ShaderNodeNewGeometry")
    total = None
    first = None
    for index, light in enumerate(lights or [None]):
        node = tree.nodes.new("ShaderNodeGroup")
        node.node_tree = group
        node.location = (300, -400 * index)
        for key, spec in model.inputs.items():
            value = resolved[key]
            if spec.type == "enum":
                value = spec.choices.index(value)
            _set_input(node, key, value)
        tree.links.new(geometry.outputs["Position"], node.inputs["P"])
        tree.links.new(geometry.outputs[normal_output], node.inputs["normal"])
        tree.links.new(geometry.outputs["Incoming"], node.inputs["view_vector"])
        node.inputs["view_w"].default_value = 0.0
        if light is None:
            node.inputs["light_color"].default_value = (0, 0, 0, 1)
        else:
            for key, value in lighting.light_bindings(light).items():
                if key in node.inputs:
                    _set_input(node, key, value)
        first = first or node
        if total is None:
            total = node.outputs["Radiance"]
        else:
            add = tree.nodes.new("ShaderNodeVectorMath")
            add.operation = "ADD"
            tree.links.new(total, socket_in(add, "Vector"))
            tree.links.new(node.outputs["Radiance"], socket_in(add, "Vector_001"))
            total = socket_out(add, "Vector")
    add = tree.nodes.new("ShaderNodeVectorMath")
    add.operation = "ADD"
    tree.links.new(total, socket_in(add, "Vector"))
    tree.links.new(first.outputs["Ambient"], socket_in(add, "Vector_001"))
    emission = tree.nodes.new("ShaderNodeEmission")
    emission.inputs["Strength"].default_value = 1.0
    tree.links.new(socket_out(add, "Vector"), emission.inputs["Color"])
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    tree.links.new(socket_out(emission, "Emission"), output.inputs["Surface"])
    return material


def assign(objects, material):
    for obj in objects:
        obj.data.materials.clear()
        obj.data.materials.append(material)


#: Driven lights only: inside a spot's soft edge (its smoothstep ramp, t in [0, 1] widened by
#: CONE_EDGE_T), one float32 ulp of the cone cosine (computed by the nodes from the driven
#: spot size and rotation, by the reference in float64 from the light's matrix) is
#: multiplied by the edge slope 1/((1 - cos) blend), and near t = 0 divided by a value near
#: zero. There the tolerance is CONE_EDGE_TOLERANCE (measured: up to 9e-4 at blend 0.1 on
#: Blender 4.2, 8e-5 on 5.0). With constant light inputs the whole image is held to 1e-4.
CONE_EDGE_T = 0.05
CONE_EDGE_TOLERANCE = 2e-3


def cone_edge(points, lights):
    """(n,) bool: points in some spot light's soft edge (see CONE_EDGE_T)."""
    edge = np.zeros(len(points), bool)
    for light in lights:
        if light.kind != "SPOT":
            continue
        b = lighting.light_bindings(light)
        to_light = np.asarray(b["light_vector"]) - points.astype(np.float64)
        to_light /= np.linalg.norm(to_light, axis=1, keepdims=True)
        t = (-(to_light @ np.asarray(b["spot_direction"])) - b["spot_cos_half_angle"]) * b["spot_smooth"]
        edge |= (t > -CONE_EDGE_T) & (t < 1 + CONE_EDGE_T)
    return edge


def compare(model, image, lights, params=None, *, driven=False) -> dict:
    """Numpy at every covered pixel vs the render: max relative error above FLOOR, max
    absolute error below it, and how many pixels were compared. ``driven``: the light data
    came through drivers and nodes (see CONE_EDGE_T): spot-edge pixels are reported apart."""
    view = sm_scene.view_from_camera(bpy.context.scene.camera)
    reference = shade_points(model, image["P"], image["N"], lights, view, params).colors
    rendered = image["rgb"]
    edge = np.zeros(reference.shape, bool)
    if driven:
        edge[cone_edge(image["P"], lights)] = True
    above = (reference > FLOOR) & ~edge
    edge_relative = (np.abs(rendered - reference)[edge & (reference > FLOOR)]
                     / reference[edge & (reference > FLOOR)])
    relative = np.abs(rendered - reference)[above] / reference[above]
    below = np.abs(rendered - reference)[(reference <= FLOOR) & ~edge]
    edge_below = np.abs(rendered - reference)[(reference <= FLOOR) & edge]
    return {"max_relative": float(relative.max(initial=0.0)),
            "p99_relative": float(np.percentile(relative, 99)) if relative.size else 0.0,
            "max_absolute_below_floor": float(below.max(initial=0.0)),
            "values_compared": int(above.sum()), "pixels": len(reference),
            "reference_max": float(reference.max(initial=0.0)),
            "cone_edge_max_relative": float(edge_relative.max(initial=0.0)),
            "cone_edge_max_absolute_below_floor": float(edge_below.max(initial=0.0))}


def lights_of_scene():
    bpy.context.view_layer.update()  # matrix_world of new or moved objects
    lights, _ = sm_scene.scene_lights(bpy.context.scene)
    return lights


# --------------------------------------------------------------------------------------
# Light rigs used by the comparisons: every kind, rotated, coloured
# --------------------------------------------------------------------------------------

def rig(kind):
    if kind == "POINT":
        add_light("POINT", 300.0, location=(2.5, -2.0, 3.0), color=(1.0, 0.9, 0.8))
    elif kind == "SUN":
        add_light("SUN", 2.5, location=(0, 0, 5), target=(-1.0, 0.7, -2.0), color=(0.9, 1.0, 1.0))
    elif kind == "SPOT":
        add_light("SPOT", 800.0, location=(-2.0, -2.5, 3.5), target=(0.2, 0.0, -0.5),
                  spot_size=math.radians(40.0), spot_blend=0.3)
    elif kind == "AREA":
        add_light("AREA", 200.0, location=(1.5, -1.0, 3.0), target=(0, 0, 0), size=0.5)
    elif kind == "MIXED":
        add_light("POINT", 150.0, location=(2.5, -2.0, 3.0))
        add_light("SUN", 1.0, location=(0, 0, 5), target=(-1.0, 0.7, -2.0), color=(0.2, 0.4, 1.0))


MODEL_PARAMS = {
    "lambert": [{}, {"ambient": (0.02, 0.03, 0.04), "diffuse": (0.9, 0.5, 0.2)}],
    "phong": [{}, {"normalize_specular": True, "gate_specular": False, "shininess": 12.0}],
    "blinn_phong": [{}, {"normalize_specular": True, "gate_specular": False, "shininess": 80.0}],
    "cook_torrance": [{}, {"fresnel": "schlick", "normalization": "modern", "roughness": 0.5}],
    "whitted": [{}, {"shininess": 10.0, "highlight": (0.9, 0.8, 0.1)}],
    "hall": [{}, {"shininess": 20.0, "transmitted_shininess": 5.0, "ior": 1.2}],
}
FALLOFF_PARAMS = [{"falloff": "inverse"}, {"falloff": "none"},
                  {"falloff": "opengl", "falloff_constant": 0.5, "falloff_linear": 0.3,
                   "falloff_quadratic": 0.2},
                  {"falloff": "bi_inverse_linear", "falloff_distance": 2.0},
                  {"falloff": "bi_inverse_square", "falloff_distance": 3.0}]

_MEASURED: dict = {}


def _render_compare(tmp_path, model_id, kind, params, label):
    objects = build_scene()
    rig(kind)
    model = bundled()[model_id]
    lights = lights_of_scene()
    assign(objects, constant_material(model, lights, params))
    image = render(tmp_path / f"{label}.exr")
    result = compare(model, image, lights, params)
    _MEASURED[label] = result
    print(label, result)
    return result


def _check(result):
    assert result["values_compared"] > 600, result  # the scene is lit where we look
    assert result["max_relative"] <= RELATIVE_TOLERANCE, result
    assert result["max_absolute_below_floor"] <= FLOOR * RELATIVE_TOLERANCE * 10, result
    assert result["cone_edge_max_relative"] <= CONE_EDGE_TOLERANCE, result
    assert result["cone_edge_max_absolute_below_floor"] <= FLOOR * CONE_EDGE_TOLERANCE * 50, result


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["POINT", "SUN", "SPOT", "AREA", "MIXED"])
@pytest.mark.parametrize("model_id", sorted(MODEL_PARAMS))
def test_group_matches_numpy_per_pixel(tmp_path, model_id, kind):
    """Every bundled model under every light kind, default parameters and a variant."""
    for n, params in enumerate(MODEL_PARAMS[model_id]):
        if n and kind not in ("POINT", "SPOT"):
            continue  # the variants once per light with a position is enough
        _check(_render_compare(tmp_path, model_id, kind, params, f"{model_id}-{kind}-{n}"))


@pytest.mark.slow
@pytest.mark.parametrize("params", FALLOFF_PARAMS, ids=lambda p: p["falloff"])
def test_falloff_choices_match_numpy(tmp_path, params):
    _check(_render_compare(tmp_path, "blinn_phong", "POINT", params, f"falloff-{params['falloff']}"))


@pytest.mark.slow
def test_lambert_equals_cycles_diffuse_bsdf(tmp_path):
    """Lambert with k_d = rho/pi under a point light of P watts is Cycles' Diffuse BSDF of
    color rho under that light (away from the terminator, where Cycles' shadow rays on a
    faceted sphere self-shadow). Direct light only; 0.5 % per pixel."""
    objects = build_scene(plane=False)
    add_light("POINT", 500.0, location=(0.0, -3.0, 3.0))
    model = bundled()["lambert"]
    rho = (0.7, 0.5, 0.3)
    lights = lights_of_scene()
    assign(objects, constant_material(model, lights, {"diffuse": rho}))
    emitted = render(tmp_path / "lambert.exr")

    diffuse = bpy.data.materials.new("diffuse")
    materials.ensure_nodes(diffuse)
    bsdf = diffuse.node_tree.nodes.get("Principled BSDF")
    diffuse.node_tree.nodes.remove(bsdf)
    node = diffuse.node_tree.nodes.new("ShaderNodeBsdfDiffuse")
    node.inputs["Color"].default_value = (*rho, 1.0)
    node.inputs["Roughness"].default_value = 0.0
    output = diffuse.node_tree.nodes["Material Output"]
    diffuse.node_tree.links.new(node.outputs["BSDF"], output.inputs["Surface"])
    assign(objects, diffuse)
    scene = bpy.context.scene
    scene.cycles.max_bounces = 1
    scene.cycles.diffuse_bounces = 0  # direct light only: no sphere-on-sphere bounce
    scene.cycles.samples = 1
    reference = render(tmp_path / "diffuse.exr")
    assert np.array_equal(emitted["mask"], reference["mask"])
    # Away from the terminator (n.l > 0.2) the self-shadowing of the faceted mesh is absent.
    light = lights[0]
    to_light = np.asarray(light.position, np.float32) - emitted["P"]
    to_light /= np.linalg.norm(to_light, axis=1, keepdims=True)
    lit = np.einsum("ij,ij->i", to_light, emitted["N"]) > 0.2
    assert lit.sum() > 300
    ratio = emitted["rgb"][lit] / reference["rgb"][lit]
    worst = float(np.abs(ratio - 1).max())
    _MEASURED["lambert-vs-diffuse-bsdf"] = worst
    print("lambert vs diffuse bsdf: max relative difference", worst)
    assert worst <= 0.005


# --------------------------------------------------------------------------------------
# The IR's trigonometric and integer operations, and Blender Internal's shaders
# --------------------------------------------------------------------------------------

OPS_PROBE = '''
id = "ops_probe"
name = "Ops Probe"

[inputs.scale]
type = "float"
default = 0.9
min = 0.0
max = 1.0

[formula]
per_light = """
nl = dot(N, L)
angle = acos(1.2 * nl)
steps = floor(2.5 + 0.4 * nl) + floor(-0.5 + 0.4 * nl)
remainder = fmod(4 + scale * nl, 2.5) + 0.5 * fmod(-4 - scale * nl, 2.5)
waves = sin(3 * angle) * cos(2 * angle) + tan(0.45 * angle)
radiance = E * (2 + 0.1 * steps + 0.2 * remainder + 0.1 * waves + 0.05 * angle)
"""
'''


@pytest.mark.slow
def test_new_operations_match_numpy_per_pixel(tmp_path):
    """floor, fmod (C's, the sign of the dividend), acos (clamped: its argument runs past
    +-1 here), sin, cos and tan: the Math node and the numpy pass agree at every pixel."""
    from addon.core import parse_model

    path = tmp_path / "ops_probe.toml"
    path.write_text(OPS_PROBE)
    model = parse_model(OPS_PROBE, path)
    objects = build_scene()
    rig("POINT")
    lights = lights_of_scene()
    assign(objects, constant_material(model, lights))
    image = render(tmp_path / "ops.exr")
    result = compare(model, image, lights)
    _MEASURED["ir-operations"] = result
    print("ir operations", result)
    assert result["values_compared"] > 3000  # every covered pixel is lit (no n.l factor)
    assert result["max_relative"] <= RELATIVE_TOLERANCE, result


BI_DIFFUSE = ("lambert", "oren_nayar", "toon", "minnaert", "fresnel")
BI_SPECULAR = ("cooktorr", "phong", "blinn", "toon", "wardiso")
#: Non-default values, so each shader's parameters matter (Fresnel's factor above 1).
BI_VARIANT = {"roughness": 1.0, "darkness": 1.4, "diffuse_toon_size": 0.9,
              "diffuse_toon_smooth": 0.3, "diffuse_fresnel": 1.5,
              "diffuse_fresnel_factor": 2.5, "specular_hardness": 40, "specular_ior": 2.5,
              "specular_toon_size": 0.3, "specular_toon_smooth": 0.2, "specular_slope": 0.2,
              "specular_intensity": 0.8, "world_ambient": (0.01, 0.02, 0.03)}


def _row_of_spheres(count, spacing=2.4, resolution=(160, 40)):
    """``count`` smooth unit spheres along x (the first is build_scene's), no plane."""
    sphere = build_scene(plane=False)[0]
    spheres = [sphere]
    for i in range(1, count):
        copy = sphere.copy()
        copy.data = sphere.data.copy()
        copy.location = (spacing * i, 0.0, 0.0)
        bpy.context.scene.collection.objects.link(copy)
        spheres.append(copy)
    for i, obj in enumerate(spheres):
        obj.location.x = spacing * (i - (count - 1) / 2)
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = resolution
    camera = scene.camera
    camera.location = (0.0, -10.0, 0.0)
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)
    camera.data.ortho_scale = spacing * count
    return spheres


def _compare_row(image, spheres, lights, params, label):
    """Per sphere of a _row_of_spheres render: the numpy pass with that sphere's
    parameters at its pixels; each result checked and kept in _MEASURED[label-i]."""
    model = bundled()["blender_internal"]
    view = sm_scene.view_from_camera(bpy.context.scene.camera)
    centres = np.array([obj.location.x for obj in spheres])
    owner = np.argmin(np.abs(image["P"][:, :1] - centres[None, :]), axis=1)
    for i, p in enumerate(params):
        mine = owner == i
        reference = shade_points(model, image["P"][mine], image["N"][mine], lights, view,
                                 p).colors
        rendered = image["rgb"][mine]
        above = reference > FLOOR
        relative = np.abs(rendered - reference)[above] / reference[above]
        below = np.abs(rendered - reference)[~above]
        result = {"max_relative": float(relative.max(initial=0.0)),
                  "max_absolute_below_floor": float(below.max(initial=0.0)),
                  "values_compared": int(above.sum()),
                  "peak": float(reference.max(initial=0.0))}
        _MEASURED[f"{label}-{i}"] = result
        print("blender internal", label, i, result)
        assert result["values_compared"] > 300, result
        assert result["max_relative"] <= RELATIVE_TOLERANCE, (label, i, result)
        assert result["max_absolute_below_floor"] <= FLOOR * RELATIVE_TOLERANCE * 10, result


def _row_materials(spheres, lights, params):
    model = bundled()["blender_internal"]
    for i, (obj, p) in enumerate(zip(spheres, params)):
        assign([obj], constant_material(model, lights, p, name=f"bi_{i}"))


@pytest.mark.slow
def test_blender_internal_hardness_around_the_cut_offs_per_pixel(tmp_path):
    """spec()'s bits and 0.001 cut-offs in the Math nodes: Phong and CookTorr at hardness
    on both sides of 32, 128 and 256, and 511."""
    spheres = _row_of_spheres(5)
    add_light("POINT", 900.0, location=(-1.0, -6.0, 3.0))
    lights = lights_of_scene()
    params = [{"specular_shader": "phong" if i % 2 else "cooktorr", "specular_hardness": h,
               "diffuse_intensity": 0.2, "specular_intensity": 1.0}
              for i, h in enumerate((31, 33, 129, 257, 511))]
    _row_materials(spheres, lights, params)
    _compare_row(render(tmp_path / "bi-hardness.exr"), spheres, lights, params, "bi-hardness")


@pytest.mark.slow
@pytest.mark.parametrize("diffuse", BI_DIFFUSE)
def test_blender_internal_pairs_match_numpy_per_pixel(tmp_path, diffuse):
    """One render per diffuse shader: five spheres, one per specular shader, 2.79's
    defaults on every other sphere and BI_VARIANT on the rest, under two coloured point
    lights. Each pixel against the numpy pass with its sphere's parameters."""
    spheres = _row_of_spheres(len(BI_SPECULAR))
    add_light("POINT", 900.0, location=(-3.0, -6.0, 4.0), color=(1.0, 0.95, 0.9))
    add_light("POINT", 500.0, location=(4.0, -5.0, -2.0), color=(0.6, 0.8, 1.0))
    lights = lights_of_scene()
    params = [{"diffuse_shader": diffuse, "specular_shader": specular,
               **(BI_VARIANT if i % 2 else {})} for i, specular in enumerate(BI_SPECULAR)]
    _row_materials(spheres, lights, params)
    image = render(tmp_path / f"bi-{diffuse}.exr")
    _compare_row(image, spheres, lights, params, f"bi-{diffuse}")


# --------------------------------------------------------------------------------------
# Structure, identity and versions
# --------------------------------------------------------------------------------------

def test_groups_have_the_model_inputs_with_their_defaults_and_ranges():
    for model in bundled():
        group = nodes.ensure_group(model)
        assert group.name == f"SM {model.name}"
        items = {i.name: i for i in group.interface.items_tree if i.item_type == "SOCKET"}
        for name, spec in model.inputs.items():
            item = items[name]
            assert item.in_out == "INPUT"
            if spec.type == "color":
                assert tuple(item.default_value)[:3] == pytest.approx(spec.default)
            elif spec.type == "enum":
                assert item.socket_type == "NodeSocketInt"
                assert item.default_value == spec.choices.index(spec.default)
                assert (item.min_value, item.max_value) == (0, len(spec.choices) - 1)
                assert all(c in item.description for c in spec.choices)
            elif spec.type == "int":
                assert item.socket_type == "NodeSocketInt"
                assert item.default_value == spec.default
                assert (item.min_value, item.max_value) == (spec.min, spec.max)
            elif spec.type == "bool":
                assert item.socket_type == "NodeSocketBool"
                assert item.default_value == spec.default
            else:
                assert item.default_value == pytest.approx(spec.default)
                if math.isfinite(spec.min):
                    assert item.min_value == pytest.approx(spec.min)
                if math.isfinite(spec.max):
                    assert item.max_value == pytest.approx(spec.max)
        for name in nodes.PRELUDE_SOCKETS:
            assert items[name].in_out == "INPUT"
        assert items["Radiance"].in_out == "OUTPUT" and items["Ambient"].in_out == "OUTPUT"


def test_one_node_per_shared_subexpression_and_terms_in_frames():
    from addon.core import ir

    for model in bundled():
        group = nodes.ensure_group(model)
        plan = nodes.plan(model)
        computed = [n for n in ir.walk(list(plan.outputs.values()))
                    if n.op not in ("const", "input")]
        assert nodes.node_count(group) == len(computed)
        frames = {n.label for n in group.nodes if n.bl_idname == "NodeFrame"}
        for name in model.terms.names:
            assert any(label.startswith(f"{name} =") or label == name for label in frames), name
        for node in group.nodes:
            if node.bl_idname not in ("NodeFrame", "NodeGroupOutput"):
                assert node.parent is not None, node.name


def test_layout_flows_left_to_right():
    """Every link goes from left to right (or stays in its column), never backwards."""
    for model in bundled():
        group = nodes.ensure_group(model)

        def x(node):
            return node.location_absolute[0] if hasattr(node, "location_absolute") else \
                node.location[0]
        for link in group.links:
            assert x(link.from_node) < x(link.to_node), (link.from_node.name, link.to_node.name)


def test_reapplying_reuses_and_an_old_version_is_rebuilt_in_place():
    model = bundled()["blinn_phong"]
    group = nodes.ensure_group(model)
    assert nodes.ensure_group(model) == group
    count = len(bpy.data.node_groups)
    # A material using the group, with a link into one of its inputs.
    material = bpy.data.materials.new("uses")
    materials.ensure_nodes(material)
    user = material.node_tree.nodes.new("ShaderNodeGroup")
    user.node_tree = group
    rgb = material.node_tree.nodes.new("ShaderNodeRGB")
    material.node_tree.links.new(socket_out(rgb, "Color"), user.inputs["diffuse"])
    # Pretend it was made by an older add-on, with a node removed.
    group[nodes.VERSION_PROP] = "old"
    group.nodes.remove(next(n for n in group.nodes if n.bl_idname == "ShaderNodeMath"))
    rebuilt = nodes.ensure_group(model)
    assert rebuilt == group and len(bpy.data.node_groups) == count
    assert group[nodes.VERSION_PROP] == nodes.model_version(model)
    assert nodes.node_count(group) == nodes.node_count(nodes.ensure_group(model))
    assert user.node_tree == group
    assert user.inputs["diffuse"].is_linked  # the material's link survived the rebuild


def test_a_users_group_of_the_same_name_is_never_touched():
    model = bundled()["lambert"]
    mine = bpy.data.node_groups.new("SM Lambert", "ShaderNodeTree")
    mine.nodes.new("ShaderNodeMath")
    group = nodes.ensure_group(model)
    assert group != mine and group.name != "SM Lambert"
    assert len(mine.nodes) == 1 and nodes.ID_PROP not in mine
    assert nodes.ensure_group(model) == group


def test_version_depends_on_the_model_file(tmp_path):
    from addon.core import load_model

    source = Path(bundled()["lambert"].path).read_text()
    path = tmp_path / "lambert.toml"
    path.write_text(source)
    first = nodes.model_version(load_model(path))
    path.write_text(source.replace("default = [0.8, 0.8, 0.8]", "default = [0.7, 0.7, 0.7]"))
    assert nodes.model_version(load_model(path)) != first


# --------------------------------------------------------------------------------------
# Whitted and Hall: the traced terms, with Cycles' own BSDFs
# --------------------------------------------------------------------------------------

SKY = (0.2, 0.5, 1.0)


def _traced_scene(plane=True, sphere=False):
    objects = build_scene(plane=plane)
    if not sphere:
        bpy.data.objects.remove(objects.pop(0))
    scene = bpy.context.scene
    scene.render.film_transparent = False
    background = next(n for n in scene.world.node_tree.nodes if n.type == "BACKGROUND")
    background.inputs["Color"].default_value = (*SKY, 1.0)
    background.inputs["Strength"].default_value = 1.0
    scene.cycles.max_bounces = 16
    for key in ("glossy_bounces", "transmission_bounces", "transparent_max_bounces"):
        setattr(scene.cycles, key, 16)
    scene.cycles.volume_bounces = 0
    return objects


def _hits(image):
    hit = np.linalg.norm(image["N"], axis=1) > 0.5
    return {k: v[hit] for k, v in image.items() if k in ("rgb", "P", "N")}


def _render_all(path):
    """Like render(), but every pixel counts (the sky is opaque here); the normal tells
    which pixels hit the surface."""
    scene = bpy.context.scene
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    channels = read_exr(path)
    layer = scene.view_layers[0].name
    return {key: np.stack([channels[f"{layer}.{p}.{c}"] for c in cs], -1).reshape(-1, 3)
            for key, p, cs in (("rgb", "Combined", "RGB"), ("P", "Position", "XYZ"),
                               ("N", "Normal", "XYZ"))}


@pytest.mark.slow
def test_whitted_mirror_and_refraction_weights(tmp_path):
    """A plane seen by the camera reflects (or lets through) the constant sky: the pixel is
    exactly k_s (or k_t) times the sky."""
    from addon.blender.backends import materials

    objects = _traced_scene()
    base = {"diffuse": (0, 0, 0), "highlight": (0, 0, 0)}
    for key, weight in (("reflectivity", (0.3, 0.6, 0.9)), ("transmissivity", (0.7, 0.4, 0.2))):
        other = "transmissivity" if key == "reflectivity" else "reflectivity"
        applying.apply(objects, "whitted", params={**base, key: weight, other: (0, 0, 0)})
        image = _hits(_render_all(tmp_path / f"whitted-{key}.exr"))
        assert len(image["rgb"]) > 1000
        expected = np.asarray(weight) * np.asarray(SKY)
        error = np.abs(image["rgb"] - expected).max()
        _MEASURED[f"whitted-{key}"] = float(error)
        print("whitted", key, error)
        assert error <= 1e-5


def _fresnel(c, ior):
    g = np.sqrt(ior * ior + c * c - 1)
    return 0.5 * (g - c) ** 2 / (g + c) ** 2 * (1 + ((c * (g + c) - 1) / (c * (g - c) + 1)) ** 2)


@pytest.mark.slow
def test_hall_fresnel_weighted_mirror(tmp_path):
    """Hall's mirror ray is weighted k_s F_r(N.V): on the plane, k_s F times the sky."""
    from addon.blender.backends import materials

    objects = _traced_scene()
    specular, ior = (0.9, 0.8, 0.7), 1.6
    applying.apply(objects, "hall", params={"diffuse": (0, 0, 0), "specular": specular,
                                             "transmission": (0, 0, 0), "ior": ior})
    image = _hits(_render_all(tmp_path / "hall-mirror.exr"))
    view = sm_scene.view_from_camera(bpy.context.scene.camera)
    towards_viewer = -np.asarray(view.direction)
    nv = image["N"] @ towards_viewer
    expected = np.asarray(specular) * _fresnel(nv, ior)[:, None] * np.asarray(SKY)
    error = float((np.abs(image["rgb"] - expected) / expected).max())
    _MEASURED["hall-mirror"] = error
    print("hall mirror", error)
    assert error <= 1e-4


@pytest.mark.slow
def test_hall_filter_attenuates_by_transmissivity_to_the_distance(tmp_path):
    """Through the middle of a glass sphere of radius 1 (normal incidence, 2 m inside):
    k_t (1 - F0) . T^2 . k_t (1 - F0) times the sky, with no mirror rays (k_s = 0)."""
    from addon.blender.backends import materials

    objects = _traced_scene(plane=False, sphere=True)
    camera = bpy.context.scene.camera
    camera.location = (0.0, 0.0, 5.0)
    camera.rotation_euler = (0.0, 0.0, 0.0)
    camera.data.ortho_scale = 3.0
    bpy.context.view_layer.update()
    transmission, ior, filter_ = (0.95, 0.9, 0.85), 1.5, (0.9, 0.6, 0.3)
    applying.apply(objects, "hall", params={"diffuse": (0, 0, 0), "specular": (0, 0, 0),
                                             "transmission": transmission, "ior": ior,
                                             "filter": filter_})
    image = _render_all(tmp_path / "hall-filter.exr")
    middle = RESOLUTION // 2
    rgb = image["rgb"].reshape(RESOLUTION, RESOLUTION, 3)[middle - 1:middle + 1, middle - 1:middle + 1]
    f0 = ((ior - 1) / (ior + 1)) ** 2
    t = np.asarray(transmission) * (1 - f0)
    expected = t * t * np.asarray(filter_) ** 2 * np.asarray(SKY)
    error = float((np.abs(rgb - expected) / expected).max())
    _MEASURED["hall-filter"] = error
    print("hall filter", rgb.reshape(-1, 3)[0], expected, error)
    assert error <= 0.02  # the four middle pixels are up to 0.03 m off the axis


# --------------------------------------------------------------------------------------
# EEVEE: the groups compile and agree (one small frame: ~30 s of shader compilation here)
# --------------------------------------------------------------------------------------

#: Measured (see docs/nodegroups.md): EEVEE renders these materials within this relative
#: error of the software pass above FLOOR, on llvmpipe: max 3.6e-3 on 5.0, 1.2e-2 on 4.2
#: (the 99th percentile is far lower; EEVEE's GPU math and render buffers are not Cycles').
EEVEE_RELATIVE_TOLERANCE = 2e-2
EEVEE_P99_TOLERANCE = 2e-3
EEVEE_CONE_EDGE_TOLERANCE = 3e-2


def eevee_engine_id() -> str:
    return versions.eevee_engine()


@pytest.mark.slow
@pytest.mark.eevee
def test_eevee_compiles_the_groups_and_agrees(tmp_path):
    from addon.blender.backends import materials

    objects = build_scene()
    rig("POINT")
    rig("SPOT")
    scene = bpy.context.scene
    scene.render.engine = eevee_engine_id()
    scene.eevee.taa_render_samples = 1
    scene.render.filter_size = 0.0 if hasattr(scene.render, "filter_size") else None
    applying.apply(objects, "blinn_phong", shadows=False)
    lights = lights_of_scene()
    started = time.perf_counter()
    image = render(tmp_path / "eevee.exr")
    seconds = time.perf_counter() - started
    result = compare(bundled()["blinn_phong"], image, lights, driven=True)
    result["seconds"] = seconds
    _MEASURED["eevee"] = result
    print("eevee", result)
    assert result["values_compared"] > 600
    assert result["max_relative"] <= EEVEE_RELATIVE_TOLERANCE, result
    assert result["cone_edge_max_relative"] <= EEVEE_CONE_EDGE_TOLERANCE, result
    assert result["p99_relative"] <= EEVEE_P99_TOLERANCE, result


# --------------------------------------------------------------------------------------
# The asset library
# --------------------------------------------------------------------------------------

def test_asset_library_holds_every_group_marked_as_an_asset(tmp_path):
    from addon.blender.ui import assets

    path = assets.write_library(tmp_path / "lib" / "shading_models.blend")
    assert (path.parent / "blender_assets.cats.txt").read_text().count(assets.CATALOG_ID) == 1
    assert not [g for g in bpy.data.node_groups if g.asset_data]  # this file is unchanged
    with bpy.data.libraries.load(str(path), assets_only=True) as (data_from, _):
        listed = set(data_from.node_groups)
    expected = {f"SM {m.name}" for m in bundled()} | {"SM Software Pass", "SM Whitted Traced",
                                                      "SM Hall Traced"}
    assert expected <= listed
    bpy.ops.wm.open_mainfile(filepath=str(path))
    for name in expected:
        group = bpy.data.node_groups[name]
        assert group.asset_data is not None and group.use_fake_user
        assert group.asset_data.catalog_id == assets.CATALOG_ID
        assert group.get(nodes.ID_PROP)
    # the identity survives the trip: using the library group, ensure_group reuses it
    model = bundled()["blinn_phong"]
    assert nodes.ensure_group(model) == bpy.data.node_groups["SM Blinn-Phong"]


def test_traced_table_is_parsed_and_checked():
    from addon.core import ModelError, parse_model

    source = Path(bundled()["whitted"].path).read_text()
    assert set(bundled()["whitted"].traced) == {"reflection", "transmission", "ior"}
    assert set(bundled()["hall"].traced) == {"reflection", "transmission", "ior", "filter"}
    assert bundled()["lambert"].traced == {}
    with pytest.raises(ModelError, match="unknown key"):
        parse_model(source + 'shadow = "1"\n')
    with pytest.raises(ModelError, match="must be a scalar"):
        parse_model(source.replace('ior = "ior"', 'ior = "reflectivity"'))
    with pytest.raises(ModelError, match="unknown name"):
        parse_model(source.replace('reflection = "reflectivity"', 'reflection = "L"'))


def test_write_asset_library_operator_writes_and_registers_the_library(tmp_path, registered):
    from addon.blender.ui import assets

    libraries = bpy.context.preferences.filepaths.asset_libraries
    before = len(libraries)
    try:
        assert bpy.ops.wm.sm_write_asset_library(directory=str(tmp_path)) == {"FINISHED"}
        assert (tmp_path / assets.FILE_NAME).is_file()
        assert [lib.name for lib in libraries if Path(lib.path) == tmp_path] == [assets.LIBRARY_NAME]
        # again: the file is rewritten, the library is not added twice
        assert bpy.ops.wm.sm_write_asset_library(directory=str(tmp_path)) == {"FINISHED"}
        assert len(libraries) == before + 1
    finally:
        while len(libraries) > before:
            bpy.ops.preferences.asset_library_remove(index=len(libraries) - 1)
