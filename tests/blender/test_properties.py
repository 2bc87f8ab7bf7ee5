"""ui.properties: settings generated from each model file, the object's own settings over
the scene's, the groups they form, and listeners told of every change."""

import bpy
import pytest

from addon.blender.ui import properties


@pytest.fixture
def settings(registered):
    return bpy.context.scene.sm_settings


def test_every_model_input_is_a_property_with_the_files_default_and_range(settings):
    from addon.blender.ui import library

    for model in library.registry():
        group = getattr(settings, properties.params_attr(model.id))
        for name, spec in model.inputs.items():
            prop = group.bl_rna.properties[name]
            assert prop.description == spec.description
            if spec.type == "float" and spec.min > float("-inf"):
                assert prop.hard_min == pytest.approx(spec.min)
    assert settings.params_blinn_phong.bl_rna.properties["shininess"].default == \
        pytest.approx(library.registry()["blinn_phong"].inputs["shininess"].default)


def test_own_settings_win_only_when_override_is_on(settings):
    cube = bpy.data.objects["Cube"]
    assert properties.effective(cube, bpy.context.scene) == settings
    cube.sm_settings.override = True
    assert properties.effective(cube, bpy.context.scene) == cube.sm_settings
    assert properties.effective(None, bpy.context.scene) == settings


def test_own_params_are_the_values_set_per_model(settings):
    cube = bpy.data.objects["Cube"]
    cube.sm_settings.params_lambert.diffuse = (0.1, 0.2, 0.3)
    assert properties.own_params(cube) == {}  # not overriding
    cube.sm_settings.override = True
    own = properties.own_params(cube)
    assert list(own) == ["lambert"] and own["lambert"]["diffuse"] == pytest.approx((0.1, 0.2, 0.3))


def test_objects_are_grouped_by_model_frequency_and_parameters(settings):
    cube = bpy.data.objects["Cube"]
    bpy.ops.mesh.primitive_uv_sphere_add()
    sphere, torus = bpy.context.object, None
    bpy.ops.mesh.primitive_torus_add()
    torus = bpy.context.object
    settings.model = "lambert"
    torus.sm_settings.override = True
    torus.sm_settings.model, torus.sm_settings.frequency = "lambert", settings.frequency
    torus.sm_settings.params_lambert.diffuse = (1.0, 0.0, 0.0)
    groups = properties.settings_groups([cube, sphere, torus], bpy.context.scene)
    assert [(m.id, objs) for m, _, _, objs in groups] == [("lambert", [cube, sphere]),
                                                          ("lambert", [torus])]
    assert groups[1][2]["diffuse"] == pytest.approx((1.0, 0.0, 0.0))


def test_every_setting_change_tells_the_listeners(settings, monkeypatch):
    heard = []
    monkeypatch.setattr(properties, "SETTINGS_LISTENERS", [lambda group, _: heard.append(group)])
    settings.frequency = "flat"
    settings.params_phong.shininess = 7.0
    assert heard == [settings, settings.params_phong]


@pytest.mark.parametrize("choice, expected", [("SCENE", None), ("ON", True), ("OFF", False)])
def test_the_shadows_setting_is_the_apis_choice(settings, choice, expected):
    settings.shadows = choice
    assert properties.shadows_choice(bpy.context.scene) is expected
