"""The panels' draw(), run against a recording stand-in for UILayout (the bpy module has no
window): every property path and operator id drawn must exist, in every state."""

import bpy
import pytest

from addon.blender.ui import library, panels


class RecordingLayout:
    """Records prop() and operator() calls; checks each against Blender's RNA."""

    def __init__(self, log):
        self.log = log

    def _child(self, *args, **kwargs):
        return RecordingLayout(self.log)

    row = column = box = split = column_flow = grid_flow = _child

    def label(self, text="", icon="NONE", **_):
        self.log.append(("label", text))
        if icon != "NONE":
            assert icon in bpy.types.UILayout.bl_rna.functions["label"].parameters["icon"] \
                .enum_items.keys(), f"unknown icon {icon}"

    def prop(self, data, path, icon="NONE", **_):
        assert data is not None, f"prop('{path}') on None"
        assert path in data.bl_rna.properties, f"{data.bl_rna.identifier} has no '{path}'"
        self.log.append(("prop", data.bl_rna.identifier, path))

    def operator(self, idname, **_):
        category, name = idname.split(".")
        cls_name = f"{category.upper()}_OT_{name}"
        assert hasattr(bpy.types, cls_name), f"no operator {idname}"
        self.log.append(("operator", idname))
        return type("Props", (), {})()

    def separator(self, **_):
        pass


class Context:
    def __init__(self, scene, selected, active):
        self.scene, self.selected_objects, self.active_object = scene, selected, active


def draw(selected, active):
    log = []
    panels.draw_shading(RecordingLayout(log), Context(bpy.context.scene, selected, active))
    return log


@pytest.fixture
def scene_objects(registered):
    scene = bpy.context.scene
    cube = scene.objects["Cube"]
    light = scene.objects["Light"]
    bpy.ops.mesh.primitive_uv_sphere_add()
    sphere = bpy.context.object
    return cube, sphere, light


@pytest.mark.parametrize("state", ["nothing", "non-mesh", "mesh", "many"])
def test_every_model_draws_in_every_state(scene_objects, state):
    cube, sphere, light = scene_objects
    selected, active = {"nothing": ([], None), "non-mesh": ([light], light),
                        "mesh": ([cube], cube), "many": ([cube, sphere, light], sphere)}[state]
    settings = bpy.context.scene.sm_settings
    for model in library.registry():
        settings.model = model.id
        log = draw(selected, active)
        drawn = {entry[2] for entry in log if entry[0] == "prop"}
        shown = model.used_inputs({})  # the default choices
        assert "falloff_constant" not in shown and "falloff" in shown
        assert shown <= drawn, f"{model.id}: missing {shown - drawn}"
        ops = {entry[1] for entry in log if entry[0] == "operator"}
        assert ops == {"object.sm_apply_model", "object.sm_match_material", "object.sm_revert",
                       "object.sm_bake", "object.sm_compare", "object.sm_ab_toggle"}


def test_opengl_falloff_shows_its_coefficients(scene_objects):
    cube, _, _ = scene_objects
    settings = bpy.context.scene.sm_settings
    settings.params_blinn_phong.falloff = "opengl"
    drawn = {e[2] for e in draw([cube], cube) if e[0] == "prop"}
    assert {"falloff_constant", "falloff_linear", "falloff_quadratic"} <= drawn


def test_blender_internal_shows_only_the_chosen_shaders_parameters(scene_objects):
    """As 2.79's panel: Toon/Toon shows the toon sizes, not the hardness or roughness."""
    cube, _, _ = scene_objects
    settings = bpy.context.scene.sm_settings
    settings.model = "blender_internal"
    params = settings.params_blender_internal
    drawn = {e[2] for e in draw([cube], cube) if e[0] == "prop"}
    assert "specular_hardness" in drawn and "diffuse_toon_size" not in drawn
    params.diffuse_shader, params.specular_shader = "toon", "toon"
    drawn = {e[2] for e in draw([cube], cube) if e[0] == "prop"}
    assert {"diffuse_toon_size", "diffuse_toon_smooth", "specular_toon_size",
            "specular_toon_smooth"} <= drawn
    assert not {"specular_hardness", "roughness", "darkness", "specular_slope"} & drawn
    params.specular_hardness = 300
    assert params.specular_hardness == 300  # an IntProperty


def test_lights_are_listed_with_their_power(scene_objects):
    labels = [e[1] for e in draw([], None) if e[0] == "label"]
    assert "Light: 1000 W" in labels and "Lights (1)" in labels


def test_selection_summary_counts_skipped_objects(scene_objects):
    cube, sphere, light = scene_objects
    labels = [e[1] for e in draw([cube, sphere, light], cube) if e[0] == "label"]
    assert "2 meshes selected, 1 other skipped" in labels


def test_own_settings_toggle_is_drawn_for_a_mesh(scene_objects):
    cube, _, light = scene_objects
    assert ("prop", "SM_PG_object_settings", "override") in draw([cube], cube)
    assert ("prop", "SM_PG_object_settings", "override") not in draw([light], light)


def test_model_menu_numbers_survive_a_new_model_file():
    """Saved scenes store the menu item's number: the first models keep their old
    positions' numbers, a new model gets one from its id, all distinct."""
    numbers = {item[0]: item[3] for item in library.model_items()}
    assert numbers["blinn_phong"] == 0 and numbers["cook_torrance"] == 1
    assert numbers["whitted"] == 5 and numbers["blender_internal"] >= 1024
    assert len(set(numbers.values())) == len(numbers)


def test_an_engine_without_per_pixel_shadows_offers_enable_shadows(scene_objects):
    cube, _, _ = scene_objects
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.sm_settings.frequency = "phong"
    log = draw([cube], cube)
    assert ("operator", "scene.sm_enable_osl") in log
    assert any(e[0] == "label" and e[1].startswith("Shadows: none") for e in log)
    scene.sm_settings.shadows = "OFF"
    assert ("operator", "scene.sm_enable_osl") not in draw([cube], cube)
    scene.sm_settings.shadows, scene.sm_settings.frequency = "SCENE", "gouraud"
    assert ("label", "Shadows: exact (software pass, any engine)") in draw([cube], cube)


def test_light_labels_give_a_suns_unit_hidden_lights_and_no_lights(scene_objects):
    light = bpy.data.objects["Light"]
    light.data.type, light.data.energy = "SUN", 2.5
    light.hide_render = True
    assert ("label", "Light: 2.5 W/m\u00b2 (hidden)") in draw([], None)
    bpy.data.objects.remove(light)
    assert ("label", "No lights: ambient only") in draw([], None)


def test_the_last_fit_message_is_shown_under_match_my_material(scene_objects):
    cube, _, _ = scene_objects
    bpy.context.scene["sm_fit_message"] = "Material: fitted in 3 steps"
    log = draw([cube], cube)
    at = log.index(("operator", "object.sm_match_material"))
    assert log[at + 1] == ("label", "Material: fitted in 3 steps")


@pytest.mark.parametrize("panel", panels.classes)
def test_both_panels_draw_the_same_thing(scene_objects, panel):
    cube, _, _ = scene_objects
    log = []
    holder = type("Holder", (), {"layout": RecordingLayout(log)})()
    bpy.context.view_layer.objects.active = cube
    panel.draw(holder, Context(bpy.context.scene, [cube], cube))
    assert log == draw([cube], cube)
    assert hasattr(bpy.types, panel.__name__)  # registered with the add-on
