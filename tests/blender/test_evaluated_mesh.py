"""evaluated_mesh: the arrays the software pass shades, in the original mesh's topology."""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.reading import evaluated_mesh  # noqa: E402


def _cube(name="EvalCube"):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata([(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], [],
                     [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4),
                      (1, 5, 7, 3)])
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def _evaluated(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return obj.evaluated_get(depsgraph).data


def test_an_unmodified_mesh_is_read_as_it_is():
    obj = _cube()
    data, timings = evaluated_mesh.read_arrays(obj, _evaluated(obj), "flat")
    assert data["note"] == "" and data["domain"] == "CORNER" and "read" in timings
    assert data["positions"].shape == (8, 3) and len(data["face_offsets"]) == 7
    assert np.allclose(np.abs(data["face_normals"]).sum(axis=1), 1.0)  # axis-aligned faces


def test_subdivision_shades_the_original_vertices_on_the_limit_surface():
    obj = _cube("EvalSubsurf")
    obj.modifiers.new("Subdivision", "SUBSURF").levels = 1
    evaluated = _evaluated(obj)
    source, keep, note = evaluated_mesh.topology_source(obj, evaluated)
    assert source is evaluated and keep == 8 and "(Subdivision)" in note
    data, _ = evaluated_mesh.read_arrays(obj, evaluated, "gouraud")
    assert data["positions"].shape == (8, 3)
    # the limit surface pulls the cube's corners in
    assert np.all(np.abs(data["positions"]) < 1.0)


def test_a_topology_a_modifier_cannot_map_back_shades_the_mesh_before_modifiers():
    obj = _cube("EvalDecimate")
    obj.modifiers.new("Triangulate", "TRIANGULATE")
    source, keep, note = evaluated_mesh.topology_source(obj, _evaluated(obj))
    assert (source, keep) == (None, None)
    assert note == ("Triangulate change the topology in a way that cannot be mapped back: "
                    "shaded the mesh before modifiers")
