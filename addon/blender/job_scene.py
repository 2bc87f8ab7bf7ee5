"""The scene parts of a command line job (render, compare, shade, bench): the objects, the
camera, the resolution and the view transform, checked against the open scene. Bad input
is a ValueError whose message is the line for the user (the command line exits 2)."""

from __future__ import annotations

from . import colour
from . import compare as bc


def scene_parts(scene, object_names=(), camera_name=None, resolution=None) -> tuple:
    """(objects, camera): the named meshes (every renderable mesh when none are named) and
    the named camera object (None: the scene's, which must exist). ``resolution`` (W, H)
    replaces the scene's, at 100 %."""
    objects = bc.pick_objects(scene, list(object_names))
    camera = None
    if camera_name:
        camera = scene.objects.get(camera_name)
        if camera is None or camera.type != "CAMERA":
            cameras = sorted(o.name for o in scene.objects if o.type == "CAMERA")
            raise ValueError(f"no camera named {camera_name!r} (cameras: "
                             f"{', '.join(cameras) or 'none'})")
    elif scene.camera is None:
        raise ValueError("the scene has no camera: give --camera NAME")
    if resolution:
        scene.render.resolution_x, scene.render.resolution_y = resolution
        scene.render.resolution_percentage = 100
    return objects, camera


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
