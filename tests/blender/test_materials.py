"""apply / revert: materials driven by the scene's lights, and the user's work never lost."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import bpy
import numpy as np
import pytest
from addon.blender.backends import applying
from addon.blender.backends import materials, nodes
from addon.core import bundled
from tests.blender.fresh_util import OPEN_WITHOUT_EXTENSION

_spec = importlib.util.spec_from_file_location(
    "sm_test_nodes", Path(__file__).with_name("test_nodes.py"))
harness = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(harness)

REPO = Path(__file__).resolve().parents[2]


def _all_lights():
    for kind in ("POINT", "SUN", "SPOT", "AREA"):
        harness.rig(kind)


# --------------------------------------------------------------------------------------
# Driven by the lights: equal to the software pass, and following a moved light
# --------------------------------------------------------------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("model_id", ["lambert", "phong", "blinn_phong", "cook_torrance"])
def test_applied_material_matches_numpy_under_every_light_kind(tmp_path, model_id):
    objects = harness.build_scene()
    _all_lights()
    # the formula under each light kind, unshadowed (per-pixel shadows: test_shadows_cycles)
    applying.apply(objects, model_id, "phong", shadows=False)
    lights = harness.lights_of_scene()
    image = harness.render(tmp_path / "applied.exr")
    result = harness.compare(bundled()[model_id], image, lights, driven=True)
    print(model_id, result)
    harness._check(result)


@pytest.mark.slow
def test_moving_and_recoloring_a_light_updates_the_render_through_drivers(tmp_path):
    objects = harness.build_scene()
    harness.rig("SPOT")
    applying.apply(objects, "blinn_phong", "phong", shadows=False)
    spot = bpy.data.objects["spot"]
    spot.location = (1.5, -2.5, 3.0)
    spot.rotation_euler[2] += 0.3
    spot.data.energy = 1200.0
    spot.data.color = (0.5, 1.0, 0.25)
    spot.data.spot_size = 0.9
    spot.data.spot_blend = 0.1  # a hard edge: see harness.CONE_EDGE_T
    lights = harness.lights_of_scene()
    image = harness.render(tmp_path / "moved.exr")
    result = harness.compare(bundled()["blinn_phong"], image, lights, driven=True)
    print(result)
    harness._check(result)


@pytest.mark.slow
def test_flat_normal_uses_the_true_normal(tmp_path):
    objects = harness.build_scene(plane=False)
    harness.rig("POINT")
    for poly in objects[0].data.polygons:
        poly.use_smooth = False  # so the Normal pass holds the true normal
    applying.apply(objects, "lambert", "flat_normal")
    lights = harness.lights_of_scene()
    flat = harness.render(tmp_path / "flat.exr")
    harness._check(harness.compare(bundled()["lambert"], flat, lights))
    for poly in objects[0].data.polygons:
        poly.use_smooth = True
    smooth_normal_flat_shading = harness.render(tmp_path / "flat2.exr")
    # the render still shows facets: it ignores the (now smooth) shading normal
    assert np.array_equal(smooth_normal_flat_shading["rgb"], flat["rgb"])
    applying.apply(objects, "lambert", "phong")
    phong = harness.render(tmp_path / "phong.exr")
    assert not np.allclose(phong["rgb"], flat["rgb"], rtol=1e-3)


def test_flat_and_gouraud_show_the_software_pass_attributes():
    objects = [bpy.data.objects["Cube"]]
    for frequency, attribute in (("flat", "sm_flat"), ("gouraud", "sm_gouraud")):
        applying.apply(objects, "phong", frequency)
        material = objects[0].material_slots[0].material
        group = next(n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeGroup")
        assert group.node_tree.name == "SM Software Pass"
        assert group.inputs["gouraud"].default_value == (frequency == "gouraud")
        names = {n.attribute_name for n in group.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute"}
        assert attribute in names


def test_drivers_need_no_python():
    applying.apply([bpy.data.objects["Cube"]], "blinn_phong")
    rigs = [g for g in bpy.data.node_groups if nodes.is_ours(g, materials.LIGHT_KIND)]
    assert len(rigs) == 1
    drivers = rigs[0].animation_data.drivers
    assert len(drivers) >= 7
    for fcurve in drivers:
        assert fcurve.driver.type == "SUM" and fcurve.driver.is_valid
        assert len(fcurve.driver.variables) == 1
        assert fcurve.driver.variables[0].type in ("TRANSFORMS", "SINGLE_PROP")


def _light_groups(material):
    return [n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeGroup"
            and n.node_tree and n.node_tree.get(nodes.KIND_PROP) == "model"]


def test_adding_or_deleting_a_light_is_picked_up_when_applied_again():
    cube = bpy.data.objects["Cube"]
    applying.apply([cube], "phong")
    assert len(_light_groups(cube.material_slots[0].material)) == 1
    harness.add_light("SUN", 3.0, name="extra sun")
    applying.apply([cube], "phong")
    assert len(_light_groups(cube.material_slots[0].material)) == 2
    bpy.data.objects.remove(bpy.data.objects["Light"])
    bpy.data.objects.remove(bpy.data.objects["extra sun"])
    applying.apply([cube], "phong")
    groups = _light_groups(cube.material_slots[0].material)
    assert len(groups) == 1 and groups[0].inputs["light_color"].default_value[0] == 0
    assert len(applying.generated_materials()) == 1
    assert not [g for g in bpy.data.node_groups if nodes.is_ours(g, materials.LIGHT_KIND)]


def test_starting_parameters_come_from_the_principled_bsdf():
    cube = bpy.data.objects["Cube"]
    original = cube.material_slots[0].material
    bsdf = original.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.5
    bsdf.inputs["IOR"].default_value = 1.45
    applying.apply([cube], "cook_torrance")
    tree = cube.material_slots[0].material.node_tree
    assert tuple(tree.nodes["diffuse"].outputs["Color"].default_value)[:3] == pytest.approx((0.2, 0.4, 0.6))
    assert tree.nodes["roughness"].outputs["Value"].default_value == pytest.approx(0.25)
    assert tree.nodes["ior"].outputs["Value"].default_value == pytest.approx(1.45)
    applying.apply([cube], "blinn_phong", params={"specular": (0.1, 0.1, 0.1)})
    tree = cube.material_slots[0].material.node_tree
    assert tree.nodes["shininess"].outputs["Value"].default_value == pytest.approx(2 / 0.25 ** 2 - 2)
    assert tuple(tree.nodes["diffuse"].outputs["Color"].default_value)[:3] == pytest.approx((0.2, 0.4, 0.6))


def test_blender_internal_starts_from_the_principled_bsdf():
    """Base Color, Specular IOR Level and Tint, and Roughness to hardness (core.looks)."""
    cube = bpy.data.objects["Cube"]
    bsdf = cube.material_slots[0].material.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.2, 0.4, 0.6, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.35
    bsdf.inputs["Specular IOR Level"].default_value = 0.3
    applying.apply([cube], "blender_internal")
    tree = cube.material_slots[0].material.node_tree
    value = {n.name: n.outputs["Color" if n.bl_idname == "ShaderNodeRGB" else "Value"].default_value
             for n in tree.nodes
             if n.bl_idname in ("ShaderNodeValue", "ShaderNodeRGB")}
    assert tuple(value["diffuse_color"])[:3] == pytest.approx((0.2, 0.4, 0.6))
    assert value["diffuse_intensity"] == 1.0
    assert value["specular_intensity"] == pytest.approx(0.3)
    assert value["specular_hardness"] == 131  # 2 / 0.35^4 - 2, rounded
    assert value["diffuse_shader"] == 0 and value["specular_shader"] == 0  # Lambert, CookTorr


def test_bad_input_changes_nothing():
    cube = bpy.data.objects["Cube"]
    before = cube.material_slots[0].material
    with pytest.raises(ValueError):
        applying.apply([cube], "lambert", "sideways")
    with pytest.raises(ValueError):
        applying.apply([cube], "lambert", params={"no_such": 1})
    with pytest.raises(KeyError):
        applying.apply([cube], "no_such_model")
    assert cube.material_slots[0].material == before
    assert not applying.generated_materials()


# --------------------------------------------------------------------------------------
# Revert: exactly the originals, whatever happened in between
# --------------------------------------------------------------------------------------

def _tricky_objects():
    """A multi-user material on two objects, an object with an empty slot between two
    materials, an object with no slots and an empty (no material slots at all)."""
    scene = bpy.context.scene
    shared = bpy.data.materials.new("shared")
    own = bpy.data.materials.new("own")
    made = []
    for name, slots in (("a", [shared]), ("b", [shared, own]), ("c", [own, None, shared]),
                        ("bare", [])):
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
        obj = bpy.data.objects.new(name, mesh)
        scene.collection.objects.link(obj)
        for material in slots:
            mesh.materials.append(material)
        made.append(obj)
    b = bpy.data.objects["b"]
    b.material_slots[1].link = "OBJECT"  # an object-linked slot too
    b.material_slots[1].material = own
    empty = bpy.data.objects.new("empty", None)
    scene.collection.objects.link(empty)
    return made + [empty]


def _snapshot(objects):
    return {obj.name: [(s.link, s.material.name if s.material else None)
                       for s in obj.material_slots] for obj in objects}


def test_apply_then_revert_restores_every_slot():
    objects = _tricky_objects()
    before = _snapshot(objects)
    materials_before = {m.name for m in bpy.data.materials}
    report = applying.apply(objects, "blinn_phong")
    assert ("empty", report["skipped"][0][1]) == report["skipped"][0]
    for obj in objects[:-1]:
        assert obj.material_slots and all(materials._is_generated(s.material)
                                          for s in obj.material_slots)
    # the multi-user material stays multi-user: one generated material for both
    assert bpy.data.objects["a"].material_slots[0].material == \
        bpy.data.objects["b"].material_slots[0].material
    applying.revert(objects)
    assert _snapshot(objects) == before
    assert {m.name for m in bpy.data.materials} == materials_before
    assert not [g for g in bpy.data.node_groups if nodes.is_ours(g, materials.LIGHT_KIND)]


def test_applying_twice_or_another_model_on_top_then_reverting():
    objects = _tricky_objects()
    before = _snapshot(objects)
    materials_before = {m.name for m in bpy.data.materials}
    applying.apply(objects, "blinn_phong")
    applying.apply(objects, "blinn_phong")
    applying.apply(objects, "cook_torrance", "flat_normal")
    applying.apply(objects, "lambert", "gouraud")
    generated = applying.generated_materials()
    assert all(m.users > 0 for m in generated)  # the replaced ones were cleaned up
    assert len(generated) == 3  # shared, own and the empty slots: one each
    applying.revert(objects)
    assert _snapshot(objects) == before
    assert {m.name for m in bpy.data.materials} == materials_before
    applying.revert(objects)  # reverting again changes nothing
    assert _snapshot(objects) == before


def test_revert_after_save_and_reopen(tmp_path):
    objects = _tricky_objects()
    before = _snapshot(objects)
    names = [o.name for o in objects]
    applying.apply(objects, "phong")
    path = tmp_path / "applied.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    objects = [bpy.data.objects[n] for n in names]
    assert all(materials._is_generated(s.material) for s in objects[0].material_slots)
    applying.revert(objects)
    assert _snapshot(objects) == before
    assert not applying.generated_materials()


# --------------------------------------------------------------------------------------
# A saved file renders in a fresh Blender without the add-on, script auto-run off
# --------------------------------------------------------------------------------------

FRESH_RENDER = OPEN_WITHOUT_EXTENSION + textwrap.dedent("""
    spot = bpy.data.objects["spot"]
    spot.location.x += 0.5            # a farm job moving a light: the drivers must follow
    bpy.context.scene.render.filepath = out
    bpy.ops.render.render(write_still=True)
    print("SM-RESULT", json.dumps({"location": list(spot.location)}))
""")


@pytest.mark.slow
def test_saved_file_renders_in_a_fresh_blender_without_the_addon(tmp_path):
    objects = harness.build_scene()
    harness.rig("SPOT")
    harness.rig("SUN")
    applying.apply(objects, "blinn_phong", shadows=False)
    blend = tmp_path / "farm.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    exr = tmp_path / "farm.exr"
    script = tmp_path / "render.py"
    script.write_text(FRESH_RENDER)
    result = subprocess.run([sys.executable, str(script), str(blend), str(exr)],
                            capture_output=True, text=True, timeout=300, cwd=str(tmp_path))
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    # The same move here, then the software pass at the fresh render's pixels.
    bpy.data.objects["spot"].location.x += 0.5
    lights = harness.lights_of_scene()
    channels = harness.read_exr(exr)
    layer = bpy.context.scene.view_layers[0].name
    alpha = channels[f"{layer}.Combined.A"] >= 1
    image = {key: np.stack([channels[f"{layer}.{p}.{c}"] for c in cs], -1)[alpha]
             for key, p, cs in (("rgb", "Combined", "RGB"), ("P", "Position", "XYZ"),
                                ("N", "Normal", "XYZ"))}
    compared = harness.compare(bundled()["blinn_phong"], image, lights, driven=True)
    print(compared)
    harness._check(compared)


def test_light_rigs_are_built_once_per_apply_and_shared(monkeypatch):
    """Many materials share one rig per light (building it per material made Apply on 100
    objects take 25 s); a light re-created under the same name is rebuilt on the next apply."""
    scene = bpy.context.scene
    cube = scene.objects["Cube"]
    copies = []
    for i in range(5):
        copy = cube.copy()
        copy.data = cube.data.copy()
        copy.data.materials[0] = cube.data.materials[0].copy()
        scene.collection.objects.link(copy)
        copies.append(copy)
    builds = []
    original = materials.ensure_light_rig

    def counting(light, rebuild=True, **options):
        builds.append(rebuild)
        return original(light, rebuild, **options)

    monkeypatch.setattr(materials, "ensure_light_rig", counting)  # per material
    monkeypatch.setattr(applying, "ensure_light_rig", counting)  # once per apply
    applying.apply([cube, *copies], "lambert", "phong")
    assert builds.count(True) == 1  # one light, one build; every material reuses it
    rigs = [g for g in bpy.data.node_groups if nodes.is_ours(g, materials.LIGHT_KIND)]
    assert len(rigs) == 1

    light = scene.objects["Light"]  # deleted, and a new light takes its name
    data = light.data
    bpy.data.objects.remove(light)
    new = bpy.data.objects.new("Light", data)
    scene.collection.objects.link(new)
    applying.apply([cube], "lambert", "phong")
    (rig,) = [g for g in bpy.data.node_groups if nodes.is_ours(g, materials.LIGHT_KIND)]
    targets = {v.targets[0].id for d in rig.animation_data.drivers for v in d.driver.variables}
    assert new in targets or new.data in targets


# --------------------------------------------------------------------------------------
# Ownership: only what apply's record names is ours, never a name or a property
# --------------------------------------------------------------------------------------

def _cube_with(material_name="Skin"):
    cube = bpy.data.objects["Cube"]
    material = bpy.data.materials.new(material_name)
    cube.material_slots[0].material = material
    return cube, material


def test_a_renamed_copy_of_a_generated_material_in_the_slot_is_the_users():
    cube, skin = _cube_with()
    applying.apply([cube], "lambert")
    generated = cube.material_slots[0].material
    generated_name = generated.name
    tweaked = generated.copy()  # carries sm_generated and sm_original, as Blender copies
    tweaked.name = "MyTweaked"
    assert tweaked.get(materials.GENERATED_PROP) is not None
    cube.material_slots[0].material = tweaked
    report = applying.revert([cube])
    assert cube.material_slots[0].material == bpy.data.materials["MyTweaked"]
    assert report == {"restored": 0, "kept": [("Cube", 0, "MyTweaked")]}
    assert "Skin" in bpy.data.materials  # the original is not ours to remove either
    assert generated_name not in bpy.data.materials  # ours, and unused: gone
    assert applying.RECORD_PROP not in cube.data  # the record is spent


def test_a_user_material_carrying_our_properties_is_never_emptied_or_deleted():
    cube, skin = _cube_with()
    skin[materials.GENERATED_PROP] = "lambert"  # as a handed-over .blend may have it
    skin[materials.ORIGINAL_PROP] = "not a material"
    assert applying.revert([cube]) == {"restored": 0, "kept": []}
    assert cube.material_slots[0].material == skin and "Skin" in bpy.data.materials
    applying.apply([cube], "phong")  # no AttributeError: Skin is the slot's own material
    assert cube.material_slots[0].material != skin
    assert applying.revert([cube])["restored"] == 1
    assert cube.material_slots[0].material == bpy.data.materials["Skin"]


@pytest.mark.parametrize("record", [
    "a string", {"slots": {"0": {"generated": "Skin"}}, "added": "3"},
    {"slots": {"zero": {"generated": None}}, "added": -1},
])
def test_a_record_that_is_not_ours_is_ignored(record):
    """A file can carry anything under our record's name: what is not pointers to materials
    (and a whole count) is not trusted, and nothing is raised on it."""
    cube, skin = _cube_with()
    cube.data[applying.RECORD_PROP] = record
    slots = len(cube.material_slots)
    assert applying.revert([cube])["restored"] == 0
    assert cube.material_slots[0].material == skin and len(cube.material_slots) == slots
    assert "Skin" in bpy.data.materials


def test_a_slot_the_user_changed_back_by_hand_is_left_as_it_is():
    """The record names the generated material by pointer: a slot that no longer holds it
    is the user's (kept, reported); the generated material, unused, goes."""
    cube, skin = _cube_with()
    applying.apply([cube], "lambert")
    generated = cube.material_slots[0].material
    assert applying._ours(cube, 0) == (generated, skin)
    cube.material_slots[0].material = skin  # the user put theirs back by hand
    assert applying.revert([cube]) == {"restored": 0, "kept": [("Cube", 0, "Skin")]}
    assert cube.material_slots[0].material == skin and "Skin" in bpy.data.materials
