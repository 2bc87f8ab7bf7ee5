"""Linear images shown through a colour pipeline: Blender's view transform, look, exposure,
gamma and display device, from Blender's own OpenColorIO config (no bpy here).

    ViewSettings                      what Blender's Color Management panel holds
    to_display(image, view, config)   (h, w, 3) linear -> (h, w, 3) uint8, as Blender shows it
    display_processor(view, config)   the OpenColorIO processor that does it (cached)
    blender_config()                  Blender's config.ocio next to an installed bpy wheel
    srgb_encode(linear)               the hand-written sRGB curve (Standard without OCIO)

The chain is Blender's own (``create_ocio_display_processor`` in Blender's source): exposure
as a scale by 2^exposure in scene linear, then the look (a LookTransform into the look's
process space), then the display and view (a DisplayViewTransform with the looks bypassed
when a look was applied), then gamma as an exponent 1/gamma on the display values; 8 bits
by round-half-up and clamping, as Blender's ``unit_float_to_uchar_clamp``. Tested equal to
what Blender writes (``tests/blender/test_colour.py``): 0 levels apart on bpy 5.0.1, at most
1 level on 4.2.23 (whose OpenColorIO is 2.3; the bindings here are 2.4). Not rebuilt here:
the RGB curves (``use_curve_mapping``) and Blender 5's white balance; Blender's own path
(``addon/blender/reading/colour.py``) has them, since Blender applies them itself.

OpenColorIO's Python bindings (``PyOpenColorIO``) come from the PyPI wheel ``opencolorio``
(each ``requirements/bpy-X.Y.txt`` pins the one that Blender ships) or from Blender's own
site-packages. Without them only what the
hand-written curve can do is shown (sRGB display, Standard or Raw view, no look); anything
else raises ``ColourError`` saying what to install. Inside Blender the add-on does not need
this module for its images: ``addon/blender/reading/colour.py`` lets Blender itself apply the
scene's settings, and this module is what the core offers without Blender.
"""

from __future__ import annotations

import functools
import importlib.util
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

#: Where Blender keeps its OpenColorIO config, under ``bpy.utils.resource_path("LOCAL")``
#: (``site-packages/bpy/<major.minor>`` in the bpy wheel).
CONFIG_IN_RESOURCES = ("datafiles", "colormanagement", "config.ocio")

#: Blender's name for "no look".
NO_LOOK = "None"

INSTALL_HINT = ("install OpenColorIO's Python bindings (pip install opencolorio; "
                "requirements/bpy-X.Y.txt pins the one each Blender ships) or run inside "
                "Blender, which applies its own colour management")


class ColourError(ValueError):
    """A view that cannot be shown here (one line for the user)."""


@dataclass(frozen=True)
class ViewSettings:
    """Blender's scene colour management (``scene.view_settings`` and
    ``scene.display_settings``); the defaults are the plain sRGB curve."""

    view_transform: str = "Standard"
    look: str = NO_LOOK
    exposure: float = 0.0
    gamma: float = 1.0
    display_device: str = "sRGB"

    def as_dict(self) -> dict:
        return asdict(self)

    def label(self) -> str:
        """One line for the sheet, e.g. ``AgX, look Punchy, exposure +1, gamma 2.2, sRGB``."""
        parts = [self.view_transform]
        if self.look != NO_LOOK:
            parts.append(f"look {self.look}")
        if self.exposure:
            parts.append(f"exposure {self.exposure:+g}")
        if self.gamma != 1.0:
            parts.append(f"gamma {self.gamma:g}")
        parts.append(f"{self.display_device} display")
        return ", ".join(parts)

    @property
    def hand_written(self) -> bool:
        """True when the hand-written curve shows exactly this (sRGB, Standard|Raw, no look)."""
        return (self.display_device == "sRGB" and self.view_transform in ("Standard", "Raw")
                and self.look == NO_LOOK)


STANDARD = ViewSettings()


@functools.lru_cache(maxsize=None)
def ocio():
    """The PyOpenColorIO module, or None when it is not importable."""
    try:
        import PyOpenColorIO
    except ImportError:
        return None
    return PyOpenColorIO


def blender_config():
    """Path of Blender's config.ocio: ``$OCIO`` if set (Blender reads it too), else the one in
    the installed bpy wheel, found without importing bpy; None when there is neither."""
    if os.environ.get("OCIO"):
        return Path(os.environ["OCIO"])
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.origin:
        return None
    for version in sorted(Path(spec.origin).parent.glob("[0-9]*.[0-9]*")):
        path = version.joinpath(*CONFIG_IN_RESOURCES)
        if path.is_file():
            return path
    return None


@functools.lru_cache(maxsize=32)
def display_processor(view: ViewSettings, config):
    """The OpenColorIO CPU processor of Blender's display chain (see the module docstring)
    for ``view`` in the config file ``config``. ColourError when OCIO is missing or the
    config has no such display, view or look."""
    O = ocio()
    if O is None:
        raise ColourError(f"the {view.view_transform!r} view transform needs OpenColorIO: "
                          f"{INSTALL_HINT}")
    try:
        cfg = O.Config.CreateFromFile(str(config))
        group = O.GroupTransform()
        source = "scene_linear"
        if view.exposure:
            s = 2.0 ** view.exposure
            group.appendTransform(O.MatrixTransform([s, 0, 0, 0, 0, s, 0, 0, 0, 0, s, 0,
                                                     0, 0, 0, 1]))
        use_look = view.look not in ("", NO_LOOK)
        if use_look:
            look = cfg.getLook(view.look)
            if look is None:
                raise ColourError(f"no look {view.look!r} in {config}")
            # The bindings lack LookTransform.GetLooksResultColorSpace: for one look it is
            # that look's process space.
            space = look.getProcessSpace()
            if space:
                group.appendTransform(O.LookTransform(src=source, dst=space, looks=view.look))
                source = space
            else:
                use_look = False
        if view.view_transform not in cfg.getViews(view.display_device):
            raise ColourError(f"no view transform {view.view_transform!r} for display "
                              f"{view.display_device!r} in {config} (there are: "
                              f"{', '.join(cfg.getViews(view.display_device)) or 'none'})")
        group.appendTransform(O.DisplayViewTransform(src=source, display=view.display_device,
                                                     view=view.view_transform,
                                                     looksBypass=use_look))
        if view.gamma != 1.0:
            e = 1.0 / max(view.gamma, np.finfo(np.float32).eps)
            group.appendTransform(O.ExponentTransform([e, e, e, 1.0]))
        return cfg.getProcessor(group).getDefaultCPUProcessor()
    except O.Exception as exc:
        raise ColourError(f"OpenColorIO: {exc}") from None


def srgb_encode(linear) -> np.ndarray:
    """The sRGB transfer function (Blender's "Standard" view on an sRGB display) on [0, 1]."""
    x = np.clip(np.nan_to_num(np.asarray(linear, np.float64), nan=0.0), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def quantize(display) -> np.ndarray:
    """Display values -> uint8 as Blender does: clamp to [0, 1], x * 255 rounded half up."""
    x = np.clip(np.nan_to_num(np.asarray(display, np.float64), nan=0.0), 0.0, 1.0)
    return np.floor(x * 255.0 + 0.5).astype(np.uint8)


def to_display(image, view=STANDARD, config=None) -> np.ndarray:
    """(h, w, 3|4) linear scene-referred float -> (h, w, 3) uint8 display values.

    ``view``: a ViewSettings (or a view transform name). With OpenColorIO and ``config``
    (Blender's config.ocio, e.g. ``blender_config()``) it is Blender's chain; without them
    the hand-written sRGB curve serves the views it equals (sRGB display, Standard or Raw,
    no look, any exposure and gamma) and any other view raises ColourError."""
    if isinstance(view, str):
        view = ViewSettings(view_transform=view)
    x = np.nan_to_num(np.asarray(image, np.float32)[..., :3], nan=0.0)
    if config is not None and ocio() is not None:
        out = np.ascontiguousarray(x, np.float32).copy()
        display_processor(view, str(config)).applyRGB(out)
        return quantize(out)
    if not view.hand_written:
        raise ColourError(f"the view {view.label()!r} needs OpenColorIO and Blender's config: "
                          f"{INSTALL_HINT}")
    x = x.astype(np.float64) * (2.0 ** view.exposure)
    x = srgb_encode(x) if view.view_transform == "Standard" else np.clip(x, 0.0, 1.0)
    if view.gamma != 1.0:
        x = np.power(x, 1.0 / max(view.gamma, np.finfo(np.float32).eps))
    return quantize(x)
