"""An orthoview's digital depth model (seed 002, Fig. 6: step 1 of orthoview.py) and the renderings that need
no image: one ray per pixel along the view direction, cast on the surface (the mapper's ray caster); each pixel
gets its surface point, normal, depth and triangle. Grey shading and vertex colours are drawn from it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .orthoframes import ViewFrame
from .surface import Surface

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

CHUNK = 1 << 20  # rays cast per call


@dataclass
class DepthModel:
    """What each pixel of a view sees: hit mask, surface point (ENU), unit normal, depth along the view
    direction relative to the plane (NaN where empty), and triangle (-1)."""

    frame: ViewFrame
    hit: BoolArray  # (h, w)
    points: NDArray[np.float32]  # (h, w, 3)
    normals: NDArray[np.float32]
    depth: NDArray[np.float32]
    triangle: IntArray

    @property
    def coverage(self) -> float:
        return float(self.hit.mean()) if self.hit.size else 0.0


def depth_model(surface: Surface, frame: ViewFrame, *, start_m: float, progress: Callable[[float], None] | None = None
                ) -> DepthModel:
    """Cast one ray per pixel from `start_m` (depth relative to the plane) along the view direction, to
    `frame.far_m` at most."""
    h, w = frame.height_px, frame.width_px
    start = max(start_m, frame.near_m)
    pts = np.full((h, w, 3), np.nan, np.float32)
    nrm = np.zeros((h, w, 3), np.float32)
    dep = np.full((h, w), np.nan, np.float32)
    tri = np.full((h, w), -1, np.int64)
    rows_per = max(1, CHUNK // max(w, 1))
    f = frame.forward
    for r0 in range(0, h, rows_per):
        rows = slice(r0, min(h, r0 + rows_per))
        o = (frame.pixel_centres(rows) + start * f).reshape(-1, 3)
        d = np.broadcast_to(f, o.shape)
        t, prim, n = surface.cast(o, np.ascontiguousarray(d))
        ok = np.isfinite(t) & (start + t <= frame.far_m)
        k = rows.stop - rows.start
        p = o + d * np.where(ok, t, np.nan)[:, None]
        pts[rows] = p.reshape(k, w, 3)
        nrm[rows] = np.where(ok[:, None], n, 0).reshape(k, w, 3)
        dep[rows] = np.where(ok, start + t, np.nan).reshape(k, w)
        tri[rows] = np.where(ok, prim, -1).reshape(k, w)
        if progress:
            progress(rows.stop / h)
    return DepthModel(frame, np.isfinite(dep), pts, nrm, dep, tri)


def shaded(model: DepthModel, light: FloatArray | None = None) -> NDArray[np.uint8]:
    """A grey shaded rendering of the depth model (Lambert on the normals, light over the viewer's shoulder)."""
    f = model.frame
    lvec = light if light is not None else -(f.forward + 0.4 * f.down - 0.3 * f.right)
    lvec = lvec / np.linalg.norm(lvec)
    lam = np.abs(model.normals.astype(np.float64) @ lvec)
    g = np.where(model.hit, 40 + 200 * lam, 0).astype(np.uint8)
    return np.repeat(g[:, :, None], 3, axis=2)


def vertex_coloured(model: DepthModel, surface: Surface, colours: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """Colours of the surface's vertices (V, 3) interpolated at each pixel's hit (barycentric on its triangle)."""
    h, w = model.hit.shape
    out = np.zeros((h * w, 3), np.uint8)
    tri = model.triangle.ravel()
    ok = tri >= 0
    if not ok.any():
        return out.reshape(h, w, 3)
    f = surface.faces[tri[ok]]
    a, b, c = (surface.vertices[f[:, i]] for i in range(3))
    p = model.points.reshape(-1, 3)[ok].astype(np.float64)
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    den = np.where(np.abs(d00 * d11 - d01 * d01) > 1e-18, d00 * d11 - d01 * d01, 1.0)
    wb = np.clip((d11 * d20 - d01 * d21) / den, 0, 1)
    wc = np.clip((d00 * d21 - d01 * d20) / den, 0, 1)
    wa = np.clip(1 - wb - wc, 0, 1)
    col = colours[f[:, 0]] * wa[:, None] + colours[f[:, 1]] * wb[:, None] + colours[f[:, 2]] * wc[:, None]
    out[ok] = np.clip(col, 0, 255).astype(np.uint8)
    return out.reshape(h, w, 3)
