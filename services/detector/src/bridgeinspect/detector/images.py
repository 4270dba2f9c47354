"""Decoding inspection photos safely: header checks before any pixel is decoded, EXIF orientation applied.

A decompression bomb (a small file whose header declares a huge canvas) is refused from its header, so memory
stays bounded by `max_pixels`; a truncated or undecodable file is refused with the decoder's reason.
"""

from __future__ import annotations

import io
import warnings

import numpy as np
from PIL import Image, ImageOps, UnidentifiedImageError

DEFAULT_MAX_PIXELS = 120_000_000  # a 100 MP survey frame passes, a 30,000 x 30,000 canvas (900 MP) does not
FORMATS = ("JPEG", "PNG", "TIFF", "WEBP", "BMP", "MPO")


class ImageError(ValueError):
    """The bytes are not an image this service decodes; `reason` says why in words for FailedImage.message."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def image_size(data: bytes, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> tuple[int, int]:
    """(width, height) from the header, as stored (before EXIF rotation); refuses what decode_rgb refuses."""
    try:
        with Image.open(io.BytesIO(data)) as im:
            _check_header(im, max_pixels)
            return im.size
    except Image.DecompressionBombError as exc:
        raise ImageError(f"image exceeds the limit of {max_pixels:,} pixels ({exc})") from None
    except UnidentifiedImageError:
        raise ImageError("not a decodable image (unknown format)") from None


def _check_header(im: Image.Image, max_pixels: int) -> None:
    if im.format not in FORMATS:
        raise ImageError(f"image format {im.format} is not supported (one of {', '.join(FORMATS)})")
    w, h = im.size
    if w <= 0 or h <= 0:
        raise ImageError(f"image header declares an empty canvas {w} x {h}")
    if w * h > max_pixels:
        raise ImageError(f"image of {w} x {h} pixels exceeds the limit of {max_pixels:,} pixels "
                         "(decompression bomb guard); nothing was decoded")


def decode_rgb(data: bytes, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> np.ndarray:
    """The image as (H, W, 3) uint8 RGB, upright per its EXIF orientation tag."""
    if not data:
        raise ImageError("empty file")
    try:
        with Image.open(io.BytesIO(data)) as im, warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            _check_header(im, max_pixels)
            im.load()  # a truncated stream raises here instead of yielding grey rows
            up = ImageOps.exif_transpose(im)
            rgb = up.convert("RGB")
            return np.asarray(rgb)
    except ImageError:
        raise
    except Image.DecompressionBombError as exc:  # Pillow's own guard fires at open for the largest canvases
        raise ImageError(f"image exceeds the limit of {max_pixels:,} pixels (decompression bomb guard; {exc}); "
                         "nothing was decoded") from None
    except UnidentifiedImageError:
        raise ImageError("not a decodable image (unknown format)") from None
    except (OSError, SyntaxError, ValueError, Image.DecompressionBombWarning) as exc:
        raise ImageError(f"image could not be decoded: {exc}") from None
