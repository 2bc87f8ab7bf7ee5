"""handlers: one geometry counter per original ID, bumped by the depsgraph, and an epoch
that changes whenever the counters stop being trustworthy."""

import bpy
import pytest

from addon.blender.reading import handlers


@pytest.fixture
def installed():
    was = handlers.installed()
    handlers.ensure_installed()
    yield bpy.data.objects["Cube"]
    if not was:
        handlers.unregister()


def _edit(obj):
    obj.data.vertices[0].co.x += 0.25
    obj.data.update()
    bpy.context.view_layer.update()


def test_a_geometry_edit_bumps_the_object_and_its_mesh_once(installed):
    cube = installed
    before = handlers.geometry_version(cube), handlers.geometry_version(cube.data)
    _edit(cube)
    after = handlers.geometry_versions_of(cube.as_pointer(), cube.data.as_pointer())
    assert after == (before[0] + 1, before[1] + 1)
    assert handlers.geometry_version(bpy.data.objects["Camera"]) == 0


def test_updates_inside_ignoring_are_not_counted_even_after_an_error(installed):
    cube = installed
    before = handlers.geometry_version(cube.data)
    with pytest.raises(RuntimeError):
        with handlers.ignoring():
            assert handlers.is_ignoring()
            _edit(cube)
            raise RuntimeError("the pass failed")
    assert not handlers.is_ignoring()
    assert handlers.geometry_version(cube.data) == before
    _edit(cube)
    assert handlers.geometry_version(cube.data) == before + 1


def test_a_frame_change_starts_a_new_epoch_with_no_counters(installed):
    cube = installed
    _edit(cube)
    epoch = handlers.epoch()
    bpy.context.scene.frame_set(bpy.context.scene.frame_current + 1)
    assert handlers.epoch() == epoch + 1
    assert handlers.geometry_version(cube.data) == 0


def test_unregister_stops_counting_and_ensure_installed_starts_again(installed):
    cube = installed
    handlers.unregister()
    assert not handlers.installed()
    _edit(cube)
    assert handlers.geometry_version(cube.data) == 0
    epoch = handlers.epoch()
    handlers.ensure_installed()
    assert handlers.installed() and handlers.epoch() > epoch
    epoch = handlers.epoch()
    handlers.ensure_installed()  # already installed: the counters are kept
    _edit(cube)
    assert handlers.geometry_version(cube.data) == 1 and handlers.epoch() == epoch
