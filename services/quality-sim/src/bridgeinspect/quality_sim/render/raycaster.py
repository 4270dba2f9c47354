"""CPU ray-cast renderer over open3d's RaycastingScene: sun with cast shadows, sky and ground-bounce
ambient from hemisphere rays, procedural textures and defect overlays, edge anti-aliasing, fixed or
auto exposure, sensor noise, optional motion blur.

Per frame: one primary ray per pixel; a sun shadow ray per sunlit pixel; ambient light (sky
radiance where a hemisphere ray escapes, the sunlit or shaded radiance of what it hits otherwise:
this gives the darker middle and brighter edges of a deck soffit and dark bolt holes) evaluated
with `AMBIENT_RAYS` cosine-weighted rays at quarter resolution, filtered and upsampled with an
edge-aware (element, bolt and face orientation) filter, together with the smooth `tone` texture
layer; the fine `detail` texture at every pixel; two extra samples on pixels whose neighbours
belong to another element, bolt or face orientation (anti-aliasing).

Units: metres; radiometry is relative (sun irradiance 1). Images are sRGB uint8. All per-pixel
arithmetic is float32.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import cv2
import numpy as np
import open3d as o3d
import open3d.core as o3c
from numpy.typing import NDArray

from ..twin.bridges import Bridge
from ..twin.defects import Defect
from ..twin.meshing import FloatArray, Material
from .cameras import Camera, Pose
from .textures import MEAN_ALBEDO, albedo, surface_uv, texture_bank

F32 = NDArray[np.float32]
SKY_TOP = np.array([0.55, 0.70, 1.00], np.float32)
SKY_HORIZON = np.array([0.85, 0.90, 1.00], np.float32)
AMBIENT_RAYS = 4  # per quarter-resolution sample; a 3x3 filter makes it 36 directions in effect
GRID = 4  # ambient / tone grid step in pixels
_MISS = 4294967295
_SRGB_LUT = np.clip(
    np.round(255 * np.where((x := np.linspace(0, 1, 16384)) <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)), 0, 255
).astype(np.uint8)


@dataclass(frozen=True)
class Lighting:
    """Sun direction (azimuth clockwise from north, elevation, degrees) and relative intensities."""

    sun_azimuth_deg: float = 140.0
    sun_elevation_deg: float = 48.0
    sun: tuple[float, float, float] = (1.0, 0.96, 0.88)
    sky: tuple[float, float, float] = (0.30, 0.36, 0.46)  # irradiance on an open, upward face
    bounce: tuple[float, float, float] = (0.16, 0.15, 0.11)  # kept for compatibility (bounce is ray traced)

    @property
    def sun_direction(self) -> FloatArray:
        """Unit ENU vector towards the sun."""
        az, el = np.radians(self.sun_azimuth_deg), np.radians(self.sun_elevation_deg)
        return np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])


@dataclass(frozen=True)
class RenderSettings:
    """What the renderer does per frame."""

    shadows: bool = True
    sky_visibility: bool = True  # ray-traced ambient (sky, ground bounce); False: analytic ambient
    antialias: bool = True
    exposure_ev: float | None = None  # None: auto exposure (median luminance to mid grey); set one per capture
    noise: float = 0.01  # read noise std, fraction of full scale; shot noise scales with it
    motion_blur_m: tuple[float, float, float] | None = None  # camera displacement during exposure (ENU m)
    motion_samples: int = 4
    depth: bool = True
    seed: int = 0  # noise seed


@dataclass
class Frame:
    """One rendered image with per-pixel ground truth (pixel centres at integer OpenCV coordinates)."""

    image: NDArray[np.uint8]  # (H, W, 3) sRGB
    depth: NDArray[np.float32]  # (H, W) z-depth along the optical axis, metres; inf where nothing was hit
    element_id: NDArray[np.int32]  # (H, W), -1 for sky
    bolt_id: NDArray[np.int32]  # (H, W), -1 where no bolt
    defect_id: NDArray[np.int32]  # (H, W), -1 where no defect; a defect under another shows the top one
    exposure_ev: float = 0.0
    rays_cast: int = 0


@dataclass
class _Hits:
    t: NDArray[np.float32]
    prim: NDArray[np.int64]
    normal: NDArray[np.float32]
    rgb: NDArray[np.float32] = field(default_factory=lambda: np.zeros((0, 3), np.float32))
    defect: NDArray[np.int32] = field(default_factory=lambda: np.zeros(0, np.int32))


@dataclass
class _Geo:
    """Surface attributes of the rays that hit something (all arrays over hits)."""

    idx: NDArray[np.int64]  # index of the ray in its batch
    px: F32  # pixel coordinates (for the ambient grid)
    py: F32
    t: F32
    p: F32  # ENU hit point
    n: F32  # ENU unit normal facing the camera
    u: F32  # texture coordinates (metres)
    v: F32
    ax: NDArray[np.int8]
    key: NDArray[np.int64]  # element, bolt and facing-axis code (edge-aware filters, anti-aliasing)
    fp: F32  # footprint, metres per pixel
    prim: NDArray[np.int64]

    def take(self, sel: NDArray[np.int64]) -> _Geo:
        return _Geo(**{k: getattr(self, k)[sel] for k in self.__dataclass_fields__})


@dataclass
class _Grid:
    """Quarter-resolution ambient light and tone texture with their keys."""

    amb: F32  # (gh, gw, 3)
    tone: F32  # (gh, gw, 2)
    key: NDArray[np.int64]  # (gh, gw), -1 where the sample saw the sky


_POOL: ThreadPoolExecutor | None = None
_THREADS = os.environ.get("QS_RENDER_THREADS", "1") != "0"


def _forget_pool() -> None:  # a forked worker must not reuse the parent's (thread-less) pool
    global _POOL
    _POOL = None


os.register_at_fork(after_in_child=_forget_pool)


def _pool() -> ThreadPoolExecutor:
    global _POOL
    if _POOL is None:
        _POOL = ThreadPoolExecutor(max(1, min(2, os.cpu_count() or 1)))
    return _POOL


class Renderer:
    """Renders a Bridge; build one per process (the scene is not picklable)."""

    def __init__(self, bridge: Bridge, *, lighting: Lighting | None = None, texture_seed: int = 0) -> None:
        self.bridge = bridge
        self.lighting = lighting or Lighting()
        m = bridge.mesh
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3c.Tensor(m.vertices.astype(np.float32)), o3c.Tensor(m.faces.astype(np.uint32)))
        self.bank = texture_bank(texture_seed)
        self._ray_cache: dict[tuple, tuple[F32, F32, F32]] = {}
        self._defects_by_element: dict[int, list[Defect]] = {}
        for d in bridge.defects:
            if d.cls in ("crack", "efflorescence", "corrosion"):
                self._defects_by_element.setdefault(d.element_id, []).append(d)
        # per-face constants
        fn = m.face_normals().astype(np.float32)
        self._fn = fn
        self._rot = bridge.rotation.astype(np.float32)
        fnb = fn @ self._rot
        helper = np.where(np.abs(fn[:, 2:3]) < 0.9, np.array([0, 0, 1], np.float32), np.array([1, 0, 0], np.float32))
        t1 = np.cross(fn, helper)
        self._t1 = (t1 / np.maximum(np.linalg.norm(t1, axis=1, keepdims=True), 1e-9)).astype(np.float32)
        self._t2 = np.cross(fn, self._t1).astype(np.float32)
        self._ax = np.argmax(np.abs(fnb), axis=1).astype(np.int8)
        self._mat = m.materials.astype(np.int32)
        self._elem = m.element_ids.astype(np.int32)
        self._bolt = m.bolt_ids.astype(np.int32)
        self._dface = m.defect_ids.astype(np.int32)
        self._elem_x = np.append(self._elem, -1).astype(np.int32)
        self._bolt_x = np.append(self._bolt, -1).astype(np.int32)
        # element, bolt, dominant axis and its sign: flipping the normal (back face) toggles the last bit
        ax_sign = (np.take_along_axis(fnb, self._ax[:, None].astype(np.int64), 1)[:, 0] > 0).astype(np.int64)
        self._face_key = ((self._elem.astype(np.int64) + 1) * 65536 + (self._bolt.astype(np.int64) + 1)) * 8 + self._ax.astype(np.int64) * 2 + ax_sign
        self._defect_corners: dict[int, F32] = {}
        for ds in self._defects_by_element.values():
            for d in ds:
                sf = bridge.surfaces[d.surface]
                u0, v0, u1, v1 = d.bbox_uv
                c2 = np.array([[u0, v0], [u1, v0], [u0, v1], [u1, v1]]) + np.array([[-1, -1], [1, -1], [-1, 1], [1, 1]]) * 0.03
                c3 = sf.to_3d(c2)
                nn = sf.normal / np.linalg.norm(sf.normal)
                self._defect_corners[d.id] = np.concatenate([c3 + 0.08 * nn, c3 - 0.08 * nn]).astype(np.float32)
        self._rects: dict[int, tuple[float, float, float, float] | None] = {}
        self._has_overlay = np.zeros(len(bridge.elements) + 1, bool)
        self._has_overlay[list(self._defects_by_element)] = True
        sd = self.lighting.sun_direction
        self._sun = sd.astype(np.float32)
        self._sun_b = (sd @ bridge.rotation).astype(np.float32)
        self.rays_cast = 0

    # --- rays -------------------------------------------------------------------------------------
    def camera_rays(self, camera: Camera) -> NDArray[np.float32]:
        """(H*W, 3) unit directions in the camera frame for pixel centres (cached per camera)."""
        return self._rays(camera)[0]

    def _rays(self, camera: Camera) -> tuple[F32, F32, F32]:
        key = (camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy, tuple(camera.dist))
        if key not in self._ray_cache:
            u, v = np.meshgrid(np.arange(camera.width, dtype=np.float64), np.arange(camera.height, dtype=np.float64))
            g = camera.pixel_rays(np.stack([u.ravel(), v.ravel()], 1)).astype(np.float32)
            grid = g.reshape(camera.height, camera.width, 3)
            du = np.diff(grid, axis=1, append=grid[:, -1:] * 2 - grid[:, -2:-1]).reshape(-1, 3)
            dv = np.diff(grid, axis=0, append=grid[-1:] * 2 - grid[-2:-1]).reshape(-1, 3)
            self._ray_cache[key] = (g, du, dv)
        return self._ray_cache[key]

    def _pixels(self, camera: Camera) -> tuple[F32, F32]:
        key = ("px", camera.width, camera.height)
        if key not in self._ray_cache:
            ar = np.arange(camera.width * camera.height)
            self._ray_cache[key] = ((ar % camera.width).astype(np.float32), (ar // camera.width).astype(np.float32), None)  # type: ignore[assignment]
        return self._ray_cache[key][:2]

    def cast(self, origins: FloatArray, dirs: FloatArray) -> _Hits:
        """Closest hits of rays (N,3 origins, N,3 unit directions)."""
        rays = np.empty((dirs.shape[0], 6), np.float32)
        rays[:, :3] = origins
        rays[:, 3:] = dirs
        r = self.scene.cast_rays(o3c.Tensor.from_numpy(rays))
        self.rays_cast += rays.shape[0]
        prim = r["primitive_ids"].numpy().astype(np.int64)
        prim[prim == _MISS] = -1
        return _Hits(r["t_hit"].numpy(), prim, r["primitive_normals"].numpy())

    def _cast_prim(self, origins: FloatArray, dirs: F32) -> tuple[F32, NDArray[np.int64]]:
        rays = np.empty((dirs.shape[0], 6), np.float32)
        rays[:, :3] = origins
        rays[:, 3:] = dirs
        r = self.scene.cast_rays(o3c.Tensor.from_numpy(rays))
        self.rays_cast += rays.shape[0]
        prim = r["primitive_ids"].numpy().astype(np.int64)
        prim[prim == _MISS] = -1
        return r["t_hit"].numpy(), prim

    def occluded(self, origins: FloatArray, dirs: FloatArray) -> NDArray[np.bool_]:
        """Whether rays from origins along dirs hit anything."""
        if origins.shape[0] == 0:
            return np.zeros(0, bool)
        rays = np.empty((origins.shape[0], 6), np.float32)
        rays[:, :3] = origins
        rays[:, 3:] = dirs
        self.rays_cast += rays.shape[0]
        return self.scene.test_occlusions(o3c.Tensor.from_numpy(rays), tnear=0.0, tfar=1e4).numpy().astype(bool)

    # --- geometry ---------------------------------------------------------------------------------
    def _geometry(self, origin: F32, dirs: F32, t: F32, prim: NDArray[np.int64], px: F32, py: F32, pixel_angle: float) -> _Geo:
        idx = np.flatnonzero(prim >= 0)
        pr = prim[idx]
        tt = t[idx]
        d = np.take(dirs, idx, axis=0)
        n = np.take(self._fn, pr, axis=0)
        dn = n[:, 0] * d[:, 0]
        dn += n[:, 1] * d[:, 1]
        dn += n[:, 2] * d[:, 2]
        flip = dn > 0
        n *= np.where(flip, np.float32(-1), np.float32(1))[:, None]
        cosv = np.abs(dn)
        p = d * tt[:, None]
        p += origin
        fp = tt * np.float32(pixel_angle)
        fp /= np.maximum(cosv, np.float32(0.2))
        pb = p @ self._rot
        ax = np.take(self._ax, pr)
        u, v = surface_uv(pb, ax)
        gnd = np.flatnonzero(np.take(self._mat, pr) == Material.GROUND)
        if gnd.size:  # the ground at a larger scale than the structure
            u[gnd] = u[gnd] * np.float32(0.45) + np.float32(13.1)
            v[gnd] = v[gnd] * np.float32(0.45) - np.float32(7.7)
        key = np.take(self._face_key, pr) ^ flip
        return _Geo(idx, np.take(px, idx), np.take(py, idx), tt, p, n, u, v, ax, key, fp, pr)

    # --- ambient ----------------------------------------------------------------------------------
    def _ambient(self, p: F32, n: F32, prim: NDArray[np.int64], rot: F32) -> F32:
        """Ambient irradiance (N,3) at points with normals: mean radiance over cosine-weighted rays."""
        k = AMBIENT_RAYS
        m = p.shape[0]
        if m == 0:
            return np.zeros((0, 3), np.float32)
        li = self.lighting
        t1 = np.take(self._t1, prim, axis=0)
        t2 = np.take(self._t2, prim, axis=0)
        j = np.arange(k, dtype=np.float32)
        r = np.sqrt((j + 0.5) / k)[None, :]
        phi = 2 * np.pi * (j[None, :] + rot[:, None]) / k + 2.39996 * j[None, :]
        cz = np.sqrt(1 - r * r)
        dirs = (r * np.cos(phi))[..., None] * t1[:, None] + (r * np.sin(phi))[..., None] * t2[:, None] + cz[..., None] * n[:, None]
        dirs = dirs.reshape(-1, 3).astype(np.float32)
        o = np.repeat(p + n * np.float32(2e-3), k, 0)
        th, ph = self._cast_prim(o, dirs)
        sky = np.asarray(li.sky, np.float32)
        sun = np.asarray(li.sun, np.float32)
        rad = np.empty((m * k, 3), np.float32)
        miss = ph < 0
        dz = dirs[miss, 2]
        far_ground = MEAN_ALBEDO[Material.GROUND] * (sun * max(float(self._sun[2]), 0.0) + sky)
        rad[miss] = np.where((dz >= 0)[:, None], sky * (0.55 + 0.675 * np.maximum(dz, 0))[:, None], far_ground)
        hi = np.flatnonzero(~miss)
        if hi.size:
            pr = ph[hi]
            nh = self._fn[pr]
            dd = dirs[hi]
            flip = (nh * dd).sum(1) > 0
            nh[flip] *= -1
            ndl = nh @ self._sun
            lit = np.flatnonzero(ndl > 0)
            vis = np.zeros(hi.size, np.float32)
            if lit.size:
                q = o[hi[lit]] + dd[lit] * th[hi[lit], None] + nh[lit] * np.float32(2e-3)
                vis[lit] = ~self.occluded(q, np.broadcast_to(self._sun, q.shape))
            irr = np.outer(np.maximum(ndl, 0) * vis, sun) + np.outer(0.35 + 0.35 * nh[:, 2], sky)
            rad[hi] = MEAN_ALBEDO[self._mat[pr]] * irr
        return rad.reshape(m, k, 3).mean(1)

    def _analytic_ambient(self, n: F32) -> F32:
        li = self.lighting
        return np.outer(0.5 + 0.5 * n[:, 2], np.asarray(li.sky, np.float32)) + np.outer(0.5 - 0.5 * n[:, 2], np.asarray(li.bounce, np.float32))

    def _grid(self, camera: Camera, geo: _Geo, n_rays: int, st: RenderSettings) -> _Grid:
        w, h = camera.width, camera.height
        gx = np.arange(GRID // 2, w, GRID)
        gy = np.arange(GRID // 2, h, GRID)
        gidx = (gy[:, None] * w + gx[None, :]).ravel()
        pos = np.full(n_rays, -1, np.int64)
        pos[geo.idx] = np.arange(geo.idx.size)
        gp = pos[gidx]
        ok = np.flatnonzero(gp >= 0)
        g = geo.take(gp[ok])
        amb = np.zeros((gidx.size, 3), np.float32)
        tone = np.zeros((gidx.size, 2), np.float32)
        key = np.full(gidx.size, -1, np.int64)
        key[ok] = g.key
        tone[ok] = self.bank.tone.sample(g.u, g.v, g.fp * GRID)
        gh, gw = gy.size, gx.size
        if st.sky_visibility:
            ii, jj = np.divmod(ok, gw)
            rot = ((ii % 3) * 3 + (jj % 3)).astype(np.float32) / 9.0  # 3x3 interleaved rotations
            amb[ok] = self._ambient(g.p, g.n, g.prim, rot)
            amb, key2 = amb.reshape(gh, gw, 3), key.reshape(gh, gw)
            # 3x3 edge-aware box filter (same key only)
            acc = np.zeros_like(amb)
            cnt = np.zeros((gh, gw, 1), np.float32)
            kp = np.pad(key2, 1, constant_values=-2)
            ap = np.pad(amb, ((1, 1), (1, 1), (0, 0)))
            for dy in range(3):
                for dx in range(3):
                    same = (kp[dy : dy + gh, dx : dx + gw] == key2)[..., None]
                    acc += ap[dy : dy + gh, dx : dx + gw] * same
                    cnt += same
            amb = acc / np.maximum(cnt, 1)
        else:
            amb[ok] = self._analytic_ambient(g.n)
            amb = amb.reshape(gh, gw, 3)
        return _Grid(amb, tone.reshape(gh, gw, 2), key.reshape(gh, gw))

    def _lookup_fast(self, grid: _Grid, geo: _Geo, camera: Camera) -> tuple[F32, F32, NDArray[np.bool_]]:
        """Upsampling for primary hits (integer pixel centres): plain bilinear resampling of the whole grid
        (OpenCV) where the four grid samples around a pixel share its key, the edge-aware lookup elsewhere."""
        gh, gw = grid.key.shape
        w, h = camera.width, camera.height
        m = np.array([[1 / GRID, 0, -(GRID // 2) / GRID], [0, 1 / GRID, -(GRID // 2) / GRID]], np.float64)
        flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
        amb = cv2.warpAffine(grid.amb, m, (w, h), flags=flags, borderMode=cv2.BORDER_REPLICATE).reshape(-1, 3)
        tone = cv2.warpAffine(np.ascontiguousarray(grid.tone), m, (w, h), flags=flags, borderMode=cv2.BORDER_REPLICATE).reshape(-1, 2)
        k = grid.key
        uni = np.where((k[:-1, :-1] == k[1:, :-1]) & (k[:-1, :-1] == k[:-1, 1:]) & (k[:-1, :-1] == k[1:, 1:]), k[:-1, :-1], -3)
        cx = np.clip((np.arange(w) - GRID // 2) // GRID, 0, gw - 2)
        cy = np.clip((np.arange(h) - GRID // 2) // GRID, 0, gh - 2)
        cell = (cy[:, None] * (gw - 1) + cx[None, :]).ravel()
        ok = np.take(uni.ravel(), np.take(cell, geo.idx)) == geo.key
        a = np.take(amb, geo.idx, axis=0)
        t = np.take(tone, geo.idx, axis=0)
        bad = np.flatnonzero(~ok)
        found = np.ones(geo.idx.size, bool)
        if bad.size:
            a[bad], t[bad], found[bad] = self._lookup(grid, geo.take(bad))
        return a, t, found

    def _lookup(self, grid: _Grid, geo: _Geo) -> tuple[F32, F32, NDArray[np.bool_]]:
        """Edge-aware bilinear upsampling of the grid to the hits: ambient (N,3), tone (N,2), found (N,)."""
        gh, gw = grid.key.shape
        fx = (geo.px - GRID // 2) / np.float32(GRID)
        fy = (geo.py - GRID // 2) / np.float32(GRID)
        x0 = np.clip(np.floor(fx), 0, gw - 2).astype(np.int32)
        y0 = np.clip(np.floor(fy), 0, gh - 2).astype(np.int32)
        ax_ = np.clip(fx - x0, 0, 1)
        ay_ = np.clip(fy - y0, 0, 1)
        keys = grid.key.ravel()
        vals = np.concatenate([grid.amb.reshape(-1, 3), grid.tone.reshape(-1, 2)], 1)
        base = y0 * gw + x0
        acc = np.zeros((geo.px.size, 5), np.float32)
        wsum = np.zeros(geo.px.size, np.float32)
        for off, wgt in ((0, (1 - ax_) * (1 - ay_)), (1, ax_ * (1 - ay_)), (gw, (1 - ax_) * ay_), (gw + 1, ax_ * ay_)):
            j = base + off
            wk = (wgt + np.float32(1e-4)) * (np.take(keys, j) == geo.key)
            acc += np.take(vals, j, axis=0) * wk[:, None]
            wsum += wk
        found = wsum > 0
        acc *= (1 / np.maximum(wsum, np.float32(1e-12)))[:, None]
        return acc[:, :3], acc[:, 3:], found

    # --- shading ----------------------------------------------------------------------------------
    def _shade(self, geo: _Geo, grid: _Grid, st: RenderSettings, camera: Camera | None = None) -> tuple[F32, NDArray[np.int32]]:
        """Linear RGB (N,3) and texture-defect ids of hits."""
        nh = geo.idx.size
        ndl = geo.n @ self._sun
        vis = (ndl > 0).astype(np.float32)
        if st.shadows:
            lit = np.flatnonzero(ndl > 0)
            if lit.size:
                o = geo.p[lit] + geo.n[lit] * (np.float32(1e-3) + np.float32(1e-4) * geo.t[lit])[:, None]
                vis[lit] = ~self.occluded(o, np.broadcast_to(self._sun, o.shape))
        sun_term = np.maximum(ndl, 0) * vis
        amb, tone, found = self._lookup(grid, geo) if camera is None else self._lookup_fast(grid, geo, camera)
        lost = np.flatnonzero(~found)
        if lost.size:  # no grid sample on the same face nearby (small parts, bolt holes): per pixel
            g = geo.take(lost)
            amb[lost] = self._ambient(g.p, g.n, g.prim, np.zeros(lost.size, np.float32)) if st.sky_visibility else self._analytic_ambient(g.n)
            tone[lost] = self.bank.tone.sample(g.u, g.v, g.fp)
        dtex = np.full(nh, -1, np.int32)
        rgb = np.empty((nh, 3), np.float32)
        chunks = np.array_split(np.arange(nh), 2) if nh > 20000 and _THREADS else [np.arange(nh)]

        def work(sl: NDArray[np.int64]) -> None:
            if sl.size == 0:
                return
            s = slice(int(sl[0]), int(sl[-1]) + 1)
            pr = geo.prim[s]
            mat = self._mat[pr]
            det = self.bank.detail.sample(geo.u[s], geo.v[s], geo.fp[s])
            alb = albedo(mat, geo.u[s], geo.v[s], geo.ax[s], det, tone[s], geo.fp[s], self._bolt[pr])
            dface = self._dface[pr]
            spall = np.flatnonzero((dface >= 0) & (mat == Material.CONCRETE))
            if spall.size:  # freshly broken concrete: lighter, browner, rougher aggregate
                rough = self.bank.detail.sample(geo.u[s][spall] * np.float32(1.7), geo.v[s][spall] * np.float32(1.7), geo.fp[s][spall])[:, 0]
                alb[spall] *= np.array([1.12, 1.05, 0.95], np.float32) * (0.85 + 0.3 * rough)[:, None]
            dt = dface.copy()
            if self._rects:
                self._overlay_defects(alb, dt, geo, s)
            light = np.outer(sun_term[s], np.asarray(self.lighting.sun, np.float32))
            light += amb[s]
            rgb[s] = alb * light
            dtex[s] = dt

        if len(chunks) > 1:
            list(_pool().map(work, chunks))
        else:
            work(chunks[0])
        return rgb, dtex

    def _overlay_defects(self, alb: F32, dtex: NDArray[np.int32], geo: _Geo, s: slice) -> None:
        """Cracks, efflorescence and corrosion stains drawn into the albedo of their surface.

        Candidates per defect: the hits inside the defect's screen rectangle (rows are sorted) on its element.
        """
        rows = (geo.py[s] + np.float32(0.5)).astype(np.int32)
        cols = geo.px[s]
        prim = geo.prim[s]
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
            pe = geo.p[s][cand]
            ne = geo.n[s][cand]
            rel = pe - sf.origin.astype(np.float32)
            on = (np.abs(_dot3(rel, sf.normal)) < 0.08) & (_dot3(ne, sf.normal) > 0.7)
            if not on.any():
                continue
            idx = cand[on]
            rel = rel[on]
            uv = np.stack([_dot3(rel, sf.u), _dot3(rel, sf.v)], 1).astype(np.float64)
            u0, v0, u1, v1 = d.bbox_uv
            pad = 0.02
            inb = (uv[:, 0] > u0 - pad) & (uv[:, 0] < u1 + pad) & (uv[:, 1] > v0 - pad) & (uv[:, 1] < v1 + pad)
            if not inb.any():
                continue
            idx, uv = idx[inb], uv[inb]
            fp = geo.fp[s][idx]
            if d.cls == "crack":
                dist = _polyline_distance(uv, d.outline_uv)
                half = d.width / 2
                cover = np.clip((half + 0.5 * fp - dist) / fp, 0, 1) * np.minimum(d.width / fp, 1.0)
                alb[idx] *= (1 - 0.85 * cover)[:, None].astype(np.float32)
                lab = dist < np.maximum(half, 0.75 * fp)
                dtex[idx[lab]] = d.id
            else:
                inside = d.inside(uv)
                if not inside.any():
                    continue
                ii = idx[inside]
                uvi = (uv[inside] * 1.3 + d.id).astype(np.float32)
                g = self.bank.detail.sample(uvi[:, 0], uvi[:, 1], fp[inside])[:, 1]
                if d.cls == "efflorescence":
                    a = np.clip(0.55 + 0.35 * g, 0, 1)[:, None]
                    alb[ii] = alb[ii] * (1 - a) + np.array([0.86, 0.85, 0.80], np.float32) * a
                else:
                    a = np.clip(0.7 + 0.3 * g, 0, 1)[:, None]
                    rust = np.array([0.40, 0.18, 0.06], np.float32) * (0.8 + 0.4 * np.clip(0.5 + g, 0, 1))[:, None]
                    alb[ii] = alb[ii] * (1 - a) + rust * a
                dtex[ii] = d.id

    def _defect_rects(self, camera: Camera, pose: Pose) -> dict[int, tuple[float, float, float, float] | None]:
        """Screen rectangle (with a margin) of each overlay defect in this view; None: test every pixel."""
        out: dict[int, tuple[float, float, float, float] | None] = {}
        for did, corners in self._defect_corners.items():
            pc = pose.to_camera(corners.astype(np.float64))
            if (pc[:, 2] < 0.05).all():
                continue
            if (pc[:, 2] < 0.05).any():
                out[did] = None
                continue
            uv = camera.project(pc)
            x0, y0 = uv.min(0) - 3
            x1, y1 = uv.max(0) + 3
            if x1 < 0 or y1 < 0 or x0 > camera.width or y0 > camera.height:
                continue
            out[did] = (float(x0), float(y0), float(x1), float(y1))
        return out

    def _trace(self, origin: F32, dirs: F32, px: F32, py: F32, pixel_angle: float, grid: _Grid | None,
               camera: Camera, st: RenderSettings) -> tuple[F32, NDArray[np.int64], F32, NDArray[np.int32], _Geo, _Grid]:  # fmt: skip
        t, prim = self._cast_prim(origin, dirs)
        geo = self._geometry(origin, dirs, t, prim, px, py, pixel_angle)
        primary = grid is None
        if grid is None:
            grid = self._grid(camera, geo, dirs.shape[0], st)
        rgb = np.empty((dirs.shape[0], 3), np.float32)
        miss = prim < 0
        up = np.clip(dirs[miss, 2], 0, 1)[:, None]
        rgb[miss] = SKY_HORIZON + (SKY_TOP - SKY_HORIZON) * up
        defect = np.full(dirs.shape[0], -1, np.int32)
        if geo.idx.size:
            rgb[geo.idx], defect[geo.idx] = self._shade(geo, grid, st, camera if primary else None)
        return rgb, prim, t, defect, geo, grid

    # --- frames -----------------------------------------------------------------------------------
    def render(self, camera: Camera, pose: Pose, settings: RenderSettings | None = None) -> Frame:
        """Render one frame."""
        st = settings or RenderSettings()
        self.rays_cast = 0
        w, h = camera.width, camera.height
        dirs_cam, du, dv = self._rays(camera)
        rt = pose.R.astype(np.float32)
        dirs = dirs_cam @ rt
        centre = pose.centre.astype(np.float32)
        pixel_angle = 1.0 / camera.fx
        px, py = self._pixels(camera)
        self._rects = self._defect_rects(camera, pose)
        rng = np.random.default_rng(st.seed)
        noise_job = _pool().submit(rng.standard_normal, (w * h, 3), np.float32) if st.noise > 0 else None
        rgb, prim, t, defect, geo, grid = self._trace(centre, dirs, px, py, pixel_angle, None, camera, st)
        pk = np.full(w * h, -1, np.int64)
        pk[geo.idx] = geo.key
        elem = np.take(self._elem_x, prim)  # index -1 (sky) takes the trailing -1
        bolt = np.take(self._bolt_x, prim)
        if st.antialias:
            self._antialias(rgb, pk.reshape(h, w), dirs_cam, du, dv, rt, centre, pixel_angle, grid, camera, st)
        if st.motion_blur_m is not None and st.motion_samples > 1:
            acc = rgb.copy()
            for k in range(1, st.motion_samples):
                off = (np.asarray(st.motion_blur_m) * (k / (st.motion_samples - 1) - 0.5)).astype(np.float32)
                acc += self._trace(centre + off, dirs, px, py, pixel_angle, grid, camera, st)[0]
            rgb = acc / st.motion_samples
        zdepth = np.where(prim >= 0, t * dirs_cam[:, 2], np.inf).astype(np.float32)
        ev = self.auto_exposure(rgb, prim >= 0) if st.exposure_ev is None else float(st.exposure_ev)
        img = rgb
        img *= np.float32(2.0**ev)
        if noise_job is not None:
            sigma = np.clip(img, 0, 1)
            sigma *= np.float32(0.5 * st.noise)
            sigma += np.float32(st.noise**2)
            np.sqrt(sigma, out=sigma)
            sigma *= noise_job.result()
            img += sigma
        np.clip(img, 0, 1, out=img)
        img *= np.float32(16383)
        img += np.float32(0.5)
        image = np.take(_SRGB_LUT, img.astype(np.int32)).reshape(h, w, 3)
        return Frame(
            image=image, depth=zdepth.reshape(h, w) if st.depth else np.zeros((0, 0), np.float32),
            element_id=elem.reshape(h, w), bolt_id=bolt.reshape(h, w), defect_id=defect.reshape(h, w),
            exposure_ev=ev, rays_cast=self.rays_cast,
        )  # fmt: skip

    @staticmethod
    def auto_exposure(rgb: F32, hit: NDArray[np.bool_]) -> float:
        """Exposure (EV, 1/3-stop steps) putting the median luminance of the hit pixels at 0.2."""
        lum = 0.2126 * rgb[:, 0] + 0.7152 * rgb[:, 1] + 0.0722 * rgb[:, 2]
        med = float(np.median(lum[hit])) if hit.any() else float(np.median(lum))
        return float(np.round(np.log2(0.20 / max(med, 1e-6)) * 3) / 3)

    def meter(self, camera: Camera, poses: list[Pose], *, samples: int = 7, width: int = 256) -> float:
        """One exposure for a whole capture (a drone with locked exposure): the median of the auto
        exposures of up to `samples` evenly spaced poses rendered small."""
        from .cameras import scaled

        small = scaled(camera, min(1.0, width / camera.width))
        pick = np.unique(np.linspace(0, len(poses) - 1, min(samples, len(poses))).round().astype(int))
        evs = [self.render(small, poses[i], RenderSettings(antialias=False, noise=0.0, depth=False)).exposure_ev for i in pick]
        return float(np.round(np.median(evs) * 3) / 3)

    def _antialias(self, rgb: F32, key: NDArray[np.int64], dirs_cam: F32, du: F32, dv: F32, rt: F32, centre: F32,
                   pixel_angle: float, grid: _Grid, camera: Camera, st: RenderSettings) -> None:  # fmt: skip
        """Two extra samples on pixels next to another element, bolt or face orientation (or the sky)."""
        h, w = key.shape
        edge = np.zeros((h, w), bool)
        dx = key[:, 1:] != key[:, :-1]
        edge[:, 1:] |= dx
        edge[:, :-1] |= dx
        dy = key[1:] != key[:-1]
        edge[1:] |= dy
        edge[:-1] |= dy
        idx = np.flatnonzero(edge.ravel())
        if idx.size == 0:
            return
        offs = np.array([[-0.25, -0.25], [0.25, 0.25]], np.float32)
        d_cam = (dirs_cam[idx][:, None] + offs[None, :, :1] * du[idx][:, None] + offs[None, :, 1:] * dv[idx][:, None]).reshape(-1, 3)
        d_cam /= np.linalg.norm(d_cam, axis=1, keepdims=True)
        d = d_cam @ rt
        px = (np.repeat(idx % w, 2) + np.tile(offs[:, 0], idx.size)).astype(np.float32)
        py = (np.repeat(idx // w, 2) + np.tile(offs[:, 1], idx.size)).astype(np.float32)
        sub = self._trace(centre, d, px, py, pixel_angle, grid, camera, st)[0].reshape(-1, 2, 3)
        rgb[idx] = 0.5 * rgb[idx] + 0.25 * sub.sum(1)


def _dot3(a: FloatArray, v: FloatArray) -> FloatArray:
    """Row-wise dot of (N,3) with a 3-vector (faster than a BLAS matvec on tall arrays)."""
    return a[:, 0] * v[0] + a[:, 1] * v[1] + a[:, 2] * v[2]


def _polyline_distance(pts: FloatArray, line: FloatArray) -> FloatArray:
    """Distance (N,) from points (N,2) to a polyline (K,2)."""
    a = line[:-1][None]
    b = line[1:][None]
    p = pts[:, None]
    ab = b - a
    tt = np.clip(np.einsum("ijk,ijk->ij", p - a, ab) / np.maximum(np.einsum("ijk,ijk->ij", ab, ab), 1e-12), 0, 1)
    q = a + tt[..., None] * ab
    return np.sqrt(((p - q) ** 2).sum(-1)).min(1)
