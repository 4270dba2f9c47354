"""3D spatial mapping of 2D detections (seed 002, "3D Spatial Mapping", Algorithm 1).

1. Every box is ray-cast onto the surface: a grid of rays through the box (edges included) gives its 3D
   vertices (its footprint); hits off the surface the box's centre lies on (another face, the background) are
   dropped.
2. Each footprint is back-projected into the neighbouring views (camera centres within d, optical axes within
   the angle limit; a k-d tree, never all pairs), only where the surface does not hide it (occlusion test by a
   ray from the other camera); the bounding box of its visible projections is the back-projected box.
3. Per image and class, an original box's support is the number of distinct other views whose back-projected
   boxes overlap it with IoU > t_iou; back-projected boxes that overlap no original are clustered by IoU.
4. Predictions: an original whose cluster (itself and its supporting boxes) counts more than t_rp is kept,
   else removed; a cluster of back-projected boxes from more than t_rp views and no original gets a box added
   (greedy NMS over the cluster picks it, added when its own support exceeds t_rp). Ground truth: every
   original is kept, clusters add boxes the same way (the annotators' misses).
5. Final boxes linked through back-projection form the 3D defects (connected components).

Beyond the paper (MappingOptions.paper_rules = False, the default; measured in the README): a back-projected
box also supports an original when one of the two lies mostly (coverage_support) inside the other, since a
footprint is the source box's whole rectangle while the target sees the defect partly hidden or cut by its
frame; a box whose footprint at most t_rp other views can see needs the support of half of them (and one at
least) instead of a count they cannot reach; and an added box is the per-edge median of its supporting boxes,
which cancels their jitter, instead of the best-scoring one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .boxes import SOURCE_ADDED, Detections, clip_boxes, components, coverage, greedy_nms, iou
from .cameras import Views
from .surface import Surface

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

GRID = np.array([0.02, 0.25, 0.5, 0.75, 0.98])  # ray positions across a box, as fractions of its size
MIN_PATCH_POINTS = 3
MIN_BACKPROJECTED_PX = 2.0
PATCH_NORMAL_COS = 0.3
MIN_VISIBLE_SHARE = 0.25  # of a footprint that must be visible from a view to back-project (the visible part)
RAY_BLOCK = 400_000  # rays cast per call (memory bound)


@dataclass(frozen=True)
class MappingOptions:
    """Algorithm 1's thresholds (metres, degrees, pixels); the service fills the contract's defaults."""

    classes: tuple[int, ...]
    iou_threshold: float = 0.3
    max_camera_distance_m: float = 10.0
    max_camera_angle_deg: float = 60.0
    reprojection_count_threshold: int = 2
    nms_iou_threshold: float = 0.2
    min_score: float = 0.3
    occlusion_tolerance_m: float = 0.05
    # Beyond seed 002 (paper_rules=False): support by coverage as well as IoU, a count that asks no more views
    # than can see a footprint, and a cluster's per-edge median box added instead of its best-scoring one.
    paper_rules: bool = False
    coverage_support: float = 0.7


@dataclass
class Patches:
    """The 3D footprint of each box: up to len(GRID)^2 surface points, NaN where a ray was dropped."""

    points: FloatArray  # (N, K, 3)
    valid: NDArray[np.bool_]  # (N, K)
    centre: FloatArray  # (N, 3), NaN without a patch
    normal: FloatArray  # (N, 3)
    prim: IntArray  # (N, K) surface triangles hit

    @property
    def ok(self) -> NDArray[np.bool_]:
        return self.valid.sum(axis=1) >= MIN_PATCH_POINTS


@dataclass
class Projections:
    """Back-projected boxes: source detection, target view and box (pixels)."""

    source: IntArray
    view: IntArray
    box: FloatArray


@dataclass
class SetResult:
    """Algorithm 1 on one set (predictions or ground truth). Indices are rows of `work`, the boxes that passed
    the class and score filters (`work_rows` maps them back to the input)."""

    work: Detections
    work_rows: IntArray
    final: Detections  # kept originals then added boxes
    origin: IntArray  # per final box: the kept row of work, or -1 when added
    support: IntArray  # per final box: distinct views whose back-projections support it
    kept: NDArray[np.bool_]  # per work row
    added_sources: list[IntArray]  # per final box: the work rows whose back-projections made it (added only)
    groups: IntArray  # per final box: 3D group label (the physical defect)
    patches: Patches  # per work row
    projections: Projections  # source: work rows
    counts: dict[int, tuple[int, int, int]] = field(default_factory=dict)  # class -> kept, added, removed


def box_patches(views: Views, det: Detections, surface: Surface) -> Patches:
    """Ray-cast every box through a grid of len(GRID)^2 pixels onto the surface (step 1)."""
    n, k = len(det), len(GRID) ** 2
    fx, fy = np.meshgrid(GRID, GRID, indexing="xy")
    fx, fy = fx.ravel(), fy.ravel()
    b = det.box
    u = b[:, None, 0] + fx[None] * (b[:, None, 2] - b[:, None, 0])
    v = b[:, None, 1] + fy[None] * (b[:, None, 3] - b[:, None, 1])
    uv = np.stack([u, v], axis=-1).reshape(-1, 2)
    vi = np.repeat(det.view, k)
    pts: FloatArray = np.full((n * k, 3), np.nan)
    nrm: FloatArray = np.full((n * k, 3), np.nan)
    prim: IntArray = np.full(n * k, -1, np.int64)
    for s in range(0, len(uv), RAY_BLOCK):
        o, d = views.rays(vi[s:s + RAY_BLOCK], uv[s:s + RAY_BLOCK])
        p, pr, nr = surface.hit_points(o, d)
        pts[s:s + RAY_BLOCK], prim[s:s + RAY_BLOCK], nrm[s:s + RAY_BLOCK] = p, pr, nr
    pts, nrm, prim = pts.reshape(n, k, 3), nrm.reshape(n, k, 3), prim.reshape(n, k)
    valid = np.all(np.isfinite(pts), axis=2)
    centre_idx = k // 2
    eye = views.centres[det.view]
    dist = np.linalg.norm(pts - eye[:, None], axis=2)
    # The reference hit: the box centre's, else the hit at the median distance.
    med = np.full(n, np.nan)
    any_hit = valid.any(axis=1)
    if any_hit.any():
        med[any_hit] = np.nanmedian(np.where(valid[any_hit], dist[any_hit], np.nan), axis=1)
    ref = np.where(valid[:, centre_idx], centre_idx,
                   np.nanargmin(np.where(valid, np.abs(dist - med[:, None]), np.inf), axis=1))
    rows = np.arange(n)
    has = valid.any(axis=1)
    p0 = pts[rows, ref]
    n0 = nrm[rows, ref]
    tol = np.maximum(0.08, 0.02 * np.where(np.isfinite(med), med, 0.0))
    off = np.abs(np.einsum("nkc,nc->nk", pts - p0[:, None], np.nan_to_num(n0)))
    agree = np.einsum("nkc,nc->nk", np.nan_to_num(nrm), np.nan_to_num(n0)) > PATCH_NORMAL_COS
    valid &= has[:, None] & (off <= tol[:, None]) & agree
    pts[~valid] = np.nan
    prim[~valid] = -1
    ok = valid.sum(axis=1) >= MIN_PATCH_POINTS
    centre = np.full((n, 3), np.nan)
    if ok.any():
        centre[ok] = np.nanmean(pts[ok], axis=1)
    normal = np.where(ok[:, None], np.nan_to_num(n0), np.nan)
    return Patches(pts, valid, centre, normal, prim)


def back_project(views: Views, det: Detections, patches: Patches, surface: Surface, pairs_of: list[IntArray],
                 *, occlusion_tolerance_m: float) -> Projections:
    """Every patch into the neighbouring views where it is visible (step 2)."""
    src, tgt = [], []
    for i in np.flatnonzero(patches.ok):
        nb = pairs_of[int(det.view[i])]
        if len(nb):
            src.append(np.full(len(nb), i))
            tgt.append(nb)
    if not src:
        return Projections(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 4)))
    s = np.concatenate(src)
    t = np.concatenate(tgt)
    uv, z = views.project(t, patches.centre[s])
    wh = views.sizes[t]
    near = (z > 0) & np.isfinite(uv).all(axis=1) & (uv[:, 0] > -0.5 * wh[:, 0]) & (uv[:, 0] < 1.5 * wh[:, 0]) \
        & (uv[:, 1] > -0.5 * wh[:, 1]) & (uv[:, 1] < 1.5 * wh[:, 1])
    s, t = s[near], t[near]
    k = patches.points.shape[1]
    pts = patches.points[s].reshape(-1, 3)
    valid = patches.valid[s].reshape(-1)
    tv = np.repeat(t, k)
    vis: NDArray[np.bool_] = np.zeros(len(pts), bool)
    idx = np.flatnonzero(valid)
    for a in range(0, len(idx), RAY_BLOCK):
        sel = idx[a:a + RAY_BLOCK]
        vis[sel] = surface.visible(views.centres[tv[sel]], pts[sel], occlusion_tolerance_m)
    uvp, zp = views.project(tv, np.nan_to_num(pts))
    vis &= zp > 0
    vis = vis.reshape(len(s), k)
    uvp = uvp.reshape(len(s), k, 2)
    enough = vis.sum(axis=1) >= np.maximum(MIN_PATCH_POINTS, MIN_VISIBLE_SHARE * patches.valid[s].sum(axis=1))
    big = np.where(vis[..., None], uvp, np.nan)
    with np.errstate(invalid="ignore"):
        lo = np.nanmin(np.where(enough[:, None, None], big, 0.0), axis=1)
        hi = np.nanmax(np.where(enough[:, None, None], big, 0.0), axis=1)
    box = clip_boxes(np.column_stack([lo, hi]), views.sizes[t, 0], views.sizes[t, 1])
    ok = enough & ((box[:, 2] - box[:, 0]) >= MIN_BACKPROJECTED_PX) & ((box[:, 3] - box[:, 1]) >= MIN_BACKPROJECTED_PX)
    return Projections(s[ok], t[ok], box[ok])


def _resolve_image(orig: IntArray, det: Detections, proj_idx: IntArray, proj: Projections, opts: MappingOptions,
                   *, ground_truth: bool, seen_by: IntArray | None = None
                   ) -> tuple[list[tuple[int, int]], list[tuple[FloatArray, float, int, IntArray]]]:
    """One image and class (steps 3-4): (original, support) kept, and added (box, score, support, sources)."""
    pb = proj.box[proj_idx]
    psrc_view = det.view[proj.source[proj_idx]]
    kept: list[tuple[int, int]] = []
    free: NDArray[np.bool_] = np.ones(len(proj_idx), bool)
    if len(orig):
        ov = iou(det.box[orig], pb) if len(pb) else np.zeros((len(orig), 0))
        over = ov > opts.iou_threshold
        if not opts.paper_rules and len(pb):
            # A footprint is the source box's whole rectangle on the surface, the defect seen from elsewhere is
            # partly hidden or cut by the frame: one box lying mostly inside the other supports it too.
            cover = np.maximum(coverage(det.box[orig], pb), coverage(pb, det.box[orig]).T)
            over |= cover >= opts.coverage_support
        free = ~np.any(over, axis=0) if len(pb) else free
        for a, i in enumerate(orig):
            # The cluster's count holds the original box and the other views' boxes on it (Algorithm 1, l. 8).
            support = len(np.unique(psrc_view[over[a]]))
            keep = 1 + support > opts.reprojection_count_threshold
            if not keep and not opts.paper_rules and seen_by is not None:
                # Fewer views see the footprint than the count asks for: half of those that can see it do.
                can = int(seen_by[i])
                keep = support >= 1 and can <= opts.reprojection_count_threshold and 2 * support >= can
            if ground_truth or keep:
                kept.append((int(i), support))
    added: list[tuple[FloatArray, float, int, IntArray]] = []
    fi = np.flatnonzero(free)
    if len(fi) > opts.reprojection_count_threshold:
        fb = pb[fi]
        ov = iou(fb, fb)
        edges = np.argwhere(np.triu(ov > opts.iou_threshold, 1))
        lab = components(len(fi), edges)
        scores = det.score[proj.source[proj_idx[fi]]]
        for c in range(int(lab.max()) + 1):
            members = np.flatnonzero(lab == c)
            if len(np.unique(psrc_view[fi[members]])) <= opts.reprojection_count_threshold:
                continue
            for top in greedy_nms(fb[members], scores[members], opts.nms_iou_threshold):
                j = members[top]
                sup = members[ov[j, members] > opts.iou_threshold]
                views_sup = np.unique(psrc_view[fi[sup]])
                if len(views_sup) > opts.reprojection_count_threshold:
                    # The paper adds the most probable box; the per-edge median of the supporting boxes cancels
                    # their jitter and the occlusion each source's footprint carries.
                    box = fb[j] if opts.paper_rules else np.median(fb[sup], axis=0)
                    added.append((box, float(scores[sup].mean()), len(views_sup), proj_idx[fi[sup]]))
    return kept, added


def map_set(views: Views, det: Detections, surface: Surface, opts: MappingOptions, *, ground_truth: bool,
            pairs_of: list[IntArray] | None = None,
            progress: Callable[[str, float, str], None] | None = None) -> SetResult:
    """Algorithm 1 on one set of boxes (all views)."""
    def report(stage: str, frac: float, msg: str) -> None:
        if progress is not None:
            progress(stage, frac, msg)

    considered = np.isin(det.cls, opts.classes) & (det.view >= 0)
    if not ground_truth:
        considered &= det.score >= opts.min_score
    work = det.subset(considered)
    if pairs_of is None:
        pairs = views.neighbour_pairs(max_distance_m=opts.max_camera_distance_m,
                                      max_angle_deg=opts.max_camera_angle_deg)
        pairs_of = views.neighbours_of(pairs)
    report("raycast", 0.0, f"{len(work)} boxes onto the surface")
    patches = box_patches(views, work, surface)
    report("backproject", 0.3, f"{int(patches.ok.sum())} boxes with a 3D footprint")
    proj = back_project(views, work, patches, surface, pairs_of, occlusion_tolerance_m=opts.occlusion_tolerance_m)
    report("cluster", 0.6, f"{len(proj.source)} back-projected boxes")
    proj_cls = work.cls[proj.source]
    # Per box, the distinct other views its footprint is visible in (where a detection of it could be).
    seen_by = np.zeros(len(work), np.int64)
    if len(proj.source):
        pairs = np.unique(proj.source * (len(views) + 1) + proj.view)
        seen_by = np.bincount(pairs // (len(views) + 1), minlength=len(work))
    kept_rows: list[tuple[int, int]] = []
    added_rows: list[tuple[int, int, FloatArray, float, int, IntArray]] = []
    key_o = work.view * 1000 + work.cls
    key_p = proj.view * 1000 + proj_cls
    order_o, order_p = np.argsort(key_o, kind="stable"), np.argsort(key_p, kind="stable")
    keys = np.union1d(key_o, key_p)
    so, sp = key_o[order_o], key_p[order_p]
    for n_done, key in enumerate(keys.tolist()):
        orig = order_o[np.searchsorted(so, key, "left"):np.searchsorted(so, key, "right")]
        pidx = order_p[np.searchsorted(sp, key, "left"):np.searchsorted(sp, key, "right")]
        kept, added = _resolve_image(orig, work, pidx, proj, opts, ground_truth=ground_truth, seen_by=seen_by)
        kept_rows += kept
        added_rows += [(key // 1000, key % 1000, *a) for a in added]
        if n_done % 200 == 0:
            report("cluster", 0.6 + 0.3 * n_done / max(len(keys), 1), f"{n_done} of {len(keys)} image classes")
    kept_idx = np.array([k for k, _ in kept_rows], np.int64)
    kept_mask = np.zeros(len(work), bool)
    kept_mask[kept_idx] = True
    kept_det = work.subset(kept_idx)
    add = Detections(
        np.array([a[0] for a in added_rows], np.int64), np.array([a[1] for a in added_rows], np.int64),
        np.array([a[2] for a in added_rows]).reshape(-1, 4), np.array([a[3] for a in added_rows]),
        [f"{views.image_ids[a[0]]}/mapped-{k}" for k, a in enumerate(added_rows)],
        np.full(len(added_rows), SOURCE_ADDED, np.int64),
    )
    final = Detections.concat([kept_det, add])
    origin = np.r_[kept_idx, np.full(len(add), -1, np.int64)]
    support = np.r_[np.array([s for _, s in kept_rows], np.int64), np.array([a[4] for a in added_rows], np.int64)]
    added_sources = [np.zeros(0, np.int64)] * len(kept_idx) + [proj.source[a[5]] for a in added_rows]
    groups = _groups(work, final, origin, added_sources, proj, opts)
    counts: dict[int, tuple[int, int, int]] = {}
    for c in opts.classes:
        n_in = int((work.cls == c).sum())
        n_kept = int((kept_det.cls == c).sum())
        counts[c] = (n_kept, int((add.cls == c).sum()), n_in - n_kept)
    report("cluster", 1.0, f"{len(kept_idx)} kept, {len(add)} added")
    return SetResult(work, np.flatnonzero(considered), final, origin, support, kept_mask, added_sources, groups,
                     patches, proj, counts)


def _groups(work: Detections, final: Detections, origin: IntArray, added_sources: list[IntArray],
            proj: Projections, opts: MappingOptions) -> IntArray:
    """3D group per final box (step 5): linked when one's back-projection overlaps the other in its image."""
    n = len(final)
    final_of_work = np.full(len(work), -1, np.int64)
    final_of_work[origin[origin >= 0]] = np.flatnonzero(origin >= 0)
    edges: list[tuple[int, int]] = []
    for f, srcs in enumerate(added_sources):
        for s in srcs.tolist():
            if final_of_work[s] >= 0:
                edges.append((f, int(final_of_work[s])))
    key_f = final.view * 1000 + final.cls
    for p in range(len(proj.source)):
        a = final_of_work[proj.source[p]]
        if a < 0:
            continue
        cand = np.flatnonzero(key_f == proj.view[p] * 1000 + work.cls[proj.source[p]])
        if not len(cand):
            continue
        ov = iou(proj.box[p][None], final.box[cand])[0]
        edges += [(int(a), int(b)) for b in cand[ov > opts.iou_threshold]]
    return components(n, np.array(edges, np.int64).reshape(-1, 2))
