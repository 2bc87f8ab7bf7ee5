"""Image files, written and read without Blender (numpy, zlib, struct): the core's own
codecs, for when neither Blender nor OpenImageIO is there to do it.

    atomic_write / write_text / staged     every file goes to a temporary name and is renamed
    png_bytes / write_png / read_png       8-bit RGB(A) PNG (read_png: OpenImageIO when there)
    write_exr / read_exr / exr_rgba        uncompressed scanline OpenEXR, 32-bit float, linear

Inside Blender the add-on writes its images through Blender (``addon/blender/reading/colour.py``:
a float Image saved with ``save_render``, i.e. OpenImageIO / OpenEXR inside Blender) and
reads them back the same way. What these codecs are still for is written in
docs/comparing.md ("Colour and image files"): the core's pure path (no bpy), and an
independent decoder in the tests of what Blender writes.
Images are row 0 at the top.
"""

from __future__ import annotations

import os
import shutil
import struct
import tempfile
import zlib
from contextlib import contextmanager
from pathlib import Path

import numpy as np

# --------------------------------------------------------------------------- files

#: A file name's limit on every filesystem here (NAME_MAX, bytes), and what mkstemp and
#: mkdtemp add to a prefix: 8 random characters and the ".tmp" suffix.
NAME_MAX = 255
_RANDOM_AND_SUFFIX = 8 + len(".tmp")


def temporary_prefix(name: str) -> str:
    """The prefix of a temporary name for ``name`` (".NAME."), shortened so the whole
    temporary name fits NAME_MAX even when ``name`` itself is 255 bytes long (cut on a
    character boundary). Every temporary name is made from it and found by it."""
    room = NAME_MAX - _RANDOM_AND_SUFFIX - 2  # the two dots
    shortened = name.encode("utf-8", "surrogateescape")[:room].decode("utf-8", "ignore")
    return f".{shortened}."


def atomic_write(path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder + os.replace.
    Raises OSError (unwritable folder, ...) with nothing left behind."""
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    handle, temporary = tempfile.mkstemp(prefix=temporary_prefix(path.name), suffix=".tmp",
                                         dir=folder)
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, 0o666 & ~_umask())  # mkstemp makes 0600; give what open() would
        os.replace(temporary, path)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_text(path, text: str) -> Path:
    return atomic_write(path, text.encode("utf-8"))


@contextmanager
def staged(path):
    """For tools that write a file themselves (Blender's renderer, save_as_mainfile):
    yields a path of the same name inside a fresh temporary folder next to ``path``; when
    the block succeeds the file is renamed onto ``path`` (os.replace), and the temporary
    folder is removed whatever happens."""
    path = Path(path)
    folder = tempfile.mkdtemp(prefix=temporary_prefix(path.name), suffix=".tmp",
                              dir=path.parent if str(path.parent) else ".")
    try:
        inner = Path(folder) / path.name
        yield inner
        if not inner.exists():
            raise OSError(f"{path}: nothing was written")
        os.replace(inner, path)
    finally:
        shutil.rmtree(folder, ignore_errors=True)

def png_bytes(rgb) -> bytes:
    """A PNG file (8-bit RGB or RGBA, no interlace) of an (h, w, 3|4) uint8 array."""
    rgb = np.ascontiguousarray(rgb, np.uint8)
    if rgb.ndim != 3 or rgb.shape[2] not in (3, 4):
        raise ValueError(f"png_bytes needs (h, w, 3|4) uint8; got {rgb.shape}")
    h, w, c = rgb.shape
    raw = np.empty((h, 1 + w * c), np.uint8)
    raw[:, 0] = 0  # filter type None on every row
    raw[:, 1:] = rgb.reshape(h, w * c)

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))

    header = struct.pack(">IIBBBBB", w, h, 8, 2 if c == 3 else 6, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
            + chunk(b"IDAT", zlib.compress(raw.tobytes(), 6)) + chunk(b"IEND", b""))


def write_png(path, rgb) -> Path:
    """Write an (h, w, 3|4) uint8 image (see to_display) as a PNG, atomically."""
    return atomic_write(path, png_bytes(rgb))


def openimageio():
    """The OpenImageIO module (the PyPI wheel, pinned in requirements/bpy-X.Y.txt), or None."""
    try:
        import OpenImageIO
    except ImportError:
        return None
    return OpenImageIO


def read_png(path) -> np.ndarray:
    """(h, w, c) uint8 of an 8-bit PNG, the stored values (alpha not premultiplied): read by
    OpenImageIO when it is importable, else by decode_png here (a filtered 1300 x 1500
    screenshot: 0.1 s against 0.9 s here; the byte-by-byte decoder it replaced took 27 s)."""
    oiio = openimageio()
    if oiio is None:
        return decode_png(path)
    hints = oiio.ImageSpec()
    hints.attribute("oiio:UnassociatedAlpha", 1)
    buf = oiio.ImageBuf(str(path), 0, 0, hints)
    if buf.has_error or buf.spec().format != oiio.UINT8 or buf.file_format_name != "png":
        raise ValueError(f"{path} is not an 8-bit PNG file"
                         + (f": {buf.geterror()}" if buf.has_error else ""))
    return np.ascontiguousarray(buf.get_pixels(oiio.UINT8))


def decode_png(path) -> np.ndarray:
    """(h, w, c) uint8 of a PNG written by write_png (8-bit, filter 0 rows only) or any
    8-bit RGB/RGBA PNG with the standard filters, in numpy and zlib alone."""
    data = Path(path).read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path} is not a PNG file")
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        length, kind = struct.unpack_from(">I4s", data, pos)
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            w, h, depth, color = struct.unpack_from(">IIBB", body)
            c = {2: 3, 6: 4, 0: 1, 4: 2}[color]
            if depth != 8:
                raise ValueError("only 8-bit PNG files are read here")
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(h, 1 + w * c)
    filters = raw[:, 0].astype(np.int32)
    lines = raw[:, 1:].reshape(h, w, c).astype(np.int32)
    if not filters.any():
        return lines.astype(np.uint8)
    # Sub, Average and Paeth predict a byte from the decoded bytes left, above and above-left
    # of it, so the rows are decoded along anti-diagonals (pixels r + x = k), each a vector
    # step: h + w steps instead of h w. ``out`` has a zero row and column in front.
    out = np.zeros((h + 1, w + 1, c), np.int32)
    for k in range(h + w - 1):
        rows = np.arange(max(0, k - w + 1), min(h - 1, k) + 1)
        cols = k - rows
        a, b, d = out[rows + 1, cols], out[rows, cols + 1], out[rows, cols]
        f = filters[rows][:, None]
        p = a + b - d
        pa, pb, pc = np.abs(p - a), np.abs(p - b), np.abs(p - d)
        paeth = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, d))
        predicted = np.select([f == 0, f == 1, f == 2, f == 3],
                              [np.zeros_like(a), a, b, (a + b) // 2], paeth)
        out[rows + 1, cols + 1] = (lines[rows, cols] + predicted) & 255
    return out[1:, 1:].astype(np.uint8)


# --------------------------------------------------------------------------- OpenEXR

def write_exr(path, image) -> Path:
    """An uncompressed scanline OpenEXR file of 32-bit float channels, linear values:
    (h, w, 3) gives R, G, B; (h, w, 4) adds A. Row 0 is the top of the image. Atomic."""
    image = np.asarray(image, np.float32)
    if image.ndim != 3 or image.shape[2] not in (3, 4):
        raise ValueError(f"write_exr needs (h, w, 3|4); got {image.shape}")
    h, w, c = image.shape
    names = "RGBA"[:c]
    order = sorted(range(c), key=lambda i: names[i])  # EXR stores channels by name: A B G R

    def attribute(name, kind, value: bytes) -> bytes:
        return name.encode() + b"\0" + kind.encode() + b"\0" + struct.pack("<i", len(value)) + value

    chlist = b"".join(names[i].encode() + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1)
                      for i in order) + b"\0"
    box = struct.pack("<4i", 0, 0, w - 1, h - 1)
    header = (b"\x76\x2f\x31\x01" + struct.pack("<i", 2)
              + attribute("channels", "chlist", chlist)
              + attribute("compression", "compression", b"\0")
              + attribute("dataWindow", "box2i", box)
              + attribute("displayWindow", "box2i", box)
              + attribute("lineOrder", "lineOrder", b"\0")
              + attribute("pixelAspectRatio", "float", struct.pack("<f", 1.0))
              + attribute("screenWindowCenter", "v2f", struct.pack("<ff", 0.0, 0.0))
              + attribute("screenWindowWidth", "float", struct.pack("<f", 1.0)) + b"\0")
    line_size = 8 + w * c * 4
    start = len(header) + 8 * h
    offsets = np.arange(h, dtype="<u8") * line_size + start
    planes = np.ascontiguousarray(image[:, :, order].transpose(0, 2, 1), "<f4")  # (h, c, w)
    lines = np.empty((h, line_size), np.uint8)
    lines[:, :8] = np.frombuffer(np.stack([np.arange(h, dtype="<i4"),
                                           np.full(h, w * c * 4, "<i4")], 1).tobytes(),
                                 np.uint8).reshape(h, 8)
    lines[:, 8:] = planes.view(np.uint8).reshape(h, -1)
    return atomic_write(path, header + offsets.tobytes() + lines.tobytes())


def _exr_header(data, pos):
    header = {}
    while data[pos] != 0:
        name_end = data.index(b"\0", pos)
        type_end = data.index(b"\0", name_end + 1)
        name = data[pos:name_end].decode()
        size = struct.unpack_from("<i", data, type_end + 1)[0]
        header[name] = data[type_end + 5:type_end + 5 + size]
        pos = type_end + 5 + size
    return header, pos + 1


def read_exr(path) -> dict:
    """Channels of an uncompressed scanline OpenEXR file, single- or multi-part (Blender 5
    writes a part per pass): name -> (h, w) float32, row 0 at the top. Only what Blender
    (and write_exr) write with codec NONE is read (float or half channels)."""
    data = Path(path).read_bytes()
    if data[:4] != b"\x76\x2f\x31\x01":
        raise ValueError(f"{path} is not an OpenEXR file")
    multipart = bool(struct.unpack_from("<i", data, 4)[0] & 0x1000)
    parts, pos = [], 8
    while True:
        header, pos = _exr_header(data, pos)
        parts.append(header)
        if not multipart or data[pos] == 0:
            pos += 1 if multipart else 0
            break
    layouts = []
    for header in parts:
        if header["compression"][0] != 0:
            raise ValueError(f"{path}: only uncompressed EXR files are read here")
        channels, raw, at = [], header["channels"], 0
        while raw[at] != 0:
            end = raw.index(b"\0", at)
            channels.append((raw[at:end].decode(), struct.unpack_from("<i", raw, end + 1)[0]))
            at = end + 17
        xmin, ymin, xmax, ymax = struct.unpack("<4i", header["dataWindow"])
        chunks = struct.unpack("<i", header["chunkCount"])[0] if multipart else ymax - ymin + 1
        layouts.append((channels, xmin, ymin, xmax - xmin + 1, ymax - ymin + 1, chunks))
    dtypes = {1: np.dtype("<f2"), 2: np.dtype("<f4")}
    out = {}
    for channels, xmin, ymin, width, height, chunks in layouts:
        offsets = np.frombuffer(data, "<u8", chunks, pos)
        pos += 8 * chunks
        planes = {name: np.empty((height, width), np.float32) for name, _ in channels}
        for offset in offsets:
            at = int(offset) + (4 if multipart else 0)
            y, size = struct.unpack_from("<ii", data, at)
            at += 8
            lines = size // (width * sum(dtypes[t].itemsize for _, t in channels))
            for line in range(lines):
                for name, pixel_type in channels:
                    dtype = dtypes[pixel_type]
                    planes[name][y - ymin + line] = np.frombuffer(data, dtype, width, at)
                    at += width * dtype.itemsize
        out.update(planes)
    return out


def exr_rgba(channels: dict, layer: str = "Combined"):
    """(rgb (h, w, 3), alpha (h, w) or None) from read_exr's channels: a single-layer file's
    R, G, B, A, or a multilayer file's ``<view layer>.<layer>.R`` ..."""
    if all(c in channels for c in "RGB"):
        stem = ""
    else:
        names = [n for n in channels if n.endswith(f".{layer}.R")]
        if not names:
            raise ValueError(f"no RGB channels in {sorted(channels)}")
        stem = names[0][:-1]
    rgb = np.stack([channels[f"{stem}{c}"] for c in "RGB"], -1)
    return rgb, channels.get(f"{stem}A")
