"""applying: what apply checks before changing anything, what the record gives back, and
live refresh setting inputs or applying again. (Revert in depth: test_materials.py.)"""

import math

import bpy
import pytest

from addon.blender.backends import applying, geometry_nodes


def _slots(obj):
    return [s.material for s in obj.material_slots]


@pytest.mark.parametrize("call, message", [
    (dict(backend="opengl", frequency="flat"), "backend must be one of geometry_nodes, software"),
    (dict(shadows="on"), "shadows must be None"),
    (dict(objects=["Cube", "Gone"]), "no object named 'Gone'"),
])
def test_a_bad_argument_is_a_value_error_and_changes_nothing(call, message):
    cube = bpy.data.objects["Cube"]
    before, materials = _slots(cube), len(bpy.data.materials)
    arguments = dict(objects=[cube], model="lambert") | call
    with pytest.raises(ValueError, match=message):
        applying.apply(**arguments)
    assert _slots(cube) == before and len(bpy.data.materials) == materials
    assert not cube.modifiers


def test_a_value_the_model_refuses_in_a_principled_bsdf_names_object_and_material():
    cube = bpy.data.objects["Cube"]
    material = cube.material_slots[0].material
    material.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = math.nan
    with pytest.raises(ValueError, match=r"^Cube, material Material: .*nothing was changed"):
        applying.apply([cube], "cook_torrance")
    assert _slots(cube) == [material] and not applying.generated_materials()


def test_an_object_without_slots_gets_one_and_revert_takes_it_away():
    mesh = bpy.data.meshes.new("bare")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    bare = bpy.data.objects.new("bare", mesh)
    bpy.context.scene.collection.objects.link(bare)
    report = applying.apply([bare], "lambert")
    assert len(bare.material_slots) == 1 and report["materials"] == ["SM Lambert | empty slot"]
    assert applying.original_material(bare, 0) is None
    assert applying.revert([bare]) == {"restored": 1, "kept": []}
    assert len(bare.material_slots) == 0 and applying.RECORD_PROP not in mesh


def test_original_material_is_the_recorded_one_behind_a_generated_slot():
    cube = bpy.data.objects["Cube"]
    original = cube.material_slots[0].material
    assert applying.original_material(cube, 0) == original  # nothing applied: the slot's own
    applying.apply([cube], "phong")
    assert cube.material_slots[0].material != original
    assert applying.original_material(cube, 0) == original
    assert applying.generated_materials() == [cube.material_slots[0].material]


def test_live_flat_skips_what_is_not_a_mesh_saying_why():
    text = bpy.data.objects.new("Text", bpy.data.curves.new("Text", "FONT"))
    bpy.context.scene.collection.objects.link(text)
    report = applying.apply([bpy.data.objects["Cube"], text], "lambert", "flat")
    assert report["skipped"] == [("Text", "live flat and Gouraud colours need a mesh object")]
    assert geometry_nodes.our_modifiers(bpy.data.objects["Cube"])


def test_refresh_live_sets_inputs_for_a_parameter_and_applies_again_for_a_model():
    cube = bpy.data.objects["Cube"]
    applying.apply([cube], "lambert", "gouraud")
    modifier = geometry_nodes.our_modifiers(cube)[0]
    tree = modifier.node_group
    assert applying.refresh_live([cube], "lambert", "gouraud",
                                 {"diffuse": (0.1, 0.2, 0.3)}) == {"inputs": 1, "rebuilt": 0}
    assert geometry_nodes.our_modifiers(cube)[0].node_group == tree
    assert applying.refresh_live([cube], "phong", "gouraud") == {"inputs": 0, "rebuilt": 1}
    assert geometry_nodes.our_modifiers(cube)[0].node_group != tree
