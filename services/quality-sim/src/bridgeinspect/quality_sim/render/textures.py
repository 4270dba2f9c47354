"""Procedural, vectorised, mip-mapped textures: concrete aggregate and formwork, paint wear, rust, ground.

Textures are functions of bridge-frame surface position (metres), so every view sees the same
surface detail (what feature matching needs). Noise tiles are precomputed once per seed as mip
pyramids and looked up at the level matching each pixel's footprint, which band-limits the
texture (texture anti-aliasing) at the cost of a few gathers per pixel.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ..twin.meshing import FloatArray, Material

F32 = NDArray[np.float32]


def _spectral_tile(rng: np.random.Generator, n: int, slope: float) -> F32:
    """A periodic n x n noise tile with a 1/f^slope amplitude spectrum, normalised to zero mean, unit std."""
    fx = np.fft.fftfreq(n)[:, None]
    fy = np.fft.fftfreq(n)[None, :]
    f = np.hypot(fx, fy)
    f[0, 0] = 1.0
    spec = (rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))) / f**slope
    spec[0, 0] = 0
    t = np.real(np.fft.ifft2(spec))
    return ((t - t.mean()) / t.std()).astype(np.float32)


def _speckle_tile(rng: np.random.Generator, n: int, density: float) -> F32:
    """Periodic aggregate speckle: sparse blobs of random size and tone."""
    t = np.zeros((n, n), np.float32)
    k = int(density * n * n)
    xs, ys = rng.integers(0, n, k), rng.integers(0, n, k)
    tone = rng.uniform(-1, 1, k).astype(np.float32)
    rad = rng.choice([0, 1, 1, 2, 3], k)
    for dx in range(-3, 4):
        for dy in range(-3, 4):
            m = dx * dx + dy * dy <= rad * rad
            np.add.at(t, ((ys[m] + dy) % n, (xs[m] + dx) % n), tone[m])
    return np.clip(t, -1.5, 1.5) / 1.5


def _pyramid(tile: F32) -> list[F32]:
    levels = [tile]
    while levels[-1].shape[0] > 4:
        a = levels[-1]
        levels.append(0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]))
    return levels


@dataclass
class NoiseLayer:
    """A periodic tile of `period` metres, rotated by `angle` radians, as a mip pyramid."""

    levels: list[F32]
    period: float
    angle: float

    def sample(self, uv: FloatArray, footprint: FloatArray) -> F32:
        """Bilinear lookup at the mip level whose texel matches the footprint (metres per pixel)."""
        c, s = np.cos(self.angle), np.sin(self.angle)
        n0 = self.levels[0].shape[0]
        texel0 = self.period / n0
        lvl = np.clip(np.log2(np.maximum(footprint, 1e-9) / texel0) + 0.5, 0, len(self.levels) - 1).astype(np.int32)
        out = np.empty(uv.shape[0], np.float32)
        x = (uv[:, 0] * c - uv[:, 1] * s) / self.period
        y = (uv[:, 0] * s + uv[:, 1] * c) / self.period
        for li in np.unique(lvl):
            m = lvl == li
            tex = self.levels[li]
            n = tex.shape[0]
            xs = x[m] * n - 0.5
            ys = y[m] * n - 0.5
            x0 = np.floor(xs)
            y0 = np.floor(ys)
            fx = (xs - x0).astype(np.float32)
            fy = (ys - y0).astype(np.float32)
            ix = x0.astype(np.int64) % n
            iy = y0.astype(np.int64) % n
            ix1 = (ix + 1) % n
            iy1 = (iy + 1) % n
            flat = tex.ravel()
            a = flat[iy * n + ix] * (1 - fx) + flat[iy * n + ix1] * fx
            b = flat[iy1 * n + ix] * (1 - fx) + flat[iy1 * n + ix1] * fx
            out[m] = a * (1 - fy) + b * fy
        return out


@dataclass
class TextureBank:
    """The noise layers shared by all materials."""

    fine: NoiseLayer  # aggregate speckle, 0.6 m period, ~1.2 mm texels
    grain: NoiseLayer  # fine pink noise, 0.43 m period
    mid: NoiseLayer  # blotches, 4.1 m period
    coarse: NoiseLayer  # large-scale tone, 37 m period


@lru_cache(maxsize=4)
def texture_bank(seed: int = 0) -> TextureBank:
    """The bank for a seed (cached per process)."""
    rng = np.random.default_rng(10_000 + seed)
    speck = _speckle_tile(rng, 512, 0.05) + 0.35 * _spectral_tile(rng, 512, 0.9)
    return TextureBank(
        fine=NoiseLayer(_pyramid(speck.astype(np.float32)), 0.61, 0.31),
        grain=NoiseLayer(_pyramid(_spectral_tile(rng, 512, 0.75)), 0.43, 0.93),
        mid=NoiseLayer(_pyramid(_spectral_tile(rng, 256, 1.3)), 4.1, 0.19),
        coarse=NoiseLayer(_pyramid(_spectral_tile(rng, 128, 1.5)), 37.0, 0.0),
    )


def _hash01(i: NDArray[np.int64]) -> F32:
    """Deterministic per-integer random in [0, 1)."""
    h = (i.astype(np.int64) * 2654435761 + 374761393) & 0xFFFFFFFF
    h = (h ^ (h >> 13)) * 1274126177 & 0xFFFFFFFF
    return ((h & 0xFFFF) / 65536.0).astype(np.float32)


def planar_uv(points: FloatArray, normals: FloatArray) -> tuple[FloatArray, NDArray[np.int64]]:
    """Triplanar projection: (N,2) texture coordinates in metres and the dominant axis (0 x, 1 y, 2 z)."""
    ax = np.argmax(np.abs(normals), axis=1)
    uv = np.empty((points.shape[0], 2))
    m0, m1, m2 = ax == 0, ax == 1, ax == 2
    uv[m0] = points[m0][:, [1, 2]]
    uv[m1] = points[m1][:, [0, 2]]
    uv[m2] = points[m2][:, [0, 1]]
    return uv, ax


def albedo(
    bank: TextureBank, material: NDArray[np.int32], points: FloatArray, normals: FloatArray, footprint: FloatArray
) -> F32:
    """Linear RGB albedo (N,3) for bridge-frame hit points and normals; footprint in metres per pixel."""
    n = points.shape[0]
    out = np.empty((n, 3), np.float32)
    uv, ax = planar_uv(points, normals)
    for mat in np.unique(material):
        m = material == mat
        if not m.any():
            continue
        out[m] = _material(bank, Material(int(mat)), uv[m], ax[m], points[m], footprint[m])
    return out


def _mix(a: tuple[float, float, float], b: tuple[float, float, float], t: F32) -> F32:
    a_ = np.asarray(a, np.float32)
    b_ = np.asarray(b, np.float32)
    return a_ + (b_ - a_) * t[:, None]


def _material(bank: TextureBank, mat: Material, uv: FloatArray, ax: NDArray[np.int64], p: FloatArray, fp: FloatArray) -> F32:
    fine = bank.fine.sample(uv, fp)
    grain = bank.grain.sample(uv, fp)
    mid = bank.mid.sample(uv, fp)
    coarse = bank.coarse.sample(uv, fp)
    if mat == Material.CONCRETE:
        # formwork: 0.3 m boards across the span with a tone per board and a dark joint line
        along = np.where(ax == 2, uv[:, 1], uv[:, 0])
        board = np.floor(along / 0.3).astype(np.int64) + 7919 * ax
        tone = 0.9 + 0.18 * _hash01(board)
        joint = np.abs((along / 0.3) % 1.0 - 0.5) * 0.3
        line = 1 - 0.35 * np.exp(-((joint - 0.15) ** 2) / np.maximum((0.003 + fp) ** 2, 1e-8) * 0.5)
        base = _mix((0.50, 0.49, 0.46), (0.40, 0.40, 0.39), np.clip(0.5 + 0.25 * mid, 0, 1))
        shade = tone * line * (1 + 0.16 * fine + 0.10 * grain + 0.05 * coarse)
        dirt = np.clip(0.5 * mid - 0.4, 0, 0.6)
        rgb = base * shade[:, None]
        return rgb * (1 - 0.4 * dirt)[:, None]
    if mat == Material.STEEL_PAINT:
        wear = np.clip((mid * 0.7 + coarse * 0.3 + 0.25 * grain - 0.9) * 2.0, 0, 1)
        paint = _mix((0.36, 0.42, 0.44), (0.30, 0.34, 0.35), np.clip(0.5 + 0.3 * coarse, 0, 1))
        rust = _mix((0.36, 0.17, 0.07), (0.22, 0.10, 0.05), np.clip(0.5 + 0.5 * fine, 0, 1))
        grime = 1 + 0.12 * grain + 0.09 * fine
        return (paint * (1 - wear[:, None]) + rust * wear[:, None]) * grime[:, None]
    if mat == Material.GALVANISED:
        return _mix((0.55, 0.55, 0.53), (0.36, 0.33, 0.30), np.clip(0.5 + 0.4 * grain + 0.2 * fine, 0, 1))
    if mat == Material.GROUND:
        grass = np.clip(0.5 + 0.5 * mid + 0.25 * coarse, 0, 1)
        base = _mix((0.30, 0.26, 0.18), (0.17, 0.24, 0.09), grass)
        return base * (1 + 0.30 * fine + 0.20 * grain)[:, None]
    if mat == Material.ASPHALT:
        return np.repeat((0.10 * (1 + 0.3 * fine + 0.1 * mid))[:, None], 3, 1).astype(np.float32)
    if mat == Material.ELASTOMER:
        return np.repeat((0.06 * (1 + 0.2 * grain))[:, None], 3, 1).astype(np.float32)
    if mat == Material.REBAR:
        return _mix((0.30, 0.14, 0.06), (0.18, 0.09, 0.05), np.clip(0.5 + 0.5 * fine, 0, 1))
    return _mix((0.42, 0.41, 0.39), (0.30, 0.29, 0.28), np.clip(0.5 + 0.5 * grain, 0, 1))
