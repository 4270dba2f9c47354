"""Image decoding: bombs refused from the header, truncation caught, EXIF orientation honoured."""

from __future__ import annotations

import resource

import numpy as np
import pytest

from bridgeinspect.detector.images import ImageError, decode_rgb, image_size
from bridgeinspect.detector.samples import jpeg, png_header_bomb, truncated_jpeg


def _marked(h: int = 40, w: int = 80) -> np.ndarray:
    rgb = np.full((h, w, 3), 30, np.uint8)
    rgb[:10, :20] = (250, 20, 20)  # red block in the top-left corner as stored
    return rgb


def test_decodes_a_jpeg_to_rgb() -> None:
    out = decode_rgb(jpeg(_marked()))
    assert out.shape == (40, 80, 3)
    assert out[5, 5, 0] > 200 and out[5, 5, 1] < 60  # red stays red: RGB, not BGR


def test_exif_orientation_is_applied() -> None:
    # Orientation 6: the viewer rotates the stored image 90 degrees clockwise, so the top-left block moves to
    # the top-right and the image becomes portrait.
    out = decode_rgb(jpeg(_marked(), orientation=6))
    assert out.shape == (80, 40, 3)
    assert out[5, 34, 0] > 200 and out[5, 5, 0] < 80


def test_bomb_header_is_refused_without_decoding() -> None:
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(ImageError, match=r"900000000 pixels.*nothing was decoded"):
        decode_rgb(png_header_bomb())
    with pytest.raises(ImageError, match="exceeds"):
        image_size(png_header_bomb())
    # 900 MP of RGB would be 2.7 GB; nothing near that was allocated.
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # KiB


@pytest.mark.parametrize("data, reason", [
    (b"", "empty file"),
    (b"this is a text file, not a photo", "not a decodable image"),
    (b"%PDF-1.4 not an image", "not a decodable image"),
])
def test_non_images_are_named(data: bytes, reason: str) -> None:
    with pytest.raises(ImageError, match=reason):
        decode_rgb(data)


def test_truncated_jpeg_is_refused() -> None:
    with pytest.raises(ImageError, match="truncated|could not be decoded"):
        decode_rgb(truncated_jpeg(np.random.default_rng(0).integers(0, 255, (200, 300, 3), dtype=np.uint8)))
