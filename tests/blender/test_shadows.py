"""Shadows in the software pass, in a real Blender: a UV sphere above a subdivided plane
under a point light, a sun and a spot. The plane's vertices (Gouraud) and faces (flat) are
exactly 0 inside the analytic shadow (away from its edge) and exactly the unshadowed
formula outside it; shadows=False is today's pass; Blender's switches (a light's Cast
Shadow, an object's shadow-ray visibility, hidden for render) and instances and modifiers
do what they do in Cycles; a torus shadows itself."""

import math

import bpy
import numpy as np
import pytest

import addon.api as sm
from addon.blender.backends import pass_cache, software_pass

from .test_software_pass import LIGHTS, colors, only_light

CENTRE = np.array([0.0, 0.0, 1.5])
RADIUS = 1.0
SEGMENTS, RINGS = 32, 16
INSCRIBED = RADIUS * math.cos(math.pi / SEGMENTS) * math.cos(math.pi / RINGS)
MARGIN = 0.03


def scene_with_sphere(light, location=tuple(CENTRE)):
    """Only: a 48 x 48 grid of 8 m at z = 0, a UV sphere above it, one light."""
    for obj in [o for o in bpy.data.objects if o.type == "MESH"]:
        bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=48, y_subdivisions=48, size=8.0)
    plane = bpy.context.object
    bpy.ops.object.shade_smooth()  # one normal per vertex: Gouraud colors per vertex
    bpy.ops.mesh.primitive_uv_sphere_add(segments=SEGMENTS, ring_count=RINGS, radius=RADIUS,
                                         location=location)
    sphere = bpy.context.object
    bpy.ops.object.shade_smooth()
    light_obj = only_light(**LIGHTS[light])
    return plane, sphere, light_obj


def plane_points(plane, frequency):
    """World positions of the plane's vertices (gouraud) or face centres (flat)."""
    mesh = plane.data
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3).astype(float)
    if frequency == "flat":
        corners = np.empty(len(mesh.loops), np.int32)
        mesh.loops.foreach_get("vertex_index", corners)
        co = co[corners.reshape(-1, 4)].mean(axis=1)
    return co


def plane_colors(plane, frequency):
    domain, got = colors(plane, f"sm_{frequency}")
    return got[::4] if frequency == "flat" else got  # flat: one color per face, 4 corners


def distance_to_ray(points, light_obj, centre=CENTRE):
    """Distance from the sphere's centre to each point's segment towards the light."""
    if light_obj.data.type == "SUN":
        axis = np.array(light_obj.matrix_world.to_3x3().col[2])  # local +Z: to the sun
        d = np.broadcast_to(axis / np.linalg.norm(axis), points.shape)
        length = np.full(len(points), np.inf)
    else:
        d = np.array(light_obj.matrix_world.translation) - points
        length = np.linalg.norm(d, axis=1)
        d = d / length[:, None]
    along = np.clip(np.einsum("ij,ij->i", centre - points, d), 0, length)
    return np.linalg.norm(points + along[:, None] * d - centre, axis=1)


def shade(obj, frequency, **options):
    report = sm.shade([obj], "lambert", frequency, **options)
    assert report.ok and report[obj.name].status in ("done", "cached"), str(report)
    return plane_colors(obj, frequency), report[obj.name]


@pytest.mark.parametrize("light", sorted(LIGHTS))
@pytest.mark.parametrize("frequency", ["gouraud", "flat"])
def test_the_sphere_shadows_the_plane(light, frequency):
    plane, sphere, light_obj = scene_with_sphere(light)
    classic, _ = shade(plane, frequency, shadows=False)
    shadowed, entry = shade(plane, frequency)  # None: the scene's (the light casts)
    assert entry.shadow_rays > 0 and "shadows" in entry.timings
    distance = distance_to_ray(plane_points(plane, frequency), light_obj)
    inside, outside = distance < INSCRIBED - MARGIN, distance > RADIUS + MARGIN
    lit = classic.max(axis=1) > 1e-3
    assert (inside & lit).sum() > 10 and (outside & lit).sum() > 100
    assert np.all(shadowed[inside] == 0)
    np.testing.assert_array_equal(shadowed[outside], classic[outside])
    # True: every light casts (this one already does): the same pass, from the cache
    forced, entry = shade(plane, frequency, shadows=True)
    assert entry.status == "cached"
    np.testing.assert_array_equal(forced, shadowed)


def test_shadows_off_is_todays_pass_exactly():
    plane, sphere, light_obj = scene_with_sphere("point")
    off, _ = shade(plane, "gouraud", shadows=False)
    pass_cache.clear_cache()
    light_obj.data.use_shadow = False  # no light casts: also no ray at all
    none, entry = shade(plane, "gouraud")
    assert entry.shadow_rays == 0 and "shadows" not in entry.timings
    np.testing.assert_array_equal(off, none)
    forced, _ = shade(plane, "gouraud", shadows=True)  # True: casts regardless
    assert np.count_nonzero(forced.max(axis=1) == 0) > 10


@pytest.mark.parametrize("switch", ["visible_shadow", "hide_render"])
def test_an_object_that_does_not_cast(switch):
    plane, sphere, light_obj = scene_with_sphere("point")
    classic, _ = shade(plane, "gouraud", shadows=False)
    setattr(sphere, switch, switch == "hide_render")
    got, _ = shade(plane, "gouraud")
    np.testing.assert_array_equal(got, classic)
    setattr(sphere, switch, switch != "hide_render")  # back on: the cache sees the change
    again, _ = shade(plane, "gouraud")
    assert np.count_nonzero(again.max(axis=1) == 0) > 10


def test_instances_and_modifiers_cast():
    """An Array modifier's second sphere 3 m along x, and a collection instance of the
    sphere at -3 m: three shadows."""
    plane, sphere, light_obj = scene_with_sphere("sun")
    light_obj.rotation_euler = (0, 0, 0)  # straight down: the shadows are discs
    array = sphere.modifiers.new("Array", "ARRAY")
    array.use_relative_offset, array.use_constant_offset = False, True
    array.constant_offset_displace = (3.0, 0.0, 0.0)
    collection = bpy.data.collections.new("occluder")
    bpy.ops.mesh.primitive_uv_sphere_add(segments=SEGMENTS, ring_count=RINGS, radius=RADIUS)
    source = bpy.context.object
    for users in list(source.users_collection):
        users.objects.unlink(source)
    collection.objects.link(source)
    empty = bpy.data.objects.new("instance", None)
    empty.instance_type, empty.instance_collection = "COLLECTION", collection
    empty.location = (-3.0, 0.0, 1.5)
    bpy.context.scene.collection.objects.link(empty)
    got, _ = shade(plane, "gouraud")
    points = plane_points(plane, "gouraud")
    for centre in ((0, 0, 1.5), (3, 0, 1.5), (-3, 0, 1.5)):
        flat = np.hypot(*(points[:, :2] - centre[:2]).T)
        assert np.all(got[flat < INSCRIBED - MARGIN] == 0), centre
    assert np.all(got[np.min([np.hypot(*(points[:, :2] - c).T) for c in
                              ((0, 0), (3, 0), (-3, 0))], axis=0) > RADIUS + MARGIN] > 0)


def test_a_torus_shadows_itself():
    for obj in [o for o in bpy.data.objects if o.type == "MESH"]:
        bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_torus_add(major_segments=48, minor_segments=16, major_radius=1.0,
                                     minor_radius=0.35)
    torus = bpy.context.object
    bpy.ops.object.shade_smooth()
    light_obj = only_light("SUN", 3.0, rotation=(0.0, math.radians(-76), 0.0))
    report = sm.shade([torus], "lambert", "gouraud", shadows=False)
    _, classic = colors(torus, "sm_gouraud")
    sm.shade([torus], "lambert", "gouraud")
    _, got = colors(torus, "sm_gouraud")
    assert report.ok
    co = np.empty(len(torus.data.vertices) * 3, np.float32)
    torus.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    # facing the low sun, on the inner side of the far half: in the near half's shadow
    hidden = (classic[:, 0] > 0.05) & (got[:, 0] == 0)
    assert hidden.sum() > 10
    assert np.all(np.hypot(co[hidden, 0], co[hidden, 1]) < 1.2)
    assert np.all((got == classic) | (got == 0))


def test_a_moved_light_traces_only_its_own_shadow_rays():
    """Two casting lights; the second moves: the pass takes the first's visibility from
    the cache (occluders.visibility_cache) and gives what a pass without caches gives."""
    from addon.blender.reading import occluders

    plane, _, point = scene_with_sphere("point")
    sun_data = bpy.data.lights.new("sm_sun_too", "SUN")
    sun_data.energy = 3.0
    sun = bpy.data.objects.new(sun_data.name, sun_data)
    bpy.context.scene.collection.objects.link(sun)
    sun.rotation_euler = (0.6, 0.3, 0.0)
    shade(plane, "gouraud")
    cache = occluders.visibility_cache
    hits, misses = cache.hits, cache.misses
    point.location.x += 0.5
    bpy.context.view_layer.update()
    got, _ = shade(plane, "gouraud")
    assert (cache.hits - hits, cache.misses - misses) == (1, 1)  # the sun kept, the point new
    report = software_pass.shade([plane], "lambert", "gouraud", use_cache=False)
    assert report.ok and cache.hits - hits == 1  # use_cache=False traced everything again
    assert np.array_equal(got, plane_colors(plane, "gouraud"))
    assert (got[:, :3] == 0).all(axis=1).any()  # there is a shadow to get right


@pytest.mark.parametrize("frequency", ["flat", "gouraud"])
@pytest.mark.parametrize("location", [(4.0, -4.0, 5.0), (-3.0, -2.0, 1.0)])
def test_suzanne_faces_never_shadow_their_own_sample_point(frequency, location):
    """Suzanne (bpy's primitive: bent quads, concave ears and eyes) under one point light:
    a face (flat) or vertex (Gouraud) facing the light is black exactly when a face other
    than its own (flat: the face; Gouraud: any face around the vertex) is in the way, by an
    independent float64 test over every triangle. Before the own-face rule about a third
    of the lit faces were black: the ray from a bent quad's centroid hit the quad."""
    from tests.core.test_shadows import own_face_brute_force
    from addon.core.lighting import Light
    from addon.core.raycast import triangulate

    for obj in [o for o in bpy.data.objects if o.type == "MESH"]:
        bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_monkey_add(location=(0.0, 0.0, 1.0))
    monkey = bpy.context.object
    if frequency == "gouraud":
        bpy.ops.object.shade_smooth()
    only_light("POINT", 1000.0, location)
    report = sm.shade(monkey, "lambert", frequency, shadows=True)
    assert report[monkey.name].status == "done", report
    domain, values = colors(monkey, f"sm_{frequency}")
    mesh = monkey.data
    count = len(mesh.vertices)
    positions = np.empty(count * 3, np.float32)
    mesh.vertices.foreach_get("co", positions)
    positions = positions.reshape(-1, 3) + np.float32([0, 0, 1])
    corner_verts = np.array([v for p in mesh.polygons for v in p.vertices], np.int64)
    face_offsets = np.concatenate([[0], np.cumsum([p.loop_total for p in mesh.polygons])])
    triangles = triangulate(corner_verts, face_offsets)
    tri_face = np.repeat(np.arange(len(mesh.polygons)), np.diff(face_offsets) - 2)
    light = Light("POINT", 1000.0, position=location)
    if frequency == "flat":
        points = np.array([p.center for p in mesh.polygons]) + [0, 0, 1]
        normals = np.array([p.normal for p in mesh.polygons])
        owned = [{p.index} for p in mesh.polygons]
        value = values[[p.loop_start for p in mesh.polygons]].sum(axis=1)
    else:
        points = positions.astype(np.float64)
        normals = np.array([v.normal for v in mesh.vertices])
        owned = [set() for _ in range(count)]
        for p in mesh.polygons:
            for v in p.vertices:
                owned[v].add(p.index)
        assert domain == "POINT"
        value = values.sum(axis=1)
    facing = np.einsum("ij,ij->i", normals, np.asarray(location) - points) > 1e-6
    blocked = own_face_brute_force(positions, triangles, tri_face, points[facing], light,
                                   [owned[i] for i in np.flatnonzero(facing)])
    assert facing.sum() > 100 and blocked.sum() > 5  # the ears and brows do shadow
    np.testing.assert_array_equal(value[facing] <= 0, blocked)
