"""ui.live: what a change schedules, which objects a live pass touches, and when pending
work is dropped. (Live passes end to end: test_operators.py.)"""

import bpy
import pytest

from addon.blender.backends import applying
from addon.blender.ui import live, properties


@pytest.fixture
def scene(registered):
    live._reset()
    yield bpy.context.scene
    live._reset()


def _baked(name, frequency="gouraud", location=(0, 0, 0), segments=32):
    bpy.ops.mesh.primitive_uv_sphere_add(location=location, segments=segments)
    obj = bpy.context.object
    obj.name = name
    obj.data.color_attributes.new(f"sm_{frequency}", "FLOAT_COLOR", "POINT")
    return obj


def test_live_objects_are_light_baked_meshes_without_our_modifier(scene, monkeypatch):
    scene.sm_settings.frequency = "gouraud"
    small, big = _baked("Small"), _baked("Big", location=(3, 0, 0), segments=64)
    _baked("Flat only", "flat", (6, 0, 0))  # shows another frequency's colours
    applying.apply([_baked("Modifier", location=(9, 0, 0))], "lambert", "gouraud")
    monkeypatch.setattr(live, "vertex_limit", lambda: 10 ** 9)
    assert set(live.live_objects(scene)) == {small, big}
    monkeypatch.setattr(live, "vertex_limit", lambda: len(small.data.vertices))
    assert live.live_objects(scene) == [small]  # the big one is over the limit
    monkeypatch.setattr(live, "vertex_limit", lambda: 10 ** 9)
    scene.sm_settings.frequency = "phong"  # per pixel: nothing for the pass to do
    assert live.live_objects(scene) == []


def test_an_objects_own_setting_schedules_that_object_and_the_scenes_only_when_live(scene):
    cube = scene.objects["Cube"]
    live.settings_changed(cube.sm_settings)
    assert live._state["pending"] == {"Cube"} and not live._state["everything"]
    live._reset()
    scene.sm_settings.live = False
    live.settings_changed(scene.sm_settings)
    assert not live._state["everything"] and not live._state["pending"]
    live._reset()
    scene.sm_settings.live = True
    live.settings_changed(scene.sm_settings.params_lambert)
    assert live._state["everything"]


def test_nothing_runs_during_a_render_and_the_pending_work_is_dropped(scene):
    scene.sm_settings.live = True
    live._on_render_pre()
    try:
        live._state["pending"].add("Cube")
        assert live.flush(scene) == []
        assert live._state["pending"] == set()
    finally:
        live._on_render_post()
    assert not live._state["rendering"]


def test_undo_drops_what_was_pending(scene):
    scene.sm_settings.live = True
    live._state["pending"].add("Cube")
    live._state["everything"] = True
    live._on_undo_redo()
    assert live._state["pending"] == set() and not live._state["everything"]


def test_register_listens_once_and_unregister_stops(scene):
    assert properties.SETTINGS_LISTENERS.count(live.settings_changed) == 1
    live.register()
    assert properties.SETTINGS_LISTENERS.count(live.settings_changed) == 1
    live.unregister()
    assert live.settings_changed not in properties.SETTINGS_LISTENERS
    assert live._on_depsgraph_update not in bpy.app.handlers.depsgraph_update_post
    live.register()  # as the registered fixture found it, for its unregister
