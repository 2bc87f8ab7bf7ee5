"""Bulk reads and writes between Blender meshes and numpy (``foreach_get`` / ``foreach_set``).

Every array comes from the fastest source measured on this machine (bpy 4.2 and 5.0, a
500k-vertex mesh; see docs/software-pass.md for the table). Attribute data
(``mesh.attributes[...]`` and the normal arrays) is a memcpy; the per-element RNA
collections (``mesh.vertices``, ``mesh.loops``, ``mesh.polygons``) take 50-600x longer:

    positions       attributes["position"].data "vector"      (vertices "co": 80x slower)
    vertex normals  mesh.vertex_normals "vector"              (vertices "normal": 150x)
    corner normals  mesh.corner_normals "vector"              (4.1+)
    face normals    mesh.polygon_normals "vector"             (polygons "normal": 180x)
    corner verts    attributes[".corner_vert"].data "value"   (loops "vertex_index": 600x)
    face offsets    no attribute holds them. polygons "loop_start" is a slow path (30-50 ns
                    a face); mesh.loop_triangle_polygons is a memcpy, and since face i
                    has (corners - 2) triangles, listed in face order, the first triangle
                    t_i of each face gives offsets[i] = t_i + 2 i (about 5x faster)
    colors          attribute.data.foreach_set("color", (n, 4) float32)

Shapes: positions and normals (n, 3) float32, indices int32, face_offsets (f + 1,) int32.
"""

from __future__ import annotations

import numpy as np

POSITION = "position"
CORNER_VERT = ".corner_vert"


def _vectors(data, count: int) -> np.ndarray:
    """(count, 3) float32 from a collection with a 'vector' property, in one foreach_get."""
    out = np.empty((count, 3), np.float32)
    data.foreach_get("vector", out.ravel())
    return out


def read_positions(mesh) -> np.ndarray:
    """(v, 3) float32 vertex positions in object space."""
    return _vectors(mesh.attributes[POSITION].data, len(mesh.vertices))


def read_vertex_normals(mesh) -> np.ndarray:
    """(v, 3) float32 unit vertex normals (Blender's: angle-weighted face normals)."""
    return _vectors(mesh.vertex_normals, len(mesh.vertices))


def read_corner_normals(mesh) -> np.ndarray:
    """(c, 3) float32 face-corner normals: split where edges are sharp or faces flat."""
    return _vectors(mesh.corner_normals, len(mesh.loops))


def read_face_normals(mesh) -> np.ndarray:
    """(f, 3) float32 unit face normals (Blender's Newell normals)."""
    return _vectors(mesh.polygon_normals, len(mesh.polygons))


def read_face_areas(mesh) -> np.ndarray:
    """(f,) float32 polygon areas as Blender computes them (23 ms for 500k faces here): the
    cheap first step of finding degenerate faces (geometry.degenerate_faces)."""
    areas = np.empty(len(mesh.polygons), np.float32)
    mesh.polygons.foreach_get("area", areas)
    return areas


def read_corner_verts(mesh) -> np.ndarray:
    """(c,) int32: the vertex of each face corner, face after face."""
    out = np.empty(len(mesh.loops), np.int32)
    attribute = mesh.attributes.get(CORNER_VERT)
    if attribute is not None:
        attribute.data.foreach_get("value", out)
    else:  # not seen in 4.2 or 5.0; kept for meshes without the internal attribute
        mesh.loops.foreach_get("vertex_index", out)
    return out


def read_face_offsets(mesh) -> np.ndarray:
    """(f + 1,) int32: face i owns corners offsets[i]:offsets[i + 1].

    From the triangulation Blender keeps anyway (see the module docstring); falls back to
    ``polygons.loop_start`` if the triangles do not cover every face once in order.
    """
    faces = len(mesh.polygons)
    triangles = np.empty(len(mesh.loop_triangles), np.int32)
    mesh.loop_triangle_polygons.foreach_get("value", triangles)
    first = np.flatnonzero(np.diff(triangles, prepend=-1))
    out = np.empty(faces + 1, np.int32)
    if len(first) == faces and (faces == 0 or (triangles[0] == 0 and triangles[-1] == faces - 1)):
        np.multiply(np.arange(faces, dtype=np.int32), 2, out=out[:-1])
        out[:-1] += first.astype(np.int32)
    else:
        mesh.polygons.foreach_get("loop_start", out[:-1])
    out[-1] = len(mesh.loops)
    return out


def read_face_offsets_slow(mesh) -> np.ndarray:
    """The same from ``polygons.loop_start`` (the reference, and for the benchmark)."""
    out = np.empty(len(mesh.polygons) + 1, np.int32)
    mesh.polygons.foreach_get("loop_start", out[:-1])
    out[-1] = len(mesh.loops)
    return out


def normals_domain(mesh) -> str:
    """'POINT' when every face is smooth and no edge is sharp (one normal per vertex),
    else 'FACE' or 'CORNER' (Blender's ``Mesh.normals_domain``, 4.1+)."""
    return mesh.normals_domain


def read_mesh(mesh):
    """A whole mesh in its own (object) space, for the rasterizer: (positions (v, 3)
    float32, corner_verts (c,) int32, face_offsets (f + 1,) int32, corner_normals (c, 3)
    float32 or None, vertex_normals (v, 3) float32 or None). Smooth meshes (normals domain
    POINT) give vertex normals, flat faces their face normal on every corner, anything else
    (sharp edges, custom normals) corner normals."""
    positions = read_positions(mesh)
    corner_verts = read_corner_verts(mesh)
    face_offsets = read_face_offsets(mesh)
    domain = normals_domain(mesh)
    if domain == "POINT":
        return positions, corner_verts, face_offsets, None, read_vertex_normals(mesh)
    if domain == "FACE":
        corner_normals = np.repeat(read_face_normals(mesh), np.diff(face_offsets), axis=0)
        return positions, corner_verts, face_offsets, corner_normals, None
    return positions, corner_verts, face_offsets, read_corner_normals(mesh), None


def rgba(colors: np.ndarray) -> np.ndarray:
    """(n, 4) float32 with alpha 1 from (n, 3) colors (a (n, 4) array is passed through)."""
    if colors.ndim == 2 and colors.shape[1] == 4 and colors.dtype == np.float32 \
            and colors.flags.c_contiguous:
        return colors
    out = np.empty((len(colors), 4), np.float32)
    out[:, :3] = colors
    out[:, 3] = 1.0
    return out


def write_color_attribute(mesh, name: str, domain: str, colors: np.ndarray, *,
                          make_active: bool = True):
    """Store (n, 3|4) linear colors as a FLOAT_COLOR attribute ``name`` on ``domain``.

    An existing attribute of that name with another type or domain is replaced. The
    attribute becomes the active color attribute, so the viewport shows it.
    """
    attribute = mesh.attributes.get(name)
    if attribute is not None and (attribute.data_type != "FLOAT_COLOR"
                                  or attribute.domain != domain):
        mesh.attributes.remove(attribute)
        attribute = None
    if attribute is None:
        attribute = mesh.color_attributes.new(name, "FLOAT_COLOR", domain)
    buffer = rgba(colors)
    if len(buffer) != len(attribute.data):
        raise ValueError(f"{len(buffer)} colors for the {len(attribute.data)} elements of "
                         f"the {domain} domain")
    attribute.data.foreach_set("color", buffer.ravel())
    # (from 4.5 on a bulk write reaches the evaluated mesh by itself; 4.2 needed
    # mesh.update_tag() here: tests/blender/test_software_pass.py checks it on each Blender)
    if make_active and mesh.color_attributes.active_color_name != name:  # setting: 1.4 us
        mesh.color_attributes.active_color = mesh.color_attributes[name]
    return attribute
