"""Entry points check all their input first: bad input is one clear error and changes
nothing; what they generate and no longer use is removed."""

import math

import bpy
import pytest

import addon.api as sm
from addon.blender.backends import materials


def _two_cubes():
    scene = bpy.context.scene
    first = scene.objects["Cube"]
    second = first.copy()
    second.data = first.data.copy()
    second.name = "Cube2"
    scene.collection.objects.link(second)
    for obj in (first, second):
        material = bpy.data.materials.new(f"{obj.name} material")
        materials.ensure_nodes(material)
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


def test_a_zero_area_face_is_black_and_counted_as_in_the_core(registered):
    import numpy as np

    from addon.core import bundled, shade_flat
    from addon.blender.reading import scene as scene_io

    mesh = bpy.data.meshes.new("Sliver")
    vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (2, 0, 0), (3, 0, 0), (4, 0, 0)]
    mesh.from_pydata(vertices, [], [(0, 1, 2), (3, 4, 5)])  # the second has zero area
    obj = bpy.data.objects.new("Sliver", mesh)
    bpy.context.scene.collection.objects.link(obj)
    report = sm.shade([obj], "lambert", "flat", shadows=False)  # the classic formula
    assert report["Sliver"].status == "done" and report["Sliver"].bad == 1, report
    data = mesh.attributes["sm_flat"].data
    colors = np.empty(len(data) * 4, np.float32)
    data.foreach_get("color", colors)
    colors = colors.reshape(-1, 4)[:, :3]
    assert np.all(colors[3:] == 0) and np.all(colors[:3] > 0)
    lights, _ = scene_io.scene_lights(bpy.context.scene, bpy.context.view_layer)
    view, _ = scene_io.scene_view(bpy.context.scene)
    core = shade_flat(bundled()["lambert"], np.array(vertices, np.float32),
                      np.arange(6), np.array([0, 3, 6]), lights, view)
    assert core.bad == 1 and np.allclose(core.colors[0], colors[0], rtol=1e-5)


def test_a_geometry_nodes_instancer_is_skipped_saying_why(registered):
    cube = bpy.context.scene.objects["Cube"]
    tree = bpy.data.node_groups.new("Instancer", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    source = tree.nodes.new("NodeGroupInput")
    instance = tree.nodes.new("GeometryNodeInstanceOnPoints")
    ico = tree.nodes.new("GeometryNodeMeshIcoSphere")
    out = tree.nodes.new("NodeGroupOutput")
    tree.links.new(source.outputs["Geometry"], instance.inputs["Points"])
    tree.links.new(ico.outputs["Mesh"], instance.inputs["Instance"])
    tree.links.new(instance.outputs["Instances"], out.inputs["Geometry"])
    cube.modifiers.new("Instancer", "NODES").node_group = tree
    report = sm.shade([cube], "lambert", "gouraud")
    assert report["Cube"].status == "skipped"
    assert "Realize Instances" in report["Cube"].reason
