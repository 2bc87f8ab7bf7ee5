"""The arrays the software pass shades, read from an object's evaluated mesh (modifiers
applied) in the original mesh's topology: a color attribute can only live on the original."""

from __future__ import annotations

import time

import numpy as np

from ...core import geometry
from . import mesh_io

#: Modifiers that add elements but keep the original vertices first, in order (Blender's
#: subdivision code numbers the coarse vertices before edge and face points).
VERTEX_PREFIX_MODIFIERS = {"SUBSURF", "MULTIRES"}


def topology_source(obj, evaluated):
    """(mesh to read, vertex count to keep or None, note) when the modifiers changed the
    topology of the evaluated mesh.

    A color attribute can only be stored on the original mesh, and Blender carries it
    through the modifier stack by interpolation. So when the topology differs:
      * Subdivision / Multires keep the original vertices first: the original vertices
        are shaded where the evaluated (subdivided, limit) surface puts them, with its
        normals, and the Subdivision modifier interpolates those colors over the surface
        the user sees;
      * any other topology change (Decimate, Boolean, ...): the mesh before modifiers is
        shaded, and the note says so.
    """
    original = obj.data
    counts = (len(original.vertices), len(original.loops), len(original.polygons))
    if (len(evaluated.vertices), len(evaluated.loops), len(evaluated.polygons)) == counts:
        return evaluated, None, ""
    changing = [m for m in obj.modifiers if m.show_render or m.show_viewport]
    kinds = {m.type for m in changing}
    if len(evaluated.vertices) >= counts[0] and kinds & VERTEX_PREFIX_MODIFIERS:
        names = ", ".join(m.name for m in changing if m.type in VERTEX_PREFIX_MODIFIERS)
        return evaluated, counts[0], (
            f"the modifiers ({names}) change the topology: shaded at the original vertices "
            f"on the subdivided surface; the modifier interpolates the colors")
    names = ", ".join(m.name for m in changing) or "the modifiers"
    return None, None, (f"{names} change the topology in a way that cannot be mapped back: "
                        f"shaded the mesh before modifiers")


def read_arrays(obj, evaluated, frequency, topology=False):
    """Object-space arrays for the pass, in the original mesh's topology. topology: Gouraud
    reads the faces too (corner_verts, face_offsets), for the own-face rule of shadow rays
    (the software pass's ``_own_faces``); read here, with the rest, so the pass reads each
    mesh once."""
    source, keep, note = topology_source(obj, evaluated)
    original = obj.data
    mesh = source if source is not None else original
    timings = {}
    t = time.perf_counter()
    positions = mesh_io.read_positions(mesh)
    data = {"note": note}
    if keep is not None:
        positions = positions[:keep]
    data["positions"] = positions
    domain = mesh_io.normals_domain(original)
    if frequency == "gouraud":
        if domain == "POINT":
            normals = mesh_io.read_vertex_normals(mesh)
            data["vertex_normals"] = normals[:keep] if keep is not None else normals
        else:
            data["corner_verts"] = mesh_io.read_corner_verts(original)
            data["corner_normals"] = mesh_io.read_corner_normals(
                original if keep is not None else mesh)
        data["domain"] = "POINT" if domain == "POINT" else "CORNER"
        if topology:
            if "corner_verts" not in data:
                data["corner_verts"] = mesh_io.read_corner_verts(mesh)
            data["face_offsets"] = mesh_io.read_face_offsets(mesh)
    else:
        data["corner_verts"] = mesh_io.read_corner_verts(original)
        data["face_offsets"] = mesh_io.read_face_offsets(original)
        if keep is None:
            normals = mesh_io.read_face_normals(mesh)
            # Blender gives a zero-area face the normal (0, 0, 1); the core calls it
            # degenerate (zero normal, black, counted): found from the positions here too.
            normals[geometry.degenerate_faces(positions, data["corner_verts"],
                                              data["face_offsets"],
                                              mesh_io.read_face_areas(mesh))] = 0
            data["face_normals"] = normals
        else:
            data["face_normals"], _ = geometry.face_normals(
                positions, data["corner_verts"], data["face_offsets"], np.float32)
        data["domain"] = "CORNER"
    timings["read"] = time.perf_counter() - t
    return data, timings


