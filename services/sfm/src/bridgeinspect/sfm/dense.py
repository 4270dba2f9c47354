"""Dense reconstruction on the CPU: rectified pairs, OpenCV StereoSGBM, left-right and multi-view consistency,
fusion into one coloured cloud with normals. With CUDA, pycolmap's PatchMatch stereo and fusion instead.

Per reference view: source views are the registered images sharing the most sparse points with it at a
triangulation angle in [min_angle, 45] degrees. Each (reference, source) pair is rectified with
cv2.stereoRectify (vertical pairs are transposed so SGBM always searches along rows), matched with SGBM in
both directions, and disparities that disagree by more than 1 px between the two directions are dropped.
The surviving points are projected into the reference view as one depth map per source; a pixel is kept
when at least min_views - 1 sources agree on its depth (multi-view geometric consistency), with the median
depth. Reference views' points are concatenated; duplicates are thinned in ``surface.clean``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pycolmap

RECTIFY_ALPHA = 1.0  # cv2.stereoRectify: keep all pixels of both views
RECTIFIED_CANVAS = 1.5  # rectified image size / dense image size


@dataclass(frozen=True)
class DenseOptions:
    image_size_px: int = 1600
    neighbor_views: int = 6
    min_triangulation_angle_deg: float = 3.0
    max_triangulation_angle_deg: float = 45.0
    min_views: int = 3
    max_reprojection_error_px: float = 2.0
    depth_tolerance: float = 0.003  # relative depth agreement between sources (tighter keeps fewer, not better, points)
    threads: int = 0
    plane_sweep: bool = False
    cuda: bool = False
    max_reference_views: int = 0  # 0: every registered image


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


def _views(rec: pycolmap.Reconstruction, max_side: int) -> dict[int, _View]:
    out = {}
    for iid, im in rec.images.items():
        if not im.has_pose:
            continue
        cam = im.camera
        s = min(1.0, max_side / max(cam.width, cam.height))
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


def _load(image_dir: Path, v: _View) -> np.ndarray:
    img = cv2.imread(str(image_dir / v.name), cv2.IMREAD_COLOR)
    if img is None:
        raise FileNotFoundError(image_dir / v.name)
    if img.shape[1] != v.size[0]:
        img = cv2.resize(img, v.size, interpolation=cv2.INTER_AREA)
    return img


def _sgbm(left: np.ndarray, right: np.ndarray, dmin: int, ndisp: int) -> np.ndarray:
    block = 5
    m = cv2.StereoSGBM_create(minDisparity=dmin, numDisparities=ndisp, blockSize=block, P1=8 * 3 * block**2,
                              P2=32 * 3 * block**2, disp12MaxDiff=-1, uniquenessRatio=10, speckleWindowSize=100,
                              speckleRange=2, mode=cv2.STEREO_SGBM_MODE_SGBM)
    return m.compute(left, right).astype(np.float32) / 16.0


def pair_points(ref: _View, src: _View, img_ref: np.ndarray, img_src: np.ndarray,
                depth_range: tuple[float, float]) -> np.ndarray:
    """World points (N, 3) from one rectified pair with a left-right consistency check."""
    R_rel = src.R @ ref.R.T
    T_rel = src.t - R_rel @ ref.t
    # alpha=1 keeps every pixel of both views in the rectified pair (alpha=0 crops to the common valid area
    # and, for the oblique pairs of a close-range capture, throws most of the overlap away); the larger
    # canvas keeps the rectified focal length near the original one.
    size = (int(ref.size[0] * RECTIFIED_CANVAS), int(ref.size[1] * RECTIFIED_CANVAS))
    R1, R2, P1, P2, _, _, _ = cv2.stereoRectify(ref.K, ref.dist, src.K, src.dist, ref.size, R_rel, T_rel.reshape(3, 1),
                                                alpha=RECTIFY_ALPHA, newImageSize=size, flags=cv2.CALIB_ZERO_DISPARITY)
    vertical = abs(P2[1, 3]) > abs(P2[0, 3])
    b = P2[1, 3] if vertical else P2[0, 3]  # -f * baseline for a source to the right (below)
    if b > 0:
        return np.zeros((0, 3))  # the source lies left of (above) the reference: the reverse pair covers it
    f = P1[0, 0]
    m1 = cv2.initUndistortRectifyMap(ref.K, ref.dist, R1, P1, size, cv2.CV_32FC1)
    m2 = cv2.initUndistortRectifyMap(src.K, src.dist, R2, P2, size, cv2.CV_32FC1)
    L = cv2.cvtColor(cv2.remap(img_ref, *m1, cv2.INTER_LINEAR), cv2.COLOR_BGR2GRAY)
    Rr = cv2.cvtColor(cv2.remap(img_src, *m2, cv2.INTER_LINEAR), cv2.COLOR_BGR2GRAY)
    valid_l = cv2.remap(np.ones(img_ref.shape[:2], np.uint8), *m1, cv2.INTER_NEAREST) > 0
    if vertical:
        L, Rr, valid_l = L.T.copy(), Rr.T.copy(), valid_l.T.copy()
    fb = -b
    d_lo = max(0.0, fb / depth_range[1] * 0.8)
    d_hi = fb / depth_range[0] * 1.25
    dmin = int(np.floor(d_lo))
    ndisp = int(np.ceil((d_hi - dmin) / 16.0)) * 16
    ndisp = int(min(max(ndisp, 16), 256))
    room = L.shape[1] - 8 - dmin
    if room < 16:
        return np.zeros((0, 3))
    ndisp = min(ndisp, room // 16 * 16)
    disp = _sgbm(L, Rr, dmin, ndisp)
    # Right-to-left disparity by mirroring both images.
    disp_r = _sgbm(Rr[:, ::-1].copy(), L[:, ::-1].copy(), dmin, ndisp)[:, ::-1]
    h, w = disp.shape
    ys, xs = np.nonzero((disp > dmin) & valid_l)
    d = disp[ys, xs]
    xr = np.round(xs - d).astype(int)
    ok = (xr >= 0) & (xr < w)
    ys, xs, d, xr = ys[ok], xs[ok], d[ok], xr[ok]
    ok = np.abs(disp_r[ys, xr] - d) <= 1.0
    ys, xs, d = ys[ok], xs[ok], d[ok]
    if vertical:
        xs, ys = ys, xs
    z = fb / d
    cx, cy = P1[0, 2], P1[1, 2]
    pts_rect = np.column_stack([(xs - cx) * z / f, (ys - cy) * z / f, z])
    pts_ref = pts_rect @ R1  # rectified -> reference camera (R1 rotates reference into rectified)
    keep = (pts_ref[:, 2] > depth_range[0] * 0.7) & (pts_ref[:, 2] < depth_range[1] * 1.4)
    return (pts_ref[keep] - ref.t) @ ref.R  # camera -> world


def _depth_map(ref: _View, world: np.ndarray) -> np.ndarray:
    w, h = ref.size
    cam = world @ ref.R.T + ref.t
    z = cam[:, 2]
    uv = cam[:, :2] / z[:, None] @ ref.K[:2, :2].T + ref.K[:2, 2]
    u, v = np.round(uv[:, 0]).astype(int), np.round(uv[:, 1]).astype(int)
    ok = (u >= 0) & (u < w) & (v >= 0) & (v < h) & (z > 0)
    depth = np.full((h, w), np.inf, np.float32)
    np.minimum.at(depth, (v[ok], u[ok]), z[ok].astype(np.float32))
    depth[np.isinf(depth)] = np.nan
    return depth


def _backproject(ref: _View, depth: np.ndarray, img: np.ndarray) -> Cloud:
    v, u = np.nonzero(np.isfinite(depth))
    z = depth[v, u].astype(float)
    # Pixels are those of the undistorted reference image (the pair points were projected without distortion).
    x = np.column_stack([(u - ref.K[0, 2]) / ref.K[0, 0] * z, (v - ref.K[1, 2]) / ref.K[1, 1] * z, z])
    world = (x - ref.t) @ ref.R
    und = cv2.undistort(img, ref.K, ref.dist)
    colors = und[v, u][:, ::-1]
    # Normals from the depth map's gradient (camera frame), oriented towards the camera.
    gz_y, gz_x = np.gradient(np.nan_to_num(depth, nan=0.0))
    fx, fy = ref.K[0, 0], ref.K[1, 1]
    n_cam = np.column_stack([-gz_x[v, u] * fx / z, -gz_y[v, u] * fy / z, np.ones_like(z)])
    n_cam[:, :2] = -n_cam[:, :2] * -1
    n_cam /= np.linalg.norm(n_cam, axis=1, keepdims=True)
    n_cam *= -np.sign((n_cam * x).sum(1, keepdims=True) + 1e-12)
    return Cloud(world, colors.astype(np.uint8), n_cam @ ref.R)


def densify(rec: pycolmap.Reconstruction, image_dir: Path, work: Path, options: DenseOptions,
            progress: Callable[[int, int, str], None] | None = None) -> Cloud | None:
    """Fused dense cloud of a registered model (CPU SGBM, or pycolmap PatchMatch when options.cuda)."""
    progress = progress or (lambda *a: None)
    if options.cuda:
        return _patch_match(rec, image_dir, work, options, progress)
    if options.threads:
        cv2.setNumThreads(options.threads)
    views = _views(rec, options.image_size_px)
    neighbors = select_neighbors(rec, views, options)
    refs = sorted(views)
    if options.max_reference_views:
        refs = refs[:: max(1, len(refs) // options.max_reference_views)][: options.max_reference_views]
    # Depth range per view from its sparse points.
    depth_ranges: dict[int, tuple[float, float]] = {}
    for iid in refs:
        im = rec.images[iid]
        pts = np.array([rec.points3D[p.point3D_id].xyz for p in im.points2D if p.has_point3D()]).reshape(-1, 3)
        if len(pts) < 10:
            continue
        z = (pts @ views[iid].R.T + views[iid].t)[:, 2]
        depth_ranges[iid] = (float(np.percentile(z, 1)) * 0.8, float(np.percentile(z, 99)) * 1.25)
    clouds = []
    cache: dict[int, np.ndarray] = {}

    def image(i: int) -> np.ndarray:
        if i not in cache:
            if len(cache) > 2 * options.neighbor_views + 2:
                cache.pop(next(iter(cache)))
            cache[i] = _load(image_dir, views[i])
        return cache[i]

    need = max(options.min_views - 1, 1)
    for k, iid in enumerate(refs):
        progress(k, len(refs), f"dense view {k + 1} of {len(refs)}")
        if iid not in depth_ranges or len(neighbors.get(iid, [])) < need:
            continue
        ref = views[iid]
        maps = []
        for j in neighbors[iid]:
            pts = pair_points(ref, views[j], image(iid), image(j), depth_ranges[iid])
            if len(pts) == 0:
                # The source lies left of the reference: match it the other way round and keep the points.
                pts = pair_points(views[j], ref, image(j), image(iid), depth_ranges[iid])
            if len(pts):
                maps.append(_depth_map(ref, pts))
        if len(maps) < need:
            continue
        stack = np.stack(maps)
        with warnings.catch_warnings():  # pixels no source saw are all-NaN columns
            warnings.simplefilter("ignore", RuntimeWarning)
            med = np.nanmedian(stack, axis=0) if len(maps) > 1 else stack[0]
        close = np.abs(stack - med) <= options.depth_tolerance * med
        agree = close.sum(0)
        # The mean of the agreeing sources' depths: less noise than one source, no outlier pulls it.
        mean = np.where(close, stack, 0.0).sum(0) / np.maximum(agree, 1)
        fused = np.where(agree >= need, mean, np.nan)
        clouds.append(_backproject(ref, fused, image(iid)))
    progress(len(refs), len(refs), "fused")
    if not clouds:
        return None
    return Cloud(np.vstack([c.points for c in clouds]), np.vstack([c.colors for c in clouds]),
                 np.vstack([c.normals for c in clouds]))


def _patch_match(rec: pycolmap.Reconstruction, image_dir: Path, work: Path, options: DenseOptions,
                 progress: Callable[[int, int, str], None]) -> Cloud | None:
    """pycolmap PatchMatch stereo and fusion (CUDA builds only)."""
    import open3d as o3d

    mvs = work / "mvs"
    model = work / "model"
    model.mkdir(parents=True, exist_ok=True)
    rec.write(str(model))
    uo = pycolmap.UndistortCameraOptions()
    uo.max_image_size = options.image_size_px
    pycolmap.undistort_images(mvs, model, image_dir, undistort_options=uo)
    progress(0, 1, "PatchMatch stereo (CUDA)")
    pycolmap.patch_match_stereo(mvs)
    fo = pycolmap.StereoFusionOptions()
    fo.min_num_pixels = options.min_views
    fo.max_reproj_error = options.max_reprojection_error_px
    out = work / "fused.ply"
    pycolmap.stereo_fusion(out, mvs, options=fo)
    progress(1, 1, "fused")
    pc = o3d.io.read_point_cloud(str(out))
    if len(pc.points) == 0:
        return None
    return Cloud(np.asarray(pc.points), (np.asarray(pc.colors) * 255).astype(np.uint8), np.asarray(pc.normals))
