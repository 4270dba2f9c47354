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

import numpy as np
import open3d as o3d
import open3d.core as o3c
from numpy.typing import NDArray

from ..twin.bridges import Bridge
from ..twin.defects import Defect
from ..twin.meshing import FloatArray, Material
from .ambient import AmbientMixin
from .cameras import Camera, Pose
from .develop import develop as _develop
from .overlays import DefectOverlayMixin
from .rays import F32, I64, _dot3, _Geo, _Grid, _Hits, _rays6, _rotate, _View
from .settings import GRID, SKY_HORIZON, SKY_RADIANCE, SKY_TOP, Frame, Lighting, RenderSettings
from .textures import MEAN_ALBEDO, albedo3, put, take, texture_bank

__all__ = ["Frame", "Lighting", "RenderSettings", "Renderer"]  # the settings and frame types live in settings.py
_MISS = 4294967295


class Renderer(AmbientMixin, DefectOverlayMixin):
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
        self._eye = np.zeros(3, np.float32)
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
        self._eye = centre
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
        self._eye = centre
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
