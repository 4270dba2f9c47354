"""From linear radiance to an sRGB JPEG-like image: exposure, sensor noise, highlight shoulder, sRGB."""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from .rays import F32
from .settings import RenderSettings
from .textures import take

_SRGB_LUT = np.clip(
    np.round(255 * np.where((x := np.linspace(0, 1, 16384)) <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)), 0, 255
).astype(np.uint8)
_NOISE_STD = float(np.sqrt(2 * (256**2 - 1) / 12))  # std of the sum of two uniform random bytes
# Frames: linear [0, _DEV_MAX) to sRGB through a camera-like highlight shoulder above _KNEE (C1,
# approaching 1 at about 2.2): highlights roll off instead of clipping hard, as in a camera JPEG.
_KNEE = 0.75
_DEV_MAX = 4.0
_DEV_LUT = np.take(
    _SRGB_LUT,
    np.round(16383 * np.where((y := np.linspace(0, _DEV_MAX, 65536)) < _KNEE, y, _KNEE + (1 - _KNEE) * (1 - np.exp(-(y - _KNEE) / (1 - _KNEE))))).astype(np.intp),
)


def develop(rgb: F32, ev: float, st: RenderSettings, h: int, w: int) -> NDArray[np.uint8]:
    """Exposure, sensor noise (shot and read; deterministic per seed), highlight shoulder and sRGB of a
    (3, H*W) linear image (overwritten)."""
    k = 65535 / _DEV_MAX  # LUT entries per unit of exposed linear value
    img = rgb
    img *= np.float32(2.0**ev * k)
    if st.noise > 0:
        n = img.shape[1]
        # a cheap, deterministic near-Gaussian: the sum of two uniform random bytes (triangular, std 104.5)
        rb = np.frombuffer(np.random.default_rng(st.seed).bytes(6 * n), np.int8).reshape(2, 3, n)
        tri = np.add(rb[0], rb[1], dtype=np.int16)
        c = k / _NOISE_STD
        sigma = np.clip(img, 0, np.float32(k))  # variance: shot noise (0.5 noise x value) + read noise (noise^2)
        sigma *= np.float32(0.5 * st.noise * c * c / k)
        sigma += np.float32((st.noise * c) ** 2)
        np.sqrt(sigma, out=sigma)
        sigma *= tri
        img += sigma
    np.clip(img, 0, np.float32(65535), out=img)
    img += np.float32(0.5)
    q = take(_DEV_LUT, img.astype(np.intp))
    return cv2.merge([q[0].reshape(h, w), q[1].reshape(h, w), q[2].reshape(h, w)])
