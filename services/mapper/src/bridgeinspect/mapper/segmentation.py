"""The pixels of a defect inside its box, from the image alone: areal defects (spall, exposed rebar,
efflorescence, corrosion) as the pixels whose colour the surrounding surface does not explain; cracks as thin
dark ridges, with a photometric width.

Both compare the box's inside with a ring of the same surface around it (the box grown by RING_GROWTH), so
no threshold depends on the lighting or the paint.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]

CROP_GROWTH = 0.6  # the crop around a box, as a share of its size on each side (holds the ring)
RING_GROWTH = 0.15  # the ring starts this share of the box size outside the box
MIN_AREAL_DISTANCE = 3.0  # robust units from the ring's colour: below it nothing stands out
CLOSE_SHARE = 0.08
MIN_CRACK_DARKNESS = 0.03
MIN_COMPONENT_PX = 4


@dataclass
class Crop:
    """A crop of an image around a box: the pixels, its offset in the image, the box in crop coordinates."""

    rgb: NDArray[np.uint8]
    x0: int
    y0: int
    box: tuple[float, float, float, float]

    def grown(self, share: float) -> tuple[int, int, int, int]:
        """Integer pixel bounds (inclusive start, exclusive end) of the box grown by `share` of its size."""
        x0, y0, x1, y1 = self.box
        gx, gy = share * (x1 - x0), share * (y1 - y0)
        h, w = self.rgb.shape[:2]
        return (max(int(np.floor(x0 - gx)), 0), max(int(np.floor(y0 - gy)), 0),
                min(int(np.ceil(x1 + gx)), w), min(int(np.ceil(y1 + gy)), h))


def crop(image: NDArray[np.uint8], box: FloatArray) -> Crop:
    """The crop of `image` (H, W, 3) around `box` (pixels) with room for the ring."""
    h, w = image.shape[:2]
    x0, y0, x1, y1 = (float(v) for v in box)
    gx, gy = CROP_GROWTH * max(x1 - x0, 4.0), CROP_GROWTH * max(y1 - y0, 4.0)
    cx0, cy0 = max(int(np.floor(x0 - gx)), 0), max(int(np.floor(y0 - gy)), 0)
    cx1, cy1 = min(int(np.ceil(x1 + gx)), w), min(int(np.ceil(y1 + gy)), h)
    return Crop(image[cy0:cy1, cx0:cx1], cx0, cy0, (x0 - cx0, y0 - cy0, x1 - cx0, y1 - cy0))


def _masks(c: Crop) -> tuple[BoolArray, BoolArray]:
    """(inside the box grown slightly, ring around it) in crop coordinates."""
    h, w = c.rgb.shape[:2]
    inner = np.zeros((h, w), bool)
    a0, b0, a1, b1 = c.grown(0.05)
    inner[b0:b1, a0:a1] = True
    ring = np.ones((h, w), bool)
    r0, s0, r1, s1 = c.grown(RING_GROWTH)
    ring[s0:s1, r0:r1] = False
    return inner, ring


def _fill_holes(mask: BoolArray) -> BoolArray:
    m = mask.astype(np.uint8)
    h, w = m.shape
    flood = np.zeros((h + 2, w + 2), np.uint8)
    flood[1:-1, 1:-1] = m
    cv2.floodFill(flood, None, (0, 0), 2)
    return (flood[1:-1, 1:-1] != 2)


def _largest_parts(mask: BoolArray, keep_share: float = 0.2) -> BoolArray:
    n, lab, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    if n <= 1:
        return mask
    areas = stats[1:, cv2.CC_STAT_AREA]
    big = areas.max()
    keep = 1 + np.flatnonzero(areas >= max(keep_share * big, MIN_COMPONENT_PX))
    return np.isin(lab, keep)


def areal_mask(c: Crop) -> BoolArray:
    """Pixels of an areal defect: colour (CIELAB, lightly smoothed: a defect is a region, noise is per pixel)
    farther from the ring's median, in robust (MAD) units per channel, than half the box's upper decile and at
    least MIN_AREAL_DISTANCE; closed, holes filled, its largest parts kept."""
    inner, ring = _masks(c)
    if ring.sum() < 20 or inner.sum() < 4:
        return inner
    x0, y0, x1, y1 = c.box
    sigma = max(1.0, 0.02 * max(x1 - x0, y1 - y0))
    lab = cv2.GaussianBlur(cv2.cvtColor(np.ascontiguousarray(c.rgb), cv2.COLOR_RGB2LAB).astype(np.float32), (0, 0),
                           sigma).astype(np.float64)
    bg = lab[ring]
    mu = np.median(bg, axis=0)
    scale = np.maximum(1.4826 * np.median(np.abs(bg - mu), axis=0), 1.5)
    dist = np.sqrt((((lab - mu) / scale) ** 2).sum(axis=2))
    # Half way from the surface (distance ~1) to the defect's own colour (the box's upper decile): a box
    # mostly filled with a blotchy stain keeps the whole stain (an Otsu split would cut it in two tones).
    thr = max(MIN_AREAL_DISTANCE, 0.5 * float(np.percentile(dist[inner], 90)))
    mask = (dist > thr) & inner
    # Close gaps of a few per cent of the box (a blotchy stain is one defect), then fill what they enclose.
    k = max(3, int(round(CLOSE_SHARE * max(x1 - x0, y1 - y0))) | 1)
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
    mask = cv2.morphologyEx(mask.astype(np.uint8), cv2.MORPH_CLOSE, disc).astype(bool)
    mask = _fill_holes(mask) & inner
    return _largest_parts(mask)


def darkness(c: Crop) -> FloatArray:
    """Per pixel, how much darker it is than its neighbourhood's median (0 = not darker, 1 = black)."""
    gray = cv2.cvtColor(c.rgb, cv2.COLOR_RGB2GRAY)
    k = 2 * max(3, int(0.02 * max(gray.shape)) | 1) + 1
    bg = cv2.medianBlur(gray, min(k, 31)).astype(np.float64)
    return np.clip((bg - gray.astype(np.float64)) / np.maximum(bg, 1.0), 0.0, 1.0)


def crack_mask(c: Crop) -> tuple[BoolArray, FloatArray]:
    """Pixels of a crack (darker than the ring's noise allows, in parts of a few pixels at least) and the
    darkness map the width is measured on."""
    inner, ring = _masks(c)
    dark = darkness(c)
    noise = dark[ring] if ring.sum() >= 20 else dark[~inner] if (~inner).sum() >= 20 else dark.ravel()
    mad = float(np.median(np.abs(noise - np.median(noise)))) * 1.4826
    thr = max(MIN_CRACK_DARKNESS, float(np.median(noise)) + 4.0 * mad)
    mask = (dark > thr) & inner
    n, lab, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    keep = 1 + np.flatnonzero(stats[1:, cv2.CC_STAT_AREA] >= MIN_COMPONENT_PX) if n > 1 else np.zeros(0, int)
    return np.isin(lab, keep), dark


def mask_pixels(c: Crop, mask: BoolArray) -> FloatArray:
    """Image-frame coordinates (M, 2) of the centres of a crop mask's pixels."""
    ys, xs = np.nonzero(mask)
    return np.column_stack([xs + c.x0 + 0.5, ys + c.y0 + 0.5]).astype(np.float64)
