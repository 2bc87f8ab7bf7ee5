"""Blender Internal's ramps in the node backends against the numpy pass (``addon/core``,
the full model of ``bundled(colorbands=True)``, itself tested against the C restatement in
tests/core/test_ramps.py): the shader groups per pixel in one Cycles render of many
spheres, one look each (every input kind of both ramps, every blend mode, every
interpolation, a factor below 1, bands of 1 and 32 stops, stops at equal positions).

A band makes the shading discontinuous (a CONSTANT band's steps, stops at equal
positions): a pixel whose band input lies within float32 rounding of a step may take
either side in Cycles and in the numpy pass. Each pixel is therefore compared with the
numpy pass at its own position and normal and at NEIGHBOURS nearby normals (1e-5 apart):
it agrees when one of them is within the tolerance; how many needed a neighbour is
reported and bounded (DISCONTINUITY_PIXELS).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.backends import materials, nodes  # noqa: E402
from addon.blender.reading import scene as sm_scene  # noqa: E402
from addon.blender.reading.sockets import socket_in, socket_out  # noqa: E402
from addon.core import bundled, operations, shade_points  # noqa: E402
from tests.blender import test_nodes as harness  # noqa: E402
from tests.core.test_ramps import BANDS, TOON  # noqa: E402

#: |render - numpy| <= TOLERANCE * max(1, |numpy|), per channel.
TOLERANCE = 1e-4
#: Pixels allowed to agree only with a neighbouring normal (see the module docstring).
DISCONTINUITY_PIXELS = 3
NEIGHBOUR_OFFSET = 1e-5
PIXELS_PER_SPHERE = 24


def _stops(name):
    return [[p, list(rgba)] for p, rgba in BANDS[name]]


EQUAL = _stops("equal positions")
RAMPS_ON = {**TOON, "use_diffuse_ramp": True, "use_specular_ramp": True,
            "diffuse_ramp": EQUAL, "specular_ramp": EQUAL, "diffuse_intensity": 0.9,
            "specular_intensity": 0.9, "specular_shader": "phong"}
INPUTS = ("shader", "energy", "normal", "result")


def _cases() -> dict:
    """label -> a look's parameters (few bands, so few groups are built: the band and its
    interpolation are the groups' constants, everything else a socket)."""
    cases = {}
    for kind in INPUTS:  # every input kind on both ramps
        cases[f"input {kind}"] = {**RAMPS_ON, "diffuse_ramp_input": kind,
                                  "specular_ramp_input": kind}
    for number, mode in enumerate(operations.RAMP_BLEND_MODES):  # every blend mode
        cases[f"blend {mode}"] = {**RAMPS_ON, "diffuse_ramp_blend": mode,
                                  "specular_ramp_blend": mode,
                                  "diffuse_ramp_input": "normal",
                                  "specular_ramp_input": INPUTS[number % 4],
                                  "diffuse_ramp_factor": 0.6}
    for interpolation in operations.COLORBAND_INTERPOLATIONS:
        cases[f"interpolation {interpolation}"] = {
            **RAMPS_ON, "diffuse_ramp_interpolation": interpolation,
            "specular_ramp_interpolation": interpolation, "diffuse_ramp_input": "normal",
            "specular_ramp_input": "energy", "specular_ramp_factor": 0.7}
    cases["1 and 32 stops"] = {**RAMPS_ON, "diffuse_ramp": _stops("one stop"),
                               "specular_ramp": _stops("32 stops"),
                               "specular_ramp_input": "normal", "diffuse_ramp_blend": "hue"}
    cases["32 stops constant, diffuse only"] = {
        **RAMPS_ON, "diffuse_ramp": _stops("32 stops"), "diffuse_ramp_input": "normal",
        "diffuse_ramp_interpolation": "constant", "use_specular_ramp": False}
    cases["ramps off"] = {**RAMPS_ON, "use_diffuse_ramp": False, "use_specular_ramp": False}
    return cases


CASES = _cases()


def _grid(count, columns, spacing=2.4, pixels=PIXELS_PER_SPHERE):
    """``count`` smooth unit spheres in rows of ``columns`` facing an orthographic camera
    on -y, ``pixels`` wide each; returns them in order."""
    sphere = harness.build_scene(plane=False)[0]
    rows = math.ceil(count / columns)
    spheres = [sphere]
    for _ in range(1, count):
        copy = sphere.copy()
        copy.data = sphere.data.copy()
        bpy.context.scene.collection.objects.link(copy)
        spheres.append(copy)
    for i, obj in enumerate(spheres):
        obj.location = (spacing * (i % columns - (columns - 1) / 2), 0.0,
                        spacing * ((rows - 1) / 2 - i // columns))
    scene = bpy.context.scene
    scene.render.resolution_x = columns * pixels
    scene.render.resolution_y = rows * pixels
    camera = scene.camera
    camera.location = (0.0, -10.0, 0.0)
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)
    camera.data.ortho_scale = spacing * columns
    return spheres


def _neighbours(normals):
    """The normals and NEIGHBOURS slightly turned copies of them."""
    turned = [normals]
    for axis in range(3):
        for sign in (-1.0, 1.0):
            moved = normals.astype(np.float64).copy()
            moved[:, axis] += sign * NEIGHBOUR_OFFSET
            turned.append(moved / np.linalg.norm(moved, axis=1, keepdims=True))
    return turned


def agreement(model, positions, normals, rendered, lights, view, params) -> dict:
    """The worst error of ``rendered`` against the numpy pass at these points, each point
    taking the nearest of its neighbours' values (module docstring)."""
    errors = []
    for turned in _neighbours(normals):
        reference = shade_points(model, positions, turned.astype(np.float32), lights, view,
                                 params).colors.astype(np.float64)
        errors.append((np.abs(rendered - reference) / np.maximum(1.0, np.abs(reference))
                       ).max(axis=1))
    own, best = errors[0], np.min(errors, axis=0)
    return {"max_error": float(best.max(initial=0.0)),
            "max_error_own_normal": float(own.max(initial=0.0)),
            "needed_a_neighbour": int(((own > TOLERANCE) & (best <= TOLERANCE)).sum()),
            "pixels": len(own), "peak": float(np.abs(rendered).max(initial=0.0))}


def _lights():
    harness.add_light("POINT", 900.0, location=(-3.0, -6.0, 4.0), color=(1.0, 0.95, 0.9))
    harness.add_light("POINT", 500.0, location=(4.0, -5.0, -2.0), color=(0.6, 0.8, 1.0))
    return harness.lights_of_scene()


def _owners(points, spheres):
    centres = np.array([[o.location.x, o.location.z] for o in spheres])
    distance = np.linalg.norm(points[:, None, [0, 2]] - centres[None], axis=2)
    return np.argmin(distance, axis=1)


@pytest.fixture(scope="module")
def cycles_agreement(tmp_path_factory):
    """One Cycles render of every case (a sphere each, through ``materials.build_material``,
    the lights through their rigs): label -> agreement with the numpy pass."""
    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    model = bundled(colorbands=True)["blender_internal"]
    spheres = _grid(len(CASES), 6)
    lights = _lights()
    light_objects = [o for o in bpy.context.scene.objects if o.type == "LIGHT"]
    for obj, (label, params) in zip(spheres, CASES.items()):
        material = materials.build_material(model, "phong", model.resolve(params),
                                            light_objects, f"ramp {label}")
        obj.data.materials.clear()
        obj.data.materials.append(material)
    image = harness.render(tmp_path_factory.mktemp("ramps") / "ramps.exr")
    view = sm_scene.view_from_camera(bpy.context.scene.camera)
    owner = _owners(image["P"], spheres)
    results = {}
    for i, (label, params) in enumerate(CASES.items()):
        mine = owner == i
        results[label] = agreement(model, image["P"][mine], image["N"][mine],
                                   image["rgb"][mine].astype(np.float64), lights, view, params)
        print("cycles", label, results[label])
    results["groups"] = len([g for g in bpy.data.node_groups if nodes.is_ours(g)])
    return results


def _check(result):
    assert result["pixels"] > 250, result
    assert result["max_error"] <= TOLERANCE, result
    assert result["needed_a_neighbour"] <= DISCONTINUITY_PIXELS, result


@pytest.mark.slow
@pytest.mark.parametrize("label", list(CASES))
def test_shader_groups_match_the_numpy_pass_per_pixel_in_cycles(cycles_agreement, label):
    _check(cycles_agreement[label])


@pytest.mark.slow
def test_looks_with_equal_bands_share_their_groups(cycles_agreement):
    """Bands: equal positions (linear, and one group per other interpolation), one and 32
    stops, 32 stops constant with the specular ramp off, and ramps off: 8 model groups, and
    a result group for each but the last."""
    assert cycles_agreement["groups"] == 8


@pytest.mark.slow
def test_ramps_off_is_todays_group_and_a_band_is_keyed_by_its_values():
    model = bundled(colorbands=True)["blender_internal"]
    plain = nodes.ensure_group(bundled()["blender_internal"])
    off = nodes.ensure_group(model, model.resolve({**RAMPS_ON, "use_diffuse_ramp": False,
                                                   "use_specular_ramp": False}))
    assert off is plain and nodes.BANDS_PROP not in off
    assert nodes.ensure_result_group(model, model.resolve({})) is None
    on = model.resolve(RAMPS_ON)
    banded = nodes.ensure_group(model, on)
    assert banded is not plain and banded[nodes.BANDS_PROP]
    # the blend, input and factor are sockets: the same group
    same = model.resolve({**RAMPS_ON, "diffuse_ramp_blend": "screen",
                          "specular_ramp_factor": 0.2, "diffuse_ramp_input": "result"})
    assert nodes.ensure_group(model, same) is banded
    # a stop moved, or another interpolation: another group
    moved = [[p + (0.01 if i == 0 else 0.0), rgba] for i, (p, rgba) in enumerate(EQUAL)]
    for other in ({"diffuse_ramp": moved}, {"specular_ramp_interpolation": "ease"}):
        assert nodes.ensure_group(model, model.resolve({**RAMPS_ON, **other})) is not banded
    assert {"diffuse_ramp", "diffuse_ramp_interpolation", "use_diffuse_ramp"}.isdisjoint(
        s.name for s in banded.interface.items_tree)
    assert {"diffuse_ramp_blend", "diffuse_ramp_input", "diffuse_ramp_factor"} <= {
        s.name for s in banded.interface.items_tree}


@pytest.mark.slow
def test_a_banded_group_instances_one_blend_group_and_one_group_per_band():
    """The blends whose mode is a socket and the band lookups are group nodes
    (``nodes.TreeEmitter``): the blend group serves every look, a band group every lookup
    of its band (both ramps of RAMPS_ON read one band; the model and the Result group)."""
    model = bundled(colorbands=True)["blender_internal"]
    on = model.resolve(RAMPS_ON)
    built = nodes.ensure_group(model, on), nodes.ensure_result_group(model, on)
    inner = [n.node_tree for g in built for n in g.nodes if n.bl_idname == "ShaderNodeGroup"]
    blend = nodes.ensure_blend_group()
    bands = {g for g in inner if nodes.is_ours(g, nodes.BAND_KIND)}
    assert inner.count(blend) == 4 and len(bands) == 1 and len(inner) == 8
    assert not [n for n in nodes.ensure_group(bundled()["blender_internal"]).nodes
                if n.bl_idname == "ShaderNodeGroup"]  # ramps off: no sub-group
    assert nodes.node_count(built[0]) < 400 and nodes.node_count(built[1]) < 60


# --------------------------------------------------------------------------------------
# The Geometry Nodes backend: Gouraud colours of the same looks, per vertex
# --------------------------------------------------------------------------------------

def _vertices(obj):
    """World positions and unit normals of ``obj``'s vertices (the spheres are only
    moved, so the normals are the mesh's own)."""
    mesh = obj.data
    count = len(mesh.vertices)
    positions = np.empty(count * 3, np.float32)
    mesh.vertices.foreach_get("co", positions)
    normals = np.empty(count * 3, np.float32)
    mesh.vertices.foreach_get("normal", normals)
    offset = np.array(obj.location, np.float32)
    return positions.reshape(-1, 3) + offset, normals.reshape(-1, 3)


@pytest.fixture(scope="module")
def geometry_nodes_agreement():
    """Every case on a sphere through ``geometry_nodes.apply_to_object`` (Gouraud): label
    -> agreement of the stored colours with the numpy pass at the vertices."""
    from addon.blender.backends import geometry_nodes as gn
    from tests.blender.test_geometry_nodes import evaluated_colors

    bpy.ops.wm.read_homefile(app_template="", use_factory_startup=True)
    model = bundled(colorbands=True)["blender_internal"]
    spheres = _grid(len(CASES), 6)
    lights = _lights()
    scene = bpy.context.scene
    light_objects = [o for o in scene.objects if o.type == "LIGHT"]
    for obj, params in zip(spheres, CASES.values()):
        gn.apply_to_object(obj, model, "gouraud", model.resolve(params), light_objects, scene,
                           shadows=False)
    view = sm_scene.view_from_camera(scene.camera)
    results = {}
    for obj, (label, params) in zip(spheres, CASES.items()):
        assert gn.gouraud_domain(obj) == "POINT"
        positions, normals = _vertices(obj)
        got = evaluated_colors(obj, "gouraud").astype(np.float64)
        results[label] = agreement(model, positions, normals, got, lights, view, params)
        print("geometry nodes", label, results[label])
    results["trees"] = len([g for g in bpy.data.node_groups
                            if nodes.is_ours(g, gn.MODIFIER_KIND)])
    return results


@pytest.mark.slow
@pytest.mark.parametrize("label", list(CASES))
def test_geometry_nodes_match_the_numpy_pass_per_vertex(geometry_nodes_agreement, label):
    result = geometry_nodes_agreement[label]
    assert result["pixels"] > 400, result  # vertices here
    assert result["max_error"] <= TOLERANCE, result
    assert result["needed_a_neighbour"] <= DISCONTINUITY_PIXELS, result


@pytest.mark.slow
def test_geometry_nodes_trees_are_shared_by_equal_bands(geometry_nodes_agreement):
    assert geometry_nodes_agreement["trees"] == 8  # as the shader groups (above)


# --------------------------------------------------------------------------------------
# A saved file with ramp looks, opened in a Blender without the extension
# --------------------------------------------------------------------------------------

FRESH_CASES = ("input result", "blend lighten", "interpolation cardinal", "blend hue")


@pytest.mark.slow
def test_a_saved_file_with_ramp_looks_renders_the_same_without_the_extension(tmp_path):
    """Shader materials and Geometry Nodes modifiers of four ramp looks: the file saved,
    reopened in a fresh Blender without the extension (scripts off), rendered there: the
    image and the modifiers' colours are this session's."""
    import subprocess
    import sys
    import textwrap

    from addon.blender.backends import geometry_nodes as gn
    from tests.blender.fresh_util import OPEN_WITHOUT_EXTENSION
    from tests.blender.test_geometry_nodes import evaluated_colors

    model = bundled(colorbands=True)["blender_internal"]
    spheres = _grid(2 * len(FRESH_CASES), len(FRESH_CASES))
    _lights()
    scene = bpy.context.scene
    light_objects = [o for o in scene.objects if o.type == "LIGHT"]
    shaded, live = spheres[:len(FRESH_CASES)], spheres[len(FRESH_CASES):]
    for label, obj, other in zip(FRESH_CASES, shaded, live):
        resolved = model.resolve(CASES[label])
        obj.data.materials.clear()
        obj.data.materials.append(materials.build_material(model, "phong", resolved,
                                                           light_objects, label))
        gn.apply_to_object(other, model, "gouraud", resolved, light_objects, scene,
                           shadows=False)
        other.data.materials.clear()
        other.data.materials.append(materials.build_material(model, "gouraud", resolved,
                                                             light_objects, f"{label} live"))
    here = harness.render(tmp_path / "here.exr")
    colours = {o.name: evaluated_colors(o, "gouraud") for o in live}
    blend = tmp_path / "ramps.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    script = tmp_path / "fresh.py"
    script.write_text(OPEN_WITHOUT_EXTENSION + textwrap.dedent(f"""
        bpy.context.scene.render.filepath = out + ".exr"
        bpy.ops.render.render(write_still=True)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        colours = {{}}
        for name in {[o.name for o in live]!r}:
            mesh = bpy.data.objects[name].evaluated_get(depsgraph).data
            data = mesh.attributes["sm_gouraud"].data
            values = np.empty(len(data) * 4, np.float32)
            data.foreach_get("color", values)
            colours[name] = values.reshape(-1, 4)[:, :3]
        np.savez(out, **colours)
    """))
    out = tmp_path / "fresh"
    result = subprocess.run([sys.executable, str(script), str(blend), str(out)],
                            capture_output=True, text=True, timeout=600, cwd=str(tmp_path))
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    channels = harness.read_exr(str(out) + ".exr")
    layer = scene.view_layers[0].name
    there = np.stack([channels[f"{layer}.Combined.{c}"] for c in "RGB"], -1)[here["mask"]]
    assert len(there) == len(here["rgb"]) > 1000
    assert np.abs(there - here["rgb"]).max() <= 1e-6
    fresh = np.load(str(out) + ".npz")
    for name, mine in colours.items():
        assert np.abs(fresh[name] - mine).max() <= 1e-6, name
        assert np.abs(mine).max() > 0.05


# --------------------------------------------------------------------------------------
# Why the shader groups do not use the ColorRamp node
# --------------------------------------------------------------------------------------

@pytest.mark.slow
def test_cycles_color_ramp_node_is_a_table_not_the_band(tmp_path):
    """Cycles reads a ColorRamp node from a table of 256 entries (linear between them, or
    the entry below for CONSTANT), not the band: a band whose stops lie off that grid is
    off by far more than the tolerance, where Geometry Nodes evaluates the band itself
    (test_ramp_blend_modes.py). So the shader groups build the band from Math nodes
    (``node_plans.for_nodes``). Measured: each interpolation's largest error."""
    from addon.blender.backends import node_build
    from tests.core import bi_reference as bi

    band = BANDS["equal positions"]
    stops = [(p, *rgba) for p, rgba in band]
    spheres = _grid(len(operations.COLORBAND_INTERPOLATIONS), 5, pixels=128)
    for obj, interpolation in zip(spheres, operations.COLORBAND_INTERPOLATIONS):
        material = bpy.data.materials.new(interpolation)
        materials.ensure_nodes(material)
        tree = material.node_tree
        tree.nodes.clear()
        geometry = tree.nodes.new("ShaderNodeNewGeometry")
        nv = tree.nodes.new("ShaderNodeVectorMath")
        nv.operation = "DOT_PRODUCT"
        tree.links.new(geometry.outputs["Normal"], socket_in(nv, "Vector"))
        tree.links.new(geometry.outputs["Incoming"], socket_in(nv, "Vector_001"))
        ramp = node_build.color_ramp(tree, stops, interpolation)
        tree.links.new(socket_out(nv, "Value"), ramp.inputs["Fac"])
        emission = tree.nodes.new("ShaderNodeEmission")
        tree.links.new(ramp.outputs["Color"], emission.inputs["Color"])
        output = tree.nodes.new("ShaderNodeOutputMaterial")
        tree.links.new(emission.outputs["Emission"], output.inputs["Surface"])
        obj.data.materials.clear()
        obj.data.materials.append(material)
    image = harness.render(tmp_path / "color_ramp.exr")
    view = sm_scene.view_from_camera(bpy.context.scene.camera)
    towards = -np.asarray(view.direction, np.float64)
    owner = _owners(image["P"], spheres)
    errors = {}
    for i, interpolation in enumerate(operations.COLORBAND_INTERPOLATIONS):
        mine = owner == i
        normals = image["N"][mine].astype(np.float64)
        at = (normals / np.linalg.norm(normals, axis=1, keepdims=True)) @ towards
        want = np.array([bi.do_colorband(band, interpolation, x)[:3] for x in at])
        # not within rounding of a stop (where the band may jump, here and in 2.79)
        away = np.min(np.abs(at[:, None] - np.array([p for p, _ in band])[None]), axis=1) > 1e-4
        errors[interpolation] = float(np.abs(image["rgb"][mine] - want)[away].max())
    print("Cycles ColorRamp vs 2.79 do_colorband, max error:", errors)
    # a CONSTANT step off the grid moves to the entry below it: the whole step is off
    assert errors["constant"] > 0.1, errors
    assert max(errors.values()) > 1e-3, errors
