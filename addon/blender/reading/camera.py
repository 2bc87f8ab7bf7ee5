"""A Blender scene's camera and meshes -> the software rasterizer's Camera and Mesh.

Meshes are read by ``mesh_io`` (in bulk, from the fastest sources) from the evaluated
depsgraph, so modifiers, geometry-nodes instances and drivers are what the rasterizer sees,
and go to world space through the core's ``transform.Transform``.
"""

from __future__ import annotations

import numpy as np

from ...core.camera import Camera
from ...core.meshes import Mesh
from ...core.transform import Transform
from . import mesh_io

#: Object types whose evaluated geometry can be read as a mesh.
MESH_LIKE = {"MESH", "CURVE", "SURFACE", "FONT", "META"}


def _matrix(matrix) -> np.ndarray:
    return np.array([list(row) for row in matrix], dtype=np.float64)


def camera_from_object(obj, scene) -> Camera:
    """The rasterizer Camera for a Blender camera object and the scene's render settings.

    The object's scale is removed (Blender and Cycles render with the unscaled camera);
    the resolution includes the render percentage. Panoramic cameras raise ValueError.
    """
    data = obj.data
    if data.type not in ("PERSP", "ORTHO"):
        raise ValueError(f"camera {obj.name!r} is {data.type}: only perspective and "
                         "orthographic cameras can be rasterized")
    matrix = _matrix(obj.matrix_world)
    lengths = np.linalg.norm(matrix[:3, :3], axis=0)
    if np.any(lengths == 0):
        raise ValueError(f"camera {obj.name!r} has a zero scale")
    matrix[:3, :3] /= lengths
    render = scene.render
    percent = render.resolution_percentage / 100.0
    return Camera(world_from_camera=matrix, orthographic=data.type == "ORTHO",
                  lens=float(data.lens), sensor_width=float(data.sensor_width),
                  sensor_height=float(data.sensor_height), sensor_fit=data.sensor_fit,
                  ortho_scale=float(data.ortho_scale), shift_x=float(data.shift_x),
                  shift_y=float(data.shift_y), clip_start=float(data.clip_start),
                  clip_end=float(data.clip_end),
                  resolution_x=max(1, int(render.resolution_x * percent)),
                  resolution_y=max(1, int(render.resolution_y * percent)),
                  pixel_aspect_x=float(render.pixel_aspect_x),
                  pixel_aspect_y=float(render.pixel_aspect_y))


def meshes_from_scene(scene, depsgraph, view_layer=None) -> list:
    """Every renderable mesh-like object instance of ``scene`` as a world-space Mesh.

    Reads the evaluated depsgraph's instances (so instanced and modified geometry is
    included); objects hidden for render are left out.
    """
    meshes = []
    for instance in depsgraph.object_instances:
        obj = instance.object
        if obj.type not in MESH_LIKE or obj.original.hide_render:
            continue
        if instance.is_instance and not instance.show_self:
            continue
        matrix = _matrix(instance.matrix_world)
        if obj.type == "MESH" and len(obj.data.polygons) == 0:
            continue  # no faces to render (a mesh of no vertices has no position attribute)
        if obj.type == "MESH":
            arrays = mesh_io.read_mesh(obj.data)
        else:
            temporary = obj.to_mesh()
            try:
                if len(temporary.polygons) == 0:
                    continue  # an empty text or curve (the finally clears the mesh)
                arrays = mesh_io.read_mesh(temporary)
            finally:
                obj.to_mesh_clear()
        if len(arrays[2]) < 2:
            continue
        world, corner_verts, face_offsets, corner_normals, vertex_normals = \
            Transform(matrix).mesh(*arrays)
        meshes.append(Mesh(world, corner_verts, face_offsets, vertex_normals=vertex_normals,
                           corner_normals=corner_normals, name=obj.name))
    return meshes
