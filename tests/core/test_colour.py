"""The core's colour pipeline without Blender: Blender's config.ocio through the PyPI
OpenColorIO wheel, the hand-written sRGB curve it replaces, and a clear message when
OpenColorIO is missing. (Equality with what Blender itself writes: tests/blender/test_colour.py.)"""

import numpy as np
import pytest

from addon.core import colour
from addon.core.metrics import error_metrics
from addon.core.sheet import SHEET_HEAD, SHEET_PAD, compose_sheet
from addon.core.colour import ViewSettings

CONFIG = colour.blender_config()
needs_ocio = pytest.mark.skipif(
    colour.ocio() is None or CONFIG is None,
    reason="needs OpenColorIO (pip install opencolorio, pinned in requirements/bpy-X.Y.txt) and Blender's "
           "config.ocio (the bpy wheel)")


def ramp(n=256, top=6.0):
    """(3, n, 3) linear: a grey log ramp from 2^-12 to 2^top (0 first), a warm and a cool one."""
    g = np.concatenate([[0.0], 2.0 ** np.linspace(-12, top, n - 1)])
    return np.stack([np.stack([g, g, g], -1), np.stack([g, 0.3 * g, 0.05 * g], -1),
                     np.stack([0.05 * g, 0.5 * g, g], -1)]).astype(np.float32)


def test_hand_written_standard_is_the_srgb_curve():
    out = colour.to_display(np.array([[[0.0, 0.0031308, 1.0], [0.5, 2.0, -1.0]]]))
    assert out.dtype == np.uint8
    assert out[0, 0].tolist() == [0, 10, 255]          # 0.0031308 * 12.92 * 255 = 10.3
    assert out[0, 1].tolist() == [188, 255, 0]          # 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354
    assert colour.to_display(np.full((1, 1, 3), 0.5), "Raw")[0, 0, 0] == 128
    # Exposure scales in linear before the curve; gamma is an exponent 1/gamma after it.
    x = ramp()
    assert np.array_equal(colour.to_display(x, ViewSettings(exposure=1.0)),
                          colour.to_display(2 * x))
    half = colour.to_display(np.full((1, 1, 3), 0.2140), ViewSettings(gamma=2.0))  # sRGB 0.5
    assert half[0, 0, 0] == round(255 * 0.5 ** 0.5)


def test_without_opencolorio_only_what_the_curve_can_do(monkeypatch):
    monkeypatch.setattr(colour, "ocio", lambda: None)
    x = ramp()
    assert np.array_equal(colour.to_display(x, ViewSettings(), CONFIG), colour.to_display(x))
    for view in (ViewSettings("AgX"), ViewSettings("Filmic"),
                 ViewSettings(look="Medium High Contrast"),
                 ViewSettings(display_device="Display P3")):
        with pytest.raises(colour.ColourError, match=r"pip install opencolorio"):
            colour.to_display(x, view, CONFIG)
    with pytest.raises(colour.ColourError, match="OpenColorIO"):
        colour.display_processor(ViewSettings("AgX"), "config.ocio")


@needs_ocio
def test_blenders_standard_is_the_hand_written_curve():
    x = ramp(1024)
    for view in (ViewSettings(), ViewSettings(exposure=-1.5), ViewSettings(gamma=2.2),
                 ViewSettings("Raw")):
        ocio = colour.to_display(x, view, CONFIG)
        assert np.abs(ocio.astype(int) - colour.to_display(x, view).astype(int)).max() <= 1, view


@needs_ocio
def test_agx_and_filmic_are_not_standard():
    x = ramp()
    standard = colour.to_display(x, ViewSettings(), CONFIG).astype(int)
    for name in ("AgX", "Filmic"):
        shown = colour.to_display(x, ViewSettings(name), CONFIG).astype(int)
        grey = shown[0, :, 0]
        assert (np.diff(grey) >= 0).all(), name          # monotonic on the grey ramp
        assert grey[-1] > 240 and grey[(x[0, :, 0] > 1.0).argmax()] < 250, name  # rolls off
        assert np.abs(shown - standard).max() > 20, name
    # A look changes AgX; exposure is a scale in linear, as in Blender.
    agx = colour.to_display(x, ViewSettings("AgX"), CONFIG)
    punchy = colour.to_display(x, ViewSettings("AgX", look="AgX - Punchy"), CONFIG)
    assert np.abs(agx.astype(int) - punchy.astype(int)).max() > 5
    brighter = colour.to_display(x[:, :-40], ViewSettings("AgX", exposure=2.0), CONFIG)
    assert np.abs(brighter.astype(int)
                  - colour.to_display(4 * x[:, :-40], ViewSettings("AgX"), CONFIG)).max() <= 1


@needs_ocio
def test_unknown_view_names_the_ones_there_are():
    with pytest.raises(colour.ColourError, match="AgX"):
        colour.to_display(ramp(), ViewSettings("Nope"), CONFIG)
    with pytest.raises(colour.ColourError, match="no look"):
        colour.to_display(ramp(), ViewSettings("AgX", look="Nope"), CONFIG)


def test_view_label_says_what_is_not_default():
    assert ViewSettings().label() == "Standard, sRGB display"
    assert ViewSettings("AgX", "AgX - Punchy", 1.0, 2.2).label() == \
        "AgX, look AgX - Punchy, exposure +1, gamma 2.2, sRGB display"


def test_sheet_shows_the_images_it_is_given():
    ref = np.full((6, 8, 3), 0.2, np.float32)
    cells = {("lambert", "phong"): {"model": "lambert", "frequency": "phong", "image": ref,
                                    "seconds": 0.01, **error_metrics(ref, ref)}}
    tile = np.full((6, 8, 3), 77, np.uint8)
    sheet = compose_sheet(cells, ref, models=["lambert"], frequencies=["phong"], title="T",
                          reference_label="R", displayed={("lambert", "phong"): tile})
    head, pad = SHEET_HEAD, SHEET_PAD
    assert np.array_equal(sheet[head:head + 6, pad:pad + 8], tile)
    assert np.array_equal(sheet[head:head + 6, 2 * pad + 8:2 * pad + 16],
                          colour.to_display(ref))  # the reference, made here


@needs_ocio
def test_agx_without_blender_in_the_process():
    """The core shows AgX with the OpenColorIO wheel and Blender's config file alone: bpy
    cannot be imported in that process."""
    import subprocess
    import sys

    code = ("import sys; sys.modules['bpy'] = None\n"
            "import numpy as np\n"
            "from addon.core import colour\n"
            f"x = colour.to_display(np.full((1, 1, 3), 2.0, np.float32), "
            f"colour.ViewSettings('AgX'), {str(CONFIG)!r})\n"
            "print(int(x[0, 0, 0]))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120, cwd=colour.__file__.rsplit("/addon/", 1)[0])
    assert result.returncode == 0, result.stderr
    expected = colour.to_display(np.full((1, 1, 3), 2.0, np.float32), ViewSettings("AgX"),
                                 CONFIG)[0, 0, 0]
    assert int(result.stdout) == expected != colour.to_display(np.full((1, 1, 3), 2.0))[0, 0, 0]
