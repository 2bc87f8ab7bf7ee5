"""The rasterizer against Cycles on the same scene: camera conventions, interpolation and
z-buffer (per-pixel position and normal), and per-pixel Lambert vs a Diffuse BSDF.

``cycles_pixels`` renders any material (a node tree built by a callback) and returns the
per-pixel Combined color and the Geometry node's Position and Normal (through AOVs), so the
bundled node groups can be compared the same way once they exist.
"""

import math
from pathlib import Path

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.backends import materials  # noqa: E402
from addon.blender.reading.camera import camera_from_object, meshes_from_scene  # noqa: E402
from addon.blender.reading.scene import light_from_object  # noqa: E402
from addon.core import bundled, primitives  # noqa: E402
from addon.core.imageio import read_exr  # noqa: E402
from addon.core.raster import render  # noqa: E402

#: The agreement the rasterizer must reach with Cycles at pixel centres away from silhouettes.
RELATIVE_TOLERANCE = 1e-3

#: Lambert is compared only where n.l exceeds this: nearer the terminator Cycles' shadow
#: rays self-shadow on the faceted mesh (see docs/rasterizer.md).
MIN_COSINE = 0.2


# ------------------------------------------------------------------ rendering with Cycles

def exact_cycles(scene, samples=1):
    """Cycles settings for exact, noise-free direct light: CPU, no denoiser, no indirect
    bounces, one sample at each pixel centre (Cycles puts sample 0 at the centre), linear
    32-bit float EXR output."""
    scene.render.engine = "CYCLES"
    cycles = scene.cycles
    cycles.device = "CPU"
    cycles.samples = samples
    cycles.use_denoising = False
    cycles.use_adaptive_sampling = False
    cycles.max_bounces = 0
    cycles.filter_width = 0.01
    cycles.sample_clamp_direct = 0.0
    cycles.sample_clamp_indirect = 0.0
    scene.render.film_transparent = True
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    settings = scene.render.image_settings
    if hasattr(settings, "media_type"):  # Blender 5.0 chooses multilayer output this way
        settings.media_type = "MULTI_LAYER_IMAGE"
    else:
        settings.file_format = "OPEN_EXR_MULTILAYER"
    settings.color_depth = "32"
    settings.exr_codec = "NONE"


def cycles_pixels(scene, objects, surface, folder) -> dict:
    """Render ``objects`` with a material whose surface shader ``surface(node_tree)`` returns
    (an output socket), and return per-pixel arrays, row 0 at the top:
    color (h, w, 3) and alpha (h, w) of the Combined pass, position and normal (h, w, 3)
    from the Geometry node at the first hit."""
    material = bpy.data.materials.new("sm_probe")
    materials.ensure_nodes(material)
    tree = material.node_tree
    tree.nodes.clear()
    output = tree.nodes.new("ShaderNodeOutputMaterial")
    tree.links.new(surface(tree), output.inputs["Surface"])
    geometry = tree.nodes.new("ShaderNodeNewGeometry")
    view_layer = scene.view_layers[0]
    for name, socket in (("sm_P", "Position"), ("sm_N", "Normal")):
        if name not in view_layer.aovs:
            aov = view_layer.aovs.add()
            aov.name, aov.type = name, "COLOR"
        node = tree.nodes.new("ShaderNodeOutputAOV")
        node.aov_name = name
        tree.links.new(geometry.outputs[socket], node.inputs["Color"])
    for obj in objects:
        obj.data.materials.clear()
        obj.data.materials.append(material)
    scene.render.filepath = str(Path(folder) / "cycles.exr")
    bpy.ops.render.render(write_still=True)
    channels = read_exr(scene.render.filepath)

    def rgb(pass_name):
        names = [n for n in channels if n.endswith(f".{pass_name}.R")]
        assert names, f"no {pass_name} pass in {sorted(channels)}"
        stem = names[0][:-2]
        return np.stack([channels[f"{stem}.{c}"] for c in "RGB"], -1)

    alpha = channels[next(n for n in channels if n.endswith(".Combined.A"))]
    return {"color": rgb("Combined"), "alpha": alpha, "position": rgb("sm_P"),
            "normal": rgb("sm_N")}


def diffuse_bsdf(rho):
    def build(tree):
        node = tree.nodes.new("ShaderNodeBsdfDiffuse")
        node.inputs["Color"].default_value = (rho, rho, rho, 1.0)
        node.inputs["Roughness"].default_value = 0.0
        return node.outputs["BSDF"]
    return build


# ------------------------------------------------------------------ the scene

def new_object_from_arrays(name, positions, corner_verts, face_offsets, smooth=True):
    from addon.blender.batch.fitting import object_from_arrays

    return object_from_arrays(name, positions, corner_verts, face_offsets, smooth=smooth)


def build_scene(orthographic=False):
    """A smooth UV sphere (rotated, non-uniformly scaled) on a floor, a point light of
    radius 0, a black world and a camera with lens shift on a non-square image."""
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    scene = bpy.context.scene
    world = bpy.data.worlds.new("sm_black")
    world.color = (0.0, 0.0, 0.0)
    if world.node_tree is not None:
        for node in world.node_tree.nodes:
            if node.type == "BACKGROUND":
                node.inputs["Strength"].default_value = 0.0
    scene.world = world

    sphere = new_object_from_arrays("sphere", *primitives.uv_sphere(24, 12)[:3])
    sphere.location = (0.2, 0.1, 0.0)
    sphere.rotation_euler = (0.3, -0.2, 0.5)
    sphere.scale = (1.1, 0.9, 1.0)
    floor = new_object_from_arrays("floor", *primitives.grid(4, 6.0, z=-1.0), smooth=False)

    light_data = bpy.data.lights.new("sm_point", "POINT")
    light_data.energy = 300.0
    light_data.shadow_soft_size = 0.0
    light = bpy.data.objects.new("sm_point", light_data)
    light.location = (2.5, -2.0, 3.0)
    scene.collection.objects.link(light)

    camera_data = bpy.data.cameras.new("sm_camera")
    camera = bpy.data.objects.new("sm_camera", camera_data)
    scene.collection.objects.link(camera)
    camera.location = (1.0, -6.5, 3.0)
    camera.rotation_euler = (math.radians(67), 0.0, math.radians(8))
    if orthographic:
        camera_data.type = "ORTHO"
        camera_data.ortho_scale = 5.0
        camera_data.sensor_fit = "VERTICAL"
    else:
        camera_data.lens = 40.0
        camera_data.sensor_fit = "AUTO"
    camera_data.shift_x, camera_data.shift_y = 0.05, -0.03
    scene.camera = camera
    scene.render.resolution_x, scene.render.resolution_y = 120, 90
    scene.render.resolution_percentage = 100
    exact_cycles(scene)
    return scene, sphere, floor, light


def interior(mask):
    """Pixels whose 3 x 3 neighbourhood lies wholly inside ``mask`` (away from silhouettes)."""
    padded = np.pad(mask, 1)
    h, w = mask.shape
    out = np.ones_like(mask)
    for dy in range(3):
        for dx in range(3):
            out &= padded[dy:dy + h, dx:dx + w]
    return out


def rasterize_scene(scene, light, rho):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    camera = camera_from_object(scene.camera, scene)
    meshes = meshes_from_scene(scene, depsgraph)
    frame = render(meshes, camera, bundled()["lambert"], [light_from_object(light)],
                   {"diffuse": (rho, rho, rho), "ambient": (0.0, 0.0, 0.0)}, "phong",
                   buffers=True)
    return camera, meshes, frame


def report(name, values, count):
    print(f"\n{name}: max relative error {values.max():.3g} over {count} pixels "
          f"(bpy {bpy.app.version_string})")


# ------------------------------------------------------------------ the tests

@pytest.mark.parametrize("orthographic", [False, True], ids=["perspective", "orthographic"])
def test_position_normal_and_lambert_agree_with_cycles(orthographic, tmp_path):
    rho = 0.8
    scene, sphere, floor, light = build_scene(orthographic)
    cycles = cycles_pixels(scene, [sphere, floor], diffuse_bsdf(rho), tmp_path)
    camera, meshes, frame = rasterize_scene(scene, light, rho)

    assert cycles["color"].shape == frame.image.shape
    # Same silhouette: coverage agrees except on a few edge pixels.
    cycles_covered = cycles["alpha"] > 0.5
    assert (cycles_covered != frame.coverage).sum() <= 0.01 * frame.coverage.size
    same_object = interior(frame.mesh == 0) | interior(frame.mesh == 1)  # not at occlusions
    compare = interior(frame.coverage) & interior(cycles_covered) & same_object
    count = int(compare.sum())
    assert count > 3000

    # (a) position and normal at pixel centres: camera, interpolation, z-buffer.
    ours = frame.position[compare].astype(np.float64)
    distance = np.linalg.norm(ours - camera.position, axis=1)
    position_error = np.linalg.norm(cycles["position"][compare] - ours, axis=1) / distance
    normal_error = np.linalg.norm(cycles["normal"][compare] - frame.normal[compare], axis=1)
    report("position |dP| / distance to camera", position_error, count)
    report("normal |dN|", normal_error, count)
    assert position_error.max() <= RELATIVE_TOLERANCE
    assert normal_error.max() <= RELATIVE_TOLERANCE

    # (b) Lambert per pixel vs Cycles' Diffuse BSDF on the sphere's lit side away from the
    # terminator (the floor is left out: the sphere's shadow falls on it, and the
    # rasterizer casts no shadows).
    on_sphere = frame.mesh[compare] == [m.name for m in meshes].index("sphere")
    to_light = np.asarray(light.location) - ours
    cosine = np.einsum("ij,ij->i", frame.normal[compare], to_light) / np.linalg.norm(to_light, axis=1)
    lit = (cosine > MIN_COSINE) & on_sphere
    ours_color = frame.image[compare][lit].astype(np.float64)
    theirs = cycles["color"][compare][lit]
    color_error = np.abs(theirs - ours_color).max(axis=1) / ours_color.max(axis=1)
    report("Lambert color", color_error, int(lit.sum()))
    assert lit.sum() > 500
    assert color_error.max() <= RELATIVE_TOLERANCE
