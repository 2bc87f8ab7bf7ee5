"""Cycles' own bake against the software pass's Lambert.

Baking DIFFUSE, direct light only, without the color pass, stores irradiance / pi at each
vertex (docs/blender-notes.md); Lambert with albedo 1 is (1/pi) E max(n.l, 0): the same
number. The world is removed (its background is a light too) and the light has radius 0.
Near the terminator Cycles' shadow rays self-shadow on the faceted sphere, so only
vertices with n.l > 0.2 are compared.

Measured on bpy 4.2.23 and 5.0.1 (32 x 16 UV sphere, 172 lit vertices): largest relative
difference 7.7e-5, median 1.2e-5 (float32 rounding in both). The tolerance is 5e-4.
"""

import math

import bpy
import numpy as np
import pytest
from mathutils import Vector

import addon.api as sm
from addon.blender.reading import versions
from tests.blender.bake_util import configure_direct_bake

TOLERANCE = 5e-4
MIN_COSINE = 0.2


def _bake_scene(kind):
    scene = bpy.context.scene
    scene.world = None
    for obj in [o for o in bpy.data.objects if o.type in ("MESH", "LIGHT")]:
        bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, location=(0.1, -0.2, 0.3))
    sphere = bpy.context.object
    bpy.ops.object.shade_smooth()
    material = bpy.data.materials.new("bake_diffuse")
    if not versions.has("nodes_always"):
        material.use_nodes = True
    sphere.data.materials.append(material)
    data = bpy.data.lights.new("key", kind)
    data.energy = 1000.0 if kind != "SUN" else 2.5
    data.shadow_soft_size = 0.0
    if kind == "SUN":
        data.angle = 0.0
    if kind == "SPOT":
        data.spot_size = math.radians(120)
        data.spot_blend = 0.2
    light = bpy.data.objects.new("key", data)
    scene.collection.objects.link(light)
    light.location = (3.0, -2.0, 4.0)
    light.rotation_euler = (math.radians(40), math.radians(30), math.radians(20))
    if kind == "SPOT":  # aim at the sphere
        direction = Vector((0.1, -0.2, 0.3)) - light.location
        light.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    configure_direct_bake(scene)
    return sphere, light


def _read(mesh, name):
    attribute = mesh.attributes[name]
    out = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", out)
    return out.reshape(-1, 4)[:, :3]


@pytest.mark.parametrize("kind", ["POINT", "SUN", "SPOT"])
def test_cycles_bake_agrees_with_lambert(kind):
    sphere, light = _bake_scene(kind)
    target = sphere.data.color_attributes.new("cycles_bake", "FLOAT_COLOR", "POINT")
    sphere.data.color_attributes.active_color = target
    bpy.ops.object.select_all(action="DESELECT")
    sphere.select_set(True)
    bpy.context.view_layer.objects.active = sphere
    assert bpy.ops.object.bake(type="DIFFUSE") == {"FINISHED"}
    baked = _read(sphere.data, "cycles_bake")

    report = sm.shade(sphere, "lambert", "gouraud", params={"diffuse": (1.0, 1.0, 1.0)})
    assert report[sphere.name].status == "done", str(report)
    ours = _read(sphere.data, "sm_gouraud")

    m = sphere.matrix_world
    axis = (light.matrix_world.to_3x3() @ Vector((0, 0, -1))).normalized()
    lit = []
    for v in sphere.data.vertices:
        p = m @ v.co
        n = (m.to_3x3().inverted().transposed() @ v.normal).normalized()
        l = -axis if kind == "SUN" else (light.matrix_world.translation - p).normalized()
        inside = kind != "SPOT" or (-l).dot(axis) > math.cos(light.data.spot_size / 2)
        lit.append(n.dot(l) > MIN_COSINE and inside)
    lit = np.array(lit)
    assert lit.sum() > 50
    relative = np.abs(baked[lit] - ours[lit]) / ours[lit]
    assert relative.max() < TOLERANCE, (relative.max(), np.median(relative))
