"""Colour management and image files through Blender itself (its OpenColorIO config, its
image writers and readers): nothing here is a hand-written transform or codec.

    config_path()                          Blender's config.ocio (or $OCIO, as Blender reads)
    view_settings(scene, view_transform)   the scene's colour management as core ViewSettings,
                                           with a view transform override checked by Blender
    applied(saved, scene, view)            put those settings on the scene for a while
    display(images, scene, view)           {key: (h, w, 3) linear} -> {key: (h, w, 3) uint8},
                                           as Blender's render result shows them
    write_exr(path, rgb, alpha, scene)     a linear 32-bit float OpenEXR, written by Blender
    read_image(path)                       (h, w, 4) float32 of any file Blender reads

How: a float Image holding the linear pixels (colour space: scene linear), saved with
``Image.save_render(path, scene=scene)``, is written through the scene's view transform,
look, exposure, gamma, display device (and curves, white balance where Blender has them)
when the format is 8-bit, and kept linear when it is a float OpenEXR
(docs/blender-notes.md). ``display`` stacks every image into one Image so that one save
serves a whole sheet. Every setting changed is put back afterwards.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import bpy
import numpy as np

from ...core import colour
from ...core.console import stdout_to_stderr
from ...core.imageio import staged
from .saved import Saved


def config_path() -> Path:
    """The OpenColorIO config this Blender uses: ``$OCIO`` when set, else its own."""
    if os.environ.get("OCIO"):
        return Path(os.environ["OCIO"])
    return Path(bpy.utils.resource_path("LOCAL")).joinpath(*colour.CONFIG_IN_RESOURCES)


def scene_view(scene) -> colour.ViewSettings:
    """The scene's Color Management settings as they are now."""
    vs, ds = scene.view_settings, scene.display_settings
    return colour.ViewSettings(view_transform=vs.view_transform, look=vs.look,
                               exposure=float(vs.exposure), gamma=float(vs.gamma),
                               display_device=ds.display_device)


def view_extras(scene) -> dict:
    """The scene's colour settings beyond ViewSettings that Blender applies too (and the
    core's OCIO chain does not): RGB curves, and white balance where Blender has it."""
    vs = scene.view_settings
    return {"curve_mapping": bool(vs.use_curve_mapping),
            "white_balance": bool(vs.use_white_balance) if hasattr(vs, "use_white_balance")
            else None}


def _set_enum(saved, owner, name, value, what):
    try:
        saved.set(owner, name, value)
    except TypeError as exc:
        choices = str(exc).rpartition(" not found in ")[2]
        raise ValueError(f"{what} {value!r} is not one of this Blender's: {choices}") from None


def applied(saved: Saved, scene, view: colour.ViewSettings) -> colour.ViewSettings:
    """Put ``view`` on the scene through ``saved`` (restore() puts the user's back).
    Blender resets the look when the view transform changes, so the look is recorded
    first and set last; a look the view does not have becomes "None", as in Blender's
    panel. Returns what Blender took. ValueError for a name Blender does not know."""
    vs, ds = scene.view_settings, scene.display_settings
    saved.set(vs, "look", vs.look)
    saved.set(vs, "view_transform", vs.view_transform)
    _set_enum(saved, ds, "display_device", view.display_device, "display device")
    _set_enum(saved, vs, "view_transform", view.view_transform, "view transform")
    try:
        saved.set(vs, "look", view.look)
    except TypeError:
        saved.set(vs, "look", colour.NO_LOOK)
    saved.set(vs, "exposure", float(view.exposure))
    saved.set(vs, "gamma", float(view.gamma))
    return scene_view(scene)


def view_settings(scene, view_transform: str | None = None) -> colour.ViewSettings:
    """The scene's colour management, or with ``view_transform`` instead of its own (the
    scene's look is kept if that view has it). The file is not changed. ValueError when
    this Blender has no such view transform for the scene's display (the message lists
    the ones it has)."""
    view = scene_view(scene)
    if view_transform is None or view_transform == view.view_transform:
        return view
    saved = Saved()
    try:
        return applied(saved, scene, replace(view, view_transform=view_transform))
    finally:
        saved.restore()


def set_output_format(saved: Saved, scene, file_format: str) -> None:
    """Still image output: 'OPEN_EXR' (32-bit float, uncompressed, RGBA: linear values)
    or 'PNG' (8-bit RGBA through the view transform). Blender 5 picks the kind first."""
    settings = scene.render.image_settings
    if hasattr(settings, "media_type"):
        saved.set(settings, "media_type", "IMAGE")
    saved.set(settings, "file_format", file_format)
    saved.set(settings, "color_mode", "RGBA")
    if hasattr(settings, "color_management"):  # the scene's, not an override
        saved.set(settings, "color_management", "FOLLOW_SCENE")
    if file_format == "OPEN_EXR":
        saved.set(settings, "color_depth", "32")
        saved.set(settings, "exr_codec", "NONE")
    else:
        saved.set(settings, "color_depth", "8")


def _float_image(rgb, alpha=None):
    """A new float Image holding (h, w, 3) linear ``rgb`` (row 0 at the top) and alpha."""
    rgb = np.asarray(rgb, np.float32)[..., :3]
    h, w = rgb.shape[:2]
    a = np.ones((h, w), np.float32) if alpha is None else np.asarray(alpha, np.float32)
    rgba = np.concatenate([rgb, a[..., None]], -1)[::-1]  # Blender's row 0 is the bottom
    image = bpy.data.images.new("sm_linear", w, h, alpha=True, float_buffer=True)
    try:
        image.pixels.foreach_set(np.ascontiguousarray(rgba).ravel())
    except BaseException:
        bpy.data.images.remove(image)
        raise
    return image


def _save(image, path, scene, file_format, view=None):
    saved = Saved()
    try:
        if view is not None:
            applied(saved, scene, view)
            saved.set(scene.render, "dither_intensity", 0.0)
        if file_format == "BMP":  # 8-bit RGB, uncompressed: a file read back at once
            settings = scene.render.image_settings
            if hasattr(settings, "media_type"):
                saved.set(settings, "media_type", "IMAGE")
            saved.set(settings, "file_format", "BMP")
            saved.set(settings, "color_mode", "RGB")
            if hasattr(settings, "color_management"):
                saved.set(settings, "color_management", "FOLLOW_SCENE")
        else:
            set_output_format(saved, scene, file_format)
        with stdout_to_stderr():
            image.save_render(str(path), scene=scene)
    finally:
        saved.restore()


def read_image(path) -> np.ndarray:
    """(h, w, 4) float32 of an image file, read by Blender, row 0 at the top: linear values
    for a float file (EXR), the stored 8-bit values / 255 for a PNG or BMP."""
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        w, h = image.size
        channels = image.channels
        buf = np.empty(w * h * channels, np.float32)
        image.pixels.foreach_get(buf)
    finally:
        bpy.data.images.remove(image)
    pixels = buf.reshape(h, w, channels)[::-1]
    if channels < 4:
        pixels = np.concatenate([pixels, np.ones((h, w, 4 - channels), np.float32)], -1)
    return np.ascontiguousarray(pixels)


#: Pixels per stacked Image in ``display`` (64 MB of float RGBA): a whole sheet at 320 x 240
#: is one save; 1080p cells go a few at a time.
ATLAS_PIXELS = 4 * 1024 * 1024


def display(images: dict, scene, view: colour.ViewSettings | None = None) -> dict:
    """{key: (h, w, 3|4) linear} -> {key: (h, w, 3) uint8}: each image as Blender shows
    it through ``view`` (default: the scene's own settings), undithered. They are stacked
    into float Images of up to ATLAS_PIXELS, each saved once as an 8-bit image (BMP) by
    Blender through the view and read back by Blender."""
    view = scene_view(scene) if view is None else view
    out, batch, pixels = {}, {}, 0
    for key, image in images.items():
        image = np.asarray(image, np.float32)
        if batch and pixels + image.shape[0] * image.shape[1] > ATLAS_PIXELS:
            out.update(_display_stacked(batch, scene, view))
            batch, pixels = {}, 0
        batch[key] = image
        pixels += image.shape[0] * image.shape[1]
    if batch:
        out.update(_display_stacked(batch, scene, view))
    return out


def _display_stacked(images: dict, scene, view) -> dict:
    keys = list(images)
    arrays = [images[k][..., :3] for k in keys]
    width = max(a.shape[1] for a in arrays)
    rows = np.cumsum([0] + [a.shape[0] for a in arrays])
    atlas = np.zeros((int(rows[-1]), width, 3), np.float32)
    for a, top in zip(arrays, rows):
        atlas[top:top + a.shape[0], :a.shape[1]] = np.nan_to_num(a, nan=0.0)
    image = _float_image(atlas)
    try:
        with tempfile.TemporaryDirectory(prefix="sm_display_") as folder:
            path = Path(folder) / "display.bmp"  # 2.4x faster to save than a PNG
            _save(image, path, scene, "BMP", view)
            shown = read_image(path)
    finally:
        bpy.data.images.remove(image)
    shown = np.round(shown[..., :3] * 255.0).astype(np.uint8)
    return {k: shown[top:top + a.shape[0], :a.shape[1]].copy()
            for k, a, top in zip(keys, arrays, rows)}


def write_exr(path, rgb, alpha=None, scene=None) -> Path:
    """Write (h, w, 3) linear ``rgb`` (and (h, w) ``alpha``, default 1) as a 32-bit float
    RGBA OpenEXR through Blender, atomically. The values are stored as given."""
    scene = scene or bpy.context.scene
    image = _float_image(rgb, alpha)
    try:
        with staged(path) as inner:
            _save(image, inner, scene, "OPEN_EXR")
    finally:
        bpy.data.images.remove(image)
    return Path(path)


@contextmanager
def view_applied(scene, view: colour.ViewSettings):
    """``view`` on the scene for the block (a render with write_still uses it)."""
    saved = Saved()
    try:
        applied(saved, scene, view)
        yield
    finally:
        saved.restore()
