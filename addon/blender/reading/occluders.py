"""The scene's shadow casters as one core RayCaster, rebuilt only when they change.

    caster, version = occluders.scene_caster(depsgraph)

Blender's semantics (what Cycles does): every object of the evaluated scene (modifiers
applied, instances included) that has geometry, is not hidden for render
(``hide_render``, for an instance also its instancer's) and is visible to shadow rays
(``visible_shadow``) blocks light. The shaded objects themselves are in it: self-shadowing
counts. Objects the viewport's depsgraph leaves out (hidden in the viewport) are not in it.

Triangles: each face as a fan from its first corner (mesh_io's fast arrays); a mesh with
faces of more than 4 corners uses Blender's own triangulation (``loop_triangles``, a slower
read), so a concave n-gon casts the shadow it renders with. Each triangle keeps the id of
its face, and each object (not an instance) its first face (``RayCaster.parts``, by the
object's name), for the own-face rule: a shaded face is never its own occluder
(``core.shadows.own_faces``).

Cache: the key lists every caster instance's original object and mesh, their geometry
versions (the depsgraph's updates, ``handlers``) and its world matrix, so a moved, edited,
hidden or added object rebuilds the caster and nothing else does. ``version`` changes with
every rebuild, so the software pass's per-object cache knows its shadows changed.
"""

from __future__ import annotations

import numpy as np

from ...core.raycast import RayCaster, triangulate
from ...core.shadows import VisibilityCache
from . import handlers, mesh_io

#: Object types whose evaluated geometry is a mesh (curves, text and surfaces cast too).
GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}

_state = {"key": None, "caster": None, "version": 0}
#: Each light's shadow-ray visibility of the last passes (core.shadows.VisibilityCache):
#: a light that moved is traced again, the others are not. Emptied with the caster.
visibility_cache = VisibilityCache()


def clear_cache():
    _state.update(key=None, caster=None)
    visibility_cache.clear()


def casts_shadow(obj, parent=None) -> bool:
    """Blender's rule for an evaluated object (and its instancer, for an instance)."""
    original = obj.original
    if original.hide_render or not getattr(original, "visible_shadow", True):
        return False
    return parent is None or not parent.original.hide_render


def _instances(depsgraph):
    """(evaluated object, world matrix as (4, 4) float64, key part) of every caster."""
    for instance in depsgraph.object_instances:
        obj = instance.object
        if obj.type not in GEOMETRY_TYPES:
            continue
        parent = instance.parent if instance.is_instance else None
        if not casts_shadow(obj, parent):
            continue
        matrix = np.array(instance.matrix_world, np.float64)
        original = obj.original
        data = getattr(original, "data", None)
        owner = parent.original if parent is not None else original
        key = (original.as_pointer(), handlers.geometry_version(original),
               handlers.geometry_version(data) if data is not None else 0,
               handlers.geometry_version(owner), tuple(matrix.ravel()))
        yield obj, matrix, key, parent is None


def _triangles_of(mesh):
    """((t, 3) int64 vertex indices of the mesh's triangles (see the module doc), (t,)
    int64 the face of each)."""
    face_offsets = mesh_io.read_face_offsets(mesh)
    if len(face_offsets) > 1 and np.diff(face_offsets).max() > 4:
        out = np.empty(len(mesh.loop_triangles) * 3, np.int32)
        mesh.loop_triangles.foreach_get("vertices", out)
        faces = np.empty(len(mesh.loop_triangles), np.int32)
        mesh.loop_triangle_polygons.foreach_get("value", faces)
        return out.reshape(-1, 3).astype(np.int64), faces.astype(np.int64)
    faces = np.repeat(np.arange(len(face_offsets) - 1, dtype=np.int64),
                      np.diff(face_offsets) - 2)
    return triangulate(mesh_io.read_corner_verts(mesh), face_offsets), faces


def _gather(depsgraph, instances):
    """(vertices, triangles, faces, parts) for the RayCaster (module doc)."""
    vertices, triangles, faces, parts, offset, first = [], [], [], {}, 0, 0
    for obj, matrix, _, own in instances:
        if obj.type == "MESH":
            mesh, temporary = obj.data, False
        else:
            mesh, temporary = obj.to_mesh(), True
        try:
            if mesh is None or len(mesh.polygons) == 0:
                continue
            positions = mesh_io.read_positions(mesh).astype(np.float64)
            tris, tri_faces = _triangles_of(mesh)
            count = len(mesh.polygons)
        finally:
            if temporary:
                obj.to_mesh_clear()
        vertices.append(positions @ matrix[:3, :3].T + matrix[:3, 3])
        triangles.append(tris + offset)
        faces.append(tri_faces + first)
        if own:  # an instance is never the shaded object itself
            parts[obj.original.name] = (first, count)
        offset += len(positions)
        first += count
    if not vertices:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64), None, {}
    return (np.concatenate(vertices), np.concatenate(triangles), np.concatenate(faces),
            parts)


def scene_caster(depsgraph):
    """(RayCaster, version) of the depsgraph's shadow casters; cached (module doc)."""
    instances = list(_instances(depsgraph))
    key = (handlers.epoch(), tuple(part for _, _, part, _ in instances))
    if key != _state["key"] or _state["caster"] is None:
        vertices, triangles, faces, parts = _gather(depsgraph, instances)
        visibility_cache.clear()  # its entries belong to the old caster
        _state.update(key=key, caster=RayCaster(vertices, triangles, faces=faces,
                                                parts=parts),
                      version=_state["version"] + 1)
    return _state["caster"], _state["version"]
