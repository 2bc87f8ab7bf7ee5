"""The panel's operators through bpy.ops on real scenes, as a user runs them, and live mode.

The bpy module has no window, so Ctrl+Z cannot be pressed here (``ed.undo`` fails its poll
without one): the tests check instead that every operator declares {'REGISTER', 'UNDO'}
(Blender then pushes an undo step after it) and that revert gives back exactly what apply
replaced. Esc needs the modal event loop, which the bpy module does not run either; the bake
runs through execute() there, one object at a time, the same step the modal loop takes.
"""

import re

import bmesh
import bpy
import numpy as np
import pytest

import addon
from addon.blender.backends import geometry_nodes
from addon.blender.ui import live, operators, properties
from addon.blender.reading import versions


def select(*objects):
    for obj in bpy.context.scene.objects:
        obj.select_set(obj in objects)
    bpy.context.view_layer.objects.active = objects[0] if objects else None


def slot_names(obj):
    return [s.material.name if s.material else None for s in obj.material_slots]


def info_lines(capfd):
    out = capfd.readouterr().out
    return re.findall(r"^(?:Info|Warning|Error): (.*)$", out, re.M)


@pytest.fixture
def scene(registered):
    """Cube (1 material), a two-material sphere, an empty mesh, the light and camera."""
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_uv_sphere_add(location=(3, 0, 0))
    sphere = bpy.context.object
    sphere.name = "Sphere"
    for name in ("Red", "Blue"):
        sphere.data.materials.append(bpy.data.materials.new(name))
    empty = bpy.data.objects.new("Empty Mesh", bpy.data.meshes.new("Empty Mesh"))
    scene.collection.objects.link(empty)
    return scene


def test_every_operator_is_undoable():
    for cls in operators.classes:
        assert {"REGISTER", "UNDO"} <= cls.bl_options, cls.bl_idname


def test_apply_on_a_mixed_selection_then_revert(scene, capfd):
    cube, sphere, light = scene.objects["Cube"], scene.objects["Sphere"], scene.objects["Light"]
    before = {o.name: slot_names(o) for o in (cube, sphere)}
    scene.sm_settings.frequency = "phong"
    select(cube, sphere, light)
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    assert "Applied to 2 objects (1 non-mesh object skipped)" in info_lines(capfd)
    assert all(name.startswith("SM Blinn-Phong") for name in slot_names(cube) + slot_names(sphere))
    assert len(sphere.material_slots) == 2  # multi-material: every slot gets its own

    assert bpy.ops.object.sm_revert() == {"FINISHED"}
    assert "Restored 3 material slots (1 non-mesh object skipped)" in info_lines(capfd)
    assert {o.name: slot_names(o) for o in (cube, sphere)} == before
    assert not [m for m in bpy.data.materials if m.name.startswith("SM ")]  # no orphans


def test_gouraud_apply_builds_the_live_modifier_and_shows_it(scene):
    cube = scene.objects["Cube"]
    scene.sm_settings.frequency = "gouraud"
    select(cube)
    assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    assert cube.modifiers[-1].name == "Shading Models (Blinn-Phong, Gouraud)"
    assert "sm_gouraud" not in cube.data.attributes  # no software pass ran
    evaluated = cube.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    attribute = evaluated.attributes["sm_gouraud"]
    colors = np.empty(len(attribute.data) * 4, np.float32)
    attribute.data.foreach_get("color", colors)
    assert colors.reshape(-1, 4)[:, :3].max() > 0
    assert slot_names(cube)[0].startswith("SM Blinn-Phong")
    assert bpy.ops.object.sm_revert() == {"FINISHED"}
    assert not geometry_nodes.our_modifiers(cube)


def test_own_settings_beat_the_scenes(scene):
    cube, sphere = scene.objects["Cube"], scene.objects["Sphere"]
    scene.sm_settings.frequency = "phong"
    sphere.sm_settings.override = True
    sphere.sm_settings.model = "lambert"
    sphere.sm_settings.frequency = "phong"
    select(cube, sphere)
    bpy.ops.object.sm_apply_model()
    assert slot_names(cube)[0].startswith("SM Blinn-Phong")
    assert all(n.startswith("SM Lambert") for n in slot_names(sphere))


def test_bake_writes_color_attributes_and_skips_what_it_cannot(scene, capfd):
    cube, sphere, empty = (scene.objects[n] for n in ("Cube", "Sphere", "Empty Mesh"))
    select(cube, sphere, empty, scene.objects["Camera"])
    assert bpy.ops.object.sm_bake(frequency="flat") == {"FINISHED"}
    lines = info_lines(capfd)
    assert "Baked 2 of 3 objects (1 non-mesh object skipped)" in lines
    assert any(l.startswith("Empty Mesh:") for l in lines)  # says why
    for obj in (cube, sphere):
        assert obj.data.attributes["sm_flat"].domain == "CORNER"
    assert "sm_flat" not in empty.data.attributes


def test_bake_refuses_linked_data(scene, tmp_path, capfd):
    library_file = tmp_path / "lib.blend"
    bpy.data.libraries.write(str(library_file), {scene.objects["Cube"].data})
    with bpy.data.libraries.load(str(library_file), link=True) as (source, target):
        target.meshes = ["Cube"]
    linked = bpy.data.objects.new("Linked", target.meshes[0])
    scene.collection.objects.link(linked)
    select(linked)
    assert bpy.ops.object.sm_bake() == {"CANCELLED"}
    assert any("Linked:" in l and "librar" in l for l in info_lines(capfd))


def test_edit_mode_says_why_not(scene):
    cube = scene.objects["Cube"]
    select(cube)
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        assert not bpy.ops.object.sm_bake.poll()
        scene.sm_settings.frequency = "gouraud"  # the modifier works on the edited mesh
        assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
        scene.sm_settings.frequency = "phong"  # per pixel too
        assert bpy.ops.object.sm_apply_model() == {"FINISHED"}
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")


def test_nothing_selected_greys_the_buttons(scene):
    select()
    for op in (bpy.ops.object.sm_apply_model, bpy.ops.object.sm_revert, bpy.ops.object.sm_bake,
               bpy.ops.object.sm_ab_toggle):
        assert not op.poll()


def test_bad_parameter_is_a_clear_error_and_changes_nothing(scene):
    cube = scene.objects["Cube"]
    before = slot_names(cube)
    scene.sm_settings.frequency = "phong"
    scene.sm_settings.model = "lambert"
    # the UI clamps values; a script can still put one out of the model's range
    scene.sm_settings.params_lambert["diffuse"] = (2.0, 0.5, 0.5)
    select(cube)
    with pytest.raises(RuntimeError, match="'diffuse' must be within"):
        bpy.ops.object.sm_apply_model()
    assert slot_names(cube) == before


def test_ab_toggle_switches_and_applies(scene):
    settings = scene.sm_settings
    settings.frequency = "phong"
    settings.model_a, settings.model_b = "lambert", "cook_torrance"
    settings.model = "lambert"
    cube = scene.objects["Cube"]
    select(cube)
    bpy.ops.object.sm_ab_toggle()
    assert settings.model == "cook_torrance" and slot_names(cube)[0].startswith("SM Cook-Torrance")
    bpy.ops.object.sm_ab_toggle()
    assert settings.model == "lambert" and slot_names(cube)[0].startswith("SM Lambert")


# ---- live mode ----------------------------------------------------------------------------

def test_live_mode_recomputes_exactly_the_affected_objects(scene):
    cube, sphere = scene.objects["Cube"], scene.objects["Sphere"]
    settings = scene.sm_settings
    settings.frequency = "gouraud"
    select(cube, sphere)
    bpy.ops.object.sm_bake(frequency="gouraud")
    settings.live = True
    bpy.context.view_layer.update()
    live.flush()  # whatever the bake itself left pending

    scene.objects["Light"].location.x += 1.0  # a light moves: every live object
    bpy.context.view_layer.update()
    (report,) = live.flush()
    assert sorted(o.name for o in report.done) == ["Cube", "Sphere"]

    bm = bmesh.new()  # a mesh is edited: only that object
    bm.from_mesh(sphere.data)
    bm.verts.ensure_lookup_table()
    bm.verts[0].co.z += 0.1
    bm.to_mesh(sphere.data)
    bm.free()
    sphere.data.update()
    bpy.context.view_layer.update()
    reports = live.flush()
    assert [o.name for r in reports for o in r.done] == ["Sphere"]
    assert [o.name for r in reports for o in r.objects] == ["Sphere"]

    bpy.context.view_layer.update()  # nothing changed: nothing runs
    assert all(not r.done for r in live.flush())


def test_live_mode_follows_parameter_changes_made_from_python(scene):
    cube, sphere = scene.objects["Cube"], scene.objects["Sphere"]
    settings = scene.sm_settings
    settings.model, settings.frequency = "blinn_phong", "gouraud"
    select(cube, sphere)
    bpy.ops.object.sm_bake(frequency="gouraud")
    settings.live = True
    live.flush()

    def colors(obj):
        data = obj.data.attributes["sm_gouraud"].data
        out = np.empty(len(data) * 4, np.float32)
        data.foreach_get("color", out)
        return out

    before = colors(cube)
    settings.params_blinn_phong.shininess = 2.0  # no depsgraph update is fired for this
    (report,) = live.flush()
    assert sorted(o.name for o in report.done) == ["Cube", "Sphere"]
    assert not np.array_equal(colors(cube), before)

    sphere.sm_settings.override = True  # the sphere's own settings: only the sphere
    sphere.sm_settings.model, sphere.sm_settings.frequency = "lambert", "gouraud"
    live.flush()
    sphere.sm_settings.params_lambert.diffuse = (0.1, 0.2, 0.3)
    reports = live.flush()
    assert [o.name for r in reports for o in r.done] == ["Sphere"]
    assert [o.name for r in reports for o in r.objects] == ["Sphere"]


def test_live_mode_with_the_modifier_sets_inputs_and_rebuilds_only_for_new_lights(scene):
    settings = scene.sm_settings
    settings.model, settings.frequency, settings.live = "lambert", "gouraud", True
    cube = scene.objects["Cube"]
    select(cube)
    bpy.ops.object.sm_apply_model()
    live.flush()
    tree = geometry_nodes.our_modifiers(cube)[0].node_group
    scene.objects["Light"].location.x += 1.0  # followed by the modifier itself
    bpy.context.view_layer.update()
    assert live.flush() == [] and live._state["last_geometry_nodes"]["rebuilt"] == 0
    settings.params_lambert.diffuse = (0.1, 0.9, 0.1)  # an input, not the tree
    live.flush()
    modifier = geometry_nodes.our_modifiers(cube)[0]
    assert live._state["last_geometry_nodes"] == {"inputs": 1, "rebuilt": 0}
    assert modifier.node_group == tree
    diffuse = next(i for i in tree.interface.items_tree if i.name == "diffuse")
    assert tuple(versions.modifier_input(modifier, diffuse.identifier))[:3] == pytest.approx((0.1, 0.9, 0.1))
    data = bpy.data.lights.new("second", "SUN")  # a new light: the tree is rebuilt
    second = bpy.data.objects.new("second", data)
    scene.collection.objects.link(second)
    bpy.context.view_layer.update()
    live.flush()
    assert live._state["last_geometry_nodes"]["rebuilt"] == 1
    assert "second" in geometry_nodes.our_modifiers(cube)[0].node_group[geometry_nodes.KEY_PROP]


def test_live_mode_off_runs_nothing(scene):
    scene.sm_settings.live = False
    select(scene.objects["Cube"])
    bpy.ops.object.sm_bake()
    scene.objects["Light"].location.x += 1.0
    bpy.context.view_layer.update()
    assert live.flush() == []


def test_a_process_that_registered_the_add_on_exits_cleanly(tmp_path):
    """The bpy 4.2 module segfaults at exit once a PropertyGroup with update callbacks was
    registered: a script that registers and unregisters the add-on must still exit 0.
    (Exiting with the add-on still registered crashes the 4.2 module, as it did before.)"""
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parents[2]
    code = "import addon; addon.register(); addon.unregister()"
    done = subprocess.run([sys.executable, "-c", code], cwd=repo, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, (done.returncode, done.stderr[-500:])


def test_unregister_leaves_nothing_behind():
    addon.register()
    addon.unregister()
    assert not hasattr(bpy.types.Scene, "sm_settings")
    assert not hasattr(bpy.types.Object, "sm_settings")
    for cls in operators.classes:
        assert not cls.is_registered
    for name, handler in live.HANDLERS:
        assert handler not in getattr(bpy.app.handlers, name)
    lists = [getattr(bpy.app.handlers, n) for n in dir(bpy.app.handlers) if not n.startswith("_")]
    ours = [h for handlers in lists if isinstance(handlers, list) for h in handlers
            if getattr(h, "__module__", "").startswith("addon.")]
    assert ours == []
    addon.register()  # and it comes back
    assert hasattr(bpy.types.Scene, "sm_settings")
    addon.unregister()
