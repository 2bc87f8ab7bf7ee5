"""occluders: the scene's shadow casters as one RayCaster, following Blender's rules, and
rebuilt only when a caster changes."""

import bmesh
import bpy
import numpy as np
import pytest

from addon.blender.reading import occluders


@pytest.fixture(autouse=True)
def empty_cache():
    occluders.clear_cache()
    yield
    occluders.clear_cache()


def _caster():
    return occluders.scene_caster(bpy.context.evaluated_depsgraph_get())


def test_every_visible_caster_is_in_it_with_its_faces(add_cube):
    add_cube("Second", (5, 0, 0))
    caster, _ = _caster()
    assert caster.parts == {"Cube": (0, 6), "Second": (6, 6)}
    assert caster.count == 24  # two triangles per quad
    down = np.array([[0.0, 0.0, -1.0]])
    assert caster.occluded(np.array([[5.0, 0.0, 5.0]]), down).tolist() == [True]
    assert caster.occluded(np.array([[2.5, 0.0, 5.0]]), down).tolist() == [False]


@pytest.mark.parametrize("rule", ["hide_render", "visible_shadow"])
def test_hidden_for_render_or_for_shadow_rays_casts_nothing(add_cube, rule):
    second = add_cube("Second", (5, 0, 0))
    setattr(second, rule, {"hide_render": True, "visible_shadow": False}[rule])
    assert not occluders.casts_shadow(second)
    caster, _ = _caster()
    assert set(caster.parts) == {"Cube"}


def test_the_version_changes_only_when_a_caster_changes():
    first, version = _caster()
    again, same = _caster()
    assert again is first and same == version
    bpy.data.objects["Camera"].location.x += 1  # not a caster
    assert _caster()[1] == version
    bpy.data.objects["Cube"].location.x += 1
    moved, after = _caster()
    assert after == version + 1 and moved is not first


def test_a_concave_ngon_casts_the_shadow_it_renders_with():
    """A fan from the first corner of this L-shaped hexagon would cover its notch."""
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    mesh = bpy.data.meshes.new("L")
    bm = bmesh.new()
    corners = [(0, 0, 0), (2, 0, 0), (2, 1, 0), (1, 1, 0), (1, 2, 0), (0, 2, 0)]
    bm.faces.new([bm.verts.new(c) for c in corners[2:] + corners[:2]])  # first corner (2, 1)
    bm.to_mesh(mesh)
    bm.free()
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("L", mesh))
    caster, _ = _caster()
    down = np.array([[0.0, 0.0, -1.0]] * 2)
    points = np.array([[1.25, 1.25, 1.0], [0.5, 0.5, 1.0]])  # in the notch; on the L
    assert caster.occluded(points, down).tolist() == [False, True]
