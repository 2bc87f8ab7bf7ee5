"""geometry_nodes.casters: which objects a modifier tree reads as shadow casters, through a
caster proxy where the object itself would be a cycle; the proxy's copied stack.
(Shadows against the numpy pass: test_geometry_nodes.py.)"""

import bpy

from addon.blender.backends import applying
from addon.blender.backends.geometry_nodes import casters


def test_split_casters_keeps_the_largest_separate_and_ties_by_name(add_cube):
    found = [(add_cube(f"c{i}"), False) for i in range(casters.SEPARATE_CASTERS + 2)]
    assert casters.split_casters(found[:3]) == (found[:3], [])
    bpy.ops.mesh.primitive_uv_sphere_add()
    big = bpy.context.object
    separate, joined = casters.split_casters([(big, False)] + found)
    assert separate[0] == (big, False)
    assert [o.name for o, _ in joined] == ["c7", "c8", "c9"]


def test_scene_casters_sees_plain_and_live_meshes_through_a_proxy_others_directly(add_cube):
    cube = bpy.data.objects["Cube"]
    beveled = add_cube("Beveled", (3, 0, 0))
    beveled.modifiers.new("bevel", "BEVEL")
    add_cube("Hidden", (6, 0, 0)).hide_render = True
    text = bpy.data.objects.new("Text", bpy.data.curves.new("Text", "FONT"))
    bpy.context.scene.collection.objects.link(text)
    found = casters.scene_casters(bpy.context.scene).found
    assert found == {"Cube": (cube, True), "Beveled": (beveled, False), "Text": (text, False)}
    found = casters.scene_casters(bpy.context.scene, shaded={"Beveled"}).found
    assert found["Beveled"] == (beveled, True)  # getting live colours: its proxy


def test_an_instance_is_left_out_saying_why(add_cube):
    cube = bpy.data.objects["Cube"]
    array = add_cube("Instancer", (0, 5, 0))
    array.instance_type = "VERTS"
    cube.parent = array
    result = casters.scene_casters(bpy.context.scene)
    assert ("Cube", "an instance") in result.left_out and result.casts("Cube")


def test_a_proxy_shares_the_mesh_follows_the_object_and_copies_its_shape_modifiers():
    cube = bpy.data.objects["Cube"]
    cube.modifiers.new("sub", "SUBSURF").levels = 2
    cube.modifiers.new("collision", "COLLISION")
    proxy = casters.caster_proxy(cube)
    assert proxy.data == cube.data and proxy.parent == cube and proxy[casters.CASTER_PROP] == "Cube"
    assert not proxy.users_collection and proxy.hide_render
    assert [(m.type, m.levels) for m in proxy.modifiers] == [("SUBSURF", 2)]
    assert casters.caster_proxy(cube) == proxy
    assert not casters.sync_caster_stack(proxy, cube)  # nothing differs: nothing written
    cube.modifiers["sub"].levels = 1
    assert casters.sync_caster_stack(proxy, cube) and proxy.modifiers["sub"].levels == 1


def test_shadow_setup_never_lists_the_object_among_its_own_occluders(add_cube):
    cube = bpy.data.objects["Cube"]
    other = add_cube("Other", (3, 0, 0))
    light = bpy.data.objects["Light"]
    found = casters.scene_casters(bpy.context.scene)
    setup = casters.shadow_setup(cube, [light], None, found)
    assert setup.any and setup.self_casts and setup.occluders == ((other, True),)
    assert setup.key() == "|shadows 1 self 1 Other*"
    assert casters.shadow_setup(cube, [light], False, found).key() == ""
    light.data.use_shadow = False
    assert not casters.shadow_setup(cube, [light], None, found).any


def test_proxies_nothing_reads_are_removed(add_cube):
    cube = bpy.data.objects["Cube"]
    other = add_cube("Other", (3, 0, 0))
    applying.apply([cube], "lambert", "gouraud", shadows=True)
    assert casters.existing_proxy(other) is not None
    assert casters.remove_unused_casters() == 0  # the tree reads it
    applying.revert([cube])
    assert casters.existing_proxy(other) is None
    casters.caster_proxy(other)  # made, but read by no tree
    assert casters.remove_unused_casters() == 1 and casters.existing_proxy(other) is None
