"""scene: Blender lights and cameras as the core's Light and View, and the object lists the
entry points are given, checked before anything changes."""

import math

import bpy
import pytest

from addon.blender.reading import scene


def _light(kind="SPOT", name="Spot"):
    data = bpy.data.lights.new(name, kind)
    obj = bpy.data.objects.new(name, data)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def test_a_spot_becomes_a_light_pointing_down_its_minus_z():
    obj = _light()
    obj.data.energy, obj.data.color = 250.0, (1.0, 0.5, 0.25)
    obj.data.spot_size, obj.data.spot_blend = 0.8, 0.3
    obj.location, obj.rotation_euler = (1, 2, 3), (math.pi / 2, 0, 0)
    bpy.context.view_layer.update()
    light = scene.light_from_object(obj)
    assert (light.kind, light.power, light.name) == ("SPOT", 250.0, "Spot")
    assert light.color == pytest.approx((1.0, 0.5, 0.25))
    assert light.position == pytest.approx((1, 2, 3))
    assert light.direction == pytest.approx((0, 1, 0), abs=1e-6)
    assert (light.spot_size, light.spot_blend) == pytest.approx((0.8, 0.3))


def test_the_shadows_choice_overrides_cast_shadow_and_an_unchanged_light_is_reused():
    obj = _light("POINT", "Point")
    obj.data.use_shadow = False
    assert not scene.light_from_object(obj).casts_shadow
    assert scene.light_from_object(obj, shadows=True).casts_shadow
    first = scene.light_from_object(obj)
    assert scene.light_from_object(obj) is first
    obj.data.energy += 1
    assert scene.light_from_object(obj) is not first


def test_scene_lights_skips_hidden_and_dark_lights_saying_why():
    _light("SUN", "Dark").data.color = (0, 0, 0)
    _light("POINT", "Hidden").hide_render = True
    lights, skipped = scene.scene_lights(bpy.context.scene)
    assert [light.name for light in lights] == ["Light"]
    assert sorted(skipped) == [("Dark", "no power or black color"), ("Hidden", "hidden")]


@pytest.mark.parametrize("choice", [None, True, False, 1, "yes"])
def test_check_shadows_accepts_only_none_true_false(choice):
    message = scene.check_shadows(choice)
    assert (message == "") == (choice is None or choice is True or choice is False)
    if message:
        assert repr(choice) in message


def test_no_camera_means_the_view_from_above_with_a_note():
    view, note = scene.scene_view(bpy.context.scene)
    assert note == "" and tuple(view.position) == pytest.approx(
        tuple(bpy.context.scene.camera.matrix_world.translation))
    bpy.data.objects.remove(bpy.data.objects["Camera"])
    view, note = scene.scene_view(bpy.context.scene)
    assert view is scene.NO_CAMERA_VIEW and "no camera" in note


def test_objects_from_keeps_unusable_entries_and_refuses_other_types():
    cube = bpy.data.objects["Cube"]
    removed = bpy.data.objects["Camera"]
    bpy.data.objects.remove(removed)
    items = scene.objects_from([cube, "Light", "Nope", removed])
    assert items[:2] == [cube, bpy.data.objects["Light"]]
    assert [(u.label, u.reason) for u in items[2:]] == [
        ("Nope", "no object named 'Nope' in this file"),
        ("<removed object>", "was removed from the file")]
    assert scene.objects_from("Cube") == [cube]
    for bad, name in ((None, "None"), (cube.data, "Mesh"), (3, "int"), ([cube, 3], "int")):
        with pytest.raises(TypeError, match=name):
            scene.objects_from(bad)


def test_usable_or_raise_names_every_unusable_entry():
    with pytest.raises(ValueError, match=r"cannot use A \(no object named 'A' in this file\), "
                                         r"B \(.*\); nothing was changed"):
        scene.usable_or_raise(["Cube", "A", "B"])
