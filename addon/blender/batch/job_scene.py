"""The scene parts of a command line job (render, compare, shade, bench): the objects, the
camera, the resolution and the view transform, checked against the open scene. Bad input
is a ValueError whose message is the line for the user (the command line exits 2)."""

from __future__ import annotations

import bpy

from ...core.transform import degenerate_reason
from ..reading import colour
from . import compare as bc


def skip_reason(obj, depsgraph) -> str:
    """Why ``obj`` has nothing a job can render, or "": its evaluated mesh (modifiers
    applied) has no vertices or no faces, or its transform is degenerate (the same
    wording as the software pass's)."""
    reason = degenerate_reason(obj.matrix_world)
    if reason:
        return reason
    mesh = obj.evaluated_get(depsgraph).data if obj.type == "MESH" else None
    if mesh is not None and len(mesh.vertices) == 0:
        return "its mesh has no vertices: nothing to render"
    if mesh is not None and len(mesh.polygons) == 0:
        return "its mesh has no faces: nothing to render"
    return ""


def scene_parts(scene, object_names=(), camera_name=None, resolution=None,
                keep_skipped=False) -> tuple:
    """(objects, camera, skipped): the named meshes (every renderable mesh when none are
    named) that have something to render, the named camera object (None: the scene's,
    which must exist), and [(name, why)] of the chosen objects left out (skip_reason).
    None left is a ValueError naming each and why. keep_skipped: the objects still hold
    the skipped ones (``shade``: the software pass reports each itself). ``resolution``
    (W, H) replaces the scene's, at 100 %."""
    chosen = bc.pick_objects(scene, list(object_names))
    camera = None
    if camera_name:
        camera = scene.objects.get(camera_name)
        if camera is None or camera.type != "CAMERA":
            cameras = sorted(o.name for o in scene.objects if o.type == "CAMERA")
            raise ValueError(f"no camera named {camera_name!r} (cameras: "
                             f"{', '.join(cameras) or 'none'})")
    elif scene.camera is None:
        raise ValueError("the scene has no camera: give --camera NAME")
    depsgraph = bpy.context.evaluated_depsgraph_get()
    reasons = [(obj, skip_reason(obj, depsgraph)) for obj in chosen]
    objects = [obj for obj, why in reasons if not why]
    skipped = [(obj.name, why) for obj, why in reasons if why]
    if objects and keep_skipped:
        objects = chosen
    if not objects:
        raise ValueError("nothing to render: " + "; ".join(f"{name}: {why}"
                                                           for name, why in skipped))
    if resolution:
        scene.render.resolution_x, scene.render.resolution_y = resolution
        scene.render.resolution_percentage = 100
    return objects, camera, skipped


def scene_corners(scene) -> int:
    """Face corners of every renderable mesh instance of the scene, evaluated (modifiers,
    instances): what a job holds besides its images (budget.BYTES_PER_CORNER each). Every
    mesh counts, chosen or not: the depsgraph and the shadow casters hold them all."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return sum(len(instance.object.data.loops) for instance in depsgraph.object_instances
               if instance.object.type == "MESH" and not instance.object.original.hide_render)


def resolution(scene) -> tuple:
    """(width, height) in pixels of the scene's renders (its percentage applied)."""
    percent = scene.render.resolution_percentage / 100
    return (max(1, int(scene.render.resolution_x * percent)),
            max(1, int(scene.render.resolution_y * percent)))


def check_view_transform(scene, name) -> None:
    """``name`` must be one of this Blender's view transforms for the scene's display."""
    if name:
        try:
            colour.view_settings(scene, name)
        except ValueError as exc:
            raise ValueError(f"--view-transform: {exc}") from None


def face_count(objects) -> int:
    """The faces of the objects' own meshes (before modifiers)."""
    return sum(len(o.data.polygons) for o in objects if o.type == "MESH")
