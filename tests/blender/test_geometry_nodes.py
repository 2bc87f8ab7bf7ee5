"""The Geometry Nodes backend: the modifier's colours equal the numpy pass's (``api.shade``)
for every model, frequency and light kind under any transform; they follow a moved light
in a file opened without the extension; revert gives everything back; a change rebuilds
only what changed."""

from __future__ import annotations

import math
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import bpy
import numpy as np
import pytest

import addon.api as sm
from addon.blender.backends import applying
from addon.blender.backends import geometry_nodes as gn, materials, nodes
from addon.blender.backends.geometry_nodes import casters as gn_casters
from addon.blender.reading.sockets import socket_in
from addon.core import bundled, models
from tests.blender.fresh_util import OPEN_WITHOUT_EXTENSION

REPO = Path(__file__).resolve().parents[2]
RELATIVE_TOLERANCE = 1e-4
#: Below this radiance the comparison is absolute (as test_nodes.FLOOR): near a
#: terminator a float32 rounding of the centroid is the whole value.
FLOOR = 1e-3
USER_MODEL = re.findall(r"```toml\n(.*?)```", (REPO / "docs" / "extending.md").read_text(),
                        re.S)[0]


# --------------------------------------------------------------------------------------
# A scene: four lights of every kind, a mesh under a transform with shear and mirroring
# --------------------------------------------------------------------------------------

def add_light(kind, location, rotation=(0.0, 0.0, 0.0), energy=100.0, color=(1.0, 0.8, 0.6)):
    data = bpy.data.lights.new(kind.lower(), kind)
    data.energy, data.color = energy, color
    if kind == "SPOT":
        data.spot_size, data.spot_blend = 1.2, 0.3
    obj = bpy.data.objects.new(kind.lower(), data)
    obj.location, obj.rotation_euler = location, rotation
    bpy.context.scene.collection.objects.link(obj)
    return obj


def four_lights():
    return [add_light("POINT", (3, 2, 4)),
            add_light("SUN", (0, 0, 5), (0.5, 0.3, 0.0), energy=3.0),
            add_light("SPOT", (0, -3, 3), (math.radians(45), 0.0, 0.0)),
            add_light("AREA", (-3, 1, 2), (0.0, -0.8, 0.0), energy=200.0)]


def sheared_sphere(smooth=True, segments=16, rings=8):
    """A UV sphere, mirrored and rotated, child of a non-uniformly scaled, rotated parent
    (so its world matrix has shear)."""
    for obj in list(bpy.data.objects):
        if obj.type != "CAMERA":
            bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=segments, ring_count=rings)
    sphere = bpy.context.object
    sphere.data.materials.clear()
    if smooth:
        sphere.data.shade_smooth()
    else:
        sphere.data.shade_flat()
    parent = bpy.data.objects.new("parent", None)
    bpy.context.scene.collection.objects.link(parent)
    parent.scale, parent.rotation_euler = (1.6, 0.6, 1.0), (0.0, 0.0, 0.7)
    sphere.parent = parent
    sphere.location, sphere.rotation_euler = (0.3, -0.2, 0.1), (0.4, 0.2, 0.0)
    sphere.scale = (1.0, 1.0, -1.0)
    bpy.context.view_layer.update()
    return sphere


def attribute(mesh, name) -> np.ndarray:
    data = mesh.attributes[name].data
    out = np.empty(len(data) * 4, np.float32)
    data.foreach_get("color", out)
    return out.reshape(-1, 4)[:, :3]


def evaluated_colors(obj, frequency) -> np.ndarray:
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return attribute(obj.evaluated_get(depsgraph).data, gn.ATTRIBUTES[frequency])


def numpy_colors(obj, model, frequency, params=None, shadows=None) -> np.ndarray:
    """The numpy pass's colours (``api.shade``, with the ``shadows`` choice), per element of
    the GN attribute's domain (flat: per face); the attribute is removed again, and the
    active colour attribute given back (from 5.2 on, removing the active one leaves its
    name active)."""
    active = obj.data.color_attributes.active_color_name
    report = sm.shade([obj], model, frequency, params=params, shadows=shadows)
    assert report.ok and report.done, str(report)
    colors = attribute(obj.data, gn.ATTRIBUTES[frequency])
    obj.data.attributes.remove(obj.data.attributes[gn.ATTRIBUTES[frequency]])
    obj.data.color_attributes.active_color_name = active
    return colors


def assert_agrees(got, expected):
    assert got.shape == expected.shape
    lit = expected > FLOOR
    assert lit.sum() > expected.size // 4  # enough is lit for the comparison to mean much
    relative = np.abs(got[lit] - expected[lit]) / expected[lit]
    assert relative.max() <= RELATIVE_TOLERANCE, relative.max()
    dim = ~lit
    assert np.abs(got[dim] - expected[dim]).max(initial=0.0) <= RELATIVE_TOLERANCE * FLOOR
    assert np.array_equal(got[expected == 0], expected[expected == 0])  # black stays black
    assert (expected == 0).any()  # the spot's cone and the back faces leave black points


def shade_both(obj, model, frequency, params=None):
    expected = numpy_colors(obj, model, frequency, params)
    sm.apply([obj], model, frequency, params)
    return evaluated_colors(obj, frequency), expected


@pytest.fixture
def user_model(tmp_path):
    (tmp_path / "minnaert.toml").write_text(USER_MODEL)
    models.add_user_folder("test", str(tmp_path))
    yield "minnaert"
    models.set_user_folders("test", [])


# --------------------------------------------------------------------------------------
# Agreement with the numpy pass
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("model_id", [m.id for m in bundled()] + ["user model"])
def test_every_model_agrees_with_the_numpy_pass_flat_and_gouraud(model_id, request):
    if model_id == "user model":
        model_id = request.getfixturevalue("user_model")
    sphere = sheared_sphere()
    four_lights()
    for frequency in ("gouraud", "flat"):
        got, expected = shade_both(sphere, model_id, frequency)
        assert_agrees(got, expected)
    assert gn.our_modifiers(sphere)[0] == sphere.modifiers[-1]


@pytest.mark.parametrize("camera", ["perspective", "orthographic", "none"])
def test_a_rotated_object_is_shaded_in_object_space_alike(camera):
    """A rotation and translation (mirrored too) keeps lengths and angles: the modifier
    then shades in object space, with the lights and viewer brought into it."""
    sphere = sheared_sphere()
    sphere.parent = None
    sphere.rotation_euler, sphere.location = (0.4, -0.3, 1.1), (0.5, -0.4, 0.2)
    sphere.scale = (1.0, -1.0, 1.0) if camera == "none" else (1.0, 1.0, 1.0)
    if camera == "orthographic":
        bpy.context.scene.camera.data.type = "ORTHO"
    elif camera == "none":
        bpy.data.objects.remove(bpy.context.scene.camera)
    four_lights()
    for frequency in ("gouraud", "flat"):
        got, expected = shade_both(sphere, "blinn_phong", frequency)
        assert_agrees(got, expected)


def test_blinn_phong_parameters_and_an_orthographic_camera():
    sphere = sheared_sphere()
    four_lights()
    bpy.context.scene.camera.data.type = "ORTHO"
    params = {"shininess": 12.0, "specular": (0.9, 0.5, 0.2), "falloff": "opengl",
              "falloff_linear": 0.3}
    got, expected = shade_both(sphere, "blinn_phong", "gouraud", params)
    assert_agrees(got, expected)


def test_split_normals_are_shaded_per_corner():
    """Sharp edges between smooth faces: Blender's Normal node gives corner normals."""
    sphere = sheared_sphere()
    sharp = sphere.data.attributes.new("sharp_edge", "BOOLEAN", "EDGE")
    values = np.zeros(len(sphere.data.edges), bool)
    values[::3] = True
    sharp.data.foreach_set("value", values)
    sphere.data.update()
    assert sphere.data.normals_domain != "POINT"
    four_lights()
    got, expected = shade_both(sphere, "blinn_phong", "gouraud")
    assert sphere.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.attributes[
        "sm_gouraud"].domain == "CORNER"
    assert_agrees(got, expected)


def test_moving_a_light_and_changing_its_power_and_the_camera_follow_live():
    sphere = sheared_sphere()
    point, sun, spot, area = four_lights()
    sm.apply([sphere], "blinn_phong", "gouraud")
    before = evaluated_colors(sphere, "gouraud")
    point.location.x -= 2.0
    spot.data.spot_size = 0.9
    area.data.energy = 50.0
    sun.data.color = (0.2, 0.4, 1.0)
    bpy.context.scene.camera.location.z += 1.0
    bpy.context.view_layer.update()
    got = evaluated_colors(sphere, "gouraud")
    assert not np.allclose(got, before)
    assert_agrees(got, numpy_colors(sphere, "blinn_phong", "gouraud"))


# --------------------------------------------------------------------------------------
# What is built, and what a change rebuilds
# --------------------------------------------------------------------------------------

def _ours():
    return {g.name: g for g in bpy.data.node_groups if g.get(nodes.ID_PROP) is not None}


def test_a_light_that_cannot_contribute_builds_no_nodes():
    sphere = sheared_sphere()
    point, _, spot, _ = four_lights()
    spot.data.energy = 0.0
    point.hide_render = True
    sm.apply([sphere], "lambert", "gouraud")
    tree = gn.our_modifiers(sphere)[0].node_group
    rigs = [n.node_tree for n in tree.nodes if n.bl_idname == "GeometryNodeGroup"
            and n.node_tree.get(nodes.KIND_PROP) == materials.LIGHT_KIND]
    assert sorted(r[nodes.ID_PROP] for r in rigs) == ["area", "sun"]
    assert not [g for g in _ours() if "spot" in g or "point" in g]


def test_a_parameter_changes_the_modifier_inputs_and_a_model_change_rebuilds_only_the_model():
    sphere = sheared_sphere()
    four_lights()
    sm.apply([sphere], "lambert", "gouraud", {"diffuse": (0.2, 0.3, 0.4)})
    modifier = gn.our_modifiers(sphere)[0]
    tree = modifier.node_group
    groups = {name: g.as_pointer() for name, g in _ours().items()}
    versions = {name: g[nodes.VERSION_PROP] for name, g in _ours().items()}
    node_count = len(tree.nodes)

    sm.apply([sphere], "lambert", "gouraud", {"diffuse": (0.9, 0.1, 0.4)})
    assert gn.our_modifiers(sphere)[0].node_group == tree and len(tree.nodes) == node_count
    resolved = bundled()["lambert"].resolve({"diffuse": (0.9, 0.1, 0.4)})
    # the same values again change nothing (no tag: live mode would re-trigger itself)
    assert not gn.set_inputs(gn.our_modifiers(sphere)[0], bundled()["lambert"], resolved)
    assert {n: g.as_pointer() for n, g in _ours().items()} == groups
    assert {n: g[nodes.VERSION_PROP] for n, g in _ours().items()} == versions
    got = evaluated_colors(sphere, "gouraud")
    assert_agrees(got, numpy_colors(sphere, "lambert", "gouraud", {"diffuse": (0.9, 0.1, 0.4)}))
    # the falloff too is an input: a Switch leaves the inverse-square light groups
    changed = {"diffuse": (0.9, 0.1, 0.4), "falloff": "inverse"}
    sm.apply([sphere], "lambert", "gouraud", changed)
    assert {n: g.as_pointer() for n, g in _ours().items()} == groups
    assert_agrees(evaluated_colors(sphere, "gouraud"), numpy_colors(sphere, "lambert",
                                                                    "gouraud", changed))

    sm.apply([sphere], "blinn_phong", "gouraud")
    after = _ours()
    rigs = {n for n, g in after.items() if g[nodes.KIND_PROP] == materials.LIGHT_KIND}
    assert len(rigs) == 4 and all(after[n].as_pointer() == groups[n] for n in rigs)
    assert not [n for n in after if "Lambert" in n]  # what nothing uses is gone
    assert len(gn.our_modifiers(sphere)) == 1
    assert gn.our_modifiers(sphere)[0].name == "Shading Models (Blinn-Phong, Gouraud)"


def test_objects_share_one_tree_with_their_own_inputs():
    """Without shadows: with them each object's casters are the others (another tree)."""
    sphere = sheared_sphere()
    four_lights()
    other = sphere.copy()
    other.data = sphere.data.copy()
    other.location.x += 3
    bpy.context.scene.collection.objects.link(other)
    sm.apply([sphere], "lambert", "gouraud", {"diffuse": (0.9, 0.1, 0.1)}, shadows=False)
    sm.apply([other], "lambert", "gouraud", {"diffuse": (0.1, 0.1, 0.9)}, shadows=False)
    trees = {gn.our_modifiers(o)[0].node_group.as_pointer() for o in (sphere, other)}
    assert len(trees) == 1
    a, b = evaluated_colors(sphere, "gouraud"), evaluated_colors(other, "gouraud")
    assert a[:, 0].max() > a[:, 2].max() and b[:, 2].max() > b[:, 0].max()


def test_bad_input_changes_nothing():
    sphere = sheared_sphere()
    four_lights()
    with pytest.raises(ValueError, match="backend"):
        sm.apply([sphere], "lambert", "gouraud", backend="opengl")
    with pytest.raises(ValueError):
        sm.apply([sphere], "lambert", "gouraud", {"diffuse": (float("nan"),) * 3})
    assert not gn.our_modifiers(sphere) and not _ours()


def test_the_software_backend_and_per_pixel_frequencies_remove_the_modifier():
    sphere = sheared_sphere()
    four_lights()
    sm.apply([sphere], "lambert", "flat")
    assert gn.our_modifiers(sphere)
    sm.shade([sphere], "lambert", "flat")
    sm.apply([sphere], "lambert", "flat", backend="software")
    assert not gn.our_modifiers(sphere)
    sm.apply([sphere], "lambert", "gouraud")
    sm.apply([sphere], "lambert", "phong")
    assert not gn.our_modifiers(sphere)
    assert not [g for g in _ours().values() if g.bl_idname == gn.TREE]


def test_cycles_and_workbench_show_the_modifiers_colours(tmp_path):
    for obj in [o for o in bpy.data.objects if o.type == "MESH"]:
        bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_plane_add(size=2)
    plane = bpy.context.object
    camera = bpy.context.scene.camera
    camera.location, camera.rotation_euler = (0.0, 0.0, 5.0), (0.0, 0.0, 0.0)
    bpy.data.objects["Light"].location = (0.5, 0.3, 2.0)
    scene = bpy.context.scene
    render = scene.render
    render.resolution_x = render.resolution_y = 16
    render.image_settings.file_format = "OPEN_EXR"
    render.image_settings.color_depth = "32"
    scene.view_settings.view_transform = "Standard"
    scene.cycles.samples, scene.cycles.use_denoising = 1, False
    scene.display.shading.color_type, scene.display.shading.light = "VERTEX", "FLAT"

    def centre(engine, name):
        render.engine, render.filepath = engine, str(tmp_path / f"{name}.exr")
        bpy.ops.render.render(write_still=True)
        image = bpy.data.images.load(render.filepath)
        pixels = np.array(image.pixels[:]).reshape(16, 16, 4)
        return pixels[8, 8, :3]

    sm.apply([plane], "lambert", "flat")
    (color,) = set(map(tuple, evaluated_colors(plane, "flat")))  # one face, one colour
    assert color[0] > 1.0  # far above the material's own 0.8: it is the model's radiance
    assert centre("CYCLES", "cycles") == pytest.approx(color, rel=1e-5)
    assert centre("BLENDER_WORKBENCH", "workbench")[0] > 1.0  # the active colour attribute


# --------------------------------------------------------------------------------------
# Revert, save and reopen, a fresh Blender without the extension
# --------------------------------------------------------------------------------------

def _snapshot(obj):
    return ([s.material.name if s.material else None for s in obj.material_slots],
            [(m.name, m.type) for m in obj.modifiers],
            obj.data.color_attributes.active_color_name, sorted(obj.data.keys()))


def test_revert_restores_everything_also_after_save_and_reopen(tmp_path):
    sphere = sheared_sphere()
    four_lights()
    own = bpy.data.materials.new("own")
    sphere.data.materials.append(own)
    sphere.modifiers.new("Bevel", "BEVEL")
    sphere.data.color_attributes.new("paint", "BYTE_COLOR", "CORNER")
    sphere.data.color_attributes.active_color_name = "paint"
    before = _snapshot(sphere)
    groups_before = set(bpy.data.node_groups.keys())
    sm.apply([sphere], "blinn_phong", "flat")
    assert sphere.modifiers[-1].name == "Shading Models (Blinn-Phong, Flat)"
    assert sphere.data.color_attributes.active_color_name == "sm_flat"  # Workbench shows it
    path = tmp_path / "applied.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    sphere = bpy.data.objects["Sphere"]
    assert gn.our_modifiers(sphere)
    sm.revert([sphere])
    assert _snapshot(sphere) == before
    assert set(bpy.data.node_groups.keys()) == groups_before
    assert not applying.generated_materials()


def colors_in_a_fresh_blender(tmp_path, edits: str, obj_name: str, attribute: str):
    """Save this file, open it in a new Blender without the extension (scripts off), make
    ``edits`` there (Python lines, as a farm job would) and return ``obj_name``'s evaluated
    ``attribute`` colours (rgb); the run's output must not mention a dependency cycle."""
    blend = tmp_path / "farm.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    script = tmp_path / "fresh.py"
    script.write_text(OPEN_WITHOUT_EXTENSION + textwrap.dedent(edits) + textwrap.dedent(f"""
        depsgraph = bpy.context.evaluated_depsgraph_get()
        mesh = bpy.data.objects[{obj_name!r}].evaluated_get(depsgraph).data
        data = mesh.attributes[{attribute!r}].data
        colors = np.empty(len(data) * 4, np.float32)
        data.foreach_get("color", colors)
        np.save(out, colors.reshape(-1, 4)[:, :3])
    """))
    out = tmp_path / "colors.npy"
    result = subprocess.run([sys.executable, str(script), str(blend), str(out)],
                            capture_output=True, text=True, timeout=300, cwd=str(tmp_path))
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    assert "cycle" not in result.stdout + result.stderr
    return np.load(out)


@pytest.mark.slow
def test_a_saved_file_recomputes_in_a_fresh_blender_without_the_extension(tmp_path):
    sphere = sheared_sphere()
    four_lights()
    sm.apply([sphere], "blinn_phong", "gouraud")
    before = evaluated_colors(sphere, "gouraud")
    got = colors_in_a_fresh_blender(tmp_path, """
        bpy.data.objects["point"].location.x -= 2.0   # a farm job moving a light
        bpy.data.lights["spot"].energy = 40.0         # and changing another's power
    """, "Sphere", "sm_gouraud")
    bpy.data.objects["point"].location.x -= 2.0
    bpy.data.lights["spot"].energy = 40.0
    expected = numpy_colors(sphere, "blinn_phong", "gouraud")
    assert not np.allclose(got, before)  # it did recompute
    assert_agrees(got, expected)


# --------------------------------------------------------------------------------------
# Shadows: a Raycast per casting light and caster, as the numpy pass's shadow rays
# --------------------------------------------------------------------------------------

#: Points allowed to differ because their shadow ray passes exactly along a shadow's
#: edge (Blender's triangles and ray test against the numpy caster's): none measured.
SHADOW_BOUNDARY_POINTS = 0


def shadow_scene():
    """A ground grid, a smooth torus above it (it shadows itself and the grid) and a cube
    under a sheared parent between the lights and the grid; the four lights."""
    for obj in list(bpy.data.objects):
        if obj.type != "CAMERA":
            bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=24, y_subdivisions=24, size=7)
    grid = bpy.context.object
    bpy.ops.mesh.primitive_torus_add(major_segments=32, minor_segments=12,
                                     location=(1.0, -0.8, 0.9), rotation=(0.6, 0.2, 0.3))
    torus = bpy.context.object
    torus.data.shade_smooth()
    bpy.ops.mesh.primitive_cube_add(size=0.8, location=(-0.6, 0.5, 1.4))
    cube = bpy.context.object
    parent = bpy.data.objects.new("parent", None)
    bpy.context.scene.collection.objects.link(parent)
    parent.scale, parent.rotation_euler = (1.5, 0.7, 1.0), (0.0, 0.0, 0.6)
    cube.parent, cube.rotation_euler = parent, (0.3, 0.0, 0.4)
    for obj in (grid, torus, cube):
        obj.data.materials.clear()
    lights = four_lights()
    bpy.context.view_layer.update()
    return grid, torus, cube, lights


def assert_shadows_agree(got, expected):
    """As ``assert_agrees``, with the points whose shadow differs counted and bounded."""
    assert got.shape == expected.shape
    scale = np.maximum(expected, FLOOR)
    wrong = (np.abs(got - expected) > RELATIVE_TOLERANCE * scale).any(axis=1)
    assert wrong.sum() <= SHADOW_BOUNDARY_POINTS, (wrong.sum(), np.flatnonzero(wrong)[:10])
    right = ~wrong
    assert np.array_equal(got[right][expected[right] == 0], expected[right][expected[right] == 0])


def shadow_rays(obj) -> int:
    """The shadow ray groups in ``obj``'s modifier tree: one per casting light and caster."""
    tree = gn.our_modifiers(obj)[0].node_group
    return sum(n.bl_idname == "GeometryNodeGroup"
               and n.node_tree.get(nodes.KIND_PROP) == gn.SHADOW_RAY_KIND for n in tree.nodes)


@pytest.mark.parametrize("frequency", ["gouraud", "flat"])
@pytest.mark.parametrize("shadows", [True, None])
def test_shadows_agree_with_the_numpy_pass(frequency, shadows):
    """The grid gets the cube's and the torus's shadows, the torus its own and the cube's;
    both show live colours (each sees the other through its caster proxy). With
    shadows=None the spot's Cast Shadow is off: it casts nothing, in both."""
    grid, torus, cube, (point, sun, spot, area) = shadow_scene()
    if shadows is None:
        spot.data.use_shadow = False
    model = "blinn_phong"
    expected = {o.name: numpy_colors(o, model, frequency, shadows=shadows) for o in (grid, torus)}
    unshadowed = {o.name: numpy_colors(o, model, frequency, shadows=False) for o in (grid, torus)}
    report = sm.apply([grid, torus], model, frequency, shadows=shadows)
    assert not report["warnings"], report["warnings"]
    for obj in (grid, torus):
        changed = (expected[obj.name] != unshadowed[obj.name]).any(axis=1)
        assert changed.sum() > len(changed) // 20  # the shadows are there to compare
        assert_shadows_agree(evaluated_colors(obj, frequency), expected[obj.name])
        # itself and the two others (the cube's and the other's proxies), per casting light
        assert shadow_rays(obj) == 3 * (4 if shadows else 3)
    assert {o.name for o in bpy.data.objects if o.get(gn.CASTER_PROP)} == {
        "SM caster Grid", "SM caster Torus", "SM caster Cube"}
    assert not [o for o in bpy.context.scene.objects if o.get(gn.CASTER_PROP)]


def test_no_shadows_is_the_unshadowed_pass_and_a_light_without_cast_shadow_casts_none():
    grid, torus, cube, (point, sun, spot, area) = shadow_scene()
    expected = numpy_colors(grid, "lambert", "gouraud", shadows=False)
    sm.apply([grid], "lambert", "gouraud", shadows=False)
    assert shadow_rays(grid) == 0
    assert_shadows_agree(evaluated_colors(grid, "gouraud"), expected)
    for light in (point, sun, spot, area):
        light.data.use_shadow = False
    sm.apply([grid], "lambert", "gouraud")  # shadows=None: no light casts
    assert shadow_rays(grid) == 0
    assert_shadows_agree(evaluated_colors(grid, "gouraud"), expected)


def test_shadows_follow_a_moved_occluder_and_a_changed_caster_is_a_rebuild():
    grid, torus, cube, (point, sun, spot, area) = shadow_scene()
    sm.apply([grid], "lambert", "flat", shadows=True)
    before = evaluated_colors(grid, "flat")
    cube.parent.location.x += 0.7  # moved through its parent: no Python runs
    bpy.context.view_layer.update()
    got = evaluated_colors(grid, "flat")
    assert not np.array_equal(got, before)
    assert_shadows_agree(got, numpy_colors(grid, "lambert", "flat", shadows=True))
    lights = [point, sun, spot, area]
    scene = bpy.context.scene
    assert gn.is_current(grid, bundled()["lambert"], "flat", lights, scene, True)
    for change, undo in ((lambda: setattr(torus, "visible_shadow", False),
                          lambda: setattr(torus, "visible_shadow", True)),
                         (lambda: setattr(point.data, "use_shadow", False),
                          lambda: setattr(point.data, "use_shadow", True)),
                         (lambda: bpy.data.objects.remove(cube), None)):
        change()
        bpy.context.view_layer.update()
        assert not gn.is_current(grid, bundled()["lambert"], "flat", lights, scene, None)
        done = applying.refresh_live([grid], "lambert", "flat", scene=scene)
        assert done["rebuilt"] == 1
        assert_shadows_agree(evaluated_colors(grid, "flat"),
                             numpy_colors(grid, "lambert", "flat", shadows=None))
        if undo is not None:
            undo()
    sm.revert([grid])
    assert not [o for o in bpy.data.objects if o.get(gn.CASTER_PROP)]


def test_casters_beyond_the_separate_ones_are_joined_alike(monkeypatch):
    grid, torus, cube, _ = shadow_scene()
    for number in range(3):
        bpy.ops.mesh.primitive_ico_sphere_add(radius=0.3, location=(-2 + number, 1.5, 1.2))
    monkeypatch.setattr(gn_casters, "SEPARATE_CASTERS", 2)
    expected = numpy_colors(grid, "lambert", "gouraud", shadows=True)
    sm.apply([grid], "lambert", "gouraud", shadows=True)
    tree = gn.our_modifiers(grid)[0].node_group
    (join,) = [n for n in tree.nodes if n.bl_idname == "GeometryNodeJoinGeometry"]
    assert len(socket_in(join, "Geometry").links) == 3  # five others: the two largest on their own
    assert shadow_rays(grid) == 4 * 4  # itself, two, the joined three; four lights
    assert_shadows_agree(evaluated_colors(grid, "gouraud"), expected)


def test_a_caster_proxy_copy_that_refuses_a_setting_is_not_rebuilt_again(monkeypatch):
    """A setting the proxy's copy refuses (here a made-up one) is remembered: the next
    sync sees no change, instead of rebuilding the copy on every live update."""
    bpy.ops.mesh.primitive_cube_add()
    obj = bpy.context.object
    obj.modifiers.new("Subdivision", "SUBSURF").levels = 2
    proxy = gn.caster_proxy(obj)
    settings = gn_casters.modifier_settings
    monkeypatch.setattr(gn_casters, "modifier_settings", lambda m: {  # the source has one more setting
        **settings(m), **({"not_a_setting": 1} if m.id_data == obj else {})})
    assert gn.sync_caster_stack(proxy, obj)  # the extra setting differs: rebuilt once
    assert list(proxy[gn.REFUSED_PROP]) == ["0:not_a_setting"]
    assert not gn.sync_caster_stack(proxy, obj)
    obj.modifiers["Subdivision"].levels = 1  # a real change still rebuilds
    assert gn.sync_caster_stack(proxy, obj)
    assert proxy.modifiers["Subdivision"].levels == 1


def test_live_casters_with_other_modifiers_shadow_each_other_as_in_the_numpy_pass(capfd):
    """Two objects with live colours shadowing each other, the torus under a Subdivision:
    its caster proxy carries a copy of the modifier, so the grid gets the subdivided
    torus's shadow and the torus the grid's and its own, as in the numpy pass; no
    dependency cycle; a changed level reaches the proxy (a Collision modifier, which makes
    no shape, does not); revert removes what was made."""
    grid, torus, cube, _ = shadow_scene()
    subdivision = torus.modifiers.new("Subdivision", "SUBSURF")
    subdivision.levels = subdivision.render_levels = 1
    torus.modifiers.new("Collision", "COLLISION")  # no shape: the proxy leaves it out
    bpy.context.view_layer.update()
    before = _snapshot(torus)
    model, count = "blinn_phong", len(torus.data.vertices)
    expected = {o.name: numpy_colors(o, model, "gouraud", shadows=True) for o in (grid, torus)}
    unshadowed = numpy_colors(grid, model, "gouraud", shadows=False)
    capfd.readouterr()
    report = sm.apply([grid, torus], model, "gouraud", shadows=True)
    assert not report["warnings"], report["warnings"]
    got = {o.name: evaluated_colors(o, "gouraud") for o in (grid, torus)}
    assert "cycle" not in "".join(capfd.readouterr()).lower()
    proxy = gn.caster_proxy(torus)
    assert [(m.type, m.levels) for m in proxy.modifiers] == [("SUBSURF", 1)]
    assert shadow_rays(grid) == 3 * 4 and shadow_rays(torus) == 3 * 4
    changed = (expected["Grid"] != unshadowed).any(axis=1)
    assert changed.sum() > len(changed) // 20  # the torus's shadow is there to compare
    assert_shadows_agree(got["Grid"], expected["Grid"])
    # Subdivision keeps the original vertices first: the numpy pass shades those
    assert len(got["Torus"]) > count
    assert_shadows_agree(got["Torus"][:count], expected["Torus"])

    subdivision.levels = 2  # the next Apply (live mode's refresh) brings the proxy along
    sm.apply([grid, torus], model, "gouraud", shadows=True)
    assert [m.levels for m in gn.caster_proxy(torus).modifiers] == [2]
    subdivision.levels = 1
    sm.revert([grid, torus])
    assert _snapshot(torus) == before
    assert not [o for o in bpy.data.objects if o.get(gn.CASTER_PROP)]
    assert not [g for g in _ours().values() if g.bl_idname == gn.TREE]


def test_degenerate_and_non_finite_faces_are_black_as_in_the_numpy_pass():
    for obj in list(bpy.data.objects):
        if obj.type == "MESH":
            bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=6, y_subdivisions=6, size=2,
                                    rotation=(0.3, 0.2, 0.0))
    grid = bpy.context.object
    face = grid.data.polygons[7]
    corners = list(face.vertices)
    for v in corners[1:3]:  # three corners in one place: zero area
        grid.data.vertices[v].co = grid.data.vertices[corners[0]].co
    grid.data.update()
    four_lights()
    for step in ("zero area", "a NaN vertex"):
        if step == "a NaN vertex":
            grid.data.vertices[3].co = (float("nan"), 0.0, 0.0)
            grid.data.update()
        for frequency in ("flat", "gouraud"):
            expected = numpy_colors(grid, "lambert", frequency, shadows=None)
            sm.apply([grid], "lambert", frequency)
            got = evaluated_colors(grid, frequency)
            black = ~expected.any(axis=1)
            assert black.any() or frequency == "gouraud" and step == "zero area"
            assert np.array_equal(~got.any(axis=1), black), step
            assert_shadows_agree(got, expected)


@pytest.mark.slow
def test_shadows_in_a_fresh_blender_without_the_extension_follow_a_moved_occluder(tmp_path):
    grid, torus, cube, _ = shadow_scene()
    sm.apply([grid, torus], "lambert", "flat", shadows=True)
    before = evaluated_colors(grid, "flat")
    got = colors_in_a_fresh_blender(tmp_path, """
        bpy.data.objects["parent"].location.x += 0.7   # a farm job moving the occluder
    """, "Grid", "sm_flat")
    bpy.data.objects["parent"].location.x += 0.7
    bpy.context.view_layer.update()
    assert not np.array_equal(got, before)  # it did recompute
    expected = numpy_colors(bpy.data.objects["Grid"], "lambert", "flat", shadows=True)
    assert_shadows_agree(got, expected)


#: Suzanne's flat faces whose GN shadow differs from the numpy pass's: measured 1 (face
#: 138 of bpy's monkey under this light, bpy 4.5.18 and 5.3.1; not diagnosed further), against 112
#: before the own-face rule reached the Geometry Nodes backend. Gouraud: none differ.
SUZANNE_BOUNDARY_FACES = {"flat": 1, "gouraud": 0}


@pytest.mark.parametrize("frequency, smooth", [("flat", False), ("gouraud", True),
                                               ("gouraud", False)])
def test_live_colours_keep_the_own_face_rule_on_bent_faces(frequency, smooth):
    """Suzanne's quads are not planar: a centroid lies off both of its triangles, and its
    shadow ray met its own face in a third of the lit faces; a vertex's ray can meet the
    far triangle of a bent quad around it. The live modifier skips, as the numpy pass does
    (core.raycast's own-face rule), the face a flat ray starts from and every face around
    a Gouraud vertex (per vertex when smooth, per corner when not): the two agree point
    for point, but for a measured edge case."""
    for obj in [o for o in bpy.data.objects if o.type == "MESH"]:
        bpy.data.objects.remove(obj)
    bpy.ops.mesh.primitive_monkey_add(location=(0.0, 0.0, 1.0))
    monkey = bpy.context.object
    if smooth:
        monkey.data.shade_smooth()
    for obj in [o for o in bpy.data.objects if o.type == "LIGHT"]:
        bpy.data.objects.remove(obj)
    data = bpy.data.lights.new("key", "POINT")
    data.energy, data.shadow_soft_size = 1000.0, 0.0
    light = bpy.data.objects.new("key", data)
    bpy.context.scene.collection.objects.link(light)
    light.location = (4.0, -4.0, 5.0)
    bpy.context.view_layer.update()
    # flat colours are stored per corner: one per face is compared
    pick = [p.loop_start for p in monkey.data.polygons] if frequency == "flat" else slice(None)
    expected = numpy_colors(monkey, "lambert", frequency, shadows=True)[pick]
    unshadowed = numpy_colors(monkey, "lambert", frequency, shadows=False)[pick]
    shadowed = (expected.max(axis=1) == 0) & (unshadowed.max(axis=1) > 0)
    assert shadowed.sum() > 5  # the brows and ears shadow the face: there is something
    sm.apply([monkey], "lambert", frequency, shadows=True)
    got = evaluated_colors(monkey, frequency)[pick]
    differ = (got.max(axis=1) == 0) != (expected.max(axis=1) == 0)
    assert differ.sum() <= SUZANNE_BOUNDARY_FACES[frequency], np.flatnonzero(differ)[:10]
