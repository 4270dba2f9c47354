"""Dense reconstruction on the CPU: rectified pairs, OpenCV StereoSGBM, left-right and multi-view
consistency, fusion into one coloured cloud with normals. With CUDA, pycolmap's PatchMatch stereo and
fusion instead.

Per reference view: source views are the registered images sharing the most sparse points with it at a
triangulation angle in [min_angle, max_angle] degrees. Each (reference, source) pair is rectified with its
own rotations (the baseline is the x axis, so SGBM always searches along rows with the reference as the
left image) at the reference's focal length, on canvases cropped to where the sparse points say the scene
is: OpenCV's stereoRectify with alpha=1 shrinks the oblique pairs of a close-range orbit to a quarter of
their resolution or less. SGBM (light smoothing, so that small openings are not bridged) runs in both
directions; disparities that disagree by more than lr_max_diff_px are dropped, and so are pixels next to a
disparity discontinuity (plate edges, bolt heads: mixed pixels). The disparity is then sampled at every
reference pixel (no rounding) and turned into depth along that pixel's ray.

A reference pixel is kept when at least min_views - 1 sources agree on its depth within depth_tolerance
(relative), with the baseline-weighted mean of the agreeing depths. Reference views' points are
concatenated; duplicates are thinned in ``surface.clean``.
"""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np
import pycolmap

from .dense_schedule import DepthSlots, pair_plan
from .dense_views import ImageCache, ViewTiming, median_depth, working_scale
from .disparity import nan_median, search_window, unreliable

MAX_CANVAS = 2.0  # rectified canvas side / image side at most (oblique pairs are cropped to the scene)


@dataclass(frozen=True)
class DenseOptions:
    image_size_px: int = 2000  # longest side of the working resolution (COLMAP's dense default); never enlarged
    target_gsd: float = 0.0  # model units per pixel at a view's median scene depth; 0: image_size_px alone
    neighbor_views: int = 4  # Sceaux view 1: 4 sources kept 99 % of 6's points for 0.75 x the CPU (SGBM)
    min_triangulation_angle_deg: float = 3.0
    max_triangulation_angle_deg: float = 45.0
    min_views: int = 3
    max_reprojection_error_px: float = 2.0
    depth_tolerance: float = 0.003  # relative depth agreement between sources
    threads: int = 0
    cuda: bool = False
    max_reference_views: int = 0  # 0: every registered image
    sgbm_block: int = 5
    sgbm_p1: int = 4  # times block^2: half of OpenCV's suggestion for one channel (8, 32), so that SGBM does not
    sgbm_p2: int = 12  # bridge small openings (an empty bolt hole is 8-13 px) with the plate's disparity
    uniqueness: int = 10
    speckle_window: int = 100
    speckle_range: int = 2
    lr_max_diff_px: float = 1.0
    edge_jump_px: float = 2.0  # a disparity step above this within 3 x 3 pixels is a discontinuity
    # Pixels removed (besides one) around invalid areas at least gap_min_px across. An empty bolt hole seen
    # obliquely shows its inner wall, which SGBM smooths into a sloping surface inside the hole; only a thin
    # sliver of it fails the left-right check. On the splice-plate capture at 1024 x 768, (gap 3, erosion 1)
    # left 8 % of the solid plate's density in the hole and covered 89.5 % of the plate at 5 mm; (5, 2) left
    # 10 % (not a gap) and covered 87.6 %; (3, 2) left 3 % but covered 81 %.
    edge_erosion_px: int = 1
    gap_min_px: int = 3
    # OpenCV's semi-global matcher: "sgbm" (5 paths, the default) or "3way": 0.52-0.60 x its CPU time per Sceaux
    # view at 2,000 px (31.8 against 61.6 s with 4 sources), but on the splice-plate twin (8 views, 640 px) completeness at 5 mm fell
    # from 79.4 to 74.0 % (10 mm: 92.8 to 88.7 %), so it is not the default. 3way stripes rows over OpenCV's
    # threads; densify keeps one per worker, so its cloud does not depend on the thread count either.
    sgbm_mode: str = "sgbm"
    # One SGBM pair for both views where both chose it (dense_schedule.pair_plan): on the Sceaux model 28 pairs
    # instead of 44, 0.72 x the CPU at 800 px; but on the splice-plate twin (33 views, 640 px, same model) completeness
    # fell from 85.4 to 83.4 % at 5 mm (94.3 to 93.7 % at 10 mm) for 0.86 x the CPU, so it is not the default.
    share_pairs: bool = False


@dataclass
class Cloud:
    points: np.ndarray  # (N, 3) in the model's frame (ENU metres when georegistered)
    colors: np.ndarray  # (N, 3) uint8
    normals: np.ndarray  # (N, 3) unit, facing the cameras


@dataclass
class _View:
    image_id: int
    name: str
    K: np.ndarray
    dist: np.ndarray
    R: np.ndarray
    t: np.ndarray
    size: tuple[int, int]  # width, height at dense resolution
    scale: float

    @property
    def centre(self) -> np.ndarray:
        return -self.R.T @ self.t

    @property
    def focal(self) -> float:
        return float(0.5 * (self.K[0, 0] + self.K[1, 1]))

    @cached_property
    def rays(self) -> np.ndarray:
        """(H, W, 3) camera-frame ray (x, y, 1) of every pixel of the (distorted) image."""
        w, h = self.size
        u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
        xy = cv2.undistortPoints(np.stack([u.ravel(), v.ravel()], 1).reshape(-1, 1, 2), self.K, self.dist,
                                 criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 1e-9)).reshape(h, w, 2)
        return np.concatenate([xy, np.ones((h, w, 1))], 2)


def _views(rec: pycolmap.Reconstruction, max_side: int, target_gsd: float = 0.0) -> dict[int, _View]:
    out = {}
    for iid, im in rec.images.items():
        if not im.has_pose:
            continue
        cam = im.camera
        s = working_scale(cam, max_side, median_depth(rec, im) if target_gsd > 0 else 0.0, target_gsd)
        p = np.asarray(cam.params, float)
        name = cam.model_name
        if name in ("SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL"):
            fx = fy = p[0]
            cx, cy = p[1], p[2]
            d = np.array([p[3] if len(p) > 3 else 0.0, p[4] if len(p) > 4 else 0.0, 0.0, 0.0])
        else:
            fx, fy, cx, cy = p[:4]
            d = np.array(list(p[4:8]) + ([p[8]] if len(p) > 8 else []), float) if len(p) > 4 else np.zeros(4)
        # COLMAP puts the centre of the first pixel at (0.5, 0.5), OpenCV at (0, 0): scale in COLMAP's
        # convention, then shift half a pixel into OpenCV's (remap and SGBM index pixels from 0).
        K = np.array([[fx * s, 0, cx * s - 0.5], [0, fy * s, cy * s - 0.5], [0, 0, 1.0]])
        pose = im.cam_from_world()
        out[iid] = _View(iid, im.name, K, d, np.asarray(pose.rotation.matrix(), float), np.asarray(pose.translation, float),
                         (round(cam.width * s), round(cam.height * s)), s)
    return out


def select_neighbors(rec: pycolmap.Reconstruction, views: dict[int, _View], options: DenseOptions) -> dict[int, list[int]]:
    """Source views per reference view by shared sparse points and triangulation angle."""
    shared: dict[int, dict[int, list[np.ndarray]]] = {i: {} for i in views}
    for p in rec.points3D.values():
        ids = sorted({e.image_id for e in p.track.elements if e.image_id in views})
        for a in ids:
            for b in ids:
                if a != b:
                    shared[a].setdefault(b, []).append(p.xyz)
    out = {}
    lo, hi = np.radians(options.min_triangulation_angle_deg), np.radians(options.max_triangulation_angle_deg)
    for a, others in shared.items():
        scored = []
        for b, pts in others.items():
            if len(pts) < 10:
                continue
            x = np.array(pts)
            ra = x - views[a].centre
            rb = x - views[b].centre
            cos = (ra * rb).sum(1) / (np.linalg.norm(ra, axis=1) * np.linalg.norm(rb, axis=1) + 1e-12)
            ang = float(np.median(np.arccos(np.clip(cos, -1, 1))))
            if lo <= ang <= hi:
                # Favour many shared points at a moderate angle (about 15 degrees).
                scored.append((len(pts) * min(1.0, ang / np.radians(15.0)), b))
        out[a] = [b for _, b in sorted(scored, reverse=True)[: options.neighbor_views]]
    return out


SGBM_MODES = {"sgbm": cv2.STEREO_SGBM_MODE_SGBM, "3way": cv2.STEREO_SGBM_MODE_SGBM_3WAY}


def _sgbm(left: np.ndarray, right: np.ndarray, dmin: int, ndisp: int, o: DenseOptions) -> np.ndarray:
    b = o.sgbm_block
    m = cv2.StereoSGBM.create(minDisparity=dmin, numDisparities=ndisp, blockSize=b, P1=o.sgbm_p1 * b * b,
                              P2=o.sgbm_p2 * b * b, disp12MaxDiff=-1, uniquenessRatio=o.uniqueness,
                              speckleWindowSize=o.speckle_window, speckleRange=o.speckle_range,
                              mode=SGBM_MODES[o.sgbm_mode])
    d = m.compute(left, right).astype(np.float32) / 16.0
    d[d < dmin] = np.nan
    return d


@dataclass
class _Rectified:
    R1: np.ndarray  # reference camera -> rectified frame
    R2: np.ndarray  # source camera -> rectified frame
    f: float
    c1: tuple[float, float]  # principal point (cx, cy) of the reference canvas
    c2: tuple[float, float]
    size: tuple[int, int]  # canvas width, height (both views)
    baseline: float  # model units

    def depth(self, d: np.ndarray) -> np.ndarray:
        """Rectified-frame depth of a canvas disparity (reference x minus source x)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.f * self.baseline / (d - (self.c1[0] - self.c2[0]))

    def disparity(self, z: np.ndarray) -> np.ndarray:
        return self.f * self.baseline / z + (self.c1[0] - self.c2[0])


def _rect_points(R: np.ndarray, f: float, rays: np.ndarray) -> np.ndarray:
    r = rays @ R.T
    ok = r[:, 2] > 0.05 * np.linalg.norm(r, axis=1)
    return f * r[ok, :2] / r[ok, 2:]


def _border_rays(v: _View, n: int = 24) -> np.ndarray:
    w, h = v.size
    t = np.linspace(0, 1, n)
    uv = np.concatenate([np.c_[t * (w - 1), 0 * t], np.c_[t * (w - 1), 0 * t + h - 1], np.c_[0 * t, t * (h - 1)],
                         np.c_[0 * t + w - 1, t * (h - 1)]])
    xy = cv2.undistortPoints(uv.reshape(-1, 1, 2), v.K, v.dist).reshape(-1, 2)
    return np.c_[xy, np.ones(len(xy))]


def rectify(ref: _View, src: _View, scene: np.ndarray) -> _Rectified | None:
    """Rectification with the baseline as x axis (source to the right), at the reference's focal length, on
    canvases cropped to the scene (world points `scene`, e.g. the reference's sparse points)."""
    e = src.centre - ref.centre
    base = float(np.linalg.norm(e))
    if base <= 0:
        return None
    e /= base
    z = ref.R[2] + src.R[2]
    z = z - (z @ e) * e
    if np.linalg.norm(z) < 0.2:  # the source is (nearly) in front of or behind the reference
        return None
    z /= np.linalg.norm(z)
    Rw = np.stack([e, np.cross(z, e), z])  # world -> rectified (rows x, y, z)
    R1, R2 = Rw @ ref.R.T, Rw @ src.R.T
    f = ref.focal
    boxes = []
    for v, R in ((ref, R1), (src, R2)):
        border = _rect_points(R, f, _border_rays(v))
        cam = scene @ v.R.T + v.t
        pts = _rect_points(R, f, cam[cam[:, 2] > 0] / cam[cam[:, 2] > 0, 2:])
        if len(border) < 8 or len(pts) < 10:
            return None
        lo, hi = np.percentile(pts, 1, axis=0), np.percentile(pts, 99, axis=0)
        pad = 0.15 * (hi - lo) + 16
        blo, bhi = border.min(0), border.max(0)
        lo, hi = np.maximum(lo - pad, blo), np.minimum(hi + pad, bhi)
        boxes.append((lo, hi))
    (lo1, hi1), (lo2, hi2) = boxes
    y0, y1 = max(lo1[1], lo2[1]), min(hi1[1], hi2[1])
    wmax, hmax = MAX_CANVAS * ref.size[0], MAX_CANVAS * ref.size[1]
    if y1 - y0 < 16:
        return None
    if y1 - y0 > hmax:
        yc = 0.5 * (y0 + y1)
        y0, y1 = yc - hmax / 2, yc + hmax / 2
    xs = []
    for lo, hi in ((lo1, hi1), (lo2, hi2)):
        x0, x1 = lo[0], hi[0]
        if x1 - x0 > wmax:
            xc = 0.5 * (x0 + x1)
            x0, x1 = xc - wmax / 2, xc + wmax / 2
        xs.append((x0, x1))
    w = int(np.ceil(max(x1 - x0 for x0, x1 in xs))) + 1
    h = int(np.ceil(y1 - y0)) + 1
    return _Rectified(R1, R2, f, (-xs[0][0], -y0), (-xs[1][0], -y0), (w, h), base)


def _maps(v: _View, R: np.ndarray, rect: _Rectified, c: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    P = np.array([[rect.f, 0, c[0]], [0, rect.f, c[1]], [0, 0, 1.0]])
    return cv2.initUndistortRectifyMap(v.K, v.dist, R, P, rect.size, cv2.CV_32FC1)


def _checked(disp: np.ndarray, other: np.ndarray, towards: float, inside: np.ndarray, o: DenseOptions) -> np.ndarray:
    """A canvas's disparity where the other canvas's (at x + towards * d) agrees and the pixel is trusted."""
    h, w = disp.shape
    X, Y = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    back = cv2.remap(other, X + towards * np.nan_to_num(disp, nan=1e6), Y, cv2.INTER_NEAREST,
                     borderMode=cv2.BORDER_CONSTANT, borderValue=np.nan)
    out = np.where(inside & (np.abs(back - disp) <= o.lr_max_diff_px), disp, np.nan).astype(np.float32)
    out[unreliable(out, o.edge_jump_px, o.edge_erosion_px, o.gap_min_px)] = np.nan
    return out


def _sampled(v: _View, R: np.ndarray, c: tuple[float, float], rect: _Rectified, disp: np.ndarray) -> np.ndarray:
    """Depth (along v's optical axis) at every pixel of v from its canvas's disparity: the pixel's ray in the
    rectified frame gives its canvas coordinates and the rectified depth."""
    r = v.rays @ R.T
    with np.errstate(divide="ignore", invalid="ignore"):
        mx = (rect.f * r[..., 0] / r[..., 2] + c[0]).astype(np.float32)
        my = (rect.f * r[..., 1] / r[..., 2] + c[1]).astype(np.float32)
    ds = cv2.remap(disp, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=np.nan)
    z = rect.depth(ds) / r[..., 2]
    z[~(z > 0)] = np.nan
    return z.astype(np.float32)


def pair_depths(ref: _View, src: _View, img_ref: np.ndarray, img_src: np.ndarray, scene: np.ndarray,
                o: DenseOptions, both: bool = True) -> tuple[np.ndarray, np.ndarray | None, float] | None:
    """Depth maps (H, W) of the reference's pixels and, with `both`, of the source's (NaN where unknown) from one
    rectified pair, and the baseline. SGBM runs both ways for the left-right check, so the source's map costs only
    its check and sampling."""
    rect = rectify(ref, src, scene)
    if rect is None:
        return None
    m1, m2 = _maps(ref, rect.R1, rect, rect.c1), _maps(src, rect.R2, rect, rect.c2)
    L = cv2.cvtColor(cv2.remap(img_ref, *m1, cv2.INTER_LINEAR), cv2.COLOR_BGR2GRAY)
    Rr = cv2.cvtColor(cv2.remap(img_src, *m2, cv2.INTER_LINEAR), cv2.COLOR_BGR2GRAY)
    # Disparity range from the scene points in front of both views.
    cam = scene @ (rect.R1 @ ref.R).T + rect.R1 @ ref.t
    zr = cam[cam[:, 2] > 0, 2]
    if len(zr) < 10:
        return None
    dl, dh = rect.disparity(np.percentile(zr, 99)), rect.disparity(np.percentile(zr, 1))
    span = dh - dl
    # SGBM needs minDisparity + numDisparities inside the canvas (less half a block): a canvas narrower than
    # the scene's disparity range (a pair at a wide angle to a deep scene) is searched only as far as it goes.
    search = search_window(L.shape[1], dl - 0.25 * span - 8, dh + 0.25 * span + 8, rect.disparity(zr))
    if search is None:
        return None
    disp = _sgbm(L, Rr, *search, o)
    disp_r = _sgbm(Rr[:, ::-1].copy(), L[:, ::-1].copy(), *search, o)[:, ::-1].copy()

    def inside(img: np.ndarray, m: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        return cv2.remap(np.full(img.shape[:2], 255, np.uint8), *m, cv2.INTER_NEAREST, borderValue=0) > 0

    z_ref = _sampled(ref, rect.R1, rect.c1, rect, _checked(disp, disp_r, -1.0, inside(img_ref, m1), o))
    z_src = _sampled(src, rect.R2, rect.c2, rect, _checked(disp_r, disp, 1.0, inside(img_src, m2), o)) if both else None
    return z_ref, z_src, rect.baseline


def pair_depth(ref: _View, src: _View, img_ref: np.ndarray, img_src: np.ndarray, scene: np.ndarray,
               o: DenseOptions) -> tuple[np.ndarray, float] | None:
    """Depth map (H, W) of the reference's pixels from one source (NaN where unknown), and the baseline."""
    got = pair_depths(ref, src, img_ref, img_src, scene, o, both=False)
    return None if got is None else (got[0], got[2])


def _backproject(ref: _View, depth: np.ndarray, img: np.ndarray) -> Cloud:
    pts_cam = ref.rays * depth[..., None]
    v, u = np.nonzero(np.isfinite(depth))
    x = pts_cam[v, u]
    world = (x - ref.t) @ ref.R
    colors = img[v, u][:, ::-1]
    # Normals from the point map's neighbours (cross product of the horizontal and vertical differences),
    # the viewing direction where a neighbour is missing; oriented towards the camera.
    p = np.pad(pts_cam, ((1, 1), (1, 1), (0, 0)), constant_values=np.nan)
    dx = p[1:-1, 2:] - p[1:-1, :-2]
    dy = p[2:, 1:-1] - p[:-2, 1:-1]
    n = np.cross(dx[v, u], dy[v, u])
    bad = ~np.isfinite(n).all(1) | (np.linalg.norm(np.nan_to_num(n), axis=1) == 0)
    n[bad] = -x[bad]
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    n *= -np.sign((n * x).sum(1, keepdims=True) + 1e-12)
    return Cloud(world, colors.astype(np.uint8), n @ ref.R)


def fuse(maps: list[np.ndarray], weights: list[float], options: DenseOptions) -> np.ndarray | None:
    """One reference view's depth from its sources' maps (NaN where fewer than min_views - 1 agree), the
    weighted mean of the agreeing depths; None when too few sources gave a map."""
    need = max(options.min_views - 1, 1)
    if len(maps) < need:
        return None
    stack = np.stack(maps)
    med = nan_median(stack)
    close = np.abs(stack - med) <= options.depth_tolerance * med
    agree = close.sum(0)
    wts = np.asarray(weights, np.float32)[:, None, None] * close
    mean = (np.where(close, stack, 0.0) * wts).sum(0) / np.maximum(wts.sum(0), 1e-12)
    return np.where(agree >= need, mean, np.nan).astype(np.float32)


def reference_depth(ref: _View, sources: list[_View], image: Callable[[int], np.ndarray], scene: np.ndarray,
                    options: DenseOptions) -> np.ndarray | None:
    """Fused depth map of one reference view from its sources, each pair matched for this view alone."""
    maps, weights = [], []
    for src in sources:
        got = pair_depth(ref, src, image(ref.image_id), image(src.image_id), scene, options)
        if got is not None:
            maps.append(got[0])
            weights.append(got[1] ** 2)  # depth precision grows with the baseline
    return fuse(maps, weights, options)


def workers_for(options: DenseOptions) -> int:
    """Reference views computed at once: `threads`, else every core."""
    return max(1, options.threads or os.cpu_count() or 1)


def densify(rec: pycolmap.Reconstruction, image_dir: Path, work: Path, options: DenseOptions,
            progress: Callable[[int, int, str], None] | None = None,
            stats: list[ViewTiming] | None = None) -> Cloud | None:
    """Fused dense cloud of a registered model (CPU SGBM, or pycolmap PatchMatch when options.cuda).

    CPU: the stereo pairs the reference views chose (`dense_schedule.pair_plan`; a pair two views chose is matched
    once and serves both) run `workers_for(options)` at a time on threads (SGBM, remap and numpy release the GIL);
    the thread that completes a view's last pair fuses and back-projects it, so both cores stay on the work to the
    end. Memory grows with the views holding maps at once (pairs run in view order, so few) and the image cache.
    Each map depends only on its pair's inputs and a view fuses its maps in its own source order, so the cloud
    (assembled in view order) is the same at any thread count. `stats`, when given, receives each view's timing in
    view order: its fusion plus its share of its pairs' seconds (a shared pair counts half)."""
    progress = progress or (lambda *a: None)
    if options.cuda:
        from .dense_cuda import patch_match

        return patch_match(rec, image_dir, work, options, progress)
    workers = workers_for(options)
    # One OpenCV thread per worker: the pairs are the parallel unit, and nested pools would oversubscribe the cores.
    cv2.setNumThreads(1 if workers > 1 else max(options.threads, 0))
    views = _views(rec, options.image_size_px, options.target_gsd)
    neighbors = select_neighbors(rec, views, options)
    refs = sorted(views)
    if options.max_reference_views:
        refs = refs[:: max(1, len(refs) // options.max_reference_views)][: options.max_reference_views]
    seen: dict[int, set[int]] = {iid: {p.point3D_id for p in rec.images[iid].points2D if p.has_point3D()} for iid in views}
    need = max(options.min_views - 1, 1)
    todo = [iid for iid in refs if len(seen[iid]) >= 10 and len(neighbors.get(iid, [])) >= need]
    plan = pair_plan(todo, neighbors, options.share_pairs)
    slots = DepthSlots({iid: neighbors[iid] for iid in todo})
    image = ImageCache(image_dir, views, (2 * options.neighbor_views + 2) * workers)
    seconds = dict.fromkeys(todo, 0.0)
    clock = threading.Lock()  # two workers may add to one view's seconds at once
    clouds: dict[int, Cloud | None] = {}

    def scene(ids: set[int]) -> np.ndarray:
        return np.array([rec.points3D[i].xyz for i in sorted(ids)]).reshape(-1, 3)

    def finish(iid: int) -> None:
        t0 = time.perf_counter()
        fused = fuse(*slots.take(iid), options)
        clouds[iid] = _backproject(views[iid], fused, image(iid)) if fused is not None else None
        views[iid].__dict__.pop("rays", None)  # (H, W, 3) doubles per view: kept only while its pairs run
        with clock:
            seconds[iid] += time.perf_counter() - t0

    def one(pair: tuple[int, int]) -> list[int]:
        """Match one pair, hand its maps to the views that want them, finish the views it completed."""
        t0 = time.perf_counter()
        wants = plan[pair]
        # A pair one view wants is rectified with that view as the reference, on its own sparse points (exactly as
        # when each view matched its sources alone); a shared pair on both views' points.
        a, b = (wants[0], pair[1] if wants[0] == pair[0] else pair[0]) if len(wants) == 1 else pair
        got = pair_depths(views[a], views[b], image(a), image(b), scene(seen[a] | seen[b] if len(wants) > 1 else seen[a]),
                          options, both=len(wants) > 1)
        weight = 0.0 if got is None else got[2] ** 2  # depth precision grows with the baseline
        done = [v for v, z in ((a, None if got is None else got[0]), (b, None if got is None else got[1])) if v in wants
                and slots.put(v, b if v == a else a, z, weight)]
        with clock:
            for v in wants:
                seconds[v] += (time.perf_counter() - t0) / len(wants)
        for v in done:
            finish(v)
        return done

    finished = 0
    progress(0, len(todo), f"dense: {len(todo)} reference views, {len(plan)} pairs, {workers} at a time")
    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="dense")
    try:
        for done in pool.map(one, plan):
            finished += len(done)
            if done:
                progress(finished, len(todo), f"dense view {finished} of {len(todo)}")  # may raise to cancel
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
    if stats is not None:
        for iid in todo:
            c = clouds[iid]
            stats.append(ViewTiming(views[iid].name, seconds[iid], len(neighbors[iid]), 0 if c is None else len(c.points),
                                    max(views[iid].size)))
    progress(len(todo), len(todo), "fused")
    kept = [c for iid in todo if (c := clouds[iid]) is not None]
    if not kept:
        return None
    return Cloud(np.vstack([c.points for c in kept]), np.vstack([c.colors for c in kept]),
                 np.vstack([c.normals for c in kept]))
