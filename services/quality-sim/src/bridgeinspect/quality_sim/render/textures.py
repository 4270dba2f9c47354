"""Procedural, vectorised, mip-mapped textures: concrete aggregate and formwork, paint wear, rust, ground.

Textures are functions of bridge-frame surface position (metres), so every view sees the same
surface detail (what feature matching needs). Two periodic two-channel noise tiles are
precomputed once per seed as mip pyramids packed into one flat atlas each:

- `detail` (2.46 m period, 1.2 mm texels): channel 0 aggregate speckle, channel 1 pink grain;
- `tone` (29 m period, 2.8 cm texels): channel 0 blotches / dirt (metre scale), channel 1 large-scale tone.

A lookup picks, per pixel, the mip level whose texel matches the pixel's footprint (texture
anti-aliasing) and samples all pixels in one `cv2.remap` over a packed image of the levels: one pass over
all pixels, no per-level loop. The renderer evaluates `tone` at quarter resolution (it is smooth)
and `detail` at every pixel.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import cv2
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
    """A two-channel periodic tile of `period` metres, rotated by `angle`, as a packed mip pyramid.

    `image` holds the same pyramid as one two-channel image for `cv2.remap`: level 0 on the left,
    the smaller levels stacked to its right, each with a one-texel wrapped border, so a bilinear
    lookup at any level is one remap over all pixels (OpenCV's fixed-point bilinear filter, 1/32
    texel weights).
    """

    data: F32  # (sum of level sizes, 2)
    sizes: NDArray[np.int32]  # per level edge length (powers of two)
    offsets: NDArray[np.int32]  # per level start row in data
    period: float
    angle: float
    image: F32 = field(init=False, repr=False)  # (H, W, 2) padded levels for cv2.remap
    _origin_x: F32 = field(init=False, repr=False)  # per level: image x of texel (0, 0) minus half a texel
    _origin_y: F32 = field(init=False, repr=False)
    _sizes_f: F32 = field(init=False, repr=False)

    def __post_init__(self) -> None:
        n0 = int(self.sizes[0])
        boxes, y = [(0, 0)], 0
        for n in self.sizes[1:].tolist():
            boxes.append((n0 + 2, y))
            y += n + 2
        width = n0 + 2 + (int(self.sizes[1]) + 2 if len(self.sizes) > 1 else 0)
        img = np.zeros((max(n0 + 2, y), width, 2), np.float32)
        for (bx, by), n, o in zip(boxes, self.sizes.tolist(), self.offsets.tolist(), strict=True):
            lv = self.data[o : o + n * n].reshape(n, n, 2)
            img[by : by + n + 2, bx : bx + n + 2] = np.pad(lv, ((1, 1), (1, 1), (0, 0)), mode="wrap")
        self.image = img
        origin = np.array(boxes, np.float32) + np.float32(0.5)  # image x, y of texel (0, 0) less half a texel
        self._origin_x, self._origin_y = np.ascontiguousarray(origin[:, 0]), np.ascontiguousarray(origin[:, 1])
        self._sizes_f = self.sizes.astype(np.float32)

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
        return self.sample2(u, v, footprint).T

    def sample2(self, u: F32, v: F32, footprint: F32) -> F32:
        """Channel-first (2,N) bilinear lookup at the mip level whose texel matches the footprint
        (metres per pixel), rounded to the nearest level."""
        u = np.asarray(u, np.float32).ravel()
        v = np.asarray(v, np.float32).ravel()
        nn = u.shape[0]
        if nn == 0:
            return np.zeros((2, 0), np.float32)
        cols = 1024 if nn >= 1024 else nn
        rows = -(-nn // cols)
        size = rows * cols
        c = np.float32(np.cos(self.angle) / self.period)
        s = np.float32(np.sin(self.angle) / self.period)
        mx = np.empty(size, np.float32)
        my = np.empty(size, np.float32)
        x, y = mx[:nn], my[:nn]
        np.multiply(u, c, out=x)
        x -= v * s
        np.multiply(u, s, out=y)
        y += v * c
        x -= np.floor(x)
        y -= np.floor(y)
        # nearest level: log2(footprint / texel) + 0.5, as a factor sqrt(2) inside the log
        lv = np.maximum(footprint, np.float32(1e-6))
        lv *= np.float32(np.sqrt(2.0) * float(self.sizes[0]) / self.period)
        np.log2(lv, out=lv)
        np.clip(lv, 0, len(self.sizes) - 1, out=lv)
        lvl = lv.astype(np.intp)
        nf = take(self._sizes_f, lvl)
        x *= nf
        y *= nf
        x += take(self._origin_x, lvl)
        y += take(self._origin_y, lvl)
        if size > nn:
            mx[nn:] = 0
            my[nn:] = 0
        out = cv2.remap(self.image, mx.reshape(rows, cols), my.reshape(rows, cols), cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        out = out.reshape(size, 2)[:nn]
        return np.ascontiguousarray(out.T)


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


GROUND_SOIL = (0.30, 0.26, 0.18)
GROUND_GRASS = (0.15, 0.22, 0.08)

# mean linear albedo per material (for bounce light); index = Material. The ground's is less
# saturated than its texture's mean (0.225, 0.24, 0.13): the ground that lights a deck soffit is
# mostly shaded, bare or trodden, and a lawn-green bounce gave the whole underside a green cast.
MEAN_ALBEDO = np.array(
    [[0.44, 0.43, 0.41], [0.33, 0.37, 0.38], [0.36, 0.35, 0.33], [0.06, 0.06, 0.06], [0.22, 0.23, 0.17],
     [0.10, 0.10, 0.10], [0.25, 0.12, 0.06], [0.36, 0.35, 0.33]], np.float32,
)  # fmt: skip


_LUT_I = np.arange(1024)
_BOARD_TONE = (0.95 + 0.08 * hash01(_LUT_I)).astype(np.float32)
_BOARD_JOINT = np.where(hash01(_LUT_I * 3 + 1) > 0.35, 0.10 + 0.12 * hash01(_LUT_I * 5 + 2), 0.0).astype(np.float32)
_BOLT_TINT = (hash01(_LUT_I * 7 + 3) - 0.5).astype(np.float32)
_BOLT_RUST = np.clip((hash01(_LUT_I * 11 + 1) - 0.6) * 2.5, 0, 1).astype(np.float32)


def _mix(a: tuple[float, float, float], b: tuple[float, float, float], t: F32) -> F32:
    """Channel-first (3,N) blend of two colours."""
    a_ = np.asarray(a, np.float32)[:, None]
    b_ = np.asarray(b, np.float32)[:, None]
    return a_ + (b_ - a_) * np.clip(t, 0, 1)


def albedo(
    material: NDArray[np.int32], u: F32, v: F32, ax: NDArray[np.int8], detail: F32, tone: F32, fp: F32,
    bolt: NDArray[np.int32],
) -> F32:  # fmt: skip
    """Linear RGB albedo (N,3) from texture coordinates, the per-pixel detail (N,2) and tone (N,2) samples."""
    return albedo3(material, u, v, ax, np.asarray(detail).T, np.asarray(tone).T, fp, bolt).T


def albedo3(
    material: NDArray[np.integer], u: F32, v: F32, ax: NDArray[np.int8], detail: F32, tone: F32, fp: F32,
    bolt: NDArray[np.int32] | Callable[[NDArray[np.intp] | None], NDArray[np.int32]],
) -> F32:  # fmt: skip
    """Channel-first linear RGB albedo (3,N) from texture coordinates, the detail (2,N) and tone (2,N)
    samples; `bolt` may be a function giving the bolt ids of some (None: all) of the points."""
    nn = material.shape[0]
    present = np.bincount(material, minlength=8)
    mats = np.flatnonzero(present)
    if mats.size == 1:
        return _material(Material(int(mats[0])), u, v, ax, detail, tone, fp, bolt(None) if callable(bolt) else bolt)
    out = np.empty((3, nn), np.float32)
    inputs: dict[str, Any] = {"u": u, "v": v, "ax": ax, "detail": detail, "tone": tone, "fp": fp, "bolt": bolt}
    for mat in mats:
        m = np.flatnonzero(material == mat)
        need = _NEEDS.get(Material(int(mat)), ("detail",))
        got = {k: ((a(m) if callable(a) else take(a, m)) if k in need else None) for k, a in inputs.items()}
        put(out, m, _material(Material(int(mat)), **got))  # type: ignore[arg-type]
    return out


# the inputs each material's texture uses (the others are not gathered)
_NEEDS: dict[Material, tuple[str, ...]] = {
    Material.CONCRETE: ("u", "v", "ax", "detail", "tone", "fp"), Material.STEEL_PAINT: ("detail", "tone"),
    Material.GALVANISED: ("detail", "bolt"), Material.GROUND: ("detail", "tone"), Material.ASPHALT: ("detail", "tone"),
}  # fmt: skip


def take(a: NDArray, idx: NDArray[np.intp]) -> NDArray:
    """a[..., idx] for 1-D or channel-first 2-D arrays (-1 is the last entry), one `np.take` per row.

    mode="wrap" is about twice as fast as the default (which buffers), and row by row beats
    fancy indexing and `np.take(..., axis=1)` on channel-first arrays.
    """
    if a.ndim == 1:
        return np.take(a, idx, mode="wrap")
    out = np.empty((a.shape[0], idx.shape[0]), a.dtype)
    for k in range(a.shape[0]):
        np.take(a[k], idx, out=out[k], mode="wrap")
    return out


def put(a: NDArray, idx: NDArray[np.intp], values: NDArray) -> None:
    """a[..., idx] = values for 1-D or channel-first 2-D arrays."""
    if a.ndim == 1:
        a[idx] = values
        return
    for k in range(a.shape[0]):
        a[k][idx] = values[k] if values.ndim == 2 else values


def _material(mat: Material, u: F32, v: F32, ax: NDArray[np.int8], detail: F32, tone: F32, fp: F32, bolt: NDArray[np.int32]) -> F32:  # noqa: C901
    """(3,N) albedo of one material (inputs it does not use may be None)."""
    fine, grain = detail[0], detail[1]
    mid, coarse = (tone[0], tone[1]) if tone is not None else (None, None)
    if mat == Material.CONCRETE:
        # formwork: boards of ~0.3 m (irregular widths, wavy joints), a tone per board, faint joints
        along = np.where(ax == 2, v, u)
        along += np.float32(0.03) * mid
        q = along
        q *= np.float32(1 / 0.3)
        qi = np.floor(q)
        frac = q - qi
        board = qi.astype(np.intp)
        board += 7919 * ax.astype(np.intp)
        board &= 1023
        tone_b = take(_BOARD_TONE, board)
        dist = np.minimum(frac, 1 - frac)
        dist *= np.float32(0.3)  # metres to the nearest joint
        dist *= dist
        strength = take(_BOARD_JOINT, board)
        width = np.float32(0.002) + fp
        width *= width
        dist /= width
        dist *= np.float32(-1)
        np.exp(dist, out=dist)
        dist *= strength
        line = 1 - dist
        base = _mix((0.50, 0.49, 0.46), (0.38, 0.38, 0.37), 0.5 + 0.3 * mid)
        shade = tone_b * line
        shade *= 1 + 0.20 * fine + 0.12 * grain + 0.06 * coarse
        dirt = np.clip(0.45 * mid + 0.15 * grain - 0.45, 0, 0.6)
        shade *= 1 - 0.45 * dirt
        base *= shade
        return base
    if mat == Material.STEEL_PAINT:
        wear = np.clip((mid * 0.6 + coarse * 0.3 + 0.3 * grain - 0.85) * 2.0, 0, 1)
        paint = _mix((0.36, 0.42, 0.44), (0.28, 0.32, 0.33), 0.5 + 0.3 * coarse + 0.15 * mid)
        # Worn topcoat shows grey primer and dark mill scale, not rust: rust on steel is a labelled defect
        # (corrosion), and unlabelled orange wear would contradict the detector's labels.
        rust = _mix((0.50, 0.50, 0.48), (0.17, 0.18, 0.19), 0.5 + 0.5 * fine)
        grime = 1 + 0.16 * grain + 0.12 * fine
        rust -= paint
        rust *= wear
        paint += rust
        paint *= grime
        return paint
    if mat == Material.GALVANISED:
        # weathered hot-dip zinc: darker grey, a tint per bolt, some with rust
        bi = np.maximum(bolt, 0) & 1023
        hb = take(_BOLT_TINT, bi)
        base = _mix((0.34, 0.34, 0.33), (0.22, 0.21, 0.20), 0.5 + 0.35 * grain + 0.25 * fine + 0.4 * hb)
        rusty = take(_BOLT_RUST, bi) * np.clip(0.5 + 0.6 * fine, 0, 1)
        return base * (1 - rusty) + np.array([0.30, 0.14, 0.06], np.float32)[:, None] * rusty
    if mat == Material.GROUND:
        # ground at its own (larger) scale: grass clumps, soil patches, gravel
        grass = np.clip(0.5 + 0.6 * mid + 0.3 * coarse, 0, 1)
        base = _mix(GROUND_SOIL, GROUND_GRASS, grass)
        return base * (1 + 0.30 * fine + 0.25 * grain)
    if mat == Material.ASPHALT:
        return np.broadcast_to(0.10 * (1 + 0.3 * fine + 0.1 * mid), (3, fine.shape[0])).astype(np.float32)
    if mat == Material.ELASTOMER:
        return np.broadcast_to(0.06 * (1 + 0.2 * grain), (3, fine.shape[0])).astype(np.float32)
    if mat == Material.REBAR:
        return _mix((0.30, 0.14, 0.06), (0.18, 0.09, 0.05), 0.5 + 0.5 * fine)
    return _mix((0.40, 0.39, 0.37), (0.28, 0.27, 0.26), 0.5 + 0.5 * grain)
