"""Regenerate every sample scene in this folder (run with the bpy module):

    .venv-bpy4.5/bin/python sample_blends/make_samples.py [--only NAME]

Run it with Blender 4.5 LTS, the manifest's minimum: files written by 5.x do not open in
4.5, while 5.x opens 4.5's.

Each scene is built from Blender's factory start-up minus its cube, saved compressed.
The add-on is registered while building, so per-object settings (the roughness row) are
stored in the files; a Blender without the add-on opens them too (the settings are then
plain ID properties).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import bpy
import bmesh  # noqa: I001  (bmesh needs bpy imported first)

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import addon  # noqa: E402

RESOLUTION = (320, 240)


def reset():
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for mesh in list(bpy.data.meshes):
        bpy.data.meshes.remove(mesh)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.render.resolution_x, scene.render.resolution_y = RESOLUTION
    scene.render.resolution_percentage = 100
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.view_settings.view_transform = "Standard"
    world = scene.world or bpy.data.worlds.new("World")
    scene.world = world
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0, 0, 0, 1)
    return scene


def material(name, color, roughness=0.4):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness
    return mat


def link(scene, obj):
    scene.collection.objects.link(obj)
    return obj


def mesh_object(scene, name, build, location=(0, 0, 0), smooth=True, mat=None, scale=1.0):
    mesh = bpy.data.meshes.new(name)
    bm = bmesh.new()
    build(bm)
    bm.to_mesh(mesh)
    bm.free()
    for poly in mesh.polygons:
        poly.use_smooth = smooth
    obj = link(scene, bpy.data.objects.new(name, mesh))
    obj.location = location
    obj.scale = (scale, scale, scale)
    if mat is not None:
        mesh.materials.append(mat)
    return obj


def sphere(segments=32, rings=16, radius=1.0):
    return lambda bm: bmesh.ops.create_uvsphere(bm, u_segments=segments, v_segments=rings,
                                                radius=radius)


def monkey(bm):
    bmesh.ops.create_monkey(bm)


def plane(size=10.0):
    return lambda bm: bmesh.ops.create_grid(bm, x_segments=1, y_segments=1, size=size / 2)


def light(scene, name, kind, energy, location, rotation=(0, 0, 0), color=(1, 1, 1),
          target=None, **extra):
    """A light; a spot or sun with a ``target`` is aimed at it (its -Z through the point),
    so its cone cannot miss what it is meant to light."""
    data = bpy.data.lights.new(name, kind)
    data.energy = energy
    data.color = color
    if hasattr(data, "shadow_soft_size"):
        data.shadow_soft_size = 0.0  # a true point: the models' assumption
    for key, value in extra.items():
        setattr(data, key, value)
    obj = link(scene, bpy.data.objects.new(name, data))
    obj.location = location
    obj.rotation_euler = rotation
    if target is not None:
        from mathutils import Vector

        obj.rotation_euler = (Vector(target) - Vector(location)).to_track_quat(
            "-Z", "Y").to_euler()
    return obj


def camera(scene, location, target=(0, 0, 0), lens=50.0, ortho_scale=None):
    data = bpy.data.cameras.new("Camera")
    data.lens = lens
    if ortho_scale is not None:
        data.type = "ORTHO"
        data.ortho_scale = ortho_scale
    obj = link(scene, bpy.data.objects.new("Camera", data))
    obj.location = location
    direction = [t - l for t, l in zip(target, location)]
    from mathutils import Vector

    obj.rotation_euler = Vector(direction).to_track_quat("-Z", "Y").to_euler()
    scene.camera = obj
    return obj


def lookdev():
    scene = reset()
    mesh_object(scene, "Suzanne", monkey, (-1.6, 0, 1), mat=material("Skin", (0.8, 0.45, 0.3)))
    mesh_object(scene, "Sphere", sphere(48, 24), (1.4, 0, 1), mat=material("Chrome", (0.9, 0.9, 0.9), 0.2))
    mesh_object(scene, "Ground", plane(12), (0, 0, 0), smooth=False,
                mat=material("Ground", (0.5, 0.5, 0.5), 0.8))
    light(scene, "Key", "POINT", 1500.0, (4, -4, 5))
    light(scene, "Sun", "SUN", 1.5, (0, 0, 10), rotation=(math.radians(50), 0, math.radians(30)),
          color=(0.7, 0.8, 1.0))
    # behind the objects, aimed between them: its 50-degree cone holds both (Suzanne 11
    # degrees off its axis, the sphere 15)
    light(scene, "Rim", "SPOT", 2000.0, (-3, 4, 4), target=(-0.5, 0, 0.8),
          spot_size=math.radians(50), spot_blend=0.3)
    camera(scene, (0, -8, 3), (0, 0, 0.8))
    return scene


def gouraud_highlight():
    scene = reset()
    mesh_object(scene, "LowPolySphere", sphere(16, 8), (0, 0, 0),
                mat=material("Plastic", (0.6, 0.1, 0.1), 0.2))
    light(scene, "Close", "POINT", 60.0, (0.4, -1.2, 1.3))
    camera(scene, (0, -5, 0.5), (0, 0, 0))
    return scene


def flat_vs_smooth():
    scene = reset()
    grey = material("Grey", (0.7, 0.7, 0.7))
    mesh_object(scene, "Flat", sphere(24, 12), (-1.2, 0, 0), smooth=False, mat=grey)
    mesh_object(scene, "Smooth", sphere(24, 12), (1.2, 0, 0), smooth=True, mat=grey)
    light(scene, "Key", "POINT", 800.0, (2, -4, 4))
    camera(scene, (0, -7, 1.5), (0, 0, 0))
    return scene


ROUGHNESS_ROW = (0.05, 0.1, 0.2, 0.4, 0.8)


def cook_torrance_roughness():
    scene = reset()
    for i, m in enumerate(ROUGHNESS_ROW):
        obj = mesh_object(scene, f"Roughness {m:g}", sphere(48, 24, 0.45),
                          (1.1 * (i - 2), 0, 0), mat=material(f"Metal {m:g}", (0.9, 0.7, 0.4), m))
        settings = obj.sm_settings
        settings.override = True
        settings.model = "cook_torrance"
        settings.params_cook_torrance.roughness = m
    light(scene, "Key", "POINT", 600.0, (0, -3, 3))
    camera(scene, (0, -8, 1), (0, 0, 0), lens=60)
    return scene


#: Blender Internal's shader pairs artists used most: (diffuse, specular, Principled color,
#: roughness, extra 2.79 settings). Lambert/CookTorr is 2.79's default material.
BI_PAIRS = (
    ("lambert", "cooktorr", (0.8, 0.8, 0.8), 0.5, {}),
    ("toon", "toon", (0.9, 0.35, 0.2), 0.3, {"diffuse_toon_size": 0.9,
                                              "diffuse_toon_smooth": 0.05,
                                              "specular_toon_size": 0.25,
                                              "specular_toon_smooth": 0.05}),
    ("oren_nayar", "wardiso", (0.3, 0.6, 0.35), 0.45, {"roughness": 1.0}),
    ("minnaert", "blinn", (0.25, 0.35, 0.8), 0.35, {"darkness": 1.4, "specular_ior": 3.0}),
    ("fresnel", "phong", (0.85, 0.75, 0.3), 0.3, {"diffuse_fresnel": 1.2,
                                                  "diffuse_fresnel_factor": 2.0}),
)


BI_NAMES = {"lambert": "Lambert", "oren_nayar": "Oren-Nayar", "toon": "Toon",
            "minnaert": "Minnaert", "fresnel": "Fresnel", "cooktorr": "CookTorr",
            "phong": "Phong", "blinn": "Blinn", "wardiso": "WardIso"}


def blender_internal_row():
    """One sphere per Blender Internal shader pair, each with Own Settings (model
    blender_internal, its pair and 2.79 settings) over a Principled material of the same
    color, so the comparison sheet's reference has a look too."""
    scene = reset()
    for i, (diffuse, specular, color, roughness, extra) in enumerate(BI_PAIRS):
        name = f"{BI_NAMES[diffuse]} + {BI_NAMES[specular]}"
        obj = mesh_object(scene, name, sphere(48, 24, 0.5), (1.2 * (i - 2), 0, 0),
                          mat=material(name, color, roughness))
        settings = obj.sm_settings
        settings.override = True
        settings.model = "blender_internal"
        params = settings.params_blender_internal
        params.diffuse_shader, params.specular_shader = diffuse, specular
        params.diffuse_color = color
        params.diffuse_intensity = 1.0
        for key, value in extra.items():
            setattr(params, key, value)
    light(scene, "Key", "POINT", 500.0, (-1.5, -3, 2.5))
    light(scene, "Fill", "SUN", 0.6, (0, 0, 10), rotation=(math.radians(60), 0, math.radians(-40)),
          color=(0.8, 0.9, 1.0))
    camera(scene, (0, -9, 1.2), (0, 0, 0), lens=50)
    return scene


#: The classic ramp looks (name, the sphere's colour, its parameters; bands as 2.79's stops).
RAMP_LOOKS = (
    ("Cel", (0.8, 0.3, 0.2), {
        "use_diffuse_ramp": True, "diffuse_ramp_interpolation": "constant",
        "diffuse_ramp": [[0.0, [0.25, 0.06, 0.05, 1.0]], [0.5, [1.0, 0.45, 0.3, 1.0]]]}),
    ("Toon", (0.3, 0.5, 0.8), {
        "use_diffuse_ramp": True, "diffuse_ramp_interpolation": "constant",
        "diffuse_ramp": [[0.0, [0.05, 0.08, 0.2, 1.0]], [0.3, [0.2, 0.35, 0.65, 1.0]],
                         [0.7, [0.55, 0.75, 1.0, 1.0]]],
        "use_specular_ramp": True, "specular_ramp_interpolation": "constant",
        "specular_ramp": [[0.0, [0.0, 0.0, 0.0, 1.0]], [0.5, [1.0, 1.0, 1.0, 1.0]]],
        "specular_hardness": 30}),
    ("Rim", (0.35, 0.35, 0.35), {
        "use_diffuse_ramp": True, "diffuse_ramp_input": "normal",
        "diffuse_ramp_blend": "add", "diffuse_ramp_interpolation": "linear",
        "diffuse_ramp": [[0.0, [0.3, 0.9, 1.0, 1.0]], [0.6, [0.0, 0.0, 0.0, 0.0]]]}),
    ("Energy Gradient", (0.8, 0.8, 0.8), {
        "use_diffuse_ramp": True, "diffuse_ramp_input": "energy",
        "diffuse_ramp_interpolation": "linear",
        "diffuse_ramp": [[0.0, [0.1, 0.05, 0.3, 1.0]], [0.15, [0.9, 0.3, 0.1, 1.0]],
                         [0.5, [1.0, 0.9, 0.4, 1.0]]]}),
)


def ramps():
    """Blender Internal's classic ramp looks, one sphere each with Own Settings (model
    blender_internal, its bands in the settings' ColorRamp nodes), baked by the software
    pass (Gouraud) and applied with backend "software", so the file shows the looks in the
    viewport and in a render without the add-on too."""
    from addon.blender.backends import applying, software_pass
    from addon.blender.ui import operators, properties
    from addon.core import models

    scene = reset()
    model = models.registry(colorbands=True)["blender_internal"]
    for i, (name, color, look) in enumerate(RAMP_LOOKS):
        obj = mesh_object(scene, name, sphere(48, 24, 0.5), (1.2 * (i - 1.5), 0, 0),
                          mat=material(name, color, 0.4))
        settings = obj.sm_settings
        settings.override = True
        settings.model, settings.frequency = "blender_internal", "gouraud"
        settings.params_blender_internal.diffuse_color = color
        settings.params_blender_internal.diffuse_intensity = 1.0
        operators.set_params(settings, model, look)
    scene.sm_settings.model, scene.sm_settings.frequency = "blender_internal", "gouraud"
    light(scene, "Key", "POINT", 500.0, (-1.5, -3, 2.5))
    light(scene, "Fill", "SUN", 0.6, (0, 0, 10), rotation=(math.radians(60), 0, math.radians(-40)),
          color=(0.8, 0.9, 1.0))
    camera(scene, (0, -8, 1.2), (0, 0, 0), lens=50)
    bpy.context.view_layer.update()
    for obj in [o for o in scene.objects if o.type == "MESH"]:
        params = properties.params_of(obj.sm_settings, model)
        report = software_pass.shade([obj], model, "gouraud", params=params, scene=scene)
        if report.errors:
            raise RuntimeError(report.errors[0])
        applying.apply([obj], model, "gouraud", params, scene=scene, backend="software")
    return scene


def stress():
    """Geometry that breaks naive code: n-gons, concave and zero-area faces, a loose vertex,
    huge and tiny objects, a negatively scaled one."""
    scene = reset()

    def awkward(bm):
        v = [bm.verts.new(p) for p in [(0, 0, 0), (2, 0, 0), (2, 1, 0), (1, 1, 0), (1, 2, 0),
                                       (0, 2, 0)]]
        bm.faces.new(v)  # a concave L-shaped hexagon
        ngon = [bm.verts.new((3 + math.cos(a), math.sin(a), 0.3 * math.sin(3 * a)))
                for a in [i * 2 * math.pi / 9 for i in range(9)]]
        bm.faces.new(ngon)  # a non-planar 9-gon
        a, b, c = (bm.verts.new(p) for p in [(5, 0, 0), (6, 0, 0), (7, 0, 0)])
        bm.faces.new((a, b, c))  # zero area: collinear
        d = bm.verts.new((5, 1, 0))
        bm.faces.new((d, bm.verts.new((5, 1, 0)), bm.verts.new((5.5, 1.5, 0))))  # coincident
        bm.verts.new((0, 0, 5))  # loose

    mesh_object(scene, "Awkward", awkward, smooth=False)
    mesh_object(scene, "Huge", sphere(16, 8), (0, 3e4, 0), scale=1e4)
    mesh_object(scene, "Tiny", sphere(16, 8), (0, -2, 0.5), scale=1e-4)
    mirrored = mesh_object(scene, "Mirrored", monkey, (-3, 0, 1))
    mirrored.scale = (-1, 1, 1)
    light(scene, "Key", "POINT", 1000.0, (2, -4, 5))
    light(scene, "Sun", "SUN", 1.0, (0, 0, 10))
    camera(scene, (2, -12, 6), (2, 0, 0))
    return scene


SAMPLES = {
    "lookdev": lookdev,
    "gouraud_highlight": gouraud_highlight,
    "flat_vs_smooth": flat_vs_smooth,
    "cook_torrance_roughness": cook_torrance_roughness,
    "stress": stress,
    "blender_internal_row": blender_internal_row,
    "ramps": ramps,
}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=sorted(SAMPLES))
    parser.add_argument("--out", type=Path, default=HERE)
    args = parser.parse_args(argv)
    addon.register()
    try:
        for name, build in SAMPLES.items():
            if args.only and name != args.only:
                continue
            build()
            path = args.out / f"{name}.blend"
            bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True, copy=False)
            print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")
    finally:
        addon.unregister()


if __name__ == "__main__":
    main()
