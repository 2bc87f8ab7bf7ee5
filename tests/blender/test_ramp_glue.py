"""Blender Internal's ramps through the Blender glue: the band's ColorRamp node (the one
conversion, ``reading.colour_bands``), the settings and the panel's widget, apply / revert /
save and reopen with a ramp look, the software pass against the core's numpy pass, live
refresh after a widget edit, the refusal of the node backends that cannot carry a band yet,
and the command line's JSON and ``@MATERIAL:NODE`` bands.

The bpy module has no window, so Ctrl+Z cannot be pressed here (see test_operators): the
band lives in ID data (a node group the settings point to), which Blender's undo holds with
the rest of the file, and every operator that changes it declares UNDO."""

from pathlib import Path

import bpy
import numpy as np
import pytest

from addon import cli
from addon.blender.backends import applying, materials, software_pass
from addon.blender.reading import colour_bands, mesh_io, scene as scene_io
from addon.blender.ui import live, operators, panels, properties
from addon.core import geometry, models, shading
from addon.core.looks import Look
from tests.blender.test_geometry_nodes import evaluated_colors
from tests.blender.test_panels import Context, RecordingLayout

MODEL = "blender_internal"

#: The classic looks (params by the model file's names). Their numbers are float32 numbers
#: (binary fractions), as a ColorRamp stores them: a band that went through a node is the
#: same band.
CEL = {"use_diffuse_ramp": True, "diffuse_ramp_interpolation": "constant",
       "diffuse_ramp": [[0.0, [0.0625, 0.0625, 0.25, 1.0]], [0.5, [1.0, 0.75, 0.5, 1.0]]]}
TOON = {"use_diffuse_ramp": True, "diffuse_ramp_interpolation": "constant",
        "diffuse_ramp": [[0.0, [0.125, 0.0, 0.0, 1.0]], [0.3125, [0.5, 0.125, 0.125, 1.0]],
                         [0.6875, [1.0, 0.375, 0.3125, 1.0]]],
        "use_specular_ramp": True, "specular_ramp_interpolation": "constant",
        "specular_ramp": [[0.0, [0.0, 0.0, 0.0, 0.0]], [0.5, [1.0, 1.0, 1.0, 1.0]]]}
RIM = {"use_diffuse_ramp": True, "diffuse_ramp_input": "normal", "diffuse_ramp_blend": "add",
       "diffuse_ramp": [[0.0, [0.25, 0.625, 1.0, 1.0]], [0.375, [0.0, 0.0, 0.0, 0.0]]]}
ENERGY = {"use_diffuse_ramp": True, "diffuse_ramp_input": "energy",
          "diffuse_ramp_blend": "multiply", "diffuse_ramp_interpolation": "ease",
          "diffuse_ramp": [[0.0, [0.25, 0.0, 0.375, 1.0]], [0.25, [1.0, 0.5, 0.0, 1.0]],
                           [1.0, [1.0, 1.0, 0.8125, 1.0]]]}
LOOKS = {"cel": CEL, "toon": TOON, "rim": RIM, "energy": ENERGY}


def full_model():
    return models.registry(colorbands=True)[MODEL]


def canonical(params):
    """``params`` with each band in its canonical form."""
    model = full_model()
    return {k: model.inputs[k].validate(v) if model.inputs[k].type == "colorband" else v
            for k, v in params.items()}


def slot_names(obj):
    return [s.material.name if s.material else None for s in obj.material_slots]


def select(*objects):
    for obj in bpy.context.scene.objects:
        obj.select_set(obj in objects)
    bpy.context.view_layer.objects.active = objects[0] if objects else None


@pytest.fixture
def ramp_scene(registered):
    """The factory scene plus a small smooth UV sphere with the user's material 'Clay'."""
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8, location=(0, 0, 0))
    sphere = bpy.context.object
    sphere.name = "Sphere"
    bpy.ops.object.shade_smooth()
    clay = bpy.data.materials.new("Clay")
    sphere.data.materials.append(clay)
    scene.objects["Cube"].location = (4, 0, 0)
    return scene, sphere


def band_of(count, seed=0):
    """A band of ``count`` stops whose values are float32 numbers (k / 64): exact in a
    ColorRamp."""
    rng = np.random.default_rng(seed)
    positions = np.sort(rng.integers(0, 65, count)) / 64.0
    colours = rng.integers(0, 65, (count, 4)) / 64.0
    return tuple((float(p), tuple(float(c) for c in rgba)) for p, rgba in zip(positions, colours))


# ------------------------------------------------------------------ the one conversion

@pytest.mark.parametrize("interpolation", list(colour_bands.INTERPOLATIONS))
@pytest.mark.parametrize("count", [1, 2, 32])
def test_a_colorramp_round_trips_the_band_and_its_interpolation_exactly(interpolation, count):
    tree = bpy.data.node_groups.new("bands", "ShaderNodeTree")
    ramp = tree.nodes.new(colour_bands.NODE_IDNAME).color_ramp
    band = band_of(count, seed=count)
    colour_bands.write(ramp, band, interpolation)
    assert len(ramp.elements) == count
    assert colour_bands.read(ramp) == (band, interpolation)
    assert ramp.interpolation == colour_bands.INTERPOLATIONS[interpolation]
    # written over a ramp that had more stops, and a second time: the same
    colour_bands.write(ramp, band_of(32, seed=9), "linear")
    colour_bands.write(ramp, band, interpolation)
    assert colour_bands.read(ramp) == (band, interpolation)


def test_stops_at_equal_positions_keep_their_order_and_values_round_to_float32():
    ramp = bpy.data.node_groups.new("bands", "ShaderNodeTree").nodes.new(
        colour_bands.NODE_IDNAME).color_ramp
    tied = ((0.25, (1.0, 0.0, 0.0, 1.0)), (0.5, (0.0, 1.0, 0.0, 1.0)),
            (0.5, (0.0, 0.0, 1.0, 1.0)), (0.5, (1.0, 1.0, 0.0, 0.5)))
    colour_bands.write(ramp, tied, "constant")
    assert colour_bands.read(ramp)[0] == tied
    colour_bands.write(ramp, ((0.1, (0.3, 0.3, 0.3, 1.0)),), "linear")
    (position, rgba), = colour_bands.read(ramp)[0]
    assert position == float(np.float32(0.1)) and rgba[0] == float(np.float32(0.3))


def test_a_ramp_in_hsv_mode_is_refused_with_its_reason():
    ramp = bpy.data.node_groups.new("bands", "ShaderNodeTree").nodes.new(
        colour_bands.NODE_IDNAME).color_ramp
    ramp.color_mode = "HSV"
    with pytest.raises(colour_bands.BandError, match="colour mode is HSV.*RGB"):
        colour_bands.read(ramp)


# ------------------------------------------------------------------ settings and panel

def test_switching_a_band_on_makes_its_node_which_the_settings_read(ramp_scene):
    scene, _ = ramp_scene
    settings = scene.sm_settings
    settings.model = MODEL
    group = getattr(settings, properties.params_attr(MODEL))
    model = full_model()
    assert properties.band_node(group, "diffuse_ramp") is None
    assert properties.params_of(settings, model)["diffuse_ramp"] == model.inputs["diffuse_ramp"].default
    group.use_diffuse_ramp = True  # the switch's update makes the node, with the default band
    node = properties.band_node(group, "diffuse_ramp")
    assert node is not None and group.diffuse_ramp.get(properties.BAND_PROP) == "diffuse_ramp"
    assert properties.params_of(settings, model)["diffuse_ramp"] == model.inputs["diffuse_ramp"].default

    band = canonical(CEL)["diffuse_ramp"]
    operators.set_params(settings, model, {"diffuse_ramp": CEL["diffuse_ramp"]})
    group.diffuse_ramp_interpolation = "constant"  # the setting sets the widget's
    assert node.color_ramp.interpolation == "CONSTANT"
    params = properties.params_of(settings, model)
    assert params["diffuse_ramp"] == band and params["diffuse_ramp_interpolation"] == "constant"

    node.color_ramp.interpolation = "B_SPLINE"  # the widget: the look follows at once,
    assert properties.params_of(settings, model)["diffuse_ramp_interpolation"] == "b_spline"
    live.band_edits(scene)  # and the setting after the next depsgraph update
    node.color_ramp.interpolation = "EASE"
    assert live.band_edits(scene) is True
    assert group.diffuse_ramp_interpolation == "ease"
    assert live.band_edits(scene) is False  # nothing new


def draw(context):
    log = []

    class Layout(RecordingLayout):
        def _child(self, *args, **kwargs):
            return Layout(self.log)

        row = column = box = split = _child

        def template_color_ramp(self, data, path, expand=False):
            assert path in data.bl_rna.properties and expand
            self.log.append(("ramp", data.name, data.id_data.name))

    panels.draw_shading(Layout(log), context)
    return log


def test_the_panel_shows_the_colorramp_widget_only_while_the_band_is_on(ramp_scene):
    scene, sphere = ramp_scene
    settings = scene.sm_settings
    settings.model = MODEL
    group = getattr(settings, properties.params_attr(MODEL))
    context = Context(scene, [sphere], sphere)
    drawn = {e[2] for e in draw(context) if e[0] == "prop"}
    assert "use_diffuse_ramp" in drawn
    assert not drawn & {"diffuse_ramp_blend", "diffuse_ramp_input", "diffuse_ramp_factor",
                        "diffuse_ramp_interpolation"}
    group.use_diffuse_ramp = True
    log = draw(context)
    ramps = [e for e in log if e[0] == "ramp"]
    assert ramps == [("ramp", "diffuse_ramp", group.diffuse_ramp.name)]
    drawn = {e[2] for e in log if e[0] == "prop"}
    assert {"diffuse_ramp_blend", "diffuse_ramp_input", "diffuse_ramp_factor"} <= drawn
    assert "diffuse_ramp_interpolation" not in drawn  # the widget's own setting
    assert "specular_ramp_blend" not in drawn
    # a band whose node is gone (deleted by hand): the button that makes it again
    group.diffuse_ramp.nodes.remove(properties.band_node(group, "diffuse_ramp"))
    log = draw(context)
    assert ("operator", "scene.sm_add_band") in log and not [e for e in log if e[0] == "ramp"]
    select(sphere)
    assert bpy.ops.scene.sm_add_band(input="diffuse_ramp") == {"FINISHED"}
    assert properties.band_node(group, "diffuse_ramp") is not None
    assert "UNDO" in operators.SCENE_OT_sm_add_band.bl_options


# ------------------------------------------------------------------ the software pass

def core_colours(obj, params, frequency):
    """The core's numpy pass on the object's own arrays (identity transform)."""
    mesh = obj.data
    if frequency == "gouraud":
        points, normals = mesh_io.read_positions(mesh), mesh_io.read_vertex_normals(mesh)
    else:
        points = geometry.face_centroids(mesh_io.read_positions(mesh),  # (the pass's rule)
                                         mesh_io.read_corner_verts(mesh),
                                         mesh_io.read_face_offsets(mesh), np.float32)
        normals = mesh_io.read_face_normals(mesh)
    lights, _ = scene_io.scene_lights(bpy.context.scene)
    view, _ = scene_io.scene_view(bpy.context.scene)
    result = shading.shade_points(Look(full_model(), params), points, normals, lights, view,
                                  unit_normals=True)
    return result.colors


def stored(obj, frequency):
    attribute = obj.data.attributes[f"sm_{frequency}"]
    values = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", values)
    values = values.reshape(-1, 4)[:, :3]
    if frequency == "flat":  # per corner: one colour per face
        starts = np.empty(len(obj.data.polygons), np.int32)
        obj.data.polygons.foreach_get("loop_start", starts)
        values = values[starts]
    return values


@pytest.mark.parametrize("frequency", ["gouraud", "flat"])
def test_the_software_pass_shades_every_classic_ramp_look_as_the_numpy_pass(ramp_scene,
                                                                            frequency):
    _, sphere = ramp_scene
    off = None
    for name, look in LOOKS.items():
        report = software_pass.shade([sphere], MODEL, frequency, params=look, use_cache=False)
        assert report.ok and report[sphere.name].status == "done", str(report)
        got, want = stored(sphere, frequency), core_colours(sphere, look, frequency)
        difference = float(np.abs(got - want).max())
        print(f"{name} {frequency}: max |software pass - numpy pass| = {difference:g}")
        assert np.array_equal(got, want), (name, difference)
        if off is None:
            software_pass.shade([sphere], MODEL, frequency, use_cache=False)
            off = stored(sphere, frequency)
        assert not np.allclose(got, off, atol=1e-3), f"{name}: the ramp changed nothing"


def test_a_bad_band_is_one_message_and_changes_nothing(ramp_scene):
    scene, sphere = ramp_scene
    software_pass.shade([sphere], MODEL, "gouraud", params=CEL)
    before = stored(sphere, "gouraud").copy()
    materials, groups = set(bpy.data.materials.keys()), set(bpy.data.node_groups.keys())
    for bad, fragment in (([[0.0, [1, 1, 1]]], "1 to 32 stops"),
                          ([[1.5, [1, 1, 1, 1]]], "within [0, 1]"),
                          ([[i / 40, [1, 1, 1, 1]] for i in range(33)], "got 33 stops"),
                          ("red", "1 to 32 stops")):
        params = {**CEL, "diffuse_ramp": bad}
        report = software_pass.shade([sphere], MODEL, "gouraud", params=params)
        assert len(report.errors) == 1 and fragment in report.errors[0], report.errors
        assert "diffuse_ramp" in report.errors[0]
        with pytest.raises(ValueError, match="diffuse_ramp") as caught:
            applying.apply([sphere], MODEL, "gouraud", params, backend="software")
        assert "\n" not in str(caught.value)
    assert np.array_equal(stored(sphere, "gouraud"), before)
    assert slot_names(sphere) == ["Clay"]
    assert set(bpy.data.materials.keys()) == materials
    assert set(bpy.data.node_groups.keys()) == groups


# ------------------------------------------------------------------ apply, revert, reopen

@pytest.mark.slow  # a banded Blender Internal group is hundreds of nodes (10-30 s here)
def test_the_node_backends_carry_a_ramp_look_and_revert_gives_everything_back(ramp_scene):
    _, sphere = ramp_scene
    materials_before = set(bpy.data.materials.keys())
    report = applying.apply([sphere], MODEL, "phong", TOON)
    generated = sphere.material_slots[0].material
    assert report["materials"] == [generated.name]
    banded = [g for g in bpy.data.node_groups if "(ramps " in g.name]
    assert banded  # the look's bands are baked into its groups, named by their digest
    assert colour_bands.read(generated.node_tree.nodes["diffuse_ramp"].color_ramp)[0] == \
        canonical(TOON)["diffuse_ramp"]
    applying.apply([sphere], MODEL, "gouraud", TOON)  # the live Geometry Nodes modifier
    assert sphere.modifiers and sphere.modifiers[-1].node_group is not None
    assert applying.revert([sphere])["restored"] == 1
    assert slot_names(sphere) == ["Clay"] and not sphere.modifiers
    assert set(bpy.data.materials.keys()) == materials_before


def chosen_in_the_panel(ramp_scene, frequency, look):
    """The scene's settings set to ``look`` at ``frequency``, the sphere selected."""
    scene, sphere = ramp_scene
    settings = scene.sm_settings
    settings.model, settings.frequency = MODEL, frequency
    operators.set_params(settings, full_model(), look)
    select(sphere)
    return settings


@pytest.mark.slow  # the banded Geometry Nodes tree: 10-30 s here
def test_apply_revert_save_and_reopen_with_a_ramp_look(ramp_scene, tmp_path):
    scene, sphere = ramp_scene
    settings = chosen_in_the_panel(ramp_scene, "gouraud", TOON)
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}  # the live modifier, bands baked
    assert sphere.modifiers
    generated = sphere.material_slots[0].material
    assert generated.name.startswith("SM Blender Internal") and generated is not None
    stored_band = colour_bands.read(generated.node_tree.nodes["diffuse_ramp"].color_ramp)
    assert stored_band == (canonical(TOON)["diffuse_ramp"], "constant")
    assert "specular_ramp" in generated.node_tree.nodes
    colours = evaluated_colors(sphere, "gouraud")[:, :3].copy()
    expected = core_colours(sphere, TOON, "gouraud")
    assert np.abs(colours - expected).max() <= 1e-4 * max(1.0, float(expected.max()))
    look = properties.params_of(settings, full_model())

    path = tmp_path / "ramps.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    sphere = scene.objects["Sphere"]
    assert properties.params_of(scene.sm_settings, full_model()) == look  # the band survives
    assert np.array_equal(evaluated_colors(sphere, "gouraud")[:, :3], colours)
    generated = sphere.material_slots[0].material
    assert colour_bands.read(generated.node_tree.nodes["diffuse_ramp"].color_ramp) == stored_band
    assert applying.revert([sphere])["restored"] == 1
    assert slot_names(sphere) == ["Clay"]  # the user's own material is back
    assert not [m for m in bpy.data.materials if m.name.startswith("SM ")]
    group = getattr(scene.sm_settings, properties.params_attr(MODEL))
    assert properties.band_node(group, "diffuse_ramp") is not None  # the setting stays


def test_a_colorramp_the_model_cannot_take_is_one_message_and_changes_nothing(ramp_scene):
    _, sphere = ramp_scene
    settings = chosen_in_the_panel(ramp_scene, "gouraud", CEL)
    group = getattr(settings, properties.params_attr(MODEL))
    properties.band_node(group, "diffuse_ramp").color_ramp.color_mode = "HSV"  # the widget
    with pytest.raises(RuntimeError) as caught:
        bpy.ops.object.sm_apply_model()
    message = str(caught.value).strip()
    assert "diffuse_ramp" in message and "colour mode is HSV" in message
    assert "\n" not in message
    assert bpy.ops.object.sm_bake(frequency="gouraud") == {"CANCELLED"}  # (a warning line)
    assert slot_names(sphere) == ["Clay"] and "sm_gouraud" not in sphere.data.attributes


@pytest.mark.slow  # two banded Geometry Nodes trees: 10-30 s each here
def test_an_edit_in_the_widget_reaches_the_live_colours(ramp_scene):
    _, sphere = ramp_scene
    settings = chosen_in_the_panel(ramp_scene, "gouraud", CEL)
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    settings.live = True
    live.flush()
    bpy.context.view_layer.update()
    live.flush()
    before = evaluated_colors(sphere, "gouraud")[:, :3].copy()
    group = getattr(settings, properties.params_attr(MODEL))
    node = properties.band_node(group, "diffuse_ramp")
    node.color_ramp.elements[1].color = (0.0, 1.0, 0.0, 1.0)  # as the widget does
    bpy.context.view_layer.update()  # the depsgraph update the edit sends
    live.flush()
    edited = {**CEL, "diffuse_ramp": [CEL["diffuse_ramp"][0], [0.5, [0.0, 1.0, 0.0, 1.0]]]}
    after = evaluated_colors(sphere, "gouraud")[:, :3]
    expected = core_colours(sphere, edited, "gouraud")
    assert not np.array_equal(after, before)
    assert np.abs(after - expected).max() <= 1e-4 * max(1.0, float(expected.max()))


# ------------------------------------------------------------------ the command line

def call(capfd, *args):
    code = cli.main([str(a) for a in args])
    out, err = capfd.readouterr()
    return code, out, err


@pytest.fixture
def saved_scene(ramp_scene, tmp_path):
    """The ramp scene saved, with a ColorRamp node 'Color Ramp' in the material 'Clay'."""
    _, sphere = ramp_scene
    clay = bpy.data.materials["Clay"]
    materials.ensure_nodes(clay)
    node = clay.node_tree.nodes.new(colour_bands.NODE_IDNAME)
    node.name = "Color Ramp"
    colour_bands.write(node.color_ramp, canonical(ENERGY)["diffuse_ramp"], "ease")
    path = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path


def shaded_colours(path):
    bpy.ops.wm.open_mainfile(filepath=str(path))
    return stored(bpy.context.scene.objects["Sphere"], "gouraud").copy()


def test_the_cli_takes_a_band_as_json_or_from_a_colorramp_node(saved_scene, tmp_path, capfd):
    json_out, node_out = tmp_path / "json.blend", tmp_path / "node.blend"
    look = ENERGY
    band = '[[0,[0.25,0,0.375,1]],[0.25,[1,0.5,0,1]],[1,[1,1,0.8125,1]]]'
    switches = ["use_diffuse_ramp=true", "diffuse_ramp_input=energy",
                "diffuse_ramp_blend=multiply"]
    common = ["shade", saved_scene, "--model", MODEL, "--object", "Sphere", "--quiet"]
    params = [a for p in switches for a in ("--param", p)]
    code, out, err = call(capfd, *common, *params, "--param", f"diffuse_ramp={band}",
                          "--param", "diffuse_ramp_interpolation=ease", "--output", json_out)
    assert code == 0, err
    code, out, err = call(capfd, *common, *params, "--param",
                          "diffuse_ramp=@Clay:Color Ramp", "--output", node_out)
    assert code == 0, err
    from_json, from_node = shaded_colours(json_out), shaded_colours(node_out)
    sphere = bpy.context.scene.objects["Sphere"]
    assert np.array_equal(from_json, core_colours(sphere, look, "gouraud"))
    assert np.array_equal(from_node, from_json)  # the node's band and its interpolation


@pytest.mark.parametrize("value, fragment", [
    ("[[0,[0,0,0,1]],[0.5,[1,1,1]]]", "1 to 32 stops"),
    ("[[0,[0,0,0,1]", "not a colour band"),
    ("[" * 100000 + "]" * 100000, "a colour band is at most"),
    # (Python 3.11's json, in 4.5, stops at its recursion limit; 3.13's reads it)
    ("[" * 5000 + "]" * 5000, ("1 to 32 stops", "nested too deeply")),
    ("@Clay:No Such Node", "its ColorRamp nodes: 'Color Ramp'"),
    ("@Nothing:Color Ramp", "no material or node group 'Nothing'"),
    ("@Clay", "expected @MATERIAL:NODE"),
])
def test_a_bad_band_on_the_cli_is_one_line_and_the_file_is_unchanged(saved_scene, capfd,
                                                                     value, fragment):
    before = Path(saved_scene).read_bytes()
    code, out, err = call(capfd, "shade", saved_scene, "--model", MODEL, "--param",
                          "use_diffuse_ramp=true", "--param", f"diffuse_ramp={value}")
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, (code, err)
    fragments = fragment if isinstance(fragment, tuple) else (fragment,)
    assert lines[0].startswith("shading_models: ") and any(f in lines[0] for f in fragments), \
        lines[0][:300]
    assert len(lines[0]) < 400  # the value shown cut short
    assert Path(saved_scene).read_bytes() == before


@pytest.mark.parametrize("command", [["fit", "--model", MODEL], ["compare", "--fit",
                                                                 "--output", "OUT"]])
def test_a_fit_takes_no_band_and_says_so(saved_scene, capfd, tmp_path, command):
    command = [str(tmp_path / "out") if a == "OUT" else a for a in command]
    code, out, err = call(capfd, command[0], saved_scene, *command[1:], "--param",
                          "diffuse_ramp=[[0,[0,0,0,1]]]")
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert "colour bands and their settings reach shade, render, compare and bench, " \
        "not a fit" in lines[0]
    assert not (tmp_path / "out").exists()
