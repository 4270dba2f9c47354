"""Bad and awkward image files made in memory (tests, demos): a decompression-bomb PNG header, a truncated
JPEG, a JPEG with an EXIF orientation."""

from __future__ import annotations

import io
import struct
import zlib

import numpy as np
from PIL import Image


def png_header_bomb(width: int = 30_000, height: int = 30_000) -> bytes:
    """A valid PNG signature and IHDR declaring a huge RGB canvas, with one tiny IDAT (a few hundred bytes)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\x00" * 64)) + chunk(b"IEND", b"")


def jpeg(rgb: np.ndarray, *, orientation: int | None = None, quality: int = 92) -> bytes:
    im = Image.fromarray(rgb)
    buf = io.BytesIO()
    if orientation is None:
        im.save(buf, "JPEG", quality=quality)
    else:
        exif = Image.Exif()
        exif[0x0112] = orientation
        im.save(buf, "JPEG", quality=quality, exif=exif.tobytes())
    return buf.getvalue()


def truncated_jpeg(rgb: np.ndarray) -> bytes:
    data = jpeg(rgb)
    return data[: len(data) // 2]
