"""Many objects in one pass: shaded as one batch per kind of normals, the result must be
the same as shading each object alone, with the same per-object report, and the cache must
skip exactly the unchanged ones."""

import math

import bpy
import numpy as np
import pytest

from addon.blender.backends import pass_cache, software_pass


def _light(kind, location, rotation=(0.0, 0.0, 0.0), **settings):
    data = bpy.data.lights.new(f"batch_{kind.lower()}_{len(bpy.data.lights)}", kind)
    data.energy = 800.0
    for key, value in settings.items():
        setattr(data, key, value)
    obj = bpy.data.objects.new(data.name, data)
    bpy.context.scene.collection.objects.link(obj)
    obj.location, obj.rotation_euler = location, rotation
    return obj


@pytest.fixture
def scene():
    """Objects of different sizes, smooth, flat (split normals) and sharp-edged; moved,
    rotated (unit normals kept), scaled and mirrored (normals renormalized), one with a
    vertex at NaN (black, counted); a point light and a spot whose cone covers some."""
    for obj in [o for o in bpy.data.objects if o.type in ("MESH", "LIGHT")]:
        bpy.data.objects.remove(obj)
    _light("POINT", (4.0, 1.0, 6.0))
    _light("SPOT", (0.0, 0.0, 6.0), spot_size=math.radians(40.0), spot_blend=0.3)
    objects = []
    makers = [lambda: bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12),
              lambda: bpy.ops.mesh.primitive_monkey_add(),
              lambda: bpy.ops.mesh.primitive_cube_add(),
              lambda: bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3)]
    transforms = [((0, 0, 0), (0, 0, 0), (1, 1, 1)), ((3, 0, 0), (0.3, 0.2, 1.1), (1, 1, 1)),
                  ((-3, 1, 0), (0, 0, 0.4), (1.5, 0.5, 2.0)), ((0, 3, 1), (1, 0, 0), (-1, 1, 1)),
                  ((1, -3, 0), (0, 0, 0), (1, 1, 1)), ((-2, -2, 2), (0.5, 0.5, 0.5), (2, 2, 2))]
    for i, (location, rotation, scale) in enumerate(transforms):
        makers[i % len(makers)]()
        obj = bpy.context.object
        if i % 3 != 2:
            bpy.ops.object.shade_smooth()
        obj.location, obj.rotation_euler, obj.scale = location, rotation, scale
        objects.append(obj)
    cube = objects[2].data  # a vertex at NaN: its points are black and counted
    cube.vertices[0].co = (math.nan, 0.0, 0.0)
    cube.update()
    return objects


def _colors(obj, name):
    attribute = obj.data.attributes[name]
    out = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", out)
    return out


@pytest.mark.parametrize("frequency", ["gouraud", "flat"])
@pytest.mark.parametrize("model", ["lambert", "blinn_phong"])
def test_batch_equals_each_object_alone_bit_for_bit(scene, model, frequency):
    alone = {}
    for obj in scene:
        entry = software_pass.shade([obj], model, frequency, use_cache=False)[obj.name]
        assert entry.status == "done" and entry.batch == 1
        alone[obj.name] = (_colors(obj, software_pass.ATTRIBUTES[frequency]), entry)
    together = software_pass.shade(scene, model, frequency, use_cache=False)
    assert [o.name for o in together.objects] == [o.name for o in scene]  # input order
    # unit normals kept (moved, rotated, mirrored: 4 objects) or not (scaled: 2): 2 batches
    assert {o.batch for o in together.objects} == {2, 4}
    for obj in scene:
        colors, entry = alone[obj.name]
        batched = together[obj.name]
        assert np.array_equal(_colors(obj, software_pass.ATTRIBUTES[frequency]), colors), \
            obj.name
        assert (batched.status, batched.domain, batched.count, batched.points, batched.bad,
                batched.operations, batched.lights_skipped) == \
            (entry.status, entry.domain, entry.count, entry.points, entry.bad,
             entry.operations, entry.lights_skipped)
    assert together[scene[2].name].bad > 0  # the NaN vertex
    assert any("outside its cone" in why for o in together.objects
               for _, why in o.lights_skipped)


def test_cache_skips_exactly_the_unchanged_objects_of_a_batch(scene):
    # shadows off: with shadows, moving one object may change every object's shadows, and
    # a changed caster re-shades them all (docs/shadows.md)
    first = software_pass.shade(scene, "lambert", "gouraud", shadows=False)
    assert [o.status for o in first.objects] == ["done"] * len(scene)
    before = {obj.name: _colors(obj, "sm_gouraud") for obj in scene}
    scene[1].location.x += 0.25  # a transform
    scene[4].data.vertices[0].co.z += 0.5  # a mesh edit
    scene[4].data.update()
    again = software_pass.shade(scene, "lambert", "gouraud", shadows=False)
    changed = {scene[1].name, scene[4].name}
    assert {o.name for o in again.objects if o.status == "done"} == changed
    assert {o.name for o in again.objects if o.status == "cached"} == \
        {o.name for o in scene} - changed
    for obj in scene:
        same = np.array_equal(_colors(obj, "sm_gouraud"), before[obj.name])
        assert same == (obj.name not in changed), obj.name
    assert [o.status for o in software_pass.shade(scene, "lambert", "gouraud",
                                                  shadows=False).objects] == \
        ["cached"] * len(scene)


def test_a_cached_object_in_edit_mode_is_skipped_saying_why(scene):
    obj = scene[0]
    assert software_pass.shade([obj], "lambert", "gouraud")[obj.name].status == "done"
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        entry = software_pass.shade([obj], "lambert", "gouraud")[obj.name]
        assert entry.status == "skipped" and "Edit Mode" in entry.reason
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")


def _by_space(report):
    return {o.name: o.space for o in report.objects}


@pytest.mark.parametrize("frequency", ["gouraud", "flat"])
@pytest.mark.parametrize("model", ["lambert", "blinn_phong"])
def test_a_rigid_object_shaded_in_its_own_space_matches_world_space(scene, model, frequency,
                                                                    monkeypatch):
    """Objects under a rotation and a translation are shaded in their own space (lights
    and viewer brought there) when large enough: the same colors within float32 rounding
    (the points' coordinates are not rounded through world space, so if anything the own
    space is the closer to float64). Scaled and mirrored objects stay in world space."""
    name = software_pass.ATTRIBUTES[frequency]
    scene[4].data.shade_flat()  # a rigid object with split normals: its corners in own space
    scene[4].data.update()
    monkeypatch.setattr(software_pass, "OWN_SPACE_POINTS", 10**12)
    world = software_pass.shade(scene, model, frequency, use_cache=False, shadows=False)
    assert world[scene[4].name].domain == "CORNER"
    assert set(_by_space(world).values()) == {"world"}
    expected = {obj.name: _colors(obj, name) for obj in scene}
    monkeypatch.setattr(software_pass, "OWN_SPACE_POINTS", 0)
    own = software_pass.shade(scene, model, frequency, use_cache=False, shadows=False)
    rigid = {scene[i].name for i in (0, 1, 4)}  # identity, moved and rotated, moved
    assert _by_space(own) == {o.name: "object" if o.name in rigid else "world" for o in scene}
    for obj in scene:
        ours, theirs = _colors(obj, name), expected[obj.name]
        np.testing.assert_allclose(ours, theirs, rtol=2e-5, atol=2e-6 * theirs.max(),
                                   err_msg=obj.name)
        assert own[obj.name].bad == world[obj.name].bad
        assert own[obj.name].operations == world[obj.name].operations
        assert own[obj.name].lights_skipped == world[obj.name].lights_skipped


def test_a_model_that_reads_the_position_itself_stays_in_world_space(scene, monkeypatch):
    from addon.core import models
    from pathlib import Path
    text = (Path(__file__).parents[2] / "nodegroups" / "lambert.toml").read_text()
    reads_p = models.parse_model(text.replace("max(dot(N, L), 0)",
                                              "max(dot(N, L), 0) * (1 + 0.1 * length(P))"))
    monkeypatch.setattr(software_pass, "OWN_SPACE_POINTS", 0)
    report = software_pass.shade(scene, reads_p, "gouraud", use_cache=False, shadows=False)
    assert report.ok and set(_by_space(report).values()) == {"world"}
    assert software_pass.shade(scene, "lambert", "gouraud", use_cache=False,
                               shadows=False)[scene[1].name].space == "object"


@pytest.mark.parametrize("frequency", ["gouraud", "flat"])
def test_two_threads_give_the_same_colors_bit_for_bit(scene, frequency, monkeypatch):
    """threads=2 (the preference's value, or the API's) shades the same colors; a bad
    value is one error and changes nothing."""
    from addon import api
    name = software_pass.ATTRIBUTES[frequency]
    monkeypatch.setattr(software_pass, "PASS_CHUNK", 64)  # many chunks per thread
    monkeypatch.setattr(software_pass, "THREADED_CHUNK", 64)
    one = software_pass.shade(scene, "blinn_phong", frequency, use_cache=False, threads=1)
    expected = {obj.name: _colors(obj, name) for obj in scene}
    # the same colors: a change of threads alone re-shades nothing
    assert {o.status for o in api.shade(scene, "blinn_phong", frequency, threads=2).objects} \
        == {"cached"}
    pass_cache.clear_cache()
    two = api.shade(scene, "blinn_phong", frequency, threads=2)
    assert [o.status for o in two.objects] == ["done"] * len(scene)
    for obj in scene:
        assert np.array_equal(_colors(obj, name), expected[obj.name]), obj.name
        assert two[obj.name].bad == one[obj.name].bad
    for bad in (0, 1.5, "2", True):
        refused = software_pass.shade(scene, "lambert", frequency, threads=bad)
        assert refused.errors and "threads" in refused.errors[0]
        assert all(o.status == "skipped" for o in refused.objects)


def test_the_threads_preference_is_read_only_when_there_is_something_to_shade(scene,
                                                                              monkeypatch):
    from addon.blender.ui import preferences
    reads, used = [], []
    monkeypatch.setattr(preferences, "pass_threads", lambda: reads.append(1) or 2)
    shade_jobs = software_pass._shade_jobs
    monkeypatch.setattr(software_pass, "_shade_jobs",
                        lambda *args: used.append(args[-1]) or shade_jobs(*args))
    done = software_pass.shade(scene, "lambert", "gouraud", use_cache=False)
    assert {o.status for o in done.objects} == {"done"} and used == [2] and reads == [1]
    cached = software_pass.shade(scene, "lambert", "gouraud")
    assert {o.status for o in cached.objects} == {"cached"} and used == [2] and reads == [1]
    software_pass.shade(scene, "lambert", "gouraud", use_cache=False, threads=1)
    assert used == [2, 1] and reads == [1]  # an explicit value wins
