"""LocateObjects' library: multi-view association of boxes and their least-squares intersection (seed 000
§3.3.2), beyond the paper's two limits it names for this step (occlusion and scale).

1. Hypotheses: in every pair of neighbouring views (a k-d tree of camera centres, never all pairs) two boxes
   of one class whose centre rays pass within the association distance, in front of both cameras, at an
   angle of at least the triangulation angle, give a 3D point.
2. Tracks: hypotheses are gathered in a k-d tree; the best-supported point (most distinct views nearby)
   seeds an object, which takes per view the one unclaimed box whose ray passes closest (one box per image
   per object, one object per box); the views where the point projects into a box of the class are added.
3. Adjustment: least squares on the box centres' reprojection error with the robust loss; observations
   beyond the inlier limit are dropped and the point adjusted again; an object needs min_views inlier views
   and a ray angle of at least the triangulation angle.
4. With a surface: a view in which the surface hides the point is never used (occlusion), an object whose
   rays meet at too small an angle for its depth is snapped along its mean ray to the surface, and the
   surface's element ids name the element each object lies on.
5. Optionally an oriented 3D box whose projections fit the observed boxes (corner rays), facing the cameras
   (or the surface normal).

The centre of a bolt is the centre of what its boxes bound: the head with its washer, or the nut end when
only that side is seen.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .boxes import Detections
from .cameras import Views
from .intersection import PointFit, adjust_point, fit_box, midpoint, ray_pairs
from .occlusion import BOX_SAMPLES, box_sample_rays, floating, half_size_m, seen_through_boxes
from .surface import Surface

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

MAX_RANGE_M = 60.0  # hypotheses farther than this from both cameras are ray pairs that merely skim
PAIR_BLOCK = 4096  # ray pairs evaluated per block (memory bound)
INLIER_BOX_SHARE = 0.5
MAX_VIEW_SPREAD_DEG = 100.0  # largest angle between two views of one object (it stands on one side of a plate)
MAX_TRACKS_PER_BOX = 1  # candidate tracks a box may seed with a box of no other track (a ghost may follow)
MIN_INLIER_PX = 1.0


@dataclass(frozen=True)
class LocateOptions:
    """Library options (metres, pixels, degrees); the service fills the contract's defaults."""

    classes: tuple[int, ...]
    association_distance_m: dict[int, float]
    min_score: float = 0.25
    min_views: int = 3
    max_reprojection_error_px: float = 4.0
    robust_loss: str = "huber"
    robust_scale_px: float = 1.5
    min_triangulation_angle_deg: float = 2.0
    estimate_boxes: bool = True
    neighbour_distance_m: float = 15.0
    neighbour_angle_deg: float = 120.0
    occlusion_tolerance_m: float = 0.05


@dataclass
class Located:
    """One located object (ENU metres, pixels)."""

    cls: int
    centre: FloatArray
    covariance: FloatArray
    detections: IntArray  # indices into the Detections given
    views: IntArray
    residual_px: FloatArray
    max_angle_deg: float
    confidence: float
    facing: FloatArray  # unit vector from the object towards its cameras (mean)
    box_axes: FloatArray | None = None  # columns u, v, n
    box_half: FloatArray | None = None
    box_rms_px: float = 0.0
    snapped: bool = False
    element: int = -1
    floating: bool = False  # in front of the surface by more than its size (occlusion.floating): a likely ghost

    @property
    def sigma(self) -> FloatArray:
        d = np.diag(self.covariance)
        return np.sqrt(np.where(np.isfinite(d) & (d >= 0), d, np.inf))

    @property
    def rms_px(self) -> float:
        return float(np.sqrt(np.mean(self.residual_px**2))) if len(self.residual_px) else 0.0


@dataclass
class LocateResult:
    objects: list[Located]
    used: int  # detections considered (class and score filters passed)
    unassociated: int
    hypotheses: int
    tracks: int
    rms_px: float
    per_view_errors: dict[int, str] = field(default_factory=dict)


def _hypotheses(views: Views, det: Detections, cand: IntArray, pairs: IntArray, origins: FloatArray,
                dirs: FloatArray, opts: LocateOptions) -> tuple[FloatArray, IntArray, FloatArray]:
    """3D points of consistent box pairs in neighbouring views: points (H, 3), detection pairs (H, 2), angles."""
    by_view: dict[tuple[int, int], IntArray] = {}
    for c in opts.classes:
        sel = cand[det.cls[cand] == c]
        order = np.argsort(det.view[sel], kind="stable")
        sel = sel[order]
        if not len(sel):
            continue
        vs = det.view[sel]
        starts = np.searchsorted(vs, np.unique(vs))
        for s, e in zip(starts, [*starts[1:], len(sel)], strict=True):
            by_view[(c, int(vs[s]))] = sel[s:e]
    cos_min = np.cos(np.radians(opts.min_triangulation_angle_deg))
    pts, idx, ang = [], [], []
    for c in opts.classes:
        dmax = opts.association_distance_m[c]
        for a, b in pairs.tolist():
            da, db = by_view.get((c, a)), by_view.get((c, b))
            if da is None or db is None:
                continue
            ia, ib = np.repeat(da, len(db)), np.tile(db, len(da))
            for s in range(0, len(ia), PAIR_BLOCK):
                pa, pb = ia[s:s + PAIR_BLOCK], ib[s:s + PAIR_BLOCK]
                dist, sa, sb, mid = ray_pairs(origins[pa], dirs[pa], origins[pb], dirs[pb])
                cos = np.einsum("ij,ij->i", dirs[pa], dirs[pb])
                ok = (dist <= dmax) & (sa > 0.05) & (sb > 0.05) & (sa < MAX_RANGE_M) & (sb < MAX_RANGE_M) \
                    & (cos <= cos_min)
                if ok.any():
                    pts.append(mid[ok])
                    idx.append(np.column_stack([pa[ok], pb[ok]]))
                    ang.append(np.degrees(np.arccos(np.clip(cos[ok], -1, 1))))
    if not pts:
        return np.zeros((0, 3)), np.zeros((0, 2), np.int64), np.zeros(0)
    return np.concatenate(pts), np.concatenate(idx), np.concatenate(ang)


def _neighbourhoods(pts: FloatArray, hyp_cls: IntArray, hyp: IntArray, det_view: IntArray,
                    radius: dict[int, float]) -> tuple[IntArray, IntArray, IntArray]:
    """Per hypothesis, the hypotheses of its class within the class's association distance (itself included) as
    CSR (offsets, members), and the number of distinct views among their detections (the support)."""
    n = len(pts)
    pairs = cKDTree(pts).query_pairs(max(radius.values()), output_type="ndarray").astype(np.int64)
    if len(pairs):
        lut = np.zeros(int(max(radius)) + 1)
        for c, v in radius.items():
            lut[c] = v
        r = lut[hyp_cls[pairs[:, 0]]]
        d = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
        pairs = pairs[(hyp_cls[pairs[:, 0]] == hyp_cls[pairs[:, 1]]) & (d <= r)]
    self_ = np.arange(n, dtype=np.int64)
    a = np.concatenate([self_, pairs[:, 0], pairs[:, 1]])
    b = np.concatenate([self_, pairs[:, 1], pairs[:, 0]])
    order = np.argsort(a, kind="stable")
    a, b = a[order], b[order]
    offsets = np.searchsorted(a, np.arange(n + 1))
    nv = int(det_view.max()) + 1 if len(det_view) else 1
    keys = np.unique(np.concatenate([a * nv + det_view[hyp[b, 0]], a * nv + det_view[hyp[b, 1]]]))
    support = np.bincount(keys // nv, minlength=n)
    return offsets, b, support


@dataclass
class _Scene:
    """What every step of one LocateObjects run reads: the views, the detections with their undistorted centres
    and viewing rays, the options, the surface, and the boxes per view and class."""

    views: Views
    det: Detections
    opts: LocateOptions
    surface: Surface | None
    xy: FloatArray
    origins: FloatArray
    dirs: FloatArray
    neighbours_of: list[IntArray]
    by_view_cls: dict[tuple[int, int], IntArray]
    centres: FloatArray  # (N, 2) box centres, pixels
    sample_rays: FloatArray  # (N, K, 3) directions through each box's occlusion samples (zero without a surface)

    def seen(self, rows: IntArray, point: FloatArray) -> NDArray[np.bool_]:
        """Per detection row, whether its view sees `point` through its box (all True without a surface)."""
        if self.surface is None:
            return np.ones(len(rows), bool)
        return seen_through_boxes(self.views, self.surface, self.det.view[rows], self.det.box[rows], point,
                                  self.opts.occlusion_tolerance_m, sample_rays=self.sample_rays[rows])

    def adjust(self, chosen: IntArray, start: FloatArray) -> PointFit:
        return adjust_point(self.views, self.det.view[chosen], self.centres[chosen], start,
                            loss=self.opts.robust_loss, scale_px=self.opts.robust_scale_px, xy=self.xy[chosen])


def locate_objects(views: Views, det: Detections, opts: LocateOptions, *, surface: Surface | None = None,
                   progress: Callable[[str, float, str], None] | None = None) -> LocateResult:
    """Locate the objects of `det` (all views' detections) in 3D; see the module docstring."""
    def report(stage: str, frac: float, msg: str) -> None:
        if progress is not None:
            progress(stage, frac, msg)

    keep = np.isin(det.cls, opts.classes) & (det.score >= opts.min_score) & (det.view >= 0)
    cand = np.flatnonzero(keep)
    xy = np.zeros((len(det), 2))
    origins = np.zeros((len(det), 3))
    dirs = np.zeros((len(det), 3))
    if len(cand):
        xy[cand] = views.normalise(det.view[cand], det.centres[cand])
        origins[cand], dirs[cand] = views.rays(det.view[cand], det.centres[cand])
    pairs = views.neighbour_pairs(max_distance_m=opts.neighbour_distance_m, max_angle_deg=opts.neighbour_angle_deg)
    report("association", 0.0, f"{len(cand)} detections, {len(pairs)} neighbouring view pairs")
    pts, hyp, ang = _hypotheses(views, det, cand, pairs, origins, dirs, opts)
    report("association", 0.3, f"{len(pts)} pair hypotheses")
    claimed = np.zeros(len(det), bool)
    objects: list[Located] = []
    tracks = 0
    if len(pts):
        hyp_cls = det.cls[hyp[:, 0]]
        offsets, members, support = _neighbourhoods(pts, hyp_cls, hyp, det.view, opts.association_distance_m)
        order = np.lexsort((-ang, -support))
        by_view_cls: dict[tuple[int, int], IntArray] = {}
        for v, c in {(int(a), int(b)) for a, b in zip(det.view[cand], det.cls[cand], strict=True)}:
            by_view_cls[(v, c)] = cand[(det.view[cand] == v) & (det.cls[cand] == c)]
        sample_rays = np.zeros((len(det), len(BOX_SAMPLES), 3))
        if surface is not None:
            sample_rays[cand] = box_sample_rays(views, det.view[cand], det.box[cand])
        scene = _Scene(views, det, opts, surface, xy, origins, dirs, views.neighbours_of(pairs), by_view_cls,
                       det.centres, sample_rays)
        # Phase A: a candidate track from every seed whose two boxes no candidate holds together yet. Tracks may
        # share boxes here: a ghost (boxes of neighbouring bolts of a regular row that meet behind the plate
        # when the cameras fly parallel to it) competes with the true point for the same boxes.
        member_of: dict[int, set[int]] = {}
        candidates: list[Located] = []
        for k, h in enumerate(order):
            if k % 2000 == 0:
                report("intersection", 0.3 + 0.4 * k / len(order), f"{len(candidates)} candidate tracks")
            a, b = int(hyp[h, 0]), int(hyp[h, 1])
            ma, mb = member_of.get(a, set()), member_of.get(b, set())
            if support[h] < max(2, opts.min_views) or ma & mb or (len(ma) >= MAX_TRACKS_PER_BOX and
                                                                   len(mb) >= MAX_TRACKS_PER_BOX):
                continue
            tracks += 1
            obj = _track(scene, members[offsets[h]:offsets[h + 1]], pts, hyp)
            if obj is not None:
                for d in obj.detections.tolist():
                    member_of.setdefault(d, set()).add(len(candidates))
                candidates.append(obj)
        # Phase B: the best candidates take their boxes first (on the surface, then more views, then a smaller
        # residual); a candidate that lost boxes to a better one is adjusted again on what is left.
        candidates.sort(key=lambda o: (o.floating, -len(o.detections), o.rms_px))
        for k, obj in enumerate(candidates):
            if k % 500 == 0:
                report("intersection", 0.7 + 0.2 * k / max(len(candidates), 1), f"{len(objects)} objects located")
            lost = claimed[obj.detections]
            if lost.any() and obj.floating:
                continue  # off the surface and competing for boxes an object on it holds: a ghost
            if lost.any():
                obj = _refit(scene, obj.detections[~lost], obj.centre)
                if obj is None:
                    continue
            claimed[obj.detections] = True
            objects.append(obj)
    report("intersection", 0.9, f"{len(objects)} objects located")
    if opts.estimate_boxes:
        for obj in objects:
            sel = obj.detections
            obj.box_axes, obj.box_half, obj.box_rms_px = fit_box(views, det.view[sel], det.box[sel], obj.centre,
                                                                obj.facing)
    if surface is not None and objects:
        _, prim = surface.closest(np.array([o.centre for o in objects]))
        for o, e in zip(objects, surface.elements(prim), strict=True):
            o.element = int(e)
    res = np.concatenate([o.residual_px for o in objects]) if objects else np.zeros(0)
    rms = float(np.sqrt(np.mean(res**2))) if len(res) else 0.0
    return LocateResult(objects, len(cand), int(len(cand) - claimed[cand].sum()), len(pts), tracks, rms)


def _track(sc: _Scene, nb: IntArray, pts: FloatArray, hyp: IntArray) -> Located | None:
    """The object a seed's neighbourhood of hypotheses points at, or None."""
    det = sc.det
    cls = int(det.cls[hyp[nb[0], 0]])
    dmax = sc.opts.association_distance_m[cls]
    x0 = np.median(pts[nb], axis=0)
    cands = np.unique(hyp[nb].ravel())
    chosen = _one_per_view(sc, cands, x0, 2 * dmax)
    if len(chosen):
        chosen = chosen[sc.seen(chosen, x0)]
    if len(np.unique(det.view[chosen])) < 2:
        return None
    x = midpoint(sc.origins[chosen], sc.dirs[chosen])
    for _ in range(2):
        fit = sc.adjust(chosen, x)
        inl = fit.residual_px <= inlier_limit_px(det.box[chosen], sc.opts)
        if inl.sum() < 2:
            return None
        chosen = chosen[inl]
        x = fit.point
        # Views where the point falls into a box of the class join the track.
        extra = _extend(sc, chosen, x, cls)
        if not len(extra):
            break
        chosen = np.concatenate([chosen, extra])
    return _refit(sc, chosen, x)


def inlier_limit_px(boxes: FloatArray, opts: LocateOptions) -> FloatArray:
    """Per observation, the largest reprojection error of an inlier: the option's limit, tightened to a share of
    the box size (at least 1 px) so that a box a few pixels wide cannot take its neighbour's place."""
    size = np.maximum(boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1])
    return np.minimum(opts.max_reprojection_error_px, np.maximum(MIN_INLIER_PX, INLIER_BOX_SHARE * size))


def _refit(sc: _Scene, chosen: IntArray, start: FloatArray) -> Located | None:
    """Adjust on `chosen`, drop outliers, check views, sides and ray angle; None when the object does not hold."""
    det, opts = sc.det, sc.opts
    if len(chosen) < 2:
        return None
    cls = int(det.cls[chosen[0]])
    fit = sc.adjust(chosen, start)
    inl = fit.residual_px <= inlier_limit_px(det.box[chosen], opts)
    if inl.sum() < max(2, opts.min_views):
        return None
    if not inl.all():
        chosen = chosen[inl]
        fit = sc.adjust(chosen, fit.point)
        if not (fit.residual_px <= inlier_limit_px(det.box[chosen], opts)).all():
            return None
    centres = sc.views.centres[det.view[chosen]]
    rays = centres - fit.point
    rays = rays / np.linalg.norm(rays, axis=1, keepdims=True)
    facing = rays.mean(axis=0)
    facing /= max(np.linalg.norm(facing), 1e-12)
    cos = rays @ rays.T
    if cos.min() < np.cos(np.radians(MAX_VIEW_SPREAD_DEG)):
        # Views from both sides of a plate cannot see one object: a head and the nut behind it, fused (their
        # point lies inside the plates, where boxes of the head's side reach it within the tolerance). The two
        # farthest-apart views anchor the sides; the side with more views stays.
        i, j = np.unravel_index(int(np.argmin(cos)), cos.shape)
        side = cos[i] >= cos[j]
        keep = chosen[side] if side.sum() >= (~side).sum() else chosen[~side]
        return _refit(sc, keep, fit.point)
    point: FloatArray | None
    point, cov, snapped, off = fit.point, fit.covariance, False, False
    if fit.max_angle_deg < opts.min_triangulation_angle_deg:
        if sc.surface is None:
            return None
        point, snapped = _snap(sc.surface, point, centres, opts.association_distance_m[cls])
        if point is None:
            return None
    elif sc.surface is not None:
        if not sc.seen(chosen, point).all():
            return None  # hidden behind the surface from one of its own views: a ghost of a regular bolt row
        # In the air, off the surface: a ghost of a regular bolt row in front of it, or a real object in front of
        # a hole in the surface (sfm's meshes lack most splice plates): it yields its boxes to the others.
        off = floating(sc.views, sc.surface, det.view[chosen], point,
                       half_size_m(sc.views, det.view[chosen], det.box[chosen], point), opts.occlusion_tolerance_m)
    return Located(cls, point, cov, chosen, det.view[chosen], fit.residual_px, fit.max_angle_deg,
                   float(det.score[chosen].mean()), facing, snapped=snapped, floating=off)


def _one_per_view(sc: _Scene, cands: IntArray, x0: FloatArray, max_dist: float) -> IntArray:
    """Per view, the candidate whose ray passes closest to x0 (within max_dist)."""
    if not len(cands):
        return cands
    det = sc.det
    rel = x0 - sc.origins[cands]
    along = np.einsum("ij,ij->i", rel, sc.dirs[cands])
    dist = np.linalg.norm(rel - along[:, None] * sc.dirs[cands], axis=1)
    ok = (dist <= max_dist) & (along > 0)
    cands, dist = cands[ok], dist[ok]
    order = np.lexsort((dist, det.view[cands]))
    cands = cands[order]
    first = np.r_[True, det.view[cands][1:] != det.view[cands][:-1]]
    return cands[first]


def _extend(sc: _Scene, chosen: IntArray, x: FloatArray, cls: int) -> IntArray:
    det, views = sc.det, sc.views
    have = set(det.view[chosen].tolist())
    near = np.unique(np.concatenate([sc.neighbours_of[v] for v in have])) if have else np.zeros(0, np.int64)
    near = np.array([v for v in near.tolist() if v not in have and (v, cls) in sc.by_view_cls], np.int64)
    if not len(near):
        return near
    uv, depth = views.project(near, np.repeat(x[None], len(near), 0))
    ok = (depth > 0) & views.inside(near, uv)
    out = []
    for v, p in zip(near[ok].tolist(), uv[ok], strict=True):
        boxes = sc.by_view_cls[(v, cls)]
        b = det.box[boxes]
        inside = (p[0] >= b[:, 0]) & (p[0] <= b[:, 2]) & (p[1] >= b[:, 1]) & (p[1] <= b[:, 3])
        err = np.linalg.norm(sc.centres[boxes] - p, axis=1)
        good = inside & (err <= inlier_limit_px(b, sc.opts))
        if good.any():
            out.append(int(boxes[good][np.argmin(err[good])]))
    found = np.array(out, np.int64)
    return found[sc.seen(found, x)] if len(found) else found


def _snap(surface: Surface, point: FloatArray, centres: FloatArray, tolerance_m: float
          ) -> tuple[FloatArray | None, bool]:
    """The first surface hit along the mean viewing ray through `point`, when it lies within the depth
    uncertainty of a narrow-angle intersection (generous: a few association distances)."""
    eye = centres.mean(axis=0)
    d = point - eye
    dist = float(np.linalg.norm(d))
    if dist <= 0:
        return None, False
    d /= dist
    t, _, _ = surface.cast(eye[None], d[None])
    if not np.isfinite(t[0]) or abs(t[0] - dist) > max(0.25 * dist, 10 * tolerance_m):
        return None, False
    return eye + t[0] * d, True
