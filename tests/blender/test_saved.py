"""saved.Saved: settings changed for a while come back in reverse order, once."""

import bpy

from addon.blender.reading.saved import Saved


def test_restore_puts_back_the_first_value_of_an_attribute_set_twice():
    render = bpy.context.scene.render
    before = render.resolution_x, render.film_transparent
    saved = Saved()
    saved.set(render, "resolution_x", 123)
    saved.set(render, "resolution_x", 456)
    saved.set(render, "film_transparent", not before[1])
    assert render.resolution_x == 456
    saved.restore()
    assert (render.resolution_x, render.film_transparent) == before


def test_a_second_restore_changes_nothing():
    render = bpy.context.scene.render
    saved = Saved()
    saved.set(render, "resolution_y", 99)
    saved.restore()
    render.resolution_y = 77  # changed by the user afterwards
    saved.restore()
    assert render.resolution_y == 77


def test_restore_skips_an_owner_removed_meanwhile_and_restores_the_rest():
    scene = bpy.context.scene
    frame = scene.frame_current
    material = bpy.data.materials.new("temporary")
    saved = Saved()
    saved.set(scene, "frame_current", frame + 5)
    saved.set(material, "diffuse_color", (1, 0, 0, 1))
    bpy.data.materials.remove(material)
    saved.restore()  # the material's RNA raises ReferenceError: skipped
    assert scene.frame_current == frame
