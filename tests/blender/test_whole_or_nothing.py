"""Entry points check all their input first: bad input is one clear error and changes
nothing; what they generate and no longer use is removed."""

import math

import bpy
import pytest

import addon.api as sm


def _two_cubes():
    scene = bpy.context.scene
    first = scene.objects["Cube"]
    second = first.copy()
    second.data = first.data.copy()
    second.name = "Cube2"
    scene.collection.objects.link(second)
    for obj in (first, second):
        material = bpy.data.materials.new(f"{obj.name} material")
        material.use_nodes = True
        obj.data.materials.clear()
        obj.data.materials.append(material)
    return first, second


def _principled(material):
    return next(n for n in material.node_tree.nodes if n.type == "BSDF_PRINCIPLED")


def test_apply_checks_every_object_before_changing_any(registered):
    first, second = _two_cubes()
    _principled(second.material_slots[0].material).inputs["Roughness"].default_value = math.nan
    before = [o.material_slots[0].material.name for o in (first, second)]
    groups, materials = len(bpy.data.node_groups), len(bpy.data.materials)
    with pytest.raises(ValueError, match="Cube2, material Cube2 material: .*nothing was changed"):
        sm.apply([first, second], "cook_torrance", "phong")
    assert [o.material_slots[0].material.name for o in (first, second)] == before
    assert (len(bpy.data.node_groups), len(bpy.data.materials)) == (groups, materials)


def test_unknown_model_is_a_value_error(registered):
    cube = bpy.context.scene.objects["Cube"]
    with pytest.raises(ValueError, match="unknown model 'nope'"):
        sm.apply([cube], "nope")
    report = sm.shade([cube], "nope")
    assert report.errors and "unknown model 'nope'" in report.errors[0]


@pytest.mark.parametrize("bad", [None, 3, 2.5, b"Cube"])
def test_what_is_not_objects_is_one_type_error(registered, bad):
    for call in (lambda: sm.shade(bad), lambda: sm.apply(bad, "lambert"), lambda: sm.revert(bad)):
        with pytest.raises(TypeError, match="expected an object, an object's name, or a list"):
            call()


def test_a_mesh_datablock_is_not_an_object(registered):
    with pytest.raises(TypeError, match="got Mesh"):
        sm.shade(bpy.data.meshes["Cube"])


def test_names_and_removed_objects(registered):
    scene = bpy.context.scene
    report = sm.shade("Cube", "lambert", "gouraud")
    assert [o.name for o in report.objects] == ["Cube"] and report["Cube"].status == "done"
    report = sm.shade(["Cube", "Nobody"], "lambert", "gouraud")
    assert report["Nobody"].status == "skipped" and "no object named" in report["Nobody"].reason
    doomed = scene.objects["Cube"].copy()
    scene.collection.objects.link(doomed)
    bpy.data.objects.remove(doomed)
    report = sm.shade([doomed], "lambert")
    assert report.objects[0].status == "skipped" and "removed" in report.objects[0].reason
    with pytest.raises(ValueError, match="removed.*nothing was changed"):
        sm.apply([scene.objects["Cube"], doomed], "lambert")
    assert not scene.objects["Cube"].material_slots[0].material.name.startswith("SM ")
    with pytest.raises(ValueError, match="no object named 'Nobody'"):
        sm.apply(["Nobody"], "lambert")


def test_revert_removes_the_node_groups_nothing_uses(registered):
    cube = bpy.context.scene.objects["Cube"]
    before = {g.name for g in bpy.data.node_groups}
    sm.apply(["Cube"], "blinn_phong", "phong")
    assert {g.name for g in bpy.data.node_groups} - before  # a model group and light rigs
    sm.revert("Cube")
    assert {g.name for g in bpy.data.node_groups} == before
    assert cube.material_slots[0].material.name == "Material"
