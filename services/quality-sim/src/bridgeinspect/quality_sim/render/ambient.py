"""Ambient light of the renderer: sky and ground bounce from cosine-weighted hemisphere rays on a quarter-
resolution grid (or analytic), filtered and looked up edge-aware per pixel (Renderer's part)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import cv2
import numpy as np
from numpy.typing import NDArray

from ..twin.meshing import Material
from .cameras import Camera
from .rays import F32, I64, _dot3, _Geo, _Grid, _View
from .settings import AMBIENT_RAYS, GRID, Lighting, RenderSettings
from .textures import MEAN_ALBEDO, put, take


class AmbientMixin:
    """Renderer's ambient light (the renderer holds the scene, textures and lighting declared here)."""

    if TYPE_CHECKING:
        lighting: Lighting
        bank: Any
        _fn_x: F32  # (3, faces + 1) face normals, channel-first, with the dummy entry
        _t1_x: F32  # (3, faces + 1) texture tangents
        _t2_x: F32
        _mat_x: I64  # (faces + 1,) material per face
        _mean_albedo: F32  # (3, materials)
        _sun: F32  # unit ENU vector towards the sun
        _sun_rgb: F32
        _sky_rgb: F32

        def _cast(self, o: F32, d: F32, n: int) -> tuple[F32, I64]: ...
        def _blocked(self, o: F32, d: F32, n: int) -> NDArray[np.bool_]: ...

    def _ambient(self, p: F32, n: F32, prim: I64, rot: F32) -> F32:
        """Ambient irradiance (3, M) at points (3, M) with normals (3, M): mean radiance over cosine-weighted rays."""
        k = AMBIENT_RAYS
        m = p.shape[1]
        if m == 0:
            return np.zeros((3, 0), np.float32)
        t1 = take(self._t1_x, prim)
        t2 = take(self._t2_x, prim)
        j = np.arange(k, dtype=np.float32)[:, None]
        r = np.sqrt((j + 0.5) / k)
        phi = (j + rot[None, :]) * np.float32(2 * np.pi / k) + np.float32(2.39996) * j  # (k, m)
        a = r * np.cos(phi)
        b = r * np.sin(phi)
        cz = np.sqrt(1 - r * r)
        d3 = np.empty((3, k, m), np.float32)
        for c in range(3):
            np.multiply(a, t1[c], out=d3[c])
            d3[c] += b * t2[c]
            d3[c] += cz * n[c]
        dirs = d3.reshape(3, k * m)
        o = n * np.float32(2e-3)
        o += p
        o = np.broadcast_to(o[:, None, :], (3, k, m)).reshape(3, k * m)
        th, ph = self._cast(o, dirs, k * m)
        # what the rays hit, through the dummy entry for misses (zero normal)
        nh = take(self._fn_x, ph)
        flip = _dot3(nh, dirs) > 0
        sgn = flip.astype(np.float32)
        sgn *= np.float32(-2)
        sgn += np.float32(1)
        nh *= sgn
        ndl = _dot3(nh, self._sun)
        lit = np.flatnonzero(ndl > 0)
        if lit.size:
            q = take(dirs, lit)
            q *= take(th, lit)
            q += take(o, lit)
            q += take(nh, lit) * np.float32(2e-3)
            ndl[lit[self._blocked(q, self._sun, lit.size)]] = 0
        np.maximum(ndl, 0, out=ndl)
        sky_w = nh[2] * np.float32(0.35)
        sky_w += np.float32(0.35)
        alb = take(self._mean_albedo, take(self._mat_x, ph))
        rad = self._sun_rgb[:, None] * ndl
        rad += self._sky_rgb[:, None] * sky_w
        rad *= alb
        miss = np.flatnonzero(ph < 0)
        if miss.size:
            dz = take(dirs[2], miss)
            far_ground = MEAN_ALBEDO[Material.GROUND] * (self._sun_rgb * max(float(self._sun[2]), 0.0) + self._sky_rgb)
            up = dz >= 0
            sky = self._sky_rgb[:, None] * (np.float32(0.55) + np.float32(0.675) * np.maximum(dz, 0))
            put(rad, miss, np.where(up, sky, far_ground[:, None].astype(np.float32)))
        return rad.reshape(3, k, m).mean(1)

    def _analytic_ambient(self, n: F32) -> F32:
        li = self.lighting
        up = np.float32(0.5) + np.float32(0.5) * n[2]
        return np.asarray(li.sky, np.float32)[:, None] * up + np.asarray(li.bounce, np.float32)[:, None] * (1 - up)

    def _grid(self, view: _View, geo: _Geo, n_rays: int, st: RenderSettings, camera: Camera) -> _Grid:
        w, h = camera.width, camera.height
        gw, gh = len(range(GRID // 2, w, GRID)), len(range(GRID // 2, h, GRID))
        gidx = view.gidx
        if geo.idx.size == n_rays:
            gp = gidx
        else:
            pos = np.full(n_rays, -1, np.intp)
            pos[geo.idx] = np.arange(geo.idx.size)
            gp = pos[gidx]
        ok = np.flatnonzero(gp >= 0)
        g = geo.take(gp[ok])
        vals = np.zeros((5, gidx.size), np.float32)
        key = np.full(gidx.size, -1, np.int64)
        key[ok] = g.key
        put(vals[3:], ok, self.bank.tone.sample2(g.u, g.v, g.fp * GRID))
        if st.sky_visibility:
            ii, jj = np.divmod(ok, gw)
            rot = ((ii % 3) * 3 + (jj % 3)).astype(np.float32) / 9.0  # 3x3 interleaved rotations
            put(vals[:3], ok, self._ambient(g.p, g.n, g.prim, rot))
            amb, key2 = vals[:3].reshape(3, gh, gw), key.reshape(gh, gw)
            # 3x3 edge-aware box filter (same key only)
            acc = np.zeros_like(amb)
            cnt = np.zeros((gh, gw), np.float32)
            kp = np.pad(key2, 1, constant_values=-2)
            ap = np.pad(amb, ((0, 0), (1, 1), (1, 1)))
            for dy in range(3):
                for dx in range(3):
                    same = kp[dy : dy + gh, dx : dx + gw] == key2
                    acc += ap[:, dy : dy + gh, dx : dx + gw] * same
                    cnt += same
            acc /= np.maximum(cnt, 1)
            vals[:3] = acc.reshape(3, -1)
        else:
            put(vals[:3], ok, self._analytic_ambient(g.n))
        k = key.reshape(gh, gw)
        uni = np.where((k[:-1, :-1] == k[1:, :-1]) & (k[:-1, :-1] == k[:-1, 1:]) & (k[:-1, :-1] == k[1:, 1:]), k[:-1, :-1], -3)
        return _Grid(vals.reshape(5, gh, gw), k, uni)

    def _lookup_fast(self, grid: _Grid, geo: _Geo, view: _View, camera: Camera) -> tuple[F32, F32, NDArray[np.bool_]]:
        """Upsampling for primary hits (integer pixel centres): plain bilinear resampling of the whole grid
        (OpenCV) where the four grid samples around a pixel share its key, the edge-aware lookup elsewhere."""
        w, h = camera.width, camera.height
        m = np.array([[1 / GRID, 0, -(GRID // 2) / GRID], [0, 1 / GRID, -(GRID // 2) / GRID]], np.float64)
        flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
        for c in range(5):
            cv2.warpAffine(grid.vals[c], m, (w, h), dst=view.warp[c], flags=flags, borderMode=cv2.BORDER_REPLICATE)
        vals = view.warp.reshape(5, -1)
        full = geo.idx.size == w * h
        if full:
            cells = view.cell
        else:
            vals = take(vals, geo.idx)
            cells = take(view.cell, geo.idx)
        ok = take(grid.uni.ravel(), cells) == geo.key
        a, t = vals[:3], vals[3:]
        bad = np.flatnonzero(~ok)
        found = np.ones(geo.idx.size, bool)
        if bad.size:
            ab, tb, fb = self._lookup(grid, take(geo.px, bad), take(geo.py, bad), take(geo.key, bad))
            put(a, bad, ab)
            put(t, bad, tb)
            found[bad] = fb
        return a, t, found

    def _lookup(self, grid: _Grid, px: F32, py: F32, key: NDArray[np.int64]) -> tuple[F32, F32, NDArray[np.bool_]]:
        """Edge-aware bilinear upsampling of the grid to points: ambient (3,N), tone (2,N), found (N,)."""
        gh, gw = grid.key.shape
        fx = (px - GRID // 2) / np.float32(GRID)
        fy = (py - GRID // 2) / np.float32(GRID)
        x0 = np.clip(np.floor(fx), 0, gw - 2).astype(np.intp)
        y0 = np.clip(np.floor(fy), 0, gh - 2).astype(np.intp)
        ax_ = np.clip(fx - x0, 0, 1)
        ay_ = np.clip(fy - y0, 0, 1)
        keys = grid.key.ravel()
        vals = grid.vals.reshape(5, -1)
        base = y0 * gw + x0
        acc = np.zeros((5, px.size), np.float32)
        wsum = np.zeros(px.size, np.float32)
        for off, wgt in ((0, (1 - ax_) * (1 - ay_)), (1, ax_ * (1 - ay_)), (gw, (1 - ax_) * ay_), (gw + 1, ax_ * ay_)):
            j = base + off
            wk = (wgt + np.float32(1e-4)) * (take(keys, j) == key)
            acc += take(vals, j) * wk
            wsum += wk
        found = wsum > 0
        acc *= 1 / np.maximum(wsum, np.float32(1e-12))
        return acc[:3], acc[3:], found

    # --- shading ----------------------------------------------------------------------------------
