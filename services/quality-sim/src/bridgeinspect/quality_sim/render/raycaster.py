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
arithmetic is float32 and channel-first: vectors and colours of N rays are (3, N) arrays, so every
numpy operation runs over long contiguous rows (an (N, 3) layout makes numpy loop over rows of three
and is several times slower). Per-face attributes are gathered with `np.take` from tables that end
with one dummy entry, so index -1 (a ray that hit nothing) is valid. No matrix products on per-pixel
arrays (a BLAS call on an (N, 3) array is slow and spins threads): rotations are written out.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np
import open3d as o3d
import open3d.core as o3c
from numpy.typing import NDArray

from ..twin.bridges import Bridge
from ..twin.defects import Defect
from ..twin.meshing import FloatArray, Material
from .cameras import Camera, Pose
from .textures import MEAN_ALBEDO, albedo3, put, take, texture_bank

F32 = NDArray[np.float32]
I64 = NDArray[np.intp]
SKY_TOP = np.array([0.55, 0.70, 1.00], np.float32)  # colours of the visible sky (zenith, horizon) ...
SKY_HORIZON = np.array([0.85, 0.90, 1.00], np.float32)
# ... times this radiance: a clear sky near the horizon about 0.7 times as bright as sunlit grey
# concrete, its mean about that of the sky light in `Lighting.sky` (a sky at 1.0 would be twice as
# bright as sunlit concrete and burn out wherever the exposure is set for the shade under a deck)
SKY_RADIANCE = 0.37
AMBIENT_RAYS = 4  # per quarter-resolution sample; a 3x3 filter makes it 36 directions in effect
GRID = 4  # ambient / tone grid step in pixels
_MISS = 4294967295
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


@dataclass(frozen=True)
class Lighting:
    """Sun direction (azimuth clockwise from north, elevation, degrees) and relative intensities."""

    sun_azimuth_deg: float = 140.0
    sun_elevation_deg: float = 48.0
    sun: tuple[float, float, float] = (1.0, 0.96, 0.88)
    sky: tuple[float, float, float] = (0.30, 0.36, 0.46)  # irradiance on an open, upward face
    bounce: tuple[float, float, float] = (0.16, 0.15, 0.11)  # analytic ambient only (with ray-traced ambient the bounce is traced)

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


class Renderer:
    """Renders a Bridge; build one per process (the scene is not picklable)."""

    def __init__(self, bridge: Bridge, *, lighting: Lighting | None = None, texture_seed: int = 0) -> None:
        self.bridge = bridge
        self.lighting = lighting or Lighting()
        m = bridge.mesh
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3c.Tensor(m.vertices.astype(np.float32)), o3c.Tensor(m.faces.astype(np.uint32)))
        self.bank = texture_bank(texture_seed)
        self._views: dict[tuple, _View] = {}
        self._defects_by_element: dict[int, list[Defect]] = {}
        for d in bridge.defects:
            if d.cls in ("crack", "efflorescence", "corrosion"):
                self._defects_by_element.setdefault(d.element_id, []).append(d)
        # per-face constants
        fn = m.face_normals().astype(np.float32)
        nf = fn.shape[0]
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
        # tables with a trailing dummy entry: index -1 (nothing hit) takes it
        self._elem_x = np.append(self._elem, -1).astype(np.int32)
        self._bolt_x = np.append(self._bolt, -1).astype(np.int32)
        self._dface_x = np.append(self._dface, -1).astype(np.int32)
        self._mat_x = np.append(self._mat, 0).astype(np.intp)
        self._ax_x = np.append(self._ax, 0).astype(np.int8)
        # element, bolt, dominant axis and its sign: flipping the normal (back face) toggles the last bit
        ax_sign = (np.take_along_axis(fnb, self._ax[:, None].astype(np.int64), 1)[:, 0] > 0).astype(np.int64)
        self._face_key = ((self._elem.astype(np.int64) + 1) * 65536 + (self._bolt.astype(np.int64) + 1)) * 8 + self._ax.astype(np.int64) * 2 + ax_sign
        self._face_key_x = np.append(self._face_key, -1).astype(np.int64)
        # per face, channel-first: normal (3), then texture coordinates as affine functions of the ENU
        # point, u = c . p + c0 and v likewise (triplanar mapping of `surface_uv`, in the bridge frame,
        # the ground at a larger scale than the structure)
        au = np.array([[0.618, 1, 0], [1, 0.618, 0], [1, 0, 0.618]], np.float64)[self._ax]
        av = np.array([[0.377, 0, 1], [0, 0.377, 1], [0, 1, 0.377]], np.float64)[self._ax]
        rot = bridge.rotation.astype(np.float64)
        cu, cv = au @ rot.T, av @ rot.T
        gnd = self._mat == Material.GROUND
        cu[gnd] *= 0.45
        cv[gnd] *= 0.45
        face = np.zeros((11, nf + 1), np.float32)
        face[0:3, :nf] = fn.T
        face[3:6, :nf] = cu.T
        face[6, :nf] = np.where(gnd, 13.1, 0.0)
        face[7:10, :nf] = cv.T
        face[10, :nf] = np.where(gnd, -7.7, 0.0)
        self._face = face
        self._fn_x = np.ascontiguousarray(face[0:3])
        self._t1_x = np.zeros((3, nf + 1), np.float32)
        self._t1_x[:, :nf] = self._t1.T
        self._t2_x = np.zeros((3, nf + 1), np.float32)
        self._t2_x[:, :nf] = self._t2.T
        self._mean_albedo = np.ascontiguousarray(MEAN_ALBEDO.T)  # (3, materials)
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
        sd = self.lighting.sun_direction
        self._sun = sd.astype(np.float32)
        self._sun_b = (sd @ bridge.rotation).astype(np.float32)
        self._sun_rgb = np.asarray(self.lighting.sun, np.float32)
        self._sky_rgb = np.asarray(self.lighting.sky, np.float32)
        self.rays_cast = 0

    # --- rays -------------------------------------------------------------------------------------
    def camera_rays(self, camera: Camera) -> NDArray[np.float32]:
        """(H*W, 3) unit directions in the camera frame for pixel centres (cached per camera)."""
        return self._view(camera).dirs

    def _rays(self, camera: Camera) -> tuple[F32, F32, F32]:
        v = self._view(camera)
        return v.dirs, v.du, v.dv

    def _view(self, camera: Camera) -> _View:
        key = (camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy, tuple(camera.dist))
        if key not in self._views:
            w, h = camera.width, camera.height
            u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
            uv = np.stack([u.ravel(), v.ravel()], 1)
            g64 = camera.pixel_rays(uv)
            g = g64.astype(np.float32)
            grid = g.reshape(h, w, 3)
            du = np.diff(grid, axis=1, append=grid[:, -1:] * 2 - grid[:, -2:-1]).reshape(-1, 3)
            dv = np.diff(grid, axis=0, append=grid[-1:] * 2 - grid[-2:-1]).reshape(-1, 3)
            ar = np.arange(w * h)
            gx = np.arange(GRID // 2, w, GRID)
            gy = np.arange(GRID // 2, h, GRID)
            gw, gh = gx.size, gy.size
            cx = np.clip((np.arange(w) - GRID // 2) // GRID, 0, gw - 2)
            cy = np.clip((np.arange(h) - GRID // 2) // GRID, 0, gh - 2)
            pin = g64[:, :2] / g64[:, 2:3] * [camera.fx, camera.fy] + [camera.cx, camera.cy]
            self._views[key] = _View(
                dirs=g, du=du.astype(np.float32), dv=dv.astype(np.float32), soa=np.ascontiguousarray(g.T),
                px=(ar % w).astype(np.float32), py=(ar // w).astype(np.float32), every=ar,
                gidx=(gy[:, None] * w + gx[None, :]).ravel(), cell=(cy[:, None] * (gw - 1) + cx[None, :]).ravel(),
                warp=np.empty((5, h, w), np.float32), margin=float(np.abs(pin - uv).max()),
            )  # fmt: skip
        return self._views[key]

    def cast(self, origins: NDArray[np.floating], dirs: NDArray[np.floating]) -> _Hits:
        """Closest hits of rays (N,3 origins, N,3 unit directions)."""
        rays = np.empty((dirs.shape[0], 6), np.float32)
        rays[:, :3] = origins
        rays[:, 3:] = dirs
        r = self.scene.cast_rays(o3c.Tensor.from_numpy(rays))
        self.rays_cast += rays.shape[0]
        prim = r["primitive_ids"].numpy().astype(np.int64)
        prim[prim == _MISS] = -1
        return _Hits(r["t_hit"].numpy(), prim, r["primitive_normals"].numpy())

    def _cast(self, o: F32, d: F32, n: int) -> tuple[F32, I64]:
        """Hit distances (inf on a miss) and primitives (-1 on a miss) of n rays, origins and directions
        (3,) or (3, n)."""
        if n == 0:
            return np.zeros(0, np.float32), np.zeros(0, np.intp)
        r = self.scene.cast_rays(o3c.Tensor.from_numpy(_rays6(o, d, n)))
        self.rays_cast += n
        prim = r["primitive_ids"].numpy().view(np.int32).astype(np.intp)  # the miss id 2^32 - 1 reads -1
        return r["t_hit"].numpy(), prim

    def _blocked(self, o: F32, d: F32, n: int) -> NDArray[np.bool_]:
        """Whether n rays (origins, directions (3,) or (3, n)) hit anything."""
        if n == 0:
            return np.zeros(0, bool)
        self.rays_cast += n
        return self.scene.test_occlusions(o3c.Tensor.from_numpy(_rays6(o, d, n)), tnear=0.0, tfar=1e4).numpy().view(bool)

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
    def _geometry(self, origin: F32, d: F32, t: F32, prim: I64, px: F32, py: F32, pixel_angle: float, every: I64 | None = None) -> _Geo:
        """Surface attributes of the hits among rays from origin (3,) along d (3, N)."""
        if every is not None and every.size == prim.size and not (prim < 0).any():
            idx, pr, tt, gx, gy = every, prim, t, px, py  # every ray hit: no gathers
        else:
            idx = np.flatnonzero(prim >= 0)
            pr = take(prim, idx)
            tt = take(t, idx)
            d = take(d, idx)
            gx, gy = take(px, idx), take(py, idx)
        f = take(self._face, pr)
        n = f[0:3]
        dn = _dot3(n, d)
        flip = dn > 0
        sgn = flip.astype(np.float32)
        sgn *= np.float32(-2)
        sgn += np.float32(1)
        n *= sgn
        cosv = np.abs(dn)
        p = d * tt
        p += origin[:, None]
        fp = tt * np.float32(pixel_angle)
        fp /= np.maximum(cosv, np.float32(0.2))
        u = f[3] * p[0]
        u += f[4] * p[1]
        u += f[5] * p[2]
        u += f[6]
        v = f[7] * p[0]
        v += f[8] * p[1]
        v += f[9] * p[2]
        v += f[10]
        key = take(self._face_key_x, pr)
        key ^= flip
        return _Geo(idx, gx, gy, tt, p, np.ascontiguousarray(n), u, v, take(self._ax_x, pr), key, fp, pr)

    # --- ambient ----------------------------------------------------------------------------------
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
    def _shade(self, geo: _Geo, grid: _Grid, st: RenderSettings, view: _View | None = None, camera: Camera | None = None) -> tuple[F32, NDArray[np.int32]]:
        """Linear RGB (3, M) and texture-defect ids of hits."""
        sun_term = _dot3(geo.n, self._sun)
        if st.shadows:
            lit = np.flatnonzero(sun_term > 0)
            if lit.size:
                o = take(geo.n, lit)
                off = take(geo.t, lit)
                off *= np.float32(1e-4)
                off += np.float32(1e-3)
                o *= off
                o += take(geo.p, lit)
                sun_term[lit[self._blocked(o, self._sun, lit.size)]] = 0
        np.maximum(sun_term, 0, out=sun_term)
        if view is None or camera is None:
            amb, tone, found = self._lookup(grid, geo.px, geo.py, geo.key)
        else:
            amb, tone, found = self._lookup_fast(grid, geo, view, camera)
        lost = np.flatnonzero(~found)
        if lost.size:  # no grid sample on the same face nearby (small parts, bolt holes): per pixel
            g = geo.take(lost)
            put(amb, lost, self._ambient(g.p, g.n, g.prim, np.zeros(lost.size, np.float32)) if st.sky_visibility else self._analytic_ambient(g.n))
            put(tone, lost, self.bank.tone.sample2(g.u, g.v, g.fp))
        pr = geo.prim
        mat = take(self._mat_x, pr)
        det = self.bank.detail.sample2(geo.u, geo.v, geo.fp)
        alb = albedo3(mat, geo.u, geo.v, geo.ax, det, tone, geo.fp, lambda sel: take(self._bolt_x, pr if sel is None else take(pr, sel)))
        dtex = take(self._dface_x, pr)
        spall = np.flatnonzero((dtex >= 0) & (mat == Material.CONCRETE))
        if spall.size:  # freshly broken concrete: lighter, browner, rougher aggregate
            su, sv = take(geo.u, spall), take(geo.v, spall)
            rough = self.bank.detail.sample2(su * np.float32(1.7), sv * np.float32(1.7), take(geo.fp, spall))[0]
            put(alb, spall, take(alb, spall) * np.array([1.12, 1.05, 0.95], np.float32)[:, None] * (0.85 + 0.3 * rough))
        if self._rects:
            self._overlay_defects(alb, dtex, geo)
        light = self._sun_rgb[:, None] * sun_term
        light += amb
        alb *= light
        return alb, dtex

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
                dist = _polyline_distance(uv, d.outline_uv)
                half = d.width / 2
                cover = np.clip((half + 0.5 * fp - dist) / fp, 0, 1) * np.minimum(d.width / fp, 1.0)
                alb[:, idx] *= (1 - 0.85 * cover).astype(np.float32)
                lab = dist < np.maximum(half, 0.75 * fp)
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

    def _trace(self, origin: F32, dirs: F32, px: F32, py: F32, pixel_angle: float, grid: _Grid | None,
               camera: Camera, st: RenderSettings, view: _View) -> tuple[F32, I64, F32, NDArray[np.int32], _Geo, _Grid]:  # fmt: skip
        """Shade rays from origin (3,) along dirs (3, N): linear RGB (3, N), primitives, distances,
        defect ids, the hits' geometry and the ambient grid (built here for the primary rays)."""
        nr = dirs.shape[1]
        t, prim = self._cast(origin, dirs, nr)
        primary = grid is None
        geo = self._geometry(origin, dirs, t, prim, px, py, pixel_angle, view.every if primary else None)
        if grid is None:
            grid = self._grid(view, geo, nr, st, camera)
        defect = np.full(nr, -1, np.int32)
        if geo.idx.size == nr:
            rgb, defect = self._shade(geo, grid, st, view if primary else None, camera)
        else:
            rgb = np.empty((3, nr), np.float32)
            miss = np.flatnonzero(prim < 0)
            up = np.clip(take(dirs[2], miss), 0, 1)
            put(rgb, miss, (SKY_HORIZON[:, None] + (SKY_TOP - SKY_HORIZON)[:, None] * up) * np.float32(SKY_RADIANCE))
            if geo.idx.size:
                col, dt = self._shade(geo, grid, st, view if primary else None, camera)
                put(rgb, geo.idx, col)
                defect[geo.idx] = dt
        return rgb, prim, t, defect, geo, grid

    # --- frames -----------------------------------------------------------------------------------
    def render(self, camera: Camera, pose: Pose, settings: RenderSettings | None = None) -> Frame:
        """Render one frame."""
        st = settings or RenderSettings()
        self.rays_cast = 0
        w, h = camera.width, camera.height
        view = self._view(camera)
        rt = pose.R.astype(np.float32)
        dirs = _rotate(view.soa, np.ascontiguousarray(rt.T))  # world directions (3, N)
        centre = pose.centre.astype(np.float32)
        pixel_angle = 1.0 / camera.fx
        self._rects = self._defect_rects(camera, pose, view.margin)
        rgb, prim, t, defect, geo, grid = self._trace(centre, dirs, view.px, view.py, pixel_angle, None, camera, st, view)
        elem = take(self._elem_x, prim)  # index -1 (sky) takes the trailing -1
        bolt = take(self._bolt_x, prim)
        if st.antialias:
            if geo.idx.size == w * h:
                pk = geo.key
            else:
                pk = np.full(w * h, -1, np.int64)
                pk[geo.idx] = geo.key
            self._antialias(rgb, pk.reshape(h, w), view, rt, centre, pixel_angle, grid, camera, st)
        if st.motion_blur_m is not None and st.motion_samples > 1:
            acc = rgb.copy()
            for k in range(1, st.motion_samples):
                off = (np.asarray(st.motion_blur_m) * (k / (st.motion_samples - 1) - 0.5)).astype(np.float32)
                acc += self._trace(centre + off, dirs, view.px, view.py, pixel_angle, grid, camera, st, view)[0]
            acc *= np.float32(1 / st.motion_samples)
            rgb = acc
        if st.depth:
            zdepth = t * view.soa[2]  # inf where nothing was hit
            zdepth[prim < 0] = np.inf
        ev = self._auto_exposure3(rgb, prim >= 0) if st.exposure_ev is None else float(st.exposure_ev)
        image = _develop(rgb, ev, st, h, w)
        return Frame(
            image=image, depth=zdepth.reshape(h, w) if st.depth else np.zeros((0, 0), np.float32),
            element_id=elem.reshape(h, w), bolt_id=bolt.reshape(h, w), defect_id=defect.reshape(h, w),
            exposure_ev=ev, rays_cast=self.rays_cast,
        )  # fmt: skip

    def id_frame(self, camera: Camera, pose: Pose) -> Frame:
        """The ground truth of a frame without shading: element, bolt and defect ids (defect overlays
        included) and depth, as `render` gives them; `image` is empty. Primary rays only."""
        self.rays_cast = 0
        w, h = camera.width, camera.height
        view = self._view(camera)
        dirs = _rotate(view.soa, np.ascontiguousarray(pose.R.astype(np.float32).T))
        centre = pose.centre.astype(np.float32)
        t, prim = self._cast(centre, dirs, w * h)
        geo = self._geometry(centre, dirs, t, prim, view.px, view.py, 1.0 / camera.fx, view.every)
        self._rects = self._defect_rects(camera, pose, view.margin)
        dt = take(self._dface_x, geo.prim)
        if self._rects and geo.idx.size:
            self._overlay_defects(np.zeros((3, geo.idx.size), np.float32), dt, geo)
        defect = np.full(w * h, -1, np.int32)
        defect[geo.idx] = dt
        zdepth = t * view.soa[2]
        zdepth[prim < 0] = np.inf
        return Frame(
            image=np.zeros((0, 0, 3), np.uint8), depth=zdepth.reshape(h, w), element_id=take(self._elem_x, prim).reshape(h, w),
            bolt_id=take(self._bolt_x, prim).reshape(h, w), defect_id=defect.reshape(h, w), rays_cast=self.rays_cast,
        )  # fmt: skip

    @staticmethod
    def auto_exposure(rgb: F32, hit: NDArray[np.bool_]) -> float:
        """Exposure (EV, 1/3-stop steps) putting the median luminance of the hit pixels at 0.2 (rgb (N,3))."""
        return Renderer._auto_exposure3(np.asarray(rgb).T, hit)

    @staticmethod
    def _auto_exposure3(rgb: F32, hit: NDArray[np.bool_]) -> float:
        lum = 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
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

    def _antialias(self, rgb: F32, key: NDArray[np.int64], view: _View, rt: F32, centre: F32,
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
        dc = take(view.soa, idx)  # (3, E)
        dus = view.du[idx].T
        dvs = view.dv[idx].T
        d_sub = np.empty((3, idx.size, 2), np.float32)  # pixel-major: rows stay sorted (defect overlays)
        for k in range(2):
            d_sub[:, :, k] = dc + offs[k, 0] * dus + offs[k, 1] * dvs
        d_cam = d_sub.reshape(3, -1)
        d_cam /= np.sqrt(_dot3(d_cam * d_cam, np.ones(3, np.float32)))
        d = _rotate(d_cam, np.ascontiguousarray(rt.T))
        px = (np.repeat(idx % w, 2) + np.tile(offs[:, 0], idx.size)).astype(np.float32)
        py = (np.repeat(idx // w, 2) + np.tile(offs[:, 1], idx.size)).astype(np.float32)
        sub = self._trace(centre, d, px, py, pixel_angle, grid, camera, st, view)[0].reshape(3, -1, 2)
        col = take(rgb, idx)
        col *= np.float32(0.5)
        col += np.float32(0.25) * sub.sum(2)
        put(rgb, idx, col)


def _develop(rgb: F32, ev: float, st: RenderSettings, h: int, w: int) -> NDArray[np.uint8]:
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


def _polyline_distance(pts: FloatArray, line: FloatArray) -> FloatArray:
    """Distance (N,) from points (N,2) to a polyline (K,2)."""
    a = line[:-1][None]
    b = line[1:][None]
    p = pts[:, None]
    ab = b - a
    tt = np.clip(np.einsum("ijk,ijk->ij", p - a, ab) / np.maximum(np.einsum("ijk,ijk->ij", ab, ab), 1e-12), 0, 1)
    q = a + tt[..., None] * ab
    return np.sqrt(((p - q) ** 2).sum(-1)).min(1)
