"""core.imageio: PNG and EXR files, written atomically."""

import zlib

import numpy as np
import pytest

from addon.core.imageio import atomic_write, exr_rgba, read_exr, read_png, write_exr, write_png


def test_png_round_trip_and_structure(tmp_path):
    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 256, (7, 11, 3), dtype=np.uint8)
    path = write_png(tmp_path / "a.png", rgb)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    assert int.from_bytes(data[16:20], "big") == 11 and int.from_bytes(data[20:24], "big") == 7
    crc = int.from_bytes(data[29:33], "big")
    assert crc == zlib.crc32(data[12:29]) & 0xFFFFFFFF
    assert np.array_equal(read_png(path), rgb)
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]  # no temporary left


def test_png_readers_agree_on_filtered_files(tmp_path):
    """read_png (OpenImageIO) and decode_png (numpy + zlib) on PNGs whose rows use the
    Sub, Up, Average and Paeth filters (written by OpenImageIO's libpng), RGB and RGBA."""
    oiio = pytest.importorskip("OpenImageIO", reason="pip install openimageio (requirements/bpy-X.Y.txt pins it)")
    from addon.core import imageio

    rng = np.random.default_rng(4)
    y, x = np.mgrid[0:40, 0:50]
    for channels in (3, 4):
        ramp = np.stack([x * 5, y * 6, (x + y) * 2, 255 - x * 3][:channels], -1)
        image = np.clip(ramp + rng.integers(0, 4, ramp.shape), 0, 255).astype(np.uint8)
        path = tmp_path / f"f{channels}.png"
        spec = oiio.ImageSpec(50, 40, channels, oiio.UINT8)
        spec.attribute("oiio:UnassociatedAlpha", 1)
        out = oiio.ImageOutput.create(str(path))
        assert out.open(str(path), spec) and out.write_image(image) and out.close()
        data = path.read_bytes()
        idat, pos = b"", 8
        while pos < len(data):
            length = int.from_bytes(data[pos:pos + 4], "big")
            if data[pos + 4:pos + 8] == b"IDAT":
                idat += data[pos + 8:pos + 8 + length]
            pos += 12 + length
        filters = set(np.frombuffer(zlib.decompress(idat), np.uint8)[::1 + 50 * channels])
        assert len(filters - {0}) >= 2, filters  # the filtered paths are exercised
        assert np.array_equal(imageio.decode_png(path), image)
        assert np.array_equal(read_png(path), image)


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    with pytest.raises(OSError):
        write_png(tmp_path / "missing" / "a.png", np.zeros((2, 2, 3), np.uint8))
    target = tmp_path / "keep.png"
    target.write_bytes(b"old")

    with pytest.raises(TypeError):
        atomic_write(target, None)  # writing fails after the temporary exists
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.png"]


def test_exr_round_trip_keeps_linear_floats(tmp_path):
    rng = np.random.default_rng(2)
    image = (rng.random((5, 9, 4)) * 10 - 1).astype(np.float32)
    image[0, 0, 0] = 1e-30
    write_exr(tmp_path / "a.exr", image)
    channels = read_exr(tmp_path / "a.exr")
    assert sorted(channels) == ["A", "B", "G", "R"]
    rgb, alpha = exr_rgba(channels)
    assert np.array_equal(rgb, image[..., :3]) and np.array_equal(alpha, image[..., 3])
