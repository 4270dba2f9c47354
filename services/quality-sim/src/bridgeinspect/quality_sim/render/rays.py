"""Ray batches and the per-hit, per-grid and per-camera buffers of the renderer (channel-first float32)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from .textures import take

F32 = NDArray[np.float32]
I64 = NDArray[np.intp]


@dataclass
class _Hits:
    t: NDArray[np.float32]
    prim: NDArray[np.int64]
    normal: NDArray[np.float32]
    rgb: NDArray[np.float32] = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    defect: NDArray[np.int32] = field(default_factory=lambda: np.zeros(0, np.int32))


@dataclass
class _Geo:
    """Surface attributes of the rays that hit something (all arrays over hits; vectors (3, M))."""

    idx: I64  # index of the ray in its batch
    px: F32  # pixel coordinates (for the ambient grid)
    py: F32
    t: F32
    p: F32  # (3, M) ENU hit point
    n: F32  # (3, M) ENU unit normal facing the camera
    u: F32  # texture coordinates (metres)
    v: F32
    ax: NDArray[np.int8]
    key: NDArray[np.int64]  # element, bolt and facing-axis code (edge-aware filters, anti-aliasing)
    fp: F32  # footprint, metres per pixel
    prim: I64

    def take(self, sel: I64) -> _Geo:
        return _Geo(**{k: take(getattr(self, k), sel) for k in self.__dataclass_fields__})


@dataclass
class _Grid:
    """Quarter-resolution ambient light and tone texture with their keys."""

    vals: F32  # (5, gh, gw): ambient RGB, tone (2 channels)
    key: NDArray[np.int64]  # (gh, gw), -1 where the sample saw the sky
    uni: NDArray[np.int64]  # (gh - 1, gw - 1): the key shared by a cell's four samples, -3 where they differ


@dataclass
class _View:
    """Per-camera constants (cached)."""

    dirs: F32  # (N, 3) unit ray directions in the camera frame
    du: F32  # (N, 3) direction change per pixel along x
    dv: F32  # (N, 3) ... along y
    soa: F32  # (3, N) the directions channel-first
    px: F32  # (N,) pixel x
    py: F32  # (N,) pixel y
    every: I64  # (N,) 0 .. N-1
    gidx: I64  # (gh * gw,) pixel index of each grid sample
    cell: I64  # (N,) grid cell (of (gh - 1) x (gw - 1)) of each pixel
    warp: F32  # (5, H, W) scratch for the upsampled grid
    margin: float  # largest shift (pixels) between a pinhole projection and the distorted one in the image


def _rays6(o: F32, d: F32, n: int) -> F32:
    """(n, 6) float32 rays for open3d from origins and directions, each (3,) or (3, n) channel-first."""
    chans = []
    for a in (o, d):
        for k in range(3):
            chans.append(np.full(n, a[k], np.float32) if a.ndim == 1 else np.ascontiguousarray(a[k], np.float32))
    return np.asarray(cv2.merge(chans), np.float32).reshape(n, 6)


def _dot3(a: NDArray[Any], v: NDArray[Any]) -> NDArray[Any]:
    """Dot products of channel-first vectors (3, N) with a 3-vector."""
    out = a[0] * v[0]
    out += a[1] * v[1]
    out += a[2] * v[2]
    return out


def _rotate(a: F32, m: F32) -> F32:
    """(3, N) channel-first vectors times a 3x3 matrix: out[i] = sum_j m[i, j] a[j]."""
    out = np.empty_like(a)
    for i in range(3):
        np.multiply(a[0], m[i, 0], out=out[i])
        out[i] += a[1] * m[i, 1]
        out[i] += a[2] * m[i, 2]
    return out
