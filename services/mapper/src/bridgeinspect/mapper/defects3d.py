"""Mapped defects on the surface in 3D: outline, area, length, widths, depth, element.

A 3D defect is a group of final boxes that back-project onto each other (mapping.py). Its plane comes from the
boxes' ray-cast footprints. In the few views that see it best (finest ground sampling, most frontal, not cut by
the image border) its pixels are segmented inside the box (segmentation.py; a spall by its depth under the
plane on the surface, a crack from the detector's centreline when it gives one) and ray-cast onto the surface;
the hits are rasterised in the defect's plane at the views' ground sampling distance. Areal defects: area of
the raster (median over the views that see the whole defect, else the union of the views), the outline its
boundary, the longest and shortest extent. Cracks: length of the longest path through the raster, simplified
to one cell; widths from the pixels' darkness (integrated across the crack: width = sum of darkness / length,
a black crack interior assumed). Without images the footprints of the boxes are the defect (marked so).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, shortest_path

from . import segmentation as seg
from .boxes import Detections
from .cameras import Views
from .surface import Surface

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

CRACK = 1
SPALL = 2
MAX_MEASURE_VIEWS = 4
BORDER_PX = 2.0
PLANE_TOLERANCE_M = 0.1  # hits farther from the defect's plane are another surface
SPALL_MIN_DEPTH_M = 0.002
SPALL_DEPTH_SHARE = 0.1
MERGE_SEARCH_M = 3.0
MERGE_OVERLAP = 0.5
MIN_CELL_M, MAX_CELL_M = 0.001, 0.02
RASTER_SHARE = 0.7  # raster cell over the finest view's pixel footprint
CRACK_RASTER_SHARE = 1.2
MAX_RASTER_CELLS = 4000  # along one side


@dataclass
class Defect3D:
    """One mapped defect (ENU metres unless named otherwise)."""

    cls: int
    members: IntArray  # rows of the final detections
    views: IntArray  # distinct views of the members
    centroid: FloatArray
    normal: FloatArray
    outline: FloatArray  # (K, 3): closed polygon (areal) or centreline (crack)
    area_m2: float = 0.0
    length_m: float = 0.0
    max_width_mm: float = 0.0
    mean_width_mm: float = 0.0
    depth_mm: float = 0.0
    element: int = -1
    component: int = -1  # index of the recognised component instance (defectcomponents), -1 when none
    confidence: float = 0.0
    measured_from: str = "boxes"  # "images" or "boxes"
    views_measured: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def closed(self) -> bool:
        return self.cls != CRACK


@dataclass
class _ViewHits:
    view: int
    member: int
    points: FloatArray  # (M, 3) surface hits of the defect's pixels
    full: bool  # the box is not cut by the image border
    gsd_m: float  # along the surface's steepest foreshortening
    widths_px: tuple[float, float] = (0.0, 0.0)  # crack: mean, max
    width_gsd_m: float = 0.0  # the mean of the two directions' sampling (a crack runs any way)
    mask: NDArray[np.bool_] | None = None  # crop pixels of the defect whose rays meet its plane's surface
    x0: int = 0
    y0: int = 0
    axis_gsd_m: float = 0.0  # depth / focal length


def _plane(points: FloatArray, towards: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    n = vt[2]
    if n @ towards < 0:
        n = -n
    e1 = vt[0] - (vt[0] @ n) * n
    e1 /= np.linalg.norm(e1)
    return c, n, e1, np.cross(n, e1)


def _longest_path(mask: NDArray[np.uint8]) -> FloatArray:
    """Cell coordinates (x, y) along the longest shortest path of the 8-connected mask's largest part."""
    ys, xs = np.nonzero(mask)
    if len(xs) < 2:
        return np.column_stack([xs, ys]).astype(float)
    index = -np.ones(mask.shape, np.int64)
    index[ys, xs] = np.arange(len(xs))
    rows, cols, w = [], [], []
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        y2, x2 = ys + dy, xs + dx
        ok = (y2 < mask.shape[0]) & (x2 >= 0) & (x2 < mask.shape[1])
        ok[ok] &= index[y2[ok], x2[ok]] >= 0
        rows.append(index[ys[ok], xs[ok]])
        cols.append(index[y2[ok], x2[ok]])
        w.append(np.full(int(ok.sum()), np.hypot(dy, dx)))
    g = coo_matrix((np.concatenate(w), (np.concatenate(rows), np.concatenate(cols))), shape=(len(xs), len(xs)))
    g = g.tocsr()
    _, lab = connected_components(g, directed=False)
    big = np.argmax(np.bincount(lab))
    start = int(np.flatnonzero(lab == big)[0])
    d = shortest_path(g, directed=False, indices=start)
    a = int(np.nanargmax(np.where(np.isfinite(d), d, -1)))
    d, pred = shortest_path(g, directed=False, indices=a, return_predecessors=True)
    b = int(np.nanargmax(np.where(np.isfinite(d), d, -1)))
    path = [b]
    while path[-1] != a and pred[path[-1]] >= 0:
        path.append(int(pred[path[-1]]))
    p = np.column_stack([xs[path], ys[path]]).astype(np.float64)
    simple = cv2.approxPolyDP(p.reshape(-1, 1, 2).astype(np.float32), 1.0, False).reshape(-1, 2)
    return simple.astype(np.float64)


def _polyline_length(p: FloatArray) -> float:
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def _areal_measures(mask: NDArray[np.uint8]) -> tuple[NDArray[np.uint8], FloatArray]:
    k = np.ones((3, 3), np.uint8)
    m = seg._fill_holes(cv2.morphologyEx(mask, cv2.MORPH_CLOSE, k).astype(bool)).astype(np.uint8)
    contours, _ = cv2.findContours(m, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        return m, np.zeros((0, 2))
    big = max(contours, key=cv2.contourArea)
    keep = np.zeros_like(m)
    for c in contours:
        if cv2.contourArea(c) >= 0.2 * cv2.contourArea(big):
            cv2.drawContours(keep, [c], -1, 1, thickness=-1)
    return keep & m, big.reshape(-1, 2).astype(np.float64)


def measure_group(views: Views, final: Detections, members: IntArray, footprints: list[FloatArray],
                  surface: Surface, image_of: Callable[[int], NDArray[np.uint8] | None], *,
                  element_surface: Surface | None = None) -> Defect3D:
    """The 3D defect of one group of final boxes (see the module docstring)."""
    cls = int(final.cls[members[0]])
    vs = np.unique(final.view[members])
    pts = np.concatenate([f for f in footprints if len(f)]) if any(len(f) for f in footprints) else np.zeros((0, 3))
    towards = (views.centres[vs] - (pts.mean(axis=0) if len(pts) else 0)).mean(axis=0)
    d = Defect3D(cls, members, vs, pts.mean(axis=0) if len(pts) else np.full(3, np.nan), np.zeros(3),
                 np.zeros((0, 3)), confidence=float(final.score[members].mean()))
    if len(pts) < 3:
        d.notes.append("no 3D footprint: the boxes hit no surface")
        return d
    c, n, e1, e2 = _plane(pts, towards)
    d.normal = n
    heights = (pts - c) @ n
    if cls == SPALL:
        c = c + np.percentile(heights, 85) * n  # the rim, not the bottom of the bowl
    hits = _view_hits(views, final, members, c, n, surface, image_of)
    ok = [h for h in hits if len(h.points) >= 3]
    source = ok if ok else [_ViewHits(int(final.view[m]), int(m), f, True, 0.0) for m, f in
                            zip(members.tolist(), footprints, strict=True) if len(f)]
    d.measured_from = "images" if ok else "boxes"
    d.views_measured = len(ok)
    allp = np.concatenate([h.points for h in source])
    uv_all = np.column_stack([(allp - c) @ e1, (allp - c) @ e2])
    fine = [h.axis_gsd_m for h in ok if h.axis_gsd_m > 0]
    # Areal defects on a raster finer than any pixel; a crack, one pixel wide, on about a pixel per cell so that
    # its raster is a one-cell line whose longest path does not zig-zag across a band.
    share = CRACK_RASTER_SHARE if cls == CRACK else RASTER_SHARE
    cell = float(np.clip(share * min(fine) if fine else 0.01, MIN_CELL_M, MAX_CELL_M))
    lo = uv_all.min(axis=0) - 3 * cell
    size = np.ceil((uv_all.max(axis=0) + 3 * cell - lo) / cell).astype(int)
    if size.max() > MAX_RASTER_CELLS:
        cell *= size.max() / MAX_RASTER_CELLS
        size = np.ceil((uv_all.max(axis=0) + 3 * cell - lo) / cell).astype(int)
    shape = (int(size[1]), int(size[0]))

    def to3d(cells: FloatArray) -> FloatArray:
        uv = lo + (cells + 0.5) * cell
        return c + uv[:, :1] * e1 + uv[:, 1:2] * e2

    gy, gx = np.mgrid[0:shape[0], 0:shape[1]]
    grid3d = to3d(np.column_stack([gx.ravel(), gy.ravel()]).astype(float))

    def raster_of(h: _ViewHits) -> NDArray[np.uint8]:
        """Cells of the defect's plane whose centre lands on one of the view's defect pixels (an inverse map:
        no gaps however foreshortened the view)."""
        if h.mask is None:  # no image: the box footprint's outline, filled
            r = np.zeros(shape, np.uint8)
            q = np.column_stack([(h.points - c) @ e1, (h.points - c) @ e2])
            hull = cv2.convexHull(((q - lo) / cell).astype(np.float32)).astype(np.int32)
            cv2.fillConvexPoly(r, hull, 1)
            return r
        uv, z = views.project(np.full(len(grid3d), h.view), grid3d)
        col = np.floor(uv[:, 0] - h.x0).astype(np.int64)
        row = np.floor(uv[:, 1] - h.y0).astype(np.int64)
        hh, ww = h.mask.shape
        inside = (z > 0) & (col >= 0) & (row >= 0) & (col < ww) & (row < hh)
        hit = np.zeros(len(grid3d), bool)
        hit[inside] = h.mask[row[inside], col[inside]]
        return hit.reshape(shape).astype(np.uint8)

    full = [h for h in source if h.full]
    close = np.ones((3, 3), np.uint8)
    if cls == CRACK:
        if full:  # the median over the views that hold the whole crack
            rasters = [np.asarray(cv2.morphologyEx(raster_of(h), cv2.MORPH_CLOSE, close), np.uint8) for h in full]
        else:  # no view holds it whole: the union of the views
            r = np.zeros(shape, np.uint8)
            for h in source:
                r |= raster_of(h)
            rasters = [np.asarray(cv2.morphologyEx(r, cv2.MORPH_CLOSE, close), np.uint8)]
        per = [(_polyline_length(path) * cell, path) for path in (_longest_path(r) for r in rasters)]
        lengths = [p[0] for p in per]
        k = int(np.argsort(lengths)[len(lengths) // 2])
        d.length_m = float(np.median(lengths))
        d.outline = to3d(per[k][1])
        widths = [(h.widths_px, h.width_gsd_m) for h in ok if h.widths_px[0] > 0]
        if widths:
            d.mean_width_mm = float(np.median([w[0] * g for w, g in widths])) * 1e3
            d.max_width_mm = float(np.median([w[1] * g for w, g in widths])) * 1e3
        d.centroid = to3d(per[k][1]).mean(axis=0) if len(per[k][1]) else c
    else:
        use = full or source
        areas, outlines = [], []
        if full:
            for h in use:
                m, contour = _areal_measures(raster_of(h))
                areas.append(float(m.sum()) * cell * cell)
                outlines.append((m, contour))
        else:
            r = np.zeros(shape, np.uint8)
            for h in source:
                r |= raster_of(h)
            m, contour = _areal_measures(r)
            areas.append(float(m.sum()) * cell * cell)
            outlines.append((m, contour))
        k = int(np.argsort(areas)[len(areas) // 2])
        d.area_m2 = float(np.median(areas))
        m, contour = outlines[k]
        if len(contour) >= 3:
            d.outline = to3d(contour)
            ys, xs = np.nonzero(m)
            d.centroid = to3d(np.column_stack([xs, ys]).astype(float)).mean(axis=0)
            hull = cv2.convexHull(contour.astype(np.float32)).reshape(-1, 2)
            diam = np.linalg.norm(hull[:, None] - hull[None], axis=2).max() if len(hull) > 1 else 0.0
            d.length_m = float(diam) * cell
            (_, (rw, rh), _) = cv2.minAreaRect(contour.astype(np.float32))
            d.max_width_mm = float(min(rw, rh)) * cell * 1e3
        if cls == SPALL:
            depth = -((allp - c) @ n)
            d.depth_mm = float(np.percentile(depth, 95)) * 1e3 if len(depth) else 0.0
    d.element = _element(allp, surface, element_surface)
    return d


def _element(points: FloatArray, surface: Surface, element_surface: Surface | None) -> int:
    sample = points[np.linspace(0, len(points) - 1, min(len(points), 400)).astype(int)]
    if element_surface is not None:
        _, prim = element_surface.closest(sample)
        e = element_surface.elements(prim)
    else:
        _, prim = surface.closest(sample)
        e = surface.elements(prim)
    e = e[e >= 0]
    if not len(e):
        return -1
    vals, counts = np.unique(e, return_counts=True)
    return int(vals[np.argmax(counts)])


def _view_hits(views: Views, final: Detections, members: IntArray, c: FloatArray, n: FloatArray,
               surface: Surface, image_of: Callable[[int], NDArray[np.uint8] | None]) -> list[_ViewHits]:
    """The defect's pixels, segmented in its best views and ray-cast onto the surface."""
    cls = int(final.cls[members[0]])
    quality = []
    for m in members.tolist():
        v = int(final.view[m])
        eye = views.centres[v]
        dist = float(np.linalg.norm(eye - c))
        cos = abs(float((eye - c) @ n)) / max(dist, 1e-9)
        gsd = dist / float(views.focal[v]) / max(cos, 0.2)
        b = final.box[m]
        w, h = views.sizes[v]
        full = b[0] > BORDER_PX and b[1] > BORDER_PX and b[2] < w - BORDER_PX and b[3] < h - BORDER_PX
        quality.append((not full, gsd, m, v, full, dist / float(views.focal[v]) / np.sqrt(max(cos, 0.2)),
                        dist / float(views.focal[v])))
    quality.sort()
    out: list[_ViewHits] = []
    used: set[int] = set()
    for _, gsd, m, v, full, width_gsd, axis_gsd in quality:
        if v in used or len(out) >= MAX_MEASURE_VIEWS:
            continue
        image = image_of(v)
        if image is None:
            continue
        used.add(v)
        cr = seg.crop(image, final.box[m])
        widths = (0.0, 0.0)
        if cls == CRACK:
            poly = final.polylines[m]
            dark = seg.darkness(cr)
            if poly is not None and len(poly) >= 2:
                drawn = np.zeros(cr.rgb.shape[:2], np.uint8)
                q = np.round(poly - [cr.x0 + 0.5, cr.y0 + 0.5]).astype(np.int32).reshape(-1, 1, 2)
                cv2.polylines(drawn, [q], False, 1, 1)
                mask = drawn.astype(bool)
            else:
                mask, dark = seg.crack_mask(cr)
            widths = _crack_widths(mask, dark)
        elif cls == SPALL:
            mask = _spall_mask(views, v, cr, c, n, surface)
            if mask.sum() < seg.MIN_COMPONENT_PX:
                mask = seg.areal_mask(cr)
        else:
            mask = seg.areal_mask(cr)
        uv = seg.mask_pixels(cr, mask)
        if not len(uv):
            continue
        o, dirs = views.rays(np.full(len(uv), v), uv)
        p, _, _ = surface.hit_points(o, dirs)
        ok = np.all(np.isfinite(p), axis=1)
        ok[ok] &= np.abs((p[ok] - c) @ n) <= PLANE_TOLERANCE_M
        ys, xs = np.nonzero(mask)
        valid = np.zeros(mask.shape, bool)
        valid[ys[ok], xs[ok]] = True
        out.append(_ViewHits(v, m, p[ok], full, gsd, widths, width_gsd, valid, cr.x0, cr.y0, axis_gsd))
    return out


def _spall_mask(views: Views, v: int, cr: seg.Crop, c: FloatArray, n: FloatArray, surface: Surface
                ) -> NDArray[np.bool_]:
    """Pixels whose surface point lies under the undamaged surface around the box (a plane fitted to the ring's
    hits) by more than a tenth of the spall's depth (its bowl flattens out towards the rim)."""
    h, w = cr.rgb.shape[:2]
    inner, ring = seg._masks(cr)
    ys, xs = np.mgrid[0:h, 0:w]
    uv = np.column_stack([xs.ravel() + cr.x0 + 0.5, ys.ravel() + cr.y0 + 0.5]).astype(float)
    o, dirs = views.rays(np.full(len(uv), v), uv)
    p, _, _ = surface.hit_points(o, dirs)
    near = np.isfinite(p).all(axis=1) & (np.abs((p - c) @ n) < PLANE_TOLERANCE_M)
    rim = near & ring.ravel()
    if rim.sum() < 10:
        return np.zeros((h, w), bool)
    q = p[rim]
    q0 = q.mean(axis=0)
    nrm = np.linalg.svd(q - q0, full_matrices=False)[2][2]
    if nrm @ n < 0:
        nrm = -nrm
    depth = np.full(len(p), np.nan)
    depth[near] = -((p[near] - q0) @ nrm)
    sel = near & inner.ravel()
    if not sel.any():
        return np.zeros((h, w), bool)
    floor = max(SPALL_MIN_DEPTH_M, SPALL_DEPTH_SHARE * float(np.nanpercentile(depth[sel], 99)))
    mask = (sel & (depth > floor)).reshape(h, w)
    return seg._largest_parts(seg._fill_holes(mask))


def _crack_widths(mask: NDArray[np.bool_], dark: FloatArray) -> tuple[float, float]:
    """(mean, max) crack width in pixels: darkness integrated across the crack per unit of its length."""
    if mask.sum() < 2:
        return 0.0, 0.0
    # The crack's length in pixels: its pixel count (a one-pixel line, possibly in fragments the longest path
    # would not join).
    length = float(mask.sum())
    band = cv2.dilate(mask.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    # The surface's own darkness (texture, noise: clipped at zero, so biased up) is taken off the band's.
    floor = float(np.median(dark[~band])) if (~band).any() else 0.0
    dark = np.clip(dark - floor, 0.0, None)
    mean = float(dark[band].sum()) / length
    r = 3
    k = np.ones((2 * r + 1, 2 * r + 1), np.float64)
    local = cv2.filter2D(np.where(band, dark, 0.0), -1, k, borderType=cv2.BORDER_CONSTANT) / (2 * r + 1)
    ys, xs = np.nonzero(mask)
    return mean, float(np.percentile(local[ys, xs], 95))


def merge_groups(final: Detections, groups: IntArray, footprints: list[FloatArray]) -> IntArray:
    """Groups of one class whose footprints overlap on the surface (at least MERGE_OVERLAP of the smaller one's
    extent, in their common plane) are one defect: back-projection links miss views that see different parts
    of it (occlusion, the frame)."""
    from scipy.spatial import cKDTree

    from .boxes import components, coverage

    labels = np.unique(groups)
    pts = []
    for g in labels:
        f = [footprints[m] for m in np.flatnonzero(groups == g) if len(footprints[m])]
        pts.append(np.concatenate(f) if f else np.zeros((0, 3)))
    ok = np.array([len(p) >= 3 for p in pts])
    if ok.sum() < 2:
        return groups
    cls = np.array([final.cls[np.flatnonzero(groups == g)[0]] for g in labels])
    centres = np.array([p.mean(axis=0) if len(p) else np.full(3, 1e9) for p in pts])
    extent = np.array([np.ptp(p, axis=0).max() if len(p) else 0.0 for p in pts])
    edges = []
    for a, b in cKDTree(centres).query_pairs(MERGE_SEARCH_M, output_type="ndarray"):
        if cls[a] != cls[b] or not (ok[a] and ok[b]):
            continue
        both = np.vstack([pts[a], pts[b]])
        c0 = both.mean(axis=0)
        _, _, vt = np.linalg.svd(both - c0, full_matrices=False)
        box = [np.r_[((p - c0) @ vt[:2].T).min(axis=0), ((p - c0) @ vt[:2].T).max(axis=0)] for p in (pts[a], pts[b])]
        if max(coverage(box[0], box[1])[0, 0], coverage(box[1], box[0])[0, 0]) >= MERGE_OVERLAP \
                and np.linalg.norm(centres[a] - centres[b]) <= extent[a] + extent[b]:
            edges.append((a, b))
    lab = components(len(labels), np.array(edges, np.int64).reshape(-1, 2))
    return lab[np.searchsorted(labels, groups)]


def build_defects(views: Views, final: Detections, groups: IntArray, footprints: list[FloatArray],
                  surface: Surface, image_of: Callable[[int], NDArray[np.uint8] | None], *,
                  element_surface: Surface | None = None,
                  progress: Callable[[int, int], None] | None = None) -> list[Defect3D]:
    """One Defect3D per group of final boxes (groups whose footprints overlap in 3D merged first)."""
    groups = merge_groups(final, groups, footprints)
    out = []
    labels = np.unique(groups)
    for k, g in enumerate(labels):
        members = np.flatnonzero(groups == g)
        out.append(measure_group(views, final, members, [footprints[m] for m in members], surface, image_of,
                                 element_surface=element_surface))
        if progress is not None:
            progress(k + 1, len(labels))
    return out
