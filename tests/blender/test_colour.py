"""The sheet's colour pipeline against Blender itself: a Cycles render written by Blender
through the scene's view transform equals our display of the same linear render (to 1/255)
for Standard, AgX and Filmic (and a look, exposure and gamma), both through Blender
(addon.blender.reading.colour) and through the core's OpenColorIO chain; EXR files we write come
back from Blender bit for bit."""

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from addon.blender.reading import colour as bcol  # noqa: E402
from addon.blender.batch import compare as bc  # noqa: E402
from addon.core import colour  # noqa: E402
from addon.core.imageio import exr_rgba, read_exr  # noqa: E402
from addon.core.colour import ViewSettings  # noqa: E402

from .test_compare import open_sample  # noqa: E402

OIIO = pytest.importorskip("OpenImageIO", reason="pip install openimageio (requirements/bpy-X.Y.txt pins it)")

VIEWS = [ViewSettings("Standard"), ViewSettings("AgX"), ViewSettings("Filmic"),
         ViewSettings("AgX", look="AgX - Punchy", exposure=0.7, gamma=1.3),
         ViewSettings("AgX", display_device="Display P3")]


def read_oiio(path):
    """(h, w, 3|4) of a file, read by OpenImageIO (not by Blender, not by our codecs)."""
    buf = OIIO.ImageBuf(str(path))
    return buf.get_pixels(OIIO.FLOAT if str(path).endswith(".exr") else OIIO.UINT8)


def render_to(scene, path, file_format):
    saved = bc.Saved()
    try:
        bc.set_output_format(saved, scene, file_format)
        bc.render_still(scene, path)
    finally:
        saved.restore()


@pytest.fixture(scope="module")
def renders(tmp_path_factory):
    """The lookdev sample rendered by Cycles once as a linear EXR, then as an 8-bit PNG
    through each of VIEWS (the same samples: Cycles on the CPU is deterministic)."""
    folder = tmp_path_factory.mktemp("views")
    scene = open_sample("lookdev", (64, 48))
    scene.render.engine = "CYCLES"
    scene.cycles.samples, scene.cycles.use_denoising = 4, False
    scene.cycles.device = "CPU"
    scene.render.dither_intensity = 0.0
    render_to(scene, folder / "linear.exr", "OPEN_EXR")
    pngs = []
    for k, view in enumerate(VIEWS):
        saved = bc.Saved()
        try:
            bcol.applied(saved, scene, view)
            render_to(scene, folder / f"view{k}.png", "PNG")
        finally:
            saved.restore()
        pngs.append(read_oiio(folder / f"view{k}.png")[..., :3].astype(int))
    linear, alpha = exr_rgba(read_exr(folder / "linear.exr"))
    # Blender's reader (what the reference is read with) and ours agree bit for bit.
    by_blender = bcol.read_image(folder / "linear.exr")
    assert np.array_equal(by_blender[..., :3], linear)
    assert alpha is None or np.array_equal(by_blender[..., 3], alpha)
    return linear, pngs


def test_our_display_is_what_blender_writes_for_each_view(renders):
    linear, pngs = renders
    scene = bpy.context.scene  # the factory scene: its own settings are AgX, not these
    assert linear.max() > 2.0  # highlights above 1: where the view transforms differ most
    before = bcol.scene_view(scene)
    shown = bcol.display({k: linear for k in range(len(VIEWS))}, scene, VIEWS[0])
    for k, view in enumerate(VIEWS):
        ours = bcol.display({"x": linear}, scene, view)["x"].astype(int)
        core = colour.to_display(linear, view, bcol.config_path()).astype(int)
        blender_vs_ours = np.abs(ours - pngs[k]).max()
        blender_vs_core = np.abs(core - pngs[k]).max()
        print(f"\n{view.label()}: |Blender - ours| {blender_vs_ours}, "
              f"|Blender - core OCIO| {blender_vs_core} (levels of 255)")
        assert blender_vs_ours <= 1 and blender_vs_core <= 1, view
    assert np.array_equal(shown[0].astype(int), bcol.display({"x": linear}, scene,
                                                             VIEWS[0])["x"].astype(int))
    # The views really differ, and the user's settings are back.
    assert np.abs(pngs[0] - pngs[1]).max() > 30 and np.abs(pngs[1] - pngs[2]).max() > 10
    assert bcol.scene_view(scene) == before


def test_view_override_is_checked_by_blender_and_changes_nothing():
    scene = bpy.context.scene
    scene.view_settings.view_transform = "AgX"
    scene.view_settings.look = "AgX - Punchy"
    scene.view_settings.exposure = 0.5
    before = bcol.scene_view(scene)
    assert bcol.view_settings(scene) == before
    filmic = bcol.view_settings(scene, "Filmic")
    assert (filmic.view_transform, filmic.look, filmic.exposure) == ("Filmic", "None", 0.5)
    with pytest.raises(ValueError, match="'Nope' is not one of this Blender's:.*AgX"):
        bcol.view_settings(scene, "Nope")
    assert bcol.scene_view(scene) == before
    assert bcol.config_path().is_file()


def test_exr_we_write_is_read_back_by_blender_bit_for_bit(tmp_path):
    rng = np.random.default_rng(7)
    rgb = (rng.random((9, 13, 3)) * 20 - 1).astype(np.float32)
    rgb[0, 0] = (1e-30, 65504.0 * 4, -0.0)
    alpha = rng.random((9, 13)).astype(np.float32)
    path = bcol.write_exr(tmp_path / "cell.exr", rgb, alpha)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cell.exr"]
    back = bcol.read_image(path)
    assert back.dtype == np.float32 and back.shape == (9, 13, 4)
    assert np.array_equal(back[..., :3], rgb) and np.array_equal(back[..., 3], alpha)
    # A second and a third reader agree: OpenImageIO and the core's own decoder.
    assert np.array_equal(read_oiio(path)[..., :3], rgb)
    ours, ours_alpha = exr_rgba(read_exr(path))
    assert np.array_equal(ours, rgb) and np.array_equal(ours_alpha, alpha)


def test_display_in_batches_equals_one_by_one(monkeypatch):
    """Images of different sizes, stacked into one save or into several: the same pixels."""
    rng = np.random.default_rng(3)
    images = {k: (rng.random(shape) * 8).astype(np.float32)
              for k, shape in enumerate([(5, 7, 3), (3, 11, 4), (6, 2, 3)])}
    scene, view = bpy.context.scene, ViewSettings("AgX")
    together = bcol.display(images, scene, view)
    monkeypatch.setattr(bcol, "ATLAS_PIXELS", 40)
    apart = bcol.display(images, scene, view)
    for k, image in images.items():
        alone = colour.to_display(image, view, bcol.config_path()).astype(int)
        assert together[k].shape == image.shape[:2] + (3,)
        assert np.array_equal(together[k], apart[k])
        assert np.abs(together[k].astype(int) - alone).max() <= 1
