"""The software pass in a real (headless) Blender: values against Lambert's formula written
out independently here (mathutils, float64), flat and split-normal layout, transforms,
bad input, and the cache."""

import math

import bpy
import numpy as np
import pytest
from mathutils import Matrix, Vector

import addon.api as sm
from addon.blender.backends import pass_cache, software_pass

ALBEDO = 0.8  # Lambert's default diffuse
RTOL = 2e-5  # float32 pass against a float64 formula


# -- scene helpers ----------------------------------------------------------------------

def only_light(kind="POINT", energy=1000.0, location=(4.0, 1.0, 6.0), rotation=(0, 0, 0),
               **settings):
    """Remove the factory light and add one light of ``kind``."""
    for obj in [o for o in bpy.data.objects if o.type == "LIGHT"]:
        bpy.data.objects.remove(obj)
    data = bpy.data.lights.new(f"sm_{kind.lower()}", kind)
    data.energy = energy
    data.shadow_soft_size = 0.0
    for key, value in settings.items():
        setattr(data, key, value)
    obj = bpy.data.objects.new(data.name, data)
    bpy.context.scene.collection.objects.link(obj)
    obj.location = location
    obj.rotation_euler = rotation
    return obj


def add(kind, smooth=True, **options):
    for obj in [o for o in bpy.data.objects if o.type == "MESH"]:
        bpy.data.objects.remove(obj)
    {"cube": bpy.ops.mesh.primitive_cube_add, "sphere": bpy.ops.mesh.primitive_uv_sphere_add,
     "suzanne": bpy.ops.mesh.primitive_monkey_add}[kind](**options)
    obj = bpy.context.object
    if smooth:
        bpy.ops.object.shade_smooth()
    else:
        bpy.ops.object.shade_flat()
    return obj


def colors(obj, name):
    attribute = obj.data.attributes[name]
    out = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", out)
    return attribute.domain, out.reshape(-1, 4)[:, :3]


def irradiance(light_obj, point: Vector, normal: Vector) -> float:
    """Lambert's irradiance factor E max(n.l, 0) written out from the Blender light."""
    data = light_obj.data
    axis = (light_obj.matrix_world.to_3x3() @ Vector((0, 0, -1))).normalized()
    n = normal.normalized()
    if data.type == "SUN":
        return data.energy * max(n.dot(-axis), 0.0)
    d = light_obj.matrix_world.translation - point
    r = d.length
    l = d / r
    e = data.energy / (4 * math.pi) / (r * r)
    if data.type == "SPOT":
        cos_half = math.cos(data.spot_size / 2)
        t = (-l).dot(axis) - cos_half
        width = (1 - cos_half) * data.spot_blend
        t = min(max(t / width if width > 0 else (1.0 if t > 0 else 0.0), 0.0), 1.0)
        e *= t * t * (3 - 2 * t)
    return e * max(n.dot(l), 0.0)


def lambert(light_obj, point, normal, albedo=ALBEDO):
    return albedo / math.pi * irradiance(light_obj, point, normal)


def world(obj, co, normal):
    m = obj.matrix_world
    return m @ Vector(co), (m.to_3x3().inverted().transposed() @ Vector(normal))


LIGHTS = {
    "point": dict(kind="POINT", energy=1000.0, location=(4.0, 1.0, 6.0)),
    "sun": dict(kind="SUN", energy=3.0, rotation=(0.6, 0.3, 0.0)),
    "spot": dict(kind="SPOT", energy=2000.0, location=(0.5, -3.0, 4.0),
                 rotation=(math.radians(40), 0, 0), spot_size=math.radians(100),
                 spot_blend=0.3),
}


# -- values -----------------------------------------------------------------------------

@pytest.mark.parametrize("light", sorted(LIGHTS))
@pytest.mark.parametrize("shape", ["sphere", "suzanne"])
def test_gouraud_matches_lamberts_formula_at_vertices(shape, light):
    obj = add(shape)
    light_obj = only_light(**LIGHTS[light])
    report = sm.shade([obj], "lambert", "gouraud", shadows=False)
    assert report.ok and report[obj.name].status == "done", str(report)
    domain, got = colors(obj, "sm_gouraud")
    assert domain == "POINT"
    mesh = obj.data
    lit = 0
    for index in range(0, len(mesh.vertices), max(1, len(mesh.vertices) // 60)):
        v = mesh.vertices[index]
        p, n = world(obj, v.co, v.normal)
        expected = lambert(light_obj, p, n)
        assert got[index] == pytest.approx([expected] * 3, rel=RTOL, abs=1e-7), index
        lit += expected > 0
    assert lit > 5


@pytest.mark.parametrize("light", sorted(LIGHTS))
def test_cube_split_normals_keep_hard_edges(light):
    """The cube is flat shaded: one color per corner, and a vertex's corners on different
    faces get their faces' colors."""
    obj = add("cube", smooth=False)
    light_obj = only_light(**LIGHTS[light])
    sm.shade(obj, "lambert", "gouraud", shadows=False)
    domain, got = colors(obj, "sm_gouraud")
    assert domain == "CORNER"
    mesh = obj.data
    for loop in mesh.loops:
        p, n = world(obj, mesh.vertices[loop.vertex_index].co, loop.normal)
        assert got[loop.index] == pytest.approx([lambert(light_obj, p, n)] * 3, rel=RTOL,
                                                abs=1e-7)
    towards = light_obj.matrix_world.translation if light != "sun" else Vector((1e3, 1e3, 1e3))
    nearest = min(mesh.vertices, key=lambda v: ((obj.matrix_world @ v.co) - towards).length)
    corners = [loop.index for loop in mesh.loops if loop.vertex_index == nearest.index]
    assert len({round(float(got[i, 0]), 6) for i in corners}) == 3  # three faces, three colors


def test_sharp_edge_on_smooth_mesh_splits_the_color():
    obj = add("sphere")
    only_light(**LIGHTS["point"])
    mesh = obj.data
    sharp = mesh.attributes.new("sharp_edge", "BOOLEAN", "EDGE")
    values = np.zeros(len(mesh.edges), bool)
    values[: len(values) // 2] = True
    sharp.data.foreach_set("value", values)
    mesh.update()
    assert mesh.normals_domain == "CORNER"
    sm.shade(obj, "lambert", "gouraud", shadows=False)
    domain, got = colors(obj, "sm_gouraud")
    assert domain == "CORNER" and len(got) == len(mesh.loops)
    normals = np.empty(len(mesh.loops) * 3, np.float32)
    mesh.corner_normals.foreach_get("vector", normals)
    light_obj = bpy.data.objects["sm_point"]
    for loop in list(mesh.loops)[::37]:
        p, _ = world(obj, mesh.vertices[loop.vertex_index].co, (0, 0, 1))
        n = obj.matrix_world.to_3x3().inverted().transposed() @ Vector(
            normals[3 * loop.index: 3 * loop.index + 3])
        assert got[loop.index] == pytest.approx([lambert(light_obj, p, n)] * 3, rel=RTOL,
                                                abs=1e-7)


@pytest.mark.parametrize("light", sorted(LIGHTS))
@pytest.mark.parametrize("shape", ["cube", "sphere", "suzanne"])
def test_flat_is_constant_per_face_and_matches_the_formula(shape, light):
    obj = add(shape)
    light_obj = only_light(**LIGHTS[light])
    report = sm.shade(obj, "lambert", "flat", shadows=False)
    assert report[obj.name].status == "done"
    domain, got = colors(obj, "sm_flat")
    assert domain == "CORNER"
    mesh = obj.data
    for face in mesh.polygons:
        corners = got[face.loop_start: face.loop_start + face.loop_total]
        assert np.all(corners == corners[0])
        if face.index % 7:
            continue
        centroid = sum((mesh.vertices[v].co for v in face.vertices), Vector()) / len(face.vertices)
        p, n = world(obj, centroid, face.normal)
        assert corners[0] == pytest.approx([lambert(light_obj, p, n)] * 3, rel=1e-4, abs=1e-6)


@pytest.mark.parametrize("scale", [(1.5, 0.5, 2.0), (-1.0, 1.0, 1.0), (-1.2, -0.7, -2.0)])
@pytest.mark.parametrize("frequency", ["gouraud", "flat"])
def test_transformed_and_negatively_scaled_objects(scale, frequency):
    obj = add("suzanne")
    obj.location = (0.3, -0.5, 0.8)
    obj.rotation_euler = (0.4, -0.2, 1.1)
    obj.scale = scale
    light_obj = only_light(**LIGHTS["point"])
    sm.shade(obj, "lambert", frequency, shadows=False)
    _, got = colors(obj, f"sm_{frequency}")
    mesh = obj.data
    lit = 0
    if frequency == "gouraud":
        for v in list(mesh.vertices)[::9]:
            p, n = world(obj, v.co, v.normal)
            expected = lambert(light_obj, p, n)
            assert got[v.index] == pytest.approx([expected] * 3, rel=1e-4, abs=1e-7)
            lit += expected > 0
    else:
        for face in list(mesh.polygons)[::9]:
            centroid = sum((mesh.vertices[i].co for i in face.vertices), Vector()) / face.loop_total
            p, n = world(obj, centroid, face.normal)
            expected = lambert(light_obj, p, n)
            assert got[face.loop_start] == pytest.approx([expected] * 3, rel=1e-4, abs=1e-6)
            lit += expected > 0
    assert lit > 3  # the normals point outward: the side facing the light is lit


def test_blinn_phong_with_four_lights_matches_the_core_in_world_space():
    from addon.core import bundled, shade_points
    from addon.blender.reading import scene as scene_io

    obj = add("sphere")
    obj.location = (0.2, 0.1, -0.3)
    only_light(**LIGHTS["point"])
    for k in range(3):
        data = bpy.data.lights.new(f"extra{k}", "POINT")
        data.energy = 200.0 * (k + 1)
        extra = bpy.data.objects.new(data.name, data)
        bpy.context.scene.collection.objects.link(extra)
        extra.location = (3 * math.cos(k), 3 * math.sin(k), 1.0 + k)
    params = {"shininess": 20.0, "specular": (0.4, 0.3, 0.2)}
    sm.shade(obj, "blinn_phong", "gouraud", params=params, shadows=False)
    _, got = colors(obj, "sm_gouraud")
    bpy.context.view_layer.update()
    lights, _ = scene_io.scene_lights(bpy.context.scene)
    assert len(lights) == 4
    view, _ = scene_io.scene_view(bpy.context.scene)
    m = obj.matrix_world
    p = np.array([tuple(m @ v.co) for v in obj.data.vertices], np.float64)
    n = np.array([tuple(m.to_3x3().inverted().transposed() @ v.normal)
                  for v in obj.data.vertices], np.float64)
    expected = shade_points(bundled()["blinn_phong"], p, n, lights, view, params,
                            dtype=np.float64).colors
    assert np.allclose(got, expected, rtol=1e-4, atol=1e-6)


# -- spot lights are dropped per point -------------------------------------------------------

def test_spot_is_dropped_outside_its_cone_and_reported():
    obj = add("sphere", segments=64, ring_count=32)
    only_light(kind="SPOT", energy=1000.0, location=(0, 0, 4), spot_size=math.radians(20),
               spot_blend=0.0)
    report = sm.shade(obj, "lambert", "gouraud", params={"ambient": (0.01, 0.02, 0.03)},
                      shadows=False)
    entry = report[obj.name]
    assert any("outside its cone" in why for _, why in entry.lights_skipped)
    _, got = colors(obj, "sm_gouraud")
    mesh = obj.data
    light_obj = bpy.data.objects["sm_spot"]
    for v in mesh.vertices:
        p, n = world(obj, v.co, v.normal)
        expected = lambert(light_obj, p, n) + np.array([0.01, 0.02, 0.03])
        assert got[v.index] == pytest.approx(expected, rel=RTOL, abs=1e-6)


# -- modifiers ----------------------------------------------------------------------------

def test_deforming_modifier_is_seen():
    obj = add("sphere")
    light_obj = only_light(**LIGHTS["point"])
    modifier = obj.modifiers.new("push", "DISPLACE")
    modifier.strength = 0.5  # no texture: moves every vertex along its normal
    sm.shade(obj, "lambert", "gouraud", shadows=False)
    _, got = colors(obj, "sm_gouraud")
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    for v in list(evaluated.vertices)[::23]:
        p, n = world(obj, v.co, v.normal)
        assert got[v.index] == pytest.approx([lambert(light_obj, p, n)] * 3, rel=RTOL, abs=1e-7)


def test_subdivision_shades_the_original_vertices_on_the_subdivided_surface():
    obj = add("suzanne")
    light_obj = only_light(**LIGHTS["point"])
    obj.modifiers.new("subdivide", "SUBSURF").levels = 2
    report = sm.shade(obj, "lambert", "gouraud", shadows=False)
    entry = report[obj.name]
    assert entry.status == "done" and any("topology" in note for note in entry.notes)
    domain, got = colors(obj, "sm_gouraud")
    assert domain == "POINT" and len(got) == len(obj.data.vertices)
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    for index in range(0, len(obj.data.vertices), 17):
        v = evaluated.vertices[index]
        p, n = world(obj, v.co, v.normal)
        assert got[index] == pytest.approx([lambert(light_obj, p, n)] * 3, rel=1e-4, abs=1e-7)
    # the user sees it: the evaluated (subdivided) mesh carries the interpolated colors
    assert "sm_gouraud" in evaluated.attributes
    assert len(evaluated.attributes["sm_gouraud"].data) == len(evaluated.vertices)
    flat = sm.shade(obj, "lambert", "flat", shadows=False)[obj.name]
    assert flat.status == "done" and flat.count == len(obj.data.loops)


# -- bad input ------------------------------------------------------------------------------

def test_bad_objects_are_skipped_with_a_reason_and_others_still_shaded():
    cube = bpy.data.objects["Cube"]
    empty_mesh = bpy.data.meshes.new("points_only")
    empty_mesh.vertices.add(3)
    points = bpy.data.objects.new("points_only", empty_mesh)
    bpy.context.scene.collection.objects.link(points)
    report = sm.shade([bpy.data.objects["Camera"], bpy.data.objects["Light"], points, cube,
                       "not an object"], "lambert", "gouraud")
    assert report["Camera"].status == "skipped" and "not a mesh" in report["Camera"].reason
    assert report["Light"].status == "skipped"
    assert report["points_only"].status == "skipped"
    assert "no faces" in report["points_only"].reason
    assert "sm_gouraud" not in empty_mesh.attributes
    assert report["not an object"].status == "skipped"
    assert report["Cube"].status == "done"
    assert "skipped" in str(report)


@pytest.mark.parametrize("kwargs, message", [
    (dict(model="no_such_model"), "unknown model"),
    (dict(frequency="phong"), "frequency"),
    (dict(params={"diffuse": 2.0}), "three numbers"),
    (dict(params={"roughness": 0.5}), "no parameter"),
])
def test_bad_input_changes_nothing(kwargs, message):
    cube = bpy.data.objects["Cube"]
    options = {"model": "lambert", "frequency": "gouraud", **kwargs}
    report = sm.shade([cube], options.pop("model"), options.pop("frequency"), **options)
    assert not report.ok and message in " ".join(report.errors)
    assert report["Cube"].status == "skipped"
    assert "sm_gouraud" not in cube.data.attributes and "sm_flat" not in cube.data.attributes


def test_no_lights_gives_ambient_with_a_warning():
    only_light()
    for obj in [o for o in bpy.data.objects if o.type == "LIGHT"]:
        bpy.data.objects.remove(obj)
    cube = bpy.data.objects["Cube"]
    report = sm.shade(cube, "lambert", "flat", params={"ambient": (0.1, 0.2, 0.3)})
    assert any("no light" in w for w in report.warnings)
    _, got = colors(cube, "sm_flat")
    assert np.allclose(got, [0.1, 0.2, 0.3])


def test_hidden_and_zero_power_lights_are_skipped_and_reported():
    light_obj = only_light(**LIGHTS["point"])
    light_obj.hide_render = True
    data = bpy.data.lights.new("dark", "POINT")
    data.energy = 0.0
    dark = bpy.data.objects.new("dark", data)
    bpy.context.scene.collection.objects.link(dark)
    cube = bpy.data.objects["Cube"]
    report = sm.shade(cube, "lambert", "gouraud")
    skipped = dict(report["Cube"].lights_skipped)
    assert skipped["sm_point"] == "hidden" and "no power" in skipped["dark"]
    assert report.warnings
    assert np.all(colors(cube, "sm_gouraud")[1] == 0)


def test_no_camera_says_what_is_assumed():
    bpy.data.objects.remove(bpy.data.objects["Camera"])
    report = sm.shade(bpy.data.objects["Cube"], "blinn_phong", "gouraud")
    assert any("no camera" in w and "(0, 0, 10)" in w for w in report.warnings)
    assert report["Cube"].status == "done"


def test_linked_library_mesh_is_not_written(tmp_path):
    path = str(tmp_path / "library.blend")
    mesh = bpy.data.meshes.new("linked_mesh")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    bpy.data.libraries.write(path, {mesh})
    bpy.data.meshes.remove(mesh)
    with bpy.data.libraries.load(path, link=True) as (source, target):
        target.meshes = ["linked_mesh"]
    linked = target.meshes[0]
    assert linked.library is not None
    obj = bpy.data.objects.new("uses_linked", linked)
    bpy.context.scene.collection.objects.link(obj)
    report = sm.shade(obj, "lambert", "gouraud", shadows=False)
    assert report["uses_linked"].status == "skipped"
    assert "linked" in report["uses_linked"].reason and "library" in report["uses_linked"].reason
    assert "sm_gouraud" not in linked.attributes


# -- the cache ----------------------------------------------------------------------------

def _status(obj, **kwargs):
    options = {"model": "lambert", "frequency": "gouraud", **kwargs}
    return sm.shade(obj, options.pop("model"), options.pop("frequency"), **options)[obj.name].status


def test_unchanged_object_is_cached_and_any_change_recomputes():
    obj = add("sphere")
    light_obj = only_light(**LIGHTS["point"])
    assert _status(obj) == "done"
    assert _status(obj) == "cached"
    before = colors(obj, "sm_gouraud")[1].copy()

    light_obj.location.x += 0.5  # move the light
    assert _status(obj) == "done"
    assert not np.allclose(colors(obj, "sm_gouraud")[1], before)
    assert _status(obj) == "cached"

    light_obj.data.energy *= 2  # light data
    assert _status(obj) == "done"
    assert _status(obj) == "cached"

    obj.data.vertices[0].co.z += 0.3  # edit the mesh
    obj.data.update()
    assert _status(obj) == "done"
    assert _status(obj) == "cached"

    positions = np.empty(len(obj.data.vertices) * 3, np.float32)  # bulk edit, no update()
    obj.data.attributes["position"].data.foreach_get("vector", positions)
    obj.data.attributes["position"].data.foreach_set("vector", positions * 1.1)
    assert _status(obj) == "done"

    assert _status(obj, params={"diffuse": (0.5, 0.5, 0.5)}) == "done"  # a parameter
    assert _status(obj, params={"diffuse": (0.5, 0.5, 0.5)}) == "cached"
    assert _status(obj, model="blinn_phong") == "done"  # the model
    assert _status(obj, frequency="flat") == "done"  # the other attribute
    assert _status(obj) == "done"  # back to lambert gouraud: parameters changed

    obj.location.y += 1  # the transform
    assert _status(obj) == "done"
    obj.modifiers.new("push", "DISPLACE").strength = 0.1  # a modifier
    assert _status(obj) == "done"
    assert _status(obj) == "cached"

    bpy.context.scene.camera.location.x += 1  # the camera
    assert _status(obj) == "done"
    obj.data.attributes.remove(obj.data.attributes["sm_gouraud"])  # the output deleted
    assert _status(obj) == "done"
    obj.data.attributes["sm_gouraud"].name = "kept"  # renamed: the depsgraph says nothing
    assert _status(obj) == "done"
    assert _status(obj) == "cached"


@pytest.mark.parametrize("frequency", ["gouraud", "flat"])
def test_a_re_shade_reaches_the_evaluated_mesh_the_viewport_shows(frequency):
    """Overwriting the colors of an existing attribute (the active one already) must reach
    the evaluated mesh too: Blender 4.2 does not tag a bulk write for the depsgraph."""
    obj = add("sphere")
    light_obj = only_light(**LIGHTS["point"])
    name = software_pass.ATTRIBUTES[frequency]
    assert _status(obj, frequency=frequency) == "done"
    light_obj.location.x += 2.0
    assert _status(obj, frequency=frequency) == "done"
    evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
    shown, written = colors(evaluated, name)[1], colors(obj, name)[1]
    assert np.array_equal(shown, written)


LIGHT_CHANGES = {
    "location": lambda o: setattr(o.location, "x", o.location.x + 1e-3),
    "rotation": lambda o: setattr(o.rotation_euler, "x", o.rotation_euler.x + 1e-3),
    "energy": lambda o: setattr(o.data, "energy", o.data.energy * 1.01),
    "color": lambda o: setattr(o.data, "color", (1.0, 0.9, 0.8)),
    "name": lambda o: setattr(o, "name", o.name + "2"),
    "cast shadow": lambda o: setattr(o.data, "use_shadow", not o.data.use_shadow),
    "spot size": lambda o: setattr(o.data, "spot_size", o.data.spot_size * 0.9),
    "spot blend": lambda o: setattr(o.data, "spot_blend", 0.5),
    "type": lambda o: setattr(o.data, "type", "POINT"),
}


@pytest.mark.parametrize("change", LIGHT_CHANGES)
def test_a_light_read_again_is_reused_only_while_nothing_it_is_made_from_changed(change):
    from addon.blender.reading import scene as scene_io

    obj = add("sphere")
    light_obj = only_light(**LIGHTS["spot"])
    scene, view_layer = bpy.context.scene, bpy.context.view_layer
    first = scene_io.scene_lights(scene, view_layer)[0][0]
    assert scene_io.scene_lights(scene, view_layer)[0][0] is first  # reused, not remade
    assert _status(obj) == "done" and _status(obj) == "cached"
    LIGHT_CHANGES[change](light_obj)
    view_layer.update()
    read = scene_io.scene_lights(scene, view_layer)[0][0]
    scene_io._light_memo.clear()
    fresh = scene_io.scene_lights(scene, view_layer)[0][0]
    assert read == fresh and read != first  # exactly what reading it anew gives
    assert _status(obj) == "done"


@pytest.mark.parametrize("change", ["location", "rotation", "type"])
def test_the_camera_read_again_is_reused_only_while_it_is_unchanged(change):
    from addon.blender.reading import scene as scene_io

    add("sphere")
    camera = bpy.context.scene.camera
    first = scene_io.view_from_camera(camera)
    assert scene_io.view_from_camera(camera) is first
    {"location": lambda: setattr(camera.location, "x", camera.location.x + 1e-3),
     "rotation": lambda: setattr(camera.rotation_euler, "z", camera.rotation_euler.z + 1e-3),
     "type": lambda: setattr(camera.data, "type", "ORTHO")}[change]()
    bpy.context.view_layer.update()
    read = scene_io.view_from_camera(camera)
    scene_io._view_memo[0] = None
    assert read == scene_io.view_from_camera(camera) and read != first


def test_cache_survives_a_render_consuming_updates():
    obj = add("sphere")
    light_obj = only_light(**LIGHTS["point"])
    assert _status(obj) == "done"
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 1
    scene.render.resolution_x = scene.render.resolution_y = 16
    obj.data.vertices[0].co.z += 0.3
    obj.data.update()
    light_obj.location.x += 0.3
    bpy.ops.render.render()
    assert _status(obj) == "done"
    assert _status(obj) == "cached"


def test_report_says_what_was_computed_and_timed():
    obj = add("sphere")
    only_light(**LIGHTS["point"])
    report = sm.shade(obj, "blinn_phong", "gouraud")
    entry = report[obj.name]
    assert entry.model == "blinn_phong" and entry.attribute == "sm_gouraud"
    assert entry.count == len(obj.data.vertices) and entry.seconds > 0
    assert {"read", "shade", "write"} <= set(entry.timings)
    assert entry.lights_used == ["sm_point"] and entry.operations > 0
    assert obj.name in str(report)
    assert software_pass.ATTRIBUTES["gouraud"] == "sm_gouraud"


# -- bulk reads ---------------------------------------------------------------------------

@pytest.mark.parametrize("shape", ["cube", "sphere", "suzanne"])
def test_fast_face_offsets_equal_loop_start(shape):
    from addon.blender.reading import mesh_io

    obj = add(shape)
    obj.modifiers.new("tri", "TRIANGULATE").min_vertices = 5  # n-gons stay, if any
    for mesh in (obj.data, obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data):
        assert np.array_equal(mesh_io.read_face_offsets(mesh), mesh_io.read_face_offsets_slow(mesh))
    ngon = bpy.data.meshes.new("ngon")
    ngon.from_pydata([(math.cos(a), math.sin(a), 0) for a in np.linspace(0, 6, 7)] + [(0, 0, 1)],
                     [], [tuple(range(7)), (0, 1, 7)])
    assert list(mesh_io.read_face_offsets(ngon)) == [0, 7, 10]


def test_cached_entry_reports_the_saving():
    obj = add("sphere")
    only_light(**LIGHTS["point"])
    first = sm.shade(obj, "lambert", "gouraud", shadows=False)[obj.name]
    again = sm.shade(obj, "lambert", "gouraud", shadows=False)
    entry = again[obj.name]
    assert entry.status == "cached" and "saving about" in entry.reason
    assert entry.count == first.count and entry.seconds >= 0
    entry.notes.append("the caller's own")  # each report's lists are the caller's
    entry.lights_used.clear()
    entry.timings["x"] = 1.0
    later = sm.shade(obj, "lambert", "gouraud", shadows=False)[obj.name]
    assert later.status == "cached" and later is not entry
    assert later.notes == first.notes and later.lights_used == first.lights_used
    assert later.timings == {} and first.status == "done"
    assert "1 unchanged" in str(again)


def test_the_pass_reuses_its_look_only_for_equal_parameters():
    """The pass keeps the last pass's validated look: parameters that compare equal reuse
    it, a changed value (also one changed in place in the caller's dict) does not, and
    numpy arrays as values (which do not compare to one bool) work every time."""
    import numpy as np
    obj = add("sphere")
    only_light(**LIGHTS["point"])
    params = {"diffuse": [0.5, 0.5, 0.5]}
    first = software_pass.shade(obj, "lambert", "gouraud", params=params, use_cache=False)
    params["diffuse"][0] = 0.25  # changed in place: a new look
    second = software_pass.shade(obj, "lambert", "gouraud", params=params, use_cache=False)
    assert first.ok and second.ok
    assert pass_cache.last_look[0][2].resolved["diffuse"] == (0.25, 0.5, 0.5)
    for _ in range(2):
        arrays = software_pass.shade(obj, "lambert", "gouraud",
                                     params={"diffuse": np.array([0.3, 0.3, 0.3])})
        assert arrays.ok, arrays.errors
