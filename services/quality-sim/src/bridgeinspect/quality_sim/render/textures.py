"""Procedural, vectorised, mip-mapped textures: concrete aggregate and formwork, paint wear, rust, ground.

Textures are functions of bridge-frame surface position (metres), so every view sees the same
surface detail (what feature matching needs). Two periodic two-channel noise tiles are
precomputed once per seed as mip pyramids packed into one flat atlas each:

- `detail` (2.46 m period, 1.2 mm texels): channel 0 aggregate speckle, channel 1 pink grain;
- `tone` (29 m period, 2.8 cm texels): channel 0 blotches / dirt (metre scale), channel 1 large-scale tone.

A lookup picks, per pixel, the mip level whose texel matches the pixel's footprint (texture
anti-aliasing) and gathers the four bilinear taps from the atlas with `np.take`: one pass over
all pixels, no per-level loop. The renderer evaluates `tone` at quarter resolution (it is smooth)
and `detail` at every pixel.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ..twin.meshing import Material

F32 = NDArray[np.float32]


def _spectral_tile(rng: np.random.Generator, n: int, slope: float, fmin: float = 0.0) -> F32:
    """A periodic n x n noise tile with a 1/f^slope amplitude spectrum (cut below fmin cycles/tile), unit std."""
    fx = np.fft.fftfreq(n)[:, None]
    fy = np.fft.rfftfreq(n)[None, :]
    f = np.hypot(fx, fy).astype(np.float32)
    f[0, 0] = 1.0
    spec = (rng.standard_normal(f.shape).astype(np.float32) + 1j * rng.standard_normal(f.shape).astype(np.float32)) / f**slope
    spec[f * n < max(fmin, 0.5)] = 0
    t = np.fft.irfft2(spec, s=(n, n))
    return ((t - t.mean()) / t.std()).astype(np.float32)


def _speckle_tile(rng: np.random.Generator, n: int, density: float) -> F32:
    """Periodic aggregate speckle: sparse blobs of random size and tone."""
    k = int(density * n * n)
    xs, ys = rng.integers(0, n, k), rng.integers(0, n, k)
    tone = rng.uniform(-1, 1, k).astype(np.float32)
    rad = rng.choice([0, 1, 1, 2, 3], k)
    acc = np.zeros(n * n, np.float64)
    for dx in range(-3, 4):
        for dy in range(-3, 4):
            m = dx * dx + dy * dy <= rad * rad
            acc += np.bincount(((ys[m] + dy) % n) * n + (xs[m] + dx) % n, weights=tone[m], minlength=n * n)
    return (np.clip(acc.reshape(n, n), -1.5, 1.5) / 1.5).astype(np.float32)


@dataclass
class Atlas:
    """A two-channel periodic tile of `period` metres, rotated by `angle`, as a packed mip pyramid."""

    data: F32  # (sum of level sizes, 2)
    sizes: NDArray[np.int32]  # per level edge length (powers of two)
    offsets: NDArray[np.int32]  # per level start row in data
    period: float
    angle: float

    @classmethod
    def build(cls, tile: F32, period: float, angle: float) -> Atlas:
        levels = [tile.astype(np.float32)]
        while levels[-1].shape[0] > 4:
            a = levels[-1]
            levels.append(0.25 * (a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]))
        sizes = np.array([lv.shape[0] for lv in levels], np.int32)
        offsets = np.concatenate([[0], np.cumsum(sizes.astype(np.int64) ** 2)[:-1]]).astype(np.int32)
        data = np.concatenate([lv.reshape(-1, 2) for lv in levels]).astype(np.float32)
        return cls(data, sizes, offsets, period, angle)

    def sample(self, u: F32, v: F32, footprint: F32) -> F32:
        """(N,2) bilinear lookup at the mip level whose texel matches the footprint (metres per pixel)."""
        c = np.float32(np.cos(self.angle) / self.period)
        s = np.float32(np.sin(self.angle) / self.period)
        x = u * c - v * s
        y = u * s + v * c
        x -= np.floor(x)
        y -= np.floor(y)
        texel0 = self.period / float(self.sizes[0])
        lv = np.log2(np.maximum(footprint, np.float32(1e-6)) * np.float32(1.0 / texel0))
        lv += np.float32(0.5)
        np.clip(lv, 0, len(self.sizes) - 1, out=lv)
        lvl = lv.astype(np.int32)
        n = self.sizes[lvl]
        nf = n.astype(np.float32)
        x *= nf
        x -= np.float32(0.5)
        y *= nf
        y -= np.float32(0.5)
        x0 = np.floor(x)
        y0 = np.floor(y)
        fx = (x - x0)[:, None]
        fy = (y - y0)[:, None]
        m = n - 1
        ix = x0.astype(np.int32) & m
        iy = y0.astype(np.int32) & m
        ix1 = (ix + 1) & m
        r0 = self.offsets[lvl] + iy * n
        r1 = self.offsets[lvl] + ((iy + 1) & m) * n
        d = self.data
        a = np.take(d, r0 + ix, axis=0)
        a += (np.take(d, r0 + ix1, axis=0) - a) * fx
        b = np.take(d, r1 + ix, axis=0)
        b += (np.take(d, r1 + ix1, axis=0) - b) * fx
        a += (b - a) * fy
        return a


@dataclass
class TextureBank:
    """The noise atlases shared by all materials."""

    detail: Atlas
    tone: Atlas


@lru_cache(maxsize=4)
def texture_bank(seed: int = 0) -> TextureBank:
    """The bank for a seed (cached per process; about a second to build)."""
    rng = np.random.default_rng(10_000 + seed)
    n = 2048
    speck = _speckle_tile(rng, n, 0.045) + 0.35 * _spectral_tile(rng, n, 0.9)
    grain = _spectral_tile(rng, n, 0.75)
    detail = np.stack([speck / speck.std(), grain], -1)
    nt = 1024
    blotch = _spectral_tile(rng, nt, 1.3, fmin=5.0)  # metre-scale blotches (>= 5 cycles per 29 m)
    coarse = _spectral_tile(rng, nt, 1.6)
    tone = np.stack([blotch, coarse], -1)
    return TextureBank(detail=Atlas.build(detail, 2.46, 0.31), tone=Atlas.build(tone, 29.0, 0.19))


def hash01(i: NDArray[np.integer]) -> F32:
    """Deterministic per-integer random in [0, 1)."""
    h = (i.astype(np.int64) * 2654435761 + 374761393) & 0xFFFFFFFF
    h = (h ^ (h >> 13)) * 1274126177 & 0xFFFFFFFF
    return ((h & 0xFFFF) / 65536.0).astype(np.float32)


def surface_uv(pb: F32, ax: NDArray[np.int8]) -> tuple[F32, F32]:
    """Triplanar texture coordinates (metres) from bridge-frame points and the face's dominant normal axis.

    The third coordinate shifts the pattern, so parallel faces (the webs of neighbouring girders)
    do not show the same texture.
    """
    x, y, z = pb[:, 0], pb[:, 1], pb[:, 2]
    u = np.where(ax == 0, y, x)
    v = np.where(ax == 2, y, z)
    w = np.where(ax == 0, x, np.where(ax == 1, y, z))
    u = u + np.float32(0.618) * w
    v = v + np.float32(0.377) * w
    return u, v


# mean linear albedo per material (for bounce light); index = Material
MEAN_ALBEDO = np.array(
    [[0.44, 0.43, 0.41], [0.33, 0.37, 0.38], [0.36, 0.35, 0.33], [0.06, 0.06, 0.06], [0.22, 0.24, 0.13],
     [0.10, 0.10, 0.10], [0.25, 0.12, 0.06], [0.36, 0.35, 0.33]], np.float32,
)  # fmt: skip


_LUT_I = np.arange(1024)
_BOARD_TONE = (0.95 + 0.08 * hash01(_LUT_I)).astype(np.float32)
_BOARD_JOINT = np.where(hash01(_LUT_I * 3 + 1) > 0.35, 0.10 + 0.12 * hash01(_LUT_I * 5 + 2), 0.0).astype(np.float32)
_BOLT_TINT = (hash01(_LUT_I * 7 + 3) - 0.5).astype(np.float32)
_BOLT_RUST = np.clip((hash01(_LUT_I * 11 + 1) - 0.6) * 2.5, 0, 1).astype(np.float32)


def _mix(a: tuple[float, float, float], b: tuple[float, float, float], t: F32) -> F32:
    a_ = np.asarray(a, np.float32)
    b_ = np.asarray(b, np.float32)
    return a_ + (b_ - a_) * np.clip(t, 0, 1)[:, None]


def albedo(
    material: NDArray[np.int32], u: F32, v: F32, ax: NDArray[np.int8], detail: F32, tone: F32, fp: F32,
    bolt: NDArray[np.int32],
) -> F32:  # fmt: skip
    """Linear RGB albedo (N,3) from texture coordinates, the per-pixel detail (N,2) and tone (N,2) samples."""
    out = np.empty((material.shape[0], 3), np.float32)
    present = np.bincount(material, minlength=8)
    for mat in np.flatnonzero(present):
        m = material == mat if present[mat] < material.shape[0] else slice(None)
        out[m] = _material(Material(int(mat)), u[m], v[m], ax[m], detail[m], tone[m], fp[m], bolt[m])
    return out


def _material(mat: Material, u: F32, v: F32, ax: NDArray[np.int8], det: F32, tone: F32, fp: F32, bolt: NDArray[np.int32]) -> F32:  # noqa: C901
    fine, grain = det[:, 0], det[:, 1]
    mid, coarse = tone[:, 0], tone[:, 1]
    if mat == Material.CONCRETE:
        # formwork: boards of ~0.3 m (irregular widths, wavy joints), a tone per board, faint joints
        along = np.where(ax == 2, v, u) + np.float32(0.03) * mid
        q = along * np.float32(1 / 0.3)
        qi = np.floor(q)
        frac = q - qi
        board = (qi.astype(np.int32) + 7919 * ax.astype(np.int32)) & 1023
        tone_b = np.take(_BOARD_TONE, board)
        dist = np.minimum(frac, 1 - frac) * np.float32(0.3)  # metres to the nearest joint
        strength = np.take(_BOARD_JOINT, board)
        width = np.float32(0.002) + fp
        line = 1 - strength * np.exp(-(dist * dist) / (width * width))
        base = _mix((0.50, 0.49, 0.46), (0.38, 0.38, 0.37), 0.5 + 0.3 * mid)
        shade = tone_b * line * (1 + 0.20 * fine + 0.12 * grain + 0.06 * coarse)
        dirt = np.clip(0.45 * mid + 0.15 * grain - 0.45, 0, 0.6)
        return base * (shade * (1 - 0.45 * dirt))[:, None]
    if mat == Material.STEEL_PAINT:
        wear = np.clip((mid * 0.6 + coarse * 0.3 + 0.3 * grain - 0.85) * 2.0, 0, 1)
        paint = _mix((0.36, 0.42, 0.44), (0.28, 0.32, 0.33), 0.5 + 0.3 * coarse + 0.15 * mid)
        rust = _mix((0.36, 0.17, 0.07), (0.20, 0.09, 0.04), 0.5 + 0.5 * fine)
        grime = 1 + 0.16 * grain + 0.12 * fine
        return (paint * (1 - wear[:, None]) + rust * wear[:, None]) * grime[:, None]
    if mat == Material.GALVANISED:
        # weathered hot-dip zinc: darker grey, a tint per bolt, some with rust
        bi = np.maximum(bolt, 0) & 1023
        hb = np.take(_BOLT_TINT, bi)
        base = _mix((0.34, 0.34, 0.33), (0.22, 0.21, 0.20), 0.5 + 0.35 * grain + 0.25 * fine + 0.4 * hb)
        rusty = np.take(_BOLT_RUST, bi) * np.clip(0.5 + 0.6 * fine, 0, 1)
        return base * (1 - rusty[:, None]) + np.array([0.30, 0.14, 0.06], np.float32) * rusty[:, None]
    if mat == Material.GROUND:
        # ground at its own (larger) scale: grass clumps, soil patches, gravel
        grass = np.clip(0.5 + 0.6 * mid + 0.3 * coarse, 0, 1)
        base = _mix((0.30, 0.26, 0.18), (0.15, 0.22, 0.08), grass)
        return base * (1 + 0.30 * fine + 0.25 * grain)[:, None]
    if mat == Material.ASPHALT:
        return np.repeat((0.10 * (1 + 0.3 * fine + 0.1 * mid))[:, None], 3, 1).astype(np.float32)
    if mat == Material.ELASTOMER:
        return np.repeat((0.06 * (1 + 0.2 * grain))[:, None], 3, 1).astype(np.float32)
    if mat == Material.REBAR:
        return _mix((0.30, 0.14, 0.06), (0.18, 0.09, 0.05), 0.5 + 0.5 * fine)
    return _mix((0.40, 0.39, 0.37), (0.28, 0.27, 0.26), 0.5 + 0.5 * grain)
