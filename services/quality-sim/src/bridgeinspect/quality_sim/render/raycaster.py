"""CPU ray-cast renderer over open3d's RaycastingScene: sun with cast shadows, sky ambient with
sky-visibility rays, ground bounce, procedural textures and defect overlays, adaptive edge
anti-aliasing, auto exposure, sensor noise, optional motion blur.

Units: metres; radiometry is relative (sun irradiance 1). Images are sRGB uint8.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import open3d as o3d
import open3d.core as o3c
from numpy.typing import NDArray

from ..twin.bridges import Bridge
from ..twin.defects import Defect
from ..twin.meshing import FloatArray, Material
from .cameras import Camera, Pose
from .textures import albedo, texture_bank

SKY_TOP = np.array([0.55, 0.70, 1.00], np.float32)
SKY_HORIZON = np.array([0.85, 0.90, 1.00], np.float32)


@dataclass(frozen=True)
class Lighting:
    """Sun direction (azimuth clockwise from north, elevation, degrees) and relative intensities."""

    sun_azimuth_deg: float = 140.0
    sun_elevation_deg: float = 48.0
    sun: tuple[float, float, float] = (1.0, 0.96, 0.88)
    sky: tuple[float, float, float] = (0.30, 0.36, 0.46)
    bounce: tuple[float, float, float] = (0.16, 0.15, 0.11)

    @property
    def sun_direction(self) -> FloatArray:
        """Unit ENU vector towards the sun."""
        az, el = np.radians(self.sun_azimuth_deg), np.radians(self.sun_elevation_deg)
        return np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])


@dataclass(frozen=True)
class RenderSettings:
    """What the renderer does per frame."""

    shadows: bool = True
    sky_visibility: bool = True
    antialias: bool = True
    exposure_ev: float | None = None  # None: auto exposure (median luminance to mid grey)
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


class Renderer:
    """Renders a Bridge; build one per process (the scene is not picklable)."""

    def __init__(self, bridge: Bridge, *, lighting: Lighting | None = None, texture_seed: int = 0) -> None:
        self.bridge = bridge
        self.lighting = lighting or Lighting()
        m = bridge.mesh
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(o3c.Tensor(m.vertices.astype(np.float32)), o3c.Tensor(m.faces.astype(np.uint32)))
        self.bank = texture_bank(texture_seed)
        self._ray_cache: dict[tuple, NDArray[np.float32]] = {}
        self._defects_by_element: dict[int, list[Defect]] = {}
        for d in bridge.defects:
            if d.cls in ("crack", "efflorescence", "corrosion"):
                self._defects_by_element.setdefault(d.element_id, []).append(d)
        self.rays_cast = 0

    # --- rays -------------------------------------------------------------------------------------
    def camera_rays(self, camera: Camera) -> NDArray[np.float32]:
        """(H*W, 3) unit directions in the camera frame for pixel centres (cached per camera)."""
        key = (camera.width, camera.height, camera.fx, camera.fy, camera.cx, camera.cy, tuple(camera.dist))
        if key not in self._ray_cache:
            u, v = np.meshgrid(np.arange(camera.width, dtype=np.float64), np.arange(camera.height, dtype=np.float64))
            self._ray_cache[key] = camera.pixel_rays(np.stack([u.ravel(), v.ravel()], 1)).astype(np.float32)
        return self._ray_cache[key]

    def cast(self, origins: FloatArray, dirs: FloatArray) -> _Hits:
        """Closest hits of rays (N,3 origins, N,3 unit directions)."""
        rays = np.concatenate([np.broadcast_to(origins, dirs.shape), dirs], 1).astype(np.float32)
        r = self.scene.cast_rays(o3c.Tensor(rays))
        self.rays_cast += rays.shape[0]
        prim = r["primitive_ids"].numpy().astype(np.int64)
        prim[prim == 4294967295] = -1
        return _Hits(r["t_hit"].numpy(), prim, r["primitive_normals"].numpy())

    def occluded(self, origins: FloatArray, dirs: FloatArray) -> NDArray[np.bool_]:
        """Whether rays from origins along dirs hit anything."""
        if origins.shape[0] == 0:
            return np.zeros(0, bool)
        rays = np.concatenate([origins, dirs], 1).astype(np.float32)
        self.rays_cast += rays.shape[0]
        return self.scene.test_occlusions(o3c.Tensor(rays), tnear=0.0, tfar=1e4).numpy().astype(bool)

    # --- shading ----------------------------------------------------------------------------------
    def shade(self, origin: FloatArray, dirs: NDArray[np.float32], pixel_angle: float, settings: RenderSettings) -> _Hits:
        """Cast and shade; returns hits with linear RGB radiance and texture-defect ids."""
        h = self.cast(origin, dirs)
        n_rays = dirs.shape[0]
        rgb = np.empty((n_rays, 3), np.float32)
        defect = np.full(n_rays, -1, np.int32)
        hit = h.prim >= 0
        miss = ~hit
        up = np.clip(dirs[miss, 2], 0, 1)[:, None]
        rgb[miss] = SKY_HORIZON + (SKY_TOP - SKY_HORIZON) * up
        if hit.any():
            mesh = self.bridge.mesh
            prim = h.prim[hit]
            t = h.t[hit].astype(np.float64)
            d = dirs[hit].astype(np.float64)
            n = h.normal[hit].astype(np.float64)
            dn = (n * d).sum(1)
            n[dn > 0] *= -1
            p = np.asarray(origin, float) + d * t[:, None]
            cosv = np.abs(dn)
            footprint = t * pixel_angle / np.maximum(cosv, 0.2)
            pb = self.bridge.to_bridge_frame(p)
            nb = self.bridge.to_bridge_frame(n)
            mat = mesh.materials[prim]
            alb = albedo(self.bank, mat, pb, nb, footprint)
            elem = mesh.element_ids[prim]
            dface = mesh.defect_ids[prim]
            dtex = np.full(prim.shape[0], -1, np.int32)
            self._overlay_defects(alb, dtex, p, n, elem, footprint)
            spall = (dface >= 0) & (mat == Material.CONCRETE)
            if spall.any():  # freshly broken concrete: lighter, browner, rougher aggregate
                alb[spall] = alb[spall] * np.array([1.12, 1.05, 0.95], np.float32) * (0.85 + 0.3 * self.bank.fine.sample(pb[spall][:, :2] * 1.7, footprint[spall]))[:, None]
            li = self.lighting
            sun_dir = li.sun_direction
            ndl = np.clip(_dot3(n, sun_dir), 0, None)
            eps = 1e-3 + 1e-4 * t
            o = p + n * eps[:, None]
            lit = ndl > 0
            vis = lit.copy()
            if settings.shadows and lit.any():
                vis[lit] = ~self.occluded(o[lit], np.broadcast_to(sun_dir, (int(lit.sum()), 3)))
            sky_w = 0.5 + 0.5 * n[:, 2]
            if settings.sky_visibility:
                sd = n + np.array([0.0, 0.0, 1.0])
                sd /= np.maximum(np.linalg.norm(sd, axis=1, keepdims=True), 1e-6)
                sky_open = ~self.occluded(o, sd)
                sky_w = sky_w * (0.25 + 0.75 * sky_open)
            bounce_w = 0.5 - 0.5 * n[:, 2]
            light = (
                np.outer(ndl * vis, li.sun)
                + np.outer(sky_w, li.sky)
                + np.outer(bounce_w, li.bounce)
            ).astype(np.float32)
            rgb[hit] = alb * light
            defect[hit] = np.where(dtex >= 0, dtex, dface)
        h.rgb, h.defect = rgb, defect
        return h

    def _overlay_defects(self, alb: NDArray[np.float32], dtex: NDArray[np.int32], p: FloatArray, n: FloatArray,
                         elem: NDArray[np.int32], footprint: FloatArray) -> None:  # fmt: skip
        """Cracks, efflorescence and corrosion stains drawn into the albedo of their surface."""
        wanted = np.array(sorted(self._defects_by_element), np.int32)
        cand = np.flatnonzero(np.isin(elem, wanted))
        if cand.size == 0:
            return
        order = cand[np.argsort(elem[cand], kind="stable")]
        keys = elem[order]
        for eid in np.unique(keys):
            em = order[np.searchsorted(keys, eid, "left") : np.searchsorted(keys, eid, "right")]
            pe, ne = p[em], n[em]
            for d in self._defects_by_element[int(eid)]:
                s = self.bridge.surfaces[d.surface]
                rel = pe - s.origin
                on = (np.abs(_dot3(rel, s.normal)) < 0.08) & (_dot3(ne, s.normal) > 0.7)
                if not on.any():
                    continue
                idx = em[on]
                rel = rel[on]
                uv = np.stack([_dot3(rel, s.u), _dot3(rel, s.v)], 1)
                u0, v0, u1, v1 = d.bbox_uv
                pad = 0.02
                inb = (uv[:, 0] > u0 - pad) & (uv[:, 0] < u1 + pad) & (uv[:, 1] > v0 - pad) & (uv[:, 1] < v1 + pad)
                if not inb.any():
                    continue
                idx, uv = idx[inb], uv[inb]
                fp = footprint[idx]
                if d.cls == "crack":
                    dist = _polyline_distance(uv, d.outline_uv)
                    half = d.width / 2
                    cover = np.clip((half + 0.5 * fp - dist) / fp, 0, 1) * np.minimum(d.width / fp, 1.0)
                    alb[idx] *= (1 - 0.85 * cover)[:, None]
                    lab = dist < np.maximum(half, 0.75 * fp)
                    dtex[idx[lab]] = d.id
                else:
                    inside = d.inside(uv)
                    if not inside.any():
                        continue
                    ii = idx[inside]
                    g = self.bank.grain.sample(uv[inside] * 1.3 + d.id, fp[inside])
                    if d.cls == "efflorescence":
                        a = np.clip(0.55 + 0.35 * g, 0, 1)[:, None]
                        alb[ii] = alb[ii] * (1 - a) + np.array([0.86, 0.85, 0.80], np.float32) * a
                    else:
                        a = np.clip(0.7 + 0.3 * g, 0, 1)[:, None]
                        rust = np.array([0.40, 0.18, 0.06], np.float32) * (0.8 + 0.4 * np.clip(0.5 + g, 0, 1))[:, None]
                        alb[ii] = alb[ii] * (1 - a) + rust * a
                    dtex[ii] = d.id

    # --- frames -----------------------------------------------------------------------------------
    def render(self, camera: Camera, pose: Pose, settings: RenderSettings | None = None) -> Frame:
        """Render one frame."""
        st = settings or RenderSettings()
        self.rays_cast = 0
        w, h = camera.width, camera.height
        dirs_cam = self.camera_rays(camera)
        rt = pose.R.astype(np.float32)
        dirs = np.stack([dirs_cam[:, 0] * rt[0, k] + dirs_cam[:, 1] * rt[1, k] + dirs_cam[:, 2] * rt[2, k] for k in range(3)], 1)
        centre = pose.centre
        pixel_angle = 1.0 / camera.fx
        hits = self.shade(centre, dirs, pixel_angle, st)
        rgb = hits.rgb.copy()
        elem = np.where(hits.prim >= 0, self.bridge.mesh.element_ids[np.maximum(hits.prim, 0)], -1).astype(np.int32)
        bolt = np.where(hits.prim >= 0, self.bridge.mesh.bolt_ids[np.maximum(hits.prim, 0)], -1).astype(np.int32)
        if st.antialias:
            self._antialias(rgb, hits, camera, pose, pixel_angle, st)
        if st.motion_blur_m is not None and st.motion_samples > 1:
            acc = rgb.copy()
            for k in range(1, st.motion_samples):
                off = np.asarray(st.motion_blur_m) * (k / (st.motion_samples - 1) - 0.5)
                acc += self.shade(centre + off, dirs, pixel_angle, st).rgb
            rgb = acc / st.motion_samples
        zdepth = np.where(hits.prim >= 0, hits.t * dirs_cam[:, 2], np.inf).astype(np.float32)
        lum = 0.2126 * rgb[:, 0] + 0.7152 * rgb[:, 1] + 0.0722 * rgb[:, 2]
        if st.exposure_ev is None:
            med = float(np.median(lum[hits.prim >= 0])) if (hits.prim >= 0).any() else float(np.median(lum))
            ev = float(np.round(np.log2(0.20 / max(med, 1e-6)) * 3) / 3)  # 1/3-stop steps
        else:
            ev = st.exposure_ev
        img = rgb * (2.0**ev)
        rng = np.random.default_rng(st.seed)
        if st.noise > 0:
            sigma = np.sqrt((st.noise**2) + 0.5 * st.noise * np.clip(img, 0, 1))
            img = img + sigma * rng.standard_normal(img.shape).astype(np.float32)
        img = np.clip(img, 0, 1)
        srgb = np.where(img <= 0.0031308, 12.92 * img, 1.055 * np.power(img, 1 / 2.4) - 0.055)
        image = (srgb * 255 + 0.5).astype(np.uint8).reshape(h, w, 3)
        return Frame(
            image=image, depth=zdepth.reshape(h, w) if st.depth else np.zeros((0, 0), np.float32),
            element_id=elem.reshape(h, w), bolt_id=bolt.reshape(h, w), defect_id=hits.defect.reshape(h, w),
            exposure_ev=ev, rays_cast=self.rays_cast,
        )  # fmt: skip

    def _antialias(self, rgb: NDArray[np.float32], hits: _Hits, camera: Camera, pose: Pose, pixel_angle: float,
                   st: RenderSettings) -> None:  # fmt: skip
        """Supersample (4 extra rays) only the pixels on geometric edges: id, normal or depth changes."""
        h, w = camera.height, camera.width
        prim = hits.prim.reshape(h, w)
        mesh = self.bridge.mesh
        key = np.where(prim >= 0, mesh.element_ids[np.maximum(prim, 0)] * 4096 + mesh.bolt_ids[np.maximum(prim, 0)] + 1, -7)
        t = np.where(prim >= 0, hits.t.reshape(h, w), 1e6)
        edge = np.zeros((h, w), bool)
        for a, b in (((slice(None), slice(1, None)), (slice(None), slice(None, -1))), ((slice(1, None), slice(None)), (slice(None, -1), slice(None)))):
            diff = (key[a] != key[b]) | (np.abs(t[a] - t[b]) > 0.03 * np.minimum(t[a], t[b]))
            edge[a] |= diff
            edge[b] |= diff
        idx = np.flatnonzero(edge.ravel())
        if idx.size == 0:
            return
        # sub-pixel rays by interpolating the cached pixel-centre rays (distortion varies slowly)
        grid = self.camera_rays(camera).reshape(h, w, 3)
        du = np.diff(grid, axis=1, append=grid[:, -1:] * 2 - grid[:, -2:-1]).reshape(-1, 3)
        dv = np.diff(grid, axis=0, append=grid[-1:] * 2 - grid[-2:-1]).reshape(-1, 3)
        g = grid.reshape(-1, 3)
        offs = np.array([[-0.25, -0.25], [0.25, 0.25]], np.float32)
        d_cam = (g[idx][:, None] + offs[None, :, :1] * du[idx][:, None] + offs[None, :, 1:] * dv[idx][:, None]).reshape(-1, 3)
        d_cam /= np.linalg.norm(d_cam, axis=1, keepdims=True)
        rt = pose.R.astype(np.float32)
        d = np.stack([d_cam[:, 0] * rt[0, k] + d_cam[:, 1] * rt[1, k] + d_cam[:, 2] * rt[2, k] for k in range(3)], 1)
        cheap = replace(st, sky_visibility=False)  # sky visibility varies slowly: the centre sample's is kept
        sub = self.shade(pose.centre, d, pixel_angle, cheap).rgb.reshape(-1, 2, 3)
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
