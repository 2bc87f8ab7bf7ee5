"""mesh_io: the bulk readers agree with Blender's per-element data, and the colour writer
replaces, checks and activates."""

import bmesh
import bpy
import numpy as np
import pytest

from addon.blender.reading import mesh_io


def _mixed_mesh():
    """A triangle, a quad and a pentagon, in that order."""
    mesh = bpy.data.meshes.new("mixed")
    bm = bmesh.new()
    v = [bm.verts.new(p) for p in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (2, 0, 0), (2, 1, 0),
                                   (3, 0, 0), (4, 0, 0), (4, 1, 0), (3.5, 2, 0), (3, 1, 0)]]
    bm.faces.new(v[0:3])
    bm.faces.new((v[1], v[3], v[4], v[2]))
    bm.faces.new(v[5:10])
    bm.to_mesh(mesh)
    bm.free()
    return mesh


def test_the_fast_arrays_equal_the_per_element_collections():
    mesh = _mixed_mesh()
    offsets = mesh_io.read_face_offsets(mesh)
    assert offsets.tolist() == [0, 3, 7, 12] and offsets.dtype == np.int32
    np.testing.assert_array_equal(offsets, mesh_io.read_face_offsets_slow(mesh))
    assert mesh_io.read_corner_verts(mesh).tolist() == [l.vertex_index for l in mesh.loops]
    np.testing.assert_array_equal(mesh_io.read_positions(mesh), [v.co for v in mesh.vertices])
    np.testing.assert_allclose(mesh_io.read_face_areas(mesh), [0.5, 1.5, 1.5])


def test_read_mesh_gives_vertex_normals_when_smooth_and_face_normals_when_flat():
    mesh = bpy.data.objects["Cube"].data
    mesh.shade_flat()
    positions, corner_verts, offsets, corner, vertex = mesh_io.read_mesh(mesh)
    assert positions.shape == (8, 3) and corner_verts.shape == (24,) and vertex is None
    faces = mesh_io.read_face_normals(mesh)
    np.testing.assert_array_equal(corner, np.repeat(faces, 4, axis=0))
    mesh.shade_smooth()
    *_, corner, vertex = mesh_io.read_mesh(mesh)
    assert corner is None
    np.testing.assert_allclose(np.abs(vertex), 1 / np.sqrt(3), rtol=1e-6)


def test_rgba_passes_a_ready_buffer_through_and_adds_alpha_one():
    ready = np.zeros((2, 4), np.float32)
    assert mesh_io.rgba(ready) is ready
    out = mesh_io.rgba(np.array([[0.5, 0.25, 1.0]]))
    assert out.dtype == np.float32 and out.tolist() == [[0.5, 0.25, 1.0, 1.0]]


def test_the_colour_writer_replaces_another_domain_and_becomes_active():
    mesh = bpy.data.objects["Cube"].data
    mesh.color_attributes.new("other", "BYTE_COLOR", "POINT")
    mesh.attributes.new("sm_test", "FLOAT", "POINT")
    colors = np.linspace(0, 1, 24 * 3, dtype=np.float32).reshape(24, 3)
    attribute = mesh_io.write_color_attribute(mesh, "sm_test", "CORNER", colors)
    assert (attribute.domain, attribute.data_type) == ("CORNER", "FLOAT_COLOR")
    assert mesh.color_attributes.active_color_name == "sm_test"
    back = np.empty(24 * 4, np.float32)
    mesh.attributes["sm_test"].data.foreach_get("color", back)
    np.testing.assert_array_equal(back.reshape(24, 4)[:, :3], colors)


def test_the_wrong_number_of_colours_is_an_error():
    mesh = bpy.data.objects["Cube"].data
    with pytest.raises(ValueError, match="7 colors for the 8 elements of the POINT domain"):
        mesh_io.write_color_attribute(mesh, "sm_test", "POINT", np.zeros((7, 3)))
