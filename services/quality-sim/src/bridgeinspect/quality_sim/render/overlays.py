"""Defect overlays of the renderer: each defect's texture drawn inside its screen rectangle only (Renderer's part)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..twin.bridges import Bridge
from ..twin.meshing import FloatArray
from .cameras import Camera, Pose
from .rays import F32, _dot3, _Geo
from .textures import take

# How much of the light a crack's gap takes where it covers a whole pixel: its inside is in deep shade.
CRACK_CONTRAST = 0.85


class DefectOverlayMixin:
    """Renderer's defect overlays (the renderer holds the bridge and the tables declared here)."""

    if TYPE_CHECKING:
        bridge: Bridge
        bank: Any
        _elem: NDArray[np.int32]  # element id per face
        _rects: dict[int, tuple[float, float, float, float] | None]  # defect screen rectangles of the frame
        _defect_corners: dict[int, F32]
        _eye: F32  # the frame's camera centre (3,): the rays' directions at the hits

    def _overlay_defects(self, alb: F32, dtex: NDArray[np.int32], geo: _Geo) -> None:
        """Cracks, efflorescence and corrosion stains drawn into the albedo (3, M) of their surface.

        Candidates per defect: the hits inside the defect's screen rectangle (rows are sorted) on its element.
        """
        rows = (geo.py + np.float32(0.5)).astype(np.int32)
        cols = geo.px
        prim = geo.prim
        for did, rect in self._rects.items():
            d = self.bridge.defects[did]
            if rect is None:
                cand = np.arange(rows.size)
            else:
                x0, y0, x1, y1 = rect
                lo, hi = np.searchsorted(rows, y0, "left"), np.searchsorted(rows, y1, "right")
                if hi <= lo:
                    continue
                cand = np.arange(lo, hi)
                cand = cand[(cols[cand] >= x0) & (cols[cand] <= x1)]
            cand = cand[self._elem[prim[cand]] == d.element_id]
            if cand.size == 0:
                continue
            sf = self.bridge.surfaces[d.surface]
            pe = take(geo.p, cand)
            ne = take(geo.n, cand)
            rel = pe - sf.origin.astype(np.float32)[:, None]
            on = (np.abs(_dot3(rel, sf.normal)) < 0.08) & (_dot3(ne, sf.normal) > 0.7)
            if not on.any():
                continue
            idx = cand[on]
            rel = rel[:, on]
            uv = np.stack([_dot3(rel, sf.u), _dot3(rel, sf.v)], 1).astype(np.float64)
            u0, v0, u1, v1 = d.bbox_uv
            pad = 0.02
            inb = (uv[:, 0] > u0 - pad) & (uv[:, 0] < u1 + pad) & (uv[:, 1] > v0 - pad) & (uv[:, 1] < v1 + pad)
            if not inb.any():
                continue
            idx, uv = idx[inb], uv[inb]
            fp = geo.fp[idx]
            if d.cls == "crack":
                dist, seg = _polyline_nearest(uv, d.outline_uv)
                step = np.diff(d.outline_uv, axis=0)[seg]
                step /= np.maximum(np.linalg.norm(step, axis=1, keepdims=True), 1e-12)
                along = (np.outer(sf.u, step[:, 0]) + np.outer(sf.v, step[:, 1])).astype(np.float32)  # (3, M)
                ray = take(geo.p, idx) - self._eye[:, None]
                ray /= np.sqrt((ray * ray).sum(0))
                cover = crack_coverage(dist, d.width, _across_footprint(ray, take(geo.n, idx), along, take(geo.t, idx), fp))
                alb[:, idx] *= (1 - CRACK_CONTRAST * cover).astype(np.float32)
                lab = dist < np.maximum(d.width / 2, 0.75 * fp)
                dtex[idx[lab]] = d.id
            else:
                inside = d.inside(uv)
                if not inside.any():
                    continue
                ii = idx[inside]
                uvi = (uv[inside] * 1.3 + d.id).astype(np.float32)
                g = self.bank.detail.sample2(uvi[:, 0], uvi[:, 1], fp[inside])[1]
                if d.cls == "efflorescence":
                    a = np.clip(0.55 + 0.35 * g, 0, 1)
                    alb[:, ii] = alb[:, ii] * (1 - a) + np.array([0.86, 0.85, 0.80], np.float32)[:, None] * a
                else:
                    a = np.clip(0.7 + 0.3 * g, 0, 1)
                    rust = np.array([0.40, 0.18, 0.06], np.float32)[:, None] * (0.8 + 0.4 * np.clip(0.5 + g, 0, 1))
                    alb[:, ii] = alb[:, ii] * (1 - a) + rust * a
                dtex[ii] = d.id

    def _defect_rects(self, camera: Camera, pose: Pose, margin: float) -> dict[int, tuple[float, float, float, float] | None]:
        """Screen rectangle (with a margin) of each overlay defect in this view. A box that crosses the
        near plane is clipped to it and projected without distortion, widened by the camera's largest
        distortion shift (`margin`)."""
        out: dict[int, tuple[float, float, float, float] | None] = {}
        near = 0.05
        for did, corners in self._defect_corners.items():
            pc = pose.to_camera(corners.astype(np.float64))
            front = pc[:, 2] >= near
            if not front.any():
                continue
            if front.all():
                uv = camera.project(pc)
                pad = 3.0
            else:  # clip: the corners in front and where the segments to those behind cross the near plane
                a, b = pc[front], pc[~front]
                s = (near - a[:, None, 2]) / (b[None, :, 2] - a[:, None, 2])
                cut = (a[:, None] + s[..., None] * (b[None] - a[:, None])).reshape(-1, 3)
                q = np.concatenate([a, cut])
                uv = q[:, :2] / q[:, 2:3] * [camera.fx, camera.fy] + [camera.cx, camera.cy]
                pad = 3.0 + margin
            x0, y0 = uv.min(0) - pad
            x1, y1 = uv.max(0) + pad
            if x1 < 0 or y1 < 0 or x0 > camera.width or y0 > camera.height:
                continue
            out[did] = (float(x0), float(y0), float(x1), float(y1))
        return out


def crack_coverage(dist: FloatArray, width: float, footprint: NDArray[np.floating[Any]]) -> FloatArray:
    """Share (N,) of each pixel a crack covers: the overlap of the pixel's extent across the crack (`footprint`,
    metres on the surface, centred `dist` metres from the centreline) with the crack's `width` (metres), over the
    footprint. Summed over a pixel grid it gives the crack's area in pixels at any width or position, so a crack
    thinner than a pixel darkens its one or two pixels by its share of them (coverage x contrast) instead of
    vanishing."""
    dpx = dist / footprint
    half = 0.5 * width / footprint
    return np.clip(np.minimum(dpx + 0.5, half) - np.maximum(dpx - 0.5, -half), 0.0, 1.0)


def _across_footprint(ray: F32, normal: F32, along: F32, t: F32, fp: F32) -> F32:
    """A pixel's extent (metres, on the surface) across a crack running `along` (3, M unit, in the surface) seen
    along `ray` (3, M unit) on a face with `normal`: the pixel size at the hit's range over the foreshortening of
    the surface direction across the crack (|ray . normal| / |ray x along|). `fp` (the footprint along the
    steepest foreshortening, t x pixel angle / max(cos, 0.2)) gives the pixel size t x pixel angle back."""
    cos = np.abs((ray * normal).sum(0))
    size = fp * np.maximum(cos, np.float32(0.2))
    ra = (ray * along).sum(0)
    sin = np.sqrt(np.maximum(1 - ra * ra, np.float32(1e-6)))
    return size * sin / np.maximum(cos, np.float32(0.05))


def _polyline_nearest(pts: FloatArray, line: FloatArray) -> tuple[FloatArray, NDArray[np.intp]]:
    """Distance (N,) from points (N,2) to a polyline (K,2) and the nearest segment (N,)."""
    a = line[:-1][None]
    b = line[1:][None]
    p = pts[:, None]
    ab = b - a
    tt = np.clip(np.einsum("ijk,ijk->ij", p - a, ab) / np.maximum(np.einsum("ijk,ijk->ij", ab, ab), 1e-12), 0, 1)
    q = a + tt[..., None] * ab
    dd = np.sqrt(((p - q) ** 2).sum(-1))
    seg = dd.argmin(1)
    return dd[np.arange(len(pts)), seg], seg
