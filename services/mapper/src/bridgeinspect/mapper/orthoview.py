"""Orthoviews (seed 002, Fig. 6 and 8c): the surface turned into a digital depth model seen from a view
plane, texture-mapped from the inspection images and stitched along seam lines.

1. Depth model (orthodepth.py, with the untextured renderings): one ray per pixel along the view direction,
   cast on the surface (the mapper's ray caster); each pixel gets its surface point, normal, depth and triangle.
2. Candidates: every image whose footprint meets the view, with a depth map of its own rays so a surface
   point it does not see (hidden behind nearer surface) is never coloured from it.
3. Best view per surface patch: per pixel the cost of each image is the size of its pixel on the surface
   (distance / focal length / cos of the incidence angle: resolution and angle in one number, metres), times
   a small penalty towards the image border where distortion and vignetting grow. Patches are blocks of
   PATCH_M; each takes the image with the lowest mean cost among those that see nearly all of it, so seams
   follow patch borders and not every pixel's whim; a pixel that image misses takes its own best.
4. Colour: each image is sampled through its full lens model (the distorted pixel of each surface point:
   undistortion without resampling the image twice), from the pyramid level that matches the view's GSD.
5. Seams: per-image gains equalise exposure over the overlaps (least squares on the overlapping pixels'
   mean intensities), then multi-band blending (Burt and Adelson, OpenCV's MultiBandBlender) along the patch
   borders; or plain patches with `blend=False`.

Everything is numpy on arrays; images come through a callable so storage stays outside.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray

from .cameras import Views
from .orthodepth import DepthModel as DepthModel
from .orthodepth import depth_model as depth_model
from .orthodepth import shaded as shaded
from .orthodepth import vertex_coloured as vertex_coloured
from .orthoframes import ViewFrame
from .surface import Surface

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

PATCH_M = 0.25  # side of a texture patch on the view plane, metres (at least PATCH_MIN_PX pixels)
PATCH_MIN_PX = 8
PATCH_COVER = 0.9  # an image must see this share of a patch's surface to texture the whole patch
MAX_INCIDENCE_DEG = 80.0  # grazing views are never used
BORDER_PENALTY = 0.5  # cost x (1 + BORDER_PENALTY * r^2), r = distance from the principal point / half diagonal
DEPTH_MAP_MAX_PX = 1024  # longest side of an image's depth map (visibility test)
DEPTH_TOLERANCE = 0.01  # visibility tolerance: a share of the distance, plus the depth map's pixel footprint
DEPTH_TOLERANCE_MIN_M = 0.02
GAIN_BLOCK = 4  # gains are fitted on blocks of this many patch-free pixels per side (speed)


# -- candidate images ---------------------------------------------------------------------------------------
@dataclass
class _Candidate:
    view: int
    pixels: IntArray  # flat view-pixel indices this image sees (inside, in front, visible, not grazing)
    uv: NDArray[np.float32]  # (n, 2) distorted image pixels of those surface points
    cost: NDArray[np.float32]  # (n,) metres per image pixel on the surface, with the border penalty
    level: int = 0  # pyramid level to sample


@dataclass
class TextureStats:
    """How a view was textured: images used, patches, gains, seam pixels."""

    images_considered: int = 0
    images_used: list[str] = field(default_factory=list)
    patches: int = 0
    gains: dict[str, float] = field(default_factory=dict)
    median_source_gsd_mm: float = 0.0


class _DepthMaps:
    """Depth maps of images: distances along the rays of a grid over each image (at most DEPTH_MAP_MAX_PX on a
    side), cast lazily. The grid's undistorted directions are computed once per lens: undistortion iterates, rotation is
    cheap."""

    def __init__(self, surface: Surface, views: Views) -> None:
        self.surface, self.views = surface, views
        self._dirs: dict[int, tuple[FloatArray, float, int, int]] = {}

    def _lens_grid(self, v: int) -> tuple[FloatArray, float, int, int]:
        lens = int(self.views.lens[v])
        if lens not in self._dirs:
            w, h = (int(x) for x in self.views.sizes[v])
            step = max(1.0, max(w, h) / DEPTH_MAP_MAX_PX)
            gw, gh = int(np.ceil(w / step)), int(np.ceil(h / step))
            xs, ys = np.meshgrid((np.arange(gw) + 0.5) * step - 0.5, (np.arange(gh) + 0.5) * step - 0.5)
            xy = self.views.normalise(np.full(xs.size, v), np.column_stack([xs.ravel(), ys.ravel()]))
            d = np.column_stack([xy, np.ones(len(xy))])
            self._dirs[lens] = (d / np.linalg.norm(d, axis=1, keepdims=True), step, gw, gh)
        return self._dirs[lens]

    def grid(self, v: int) -> tuple[float, int, int]:
        """Cell size (image pixels) and grid width and height of image v's depth map."""
        _, step, gw, gh = self._lens_grid(v)
        return step, gw, gh

    def __call__(self, v: int, cells: IntArray) -> NDArray[np.float32]:
        """Distances along image v's rays through depth-map cells `cells` (flat indices; inf where none); only
        the cells asked for are cast (a view meets a small part of most images)."""
        dc = self._lens_grid(v)[0]
        uniq, inv = np.unique(cells, return_inverse=True)
        dw = np.ascontiguousarray(dc[uniq] @ self.views.R[v])  # camera to world: R^T d, row-wise
        o = np.ascontiguousarray(np.broadcast_to(self.views.centres[v], dw.shape))
        t, _, _ = self.surface.cast(o, dw)
        return t.astype(np.float32)[inv]


def _candidate(depth_maps: _DepthMaps, views: Views, v: int, flat_pts: FloatArray, flat_nrm: FloatArray,
               sel: IntArray) -> _Candidate | None:
    """Image `v` on the view pixels `sel`: where it sees them and at what cost; None when nowhere."""
    vv = np.full(len(sel), v)
    uv, z = views.project(vv, flat_pts[sel])
    inside = views.inside(vv, uv, margin_px=1.0) & (z > 0)
    if not inside.any():
        return None
    sel, uv = sel[inside], uv[inside]
    p, n = flat_pts[sel], flat_nrm[sel]
    c = views.centres[v]
    ray = p - c
    dist = np.linalg.norm(ray, axis=1)
    # The depth model's normals face the orthoview's viewer: an image from the other side of a thin plate sees
    # its other face, whatever the depth test says.
    cos = -np.einsum("ij,ij->i", ray, n) / np.maximum(dist, 1e-9)
    ok = cos >= np.cos(np.radians(MAX_INCIDENCE_DEG))
    if not ok.any():
        return None
    sel, uv, dist, cos = sel[ok], uv[ok], dist[ok], cos[ok]
    step, gw, gh = depth_maps.grid(v)
    gi = np.clip(((uv[:, 0] + 0.5) / step).astype(np.int64), 0, gw - 1)
    gj = np.clip(((uv[:, 1] + 0.5) / step).astype(np.int64), 0, gh - 1)
    reach = depth_maps(v, gj * gw + gi)
    f = float(views.focal[v])
    # A depth-map cell spans `step` image pixels: at a depth edge its ray may hit the farther surface, so the
    # tolerance grows with the cell's footprint on the surface.
    tol = np.maximum(DEPTH_TOLERANCE_MIN_M, DEPTH_TOLERANCE * dist + 2 * step * dist / f / np.maximum(cos, 0.2))
    seen = reach >= dist - tol
    if not seen.any():
        return None
    sel, uv, dist, cos = sel[seen], uv[seen], dist[seen], cos[seen]
    w, h = views.sizes[v]
    k = views._k[v]  # noqa: SLF001 (principal point of the view's lens)
    r2 = ((uv[:, 0] - k[2]) ** 2 + (uv[:, 1] - k[3]) ** 2) / (0.25 * (w * w + h * h))
    cost = dist / f / cos * (1 + BORDER_PENALTY * r2)
    return _Candidate(v, sel, uv.astype(np.float32), cost.astype(np.float32))


def _patch_grid(frame: ViewFrame) -> tuple[IntArray, int, int]:
    b = max(PATCH_MIN_PX, int(round(PATCH_M / frame.gsd_m)))
    rows = np.arange(frame.height_px) // b
    cols = np.arange(frame.width_px) // b
    nb_c = int(cols.max()) + 1
    return (rows[:, None] * nb_c + cols[None, :]).ravel(), int(rows.max()) + 1, nb_c


def _choose_patches(cands: list[_Candidate], patch: IntArray, n_patches: int, n_pix: int, hit_flat: BoolArray
                    ) -> IntArray:
    """Per pixel, the index into `cands` that textures it (-1: none): each patch's lowest-mean-cost image among
    those seeing >= PATCH_COVER of its surface pixels; pixels it misses take their own cheapest image."""
    valid_per_patch = np.bincount(patch[hit_flat], minlength=n_patches).astype(np.float64)
    best_patch_cost = np.full(n_patches, np.inf)
    best_patch = np.full(n_patches, -1, np.int64)
    best_pix_cost = np.full(n_pix, np.inf, np.float32)
    best_pix = np.full(n_pix, -1, np.int64)
    for k, c in enumerate(cands):
        pb = patch[c.pixels]
        cnt = np.bincount(pb, minlength=n_patches)
        s = np.bincount(pb, weights=c.cost, minlength=n_patches)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = s / cnt
        ok = (cnt >= PATCH_COVER * valid_per_patch) & (cnt > 0) & (mean < best_patch_cost)
        best_patch_cost[ok], best_patch[ok] = mean[ok], k
        better = c.cost < best_pix_cost[c.pixels]
        best_pix_cost[c.pixels[better]] = c.cost[better]
        best_pix[c.pixels[better]] = k
    label = np.full(n_pix, -1, np.int64)
    for k, c in enumerate(cands):
        mine = best_patch[patch[c.pixels]] == k
        label[c.pixels[mine]] = k
    rest = (label < 0) & (best_pix >= 0)
    label[rest] = best_pix[rest]
    return label


def _sample(img: NDArray[np.uint8], uv: NDArray[np.float32], level: int) -> NDArray[np.float32]:
    """Bilinear colours (n, 3) of distorted image pixels (pixel centres at integers) at pyramid `level`."""
    s = 0.5 ** level
    n = len(uv)
    cols = 4096  # remap's maps must stay under 32767 on a side
    rows = max(1, -(-n // cols))
    maps = np.full((2, rows * cols), -1.0, np.float32)
    maps[:, :n] = ((uv.T + 0.5) * s - 0.5)
    out = cv2.remap(img, maps[0].reshape(rows, cols), maps[1].reshape(rows, cols), cv2.INTER_LINEAR,
                    borderMode=cv2.BORDER_REPLICATE)
    return out.reshape(-1, img.shape[2])[:n].astype(np.float32)


def _pyramid(img: NDArray[np.uint8], level: int) -> NDArray[np.uint8]:
    for _ in range(level):
        img = np.asarray(cv2.pyrDown(img), np.uint8)
    return img


def _gains(cands: list[_Candidate], colours: list[NDArray[np.float32]], patch: IntArray, n_patches: int,
           used: list[int]) -> FloatArray:
    """Per-image gains equalising the images where they overlap: OpenCV's gain-compensation criterion (squared
    differences of the overlap means, with a prior holding gains near 1), with overlaps counted per patch
    (pixels of a patch both images see), so the cost grows with images x patches."""
    n = len(cands)
    g = np.ones(n)
    if len(used) < 2:
        return g
    cnt = np.zeros((len(used), n_patches))
    lum = np.zeros((len(used), n_patches))
    for r, k in enumerate(used):
        pb = patch[cands[k].pixels]
        cnt[r] = np.bincount(pb, minlength=n_patches)
        lum[r] = np.bincount(pb, weights=colours[k].mean(axis=1), minlength=n_patches)
    q = cnt > 0
    mean = np.where(q, lum / np.maximum(cnt, 1), 0.0)
    qw = q * np.minimum(cnt, cnt.max(axis=0))  # weights: pixels per shared patch
    n_ij = qw @ q.T.astype(float)
    n_ij = 0.5 * (n_ij + n_ij.T)
    i_ij = (qw * mean) @ q.T.astype(float) / np.maximum(n_ij, 1)  # mean of image i over patches j also sees
    np.fill_diagonal(n_ij, 0)
    sigma_n, sigma_g = 10.0, 0.1  # intensity noise (8-bit levels) and gain prior, OpenCV's defaults
    m = len(used)
    a = np.zeros((m, m))
    b = np.zeros(m)
    for i in range(m):
        a[i, i] = (n_ij[i] * (i_ij[i] ** 2 / sigma_n ** 2 + 1 / sigma_g ** 2)).sum()
        b[i] = (n_ij[i] / sigma_g ** 2).sum()
        for j in range(m):
            if j != i:
                a[i, j] = -n_ij[i, j] * i_ij[i, j] * i_ij[j, i] / sigma_n ** 2
    alone = n_ij.sum(axis=1) == 0
    a[alone] = 0
    a[alone, alone] = 1
    b[alone] = 1
    g[used] = np.linalg.solve(a, b)
    return g


def texture(model: DepthModel, surface: Surface, views: Views, image: Callable[[int], NDArray[np.uint8] | None], *,
            blend: bool = True, progress: Callable[[float, str, int], None] | None = None
            ) -> tuple[NDArray[np.uint8], IntArray, TextureStats]:
    """The orthophoto (h, w, 3 RGB uint8), the per-pixel source view (-1 where none) and statistics.

    `image(v)` returns view v's RGB pixels or None when it cannot be read (the view is then skipped)."""
    frame = model.frame
    h, w = frame.height_px, frame.width_px
    n_pix = h * w
    hit = model.hit.ravel()
    flat_pts = model.points.reshape(-1, 3).astype(np.float64)
    flat_nrm = model.normals.reshape(-1, 3).astype(np.float64)
    stats = TextureStats()
    out = np.zeros((h, w, 3), np.uint8)
    if not hit.any() or len(views) == 0:
        return out, np.full((h, w), -1, np.int64), stats
    idx = np.flatnonzero(hit)
    patch, nbr, nbc = _patch_grid(frame)
    stats.patches = nbr * nbc
    # Pixels grouped by patch, and a sparse sample of each patch: an image is tested only on the patches its
    # footprint meets (most images of a capture see none of a given view).
    order = idx[np.argsort(patch[idx], kind="stable")]
    bounds = np.searchsorted(patch[order], np.arange(nbr * nbc + 1))
    sparse = order[np.unique(patch[order], return_index=True)[1]]
    sparse = np.unique(np.concatenate([sparse, idx[:: max(1, len(idx) // 20000)]]))
    sp = flat_pts[sparse]
    cands: list[_Candidate] = []
    depth_maps = _DepthMaps(surface, views)
    for v in range(len(views)):
        vv = np.full(len(sp), v)
        uv, z = views.project(vv, sp)
        near = views.inside(vv, uv, margin_px=-0.1 * float(views.sizes[v].max())) & (z > 0)
        if progress:
            progress(0.5 * (v + 1) / len(views), "visibility", 0)
        if not near.any():
            continue
        stats.images_considered += 1
        pg = np.zeros((nbr, nbc), np.uint8)
        pg.flat[np.unique(patch[sparse[near]])] = 1
        grown = cv2.dilate(pg, np.ones((3, 3), np.uint8)).ravel()
        sel = np.concatenate([order[bounds[p]:bounds[p + 1]] for p in np.flatnonzero(grown)])
        c = _candidate(depth_maps, views, v, flat_pts, flat_nrm, sel)
        if c is not None:
            cands.append(c)
    if not cands:
        return out, np.full((h, w), -1, np.int64), stats
    label = _choose_patches(cands, patch, nbr * nbc, n_pix, hit)
    used = sorted(set(label[label >= 0].tolist()))
    colours: list[NDArray[np.float32]] = [np.zeros((0, 3), np.float32)] * len(cands)
    gsds = []
    for n_done, k in enumerate(used, start=1):
        c = cands[k]
        img = image(c.view)
        if img is None:
            label[label == k] = -1
            continue
        # The pyramid level whose pixel matches the view's: finer source pixels would alias.
        g = float(np.median(c.cost))
        gsds.append(g)
        c.level = int(np.clip(np.floor(np.log2(max(frame.gsd_m / g, 1.0))), 0, 5))
        colours[k] = _sample(_pyramid(img, c.level), c.uv, c.level)
        stats.images_used.append(views.image_ids[c.view])
        if progress:
            progress(0.5 + 0.3 * n_done / len(used), "sampling", n_done)
    gains = _gains(cands, colours, patch, nbr * nbc, used) if blend else np.ones(len(cands))
    for k in used:
        if len(colours[k]):
            stats.gains[views.image_ids[cands[k].view]] = round(float(gains[k]), 4)
    stats.median_source_gsd_mm = 1000 * float(np.median(gsds)) if gsds else 0.0
    flat = np.zeros((n_pix, 3), np.float32)
    for k in used:
        c = cands[k]
        if not len(colours[k]):
            continue
        mine = label[c.pixels] == k
        flat[c.pixels[mine]] = colours[k][mine] * gains[k]
    base = np.clip(flat, 0, 255).reshape(h, w, 3)
    label2 = label.reshape(h, w)
    if not blend or len(used) < 2:
        return base.astype(np.uint8), label2, stats
    out = _multiband(base, label2, cands, colours, gains, used, frame, progress)
    out[label2 < 0] = 0
    return out, label2, stats


def _multiband(base: NDArray[np.float32], label: IntArray, cands: list[_Candidate], colours: list, gains: FloatArray,
               used: list[int], frame: ViewFrame, progress: Callable[[float, str, int], None] | None
               ) -> NDArray[np.uint8]:
    """Multi-band blending of the patches: each image contributes inside its patches, its own pixels (or the
    mosaic where it has none) around them, so the low frequencies cross the seams smoothly and the detail
    stays sharp."""
    h, w = label.shape
    b = max(PATCH_MIN_PX, int(round(PATCH_M / frame.gsd_m)))
    bands = int(np.clip(np.log2(b), 1, 6))
    pad = 2 ** bands
    blender = cv2.detail.MultiBandBlender(0, bands)
    blender.prepare((0, 0, w, h))
    kernel = np.ones((3, 3), np.uint8)
    for n_done, k in enumerate(used, start=1):
        mask = (label == k).astype(np.uint8)
        if not mask.any() or not len(colours[k]):
            continue
        ys, xs = np.nonzero(mask)
        y0, y1 = max(0, ys.min() - pad), min(h, ys.max() + pad + 1)
        x0, x1 = max(0, xs.min() - pad), min(w, xs.max() + pad + 1)
        img = base[y0:y1, x0:x1].copy()
        c = cands[k]
        r, q = np.divmod(c.pixels, w)
        inb = (r >= y0) & (r < y1) & (q >= x0) & (q < x1)
        img[r[inb] - y0, q[inb] - x0] = np.clip(colours[k][inb] * gains[k], 0, 255)
        m = cv2.dilate(mask[y0:y1, x0:x1], kernel) * 255  # a pixel of overlap keeps the seam closed
        blender.feed(img.astype(np.int16), m, (int(x0), int(y0)))
        if progress:
            progress(0.8 + 0.2 * n_done / len(used), "blending", n_done)
    # None lets OpenCV allocate the outputs; its stubs declare only array arguments
    res, _ = blender.blend(None, None)  # type: ignore[call-overload]
    return np.clip(res, 0, 255).astype(np.uint8)


SEAM_RATIO = 1.5  # a border is a visible seam when its colour step is this many times the step beside it


def seam_share(rgb: NDArray[np.uint8], label: IntArray, depth: NDArray[np.float32] | None = None,
               edge_m: float = 0.02) -> tuple[float, int]:
    """Share of patch borders that show as seams, and the number of borders (pairs of source images meeting).

    For every pair of neighbouring pixels from two different images, the intensity step across the border is
    compared with the steps one pixel to either side along the same line (inside the patches). A border (all
    pixel pairs between the same two images) is a visible seam when its mean step exceeds SEAM_RATIO times
    the mean step beside it; the share is counted in border length. With `depth`, pairs across a step in
    depth of more than `edge_m` are left out: there the surface itself has an edge (a flange over the deck)
    and its colour step is real."""
    g = rgb.astype(np.float32).mean(axis=2)
    dd = np.zeros(label.shape, np.float32) if depth is None else np.nan_to_num(depth, nan=1e6)
    keys, across, beside = [], [], []
    for gg, ll, zz in ((g, label, dd), (g.T, label.T, dd.T)):
        if ll.shape[1] < 4:
            continue
        a, b = ll[:, 1:-2], ll[:, 2:-1]  # the pair (c+1, c+2), with c and c+3 beside it
        left, right = ll[:, :-3], ll[:, 3:]
        flat = np.abs(zz[:, 3:] - zz[:, :-3]) <= edge_m
        m = (a >= 0) & (b >= 0) & (a != b) & (left == a) & (right == b) & flat
        step = np.abs(gg[:, 2:-1] - gg[:, 1:-2])[m]
        side = 0.5 * (np.abs(gg[:, 1:-2] - gg[:, :-3]) + np.abs(gg[:, 3:] - gg[:, 2:-1]))[m]
        lo, hi = np.minimum(a[m], b[m]), np.maximum(a[m], b[m])
        keys.append(lo * (int(label.max()) + 1) + hi)
        across.append(step)
        beside.append(side)
    if not keys or not sum(len(k) for k in keys):
        return 0.0, 0
    k, s, r = np.concatenate(keys), np.concatenate(across), np.concatenate(beside)
    uniq, inv, counts = np.unique(k, return_inverse=True, return_counts=True)
    mean_s = np.bincount(inv, weights=s) / counts
    mean_r = np.bincount(inv, weights=r) / counts
    visible = mean_s > SEAM_RATIO * np.maximum(mean_r, 0.5)
    return float(counts[visible].sum() / counts.sum()), len(uniq)
