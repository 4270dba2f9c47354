"""Component instances from per-voxel classes: connected components of one class's voxels, their oriented
boxes (yaw from the horizontal PCA of the points, upright: bridge members stand vertical or lie level), per-point
class and instance labels, and NMS between instance boxes (seed 001: kept when IoU < the threshold).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .supervoxels import FloatArray, IntArray


@dataclass
class Box:
    """Upright oriented box: centre (3,), half extents (3,) along its axes, yaw about z (radians)."""

    centre: FloatArray
    half: FloatArray
    yaw: float

    @property
    def rotation(self) -> FloatArray:
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass
class Instance:
    """One recognised component instance."""

    cls: int  # ComponentType value
    points: IntArray  # indices into the input cloud
    voxels: IntArray
    box: Box
    confidence: float
    supervoxels: int = 0


def upright_box(points: FloatArray) -> Box:
    """Box with yaw from the 2D PCA of the points' x, y (major axis first), extents from min/max."""
    p = np.asarray(points, np.float64)
    xy = p[:, :2] - p[:, :2].mean(0)
    if p.shape[0] >= 3:
        w, v = np.linalg.eigh(xy.T @ xy)
        major = v[:, 1]
    else:
        major = np.array([1.0, 0.0])
    yaw = float(np.arctan2(major[1], major[0]))
    r = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    loc = np.c_[p[:, :2] @ r, p[:, 2]]
    lo, hi = loc.min(0), loc.max(0)
    mid = 0.5 * (lo + hi)
    centre = np.r_[r @ mid[:2], mid[2]]
    return Box(centre, 0.5 * (hi - lo), yaw)


def box_iou(a: Box, b: Box, samples: int = 4096) -> float:
    """Volume IoU of two upright boxes (exact in z, Monte Carlo on a fixed lattice in the plane)."""
    za = (a.centre[2] - a.half[2], a.centre[2] + a.half[2])
    zb = (b.centre[2] - b.half[2], b.centre[2] + b.half[2])
    dz = max(0.0, min(za[1], zb[1]) - max(za[0], zb[0]))
    if dz <= 0:
        return 0.0
    m = int(np.sqrt(samples))
    g = (np.stack(np.meshgrid(np.arange(m), np.arange(m)), -1).reshape(-1, 2) + 0.5) / m * 2 - 1
    pa = g * a.half[:2] @ a.rotation[:2, :2].T + a.centre[:2]
    rb = b.rotation[:2, :2]
    inb = np.all(np.abs((pa - b.centre[:2]) @ rb) <= b.half[:2] + 1e-9, axis=1)
    area_a, area_b = 4 * a.half[0] * a.half[1], 4 * b.half[0] * b.half[1]
    inter = inb.mean() * area_a * dz
    union = area_a * 2 * a.half[2] + area_b * 2 * b.half[2] - inter
    return float(inter / union) if union > 0 else 0.0


def nms(instances: list[Instance], iou_threshold: float) -> list[Instance]:
    """Greedy NMS by confidence then size: an instance overlapping a kept one of its class by >= IoU is dropped."""
    order = sorted(instances, key=lambda i: (-i.confidence, -i.points.size))
    kept: list[Instance] = []
    for ins in order:
        if all(k.cls != ins.cls or box_iou(k.box, ins.box) < iou_threshold for k in kept):
            kept.append(ins)
    return kept


def connected_instances(centres: FloatArray, voxel_class: IntArray, point_voxel: IntArray, points: FloatArray, *,
                        link_m: float, min_points: int, confidence: FloatArray | None = None,
                        supervoxel_of: IntArray | None = None, skip: tuple[int, ...] = (0,)) -> list[Instance]:
    """One instance per connected set (single linkage within link_m) of voxels of one class."""
    order = np.argsort(point_voxel, kind="stable")
    starts = np.searchsorted(point_voxel[order], np.arange(centres.shape[0] + 1))
    out: list[Instance] = []
    for cls in np.unique(voxel_class):
        if int(cls) in skip:
            continue
        vox = np.flatnonzero(voxel_class == cls)
        pairs = cKDTree(centres[vox]).query_pairs(link_m, output_type="ndarray")
        g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(vox.size, vox.size))
        _, comp = connected_components(g, directed=False)
        for c in np.unique(comp):
            v = vox[comp == c]
            pts = np.concatenate([order[starts[i]:starts[i + 1]] for i in v]) if v.size else np.zeros(0, np.int64)
            if pts.size < min_points:
                continue
            conf = float(np.mean(confidence[v])) if confidence is not None else 1.0
            nsv = int(np.unique(supervoxel_of[v]).size) if supervoxel_of is not None else 0
            out.append(Instance(int(cls), np.sort(pts), v, upright_box(points[pts]), conf, nsv))
    return out


def point_labels(n_points: int, instances: list[Instance], point_class: IntArray) -> tuple[IntArray, IntArray]:
    """Per-point class and instance index (-1 outside every kept instance; class kept from the classifier)."""
    inst = np.full(n_points, -1, np.int64)
    for k, ins in enumerate(instances):
        inst[ins.points] = k
    return point_class.astype(np.int64), inst


def reassign_fragments(centres: FloatArray, voxel_class: IntArray, voxel_points: IntArray, *, link_m: float,
                       share: float, neighbors: int = 8) -> IntArray:
    """Voxel classes with small fragments given to their neighbours' class: a connected set of one class's voxels
    (single linkage within link_m) holding fewer points than `share` of its class's largest set, that touches
    voxels of other classes, takes the class holding most points among those touching voxels. One pass (a
    fragment's new class is not itself re-examined), so the result does not depend on an order of merges."""
    out = voxel_class.copy()
    frag_sets: list[np.ndarray] = []
    for cls in np.unique(voxel_class):
        vox = np.flatnonzero(voxel_class == cls)
        pairs = cKDTree(centres[vox]).query_pairs(link_m, output_type="ndarray")
        g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(vox.size, vox.size))
        _, comp = connected_components(g, directed=False)
        pts = np.bincount(comp, weights=voxel_points[vox].astype(np.float64))
        small = np.flatnonzero(pts < share * pts.max())
        order = np.argsort(comp, kind="stable")
        starts = np.searchsorted(comp[order], np.arange(pts.size + 1))
        frag_sets += [vox[order[starts[c]:starts[c + 1]]] for c in small]
    if not frag_sets:
        return out
    tree = cKDTree(centres)
    for v in frag_sets:
        dist, idx = tree.query(centres[v], k=min(neighbors, centres.shape[0]), distance_upper_bound=link_m)
        idx = idx[np.isfinite(dist)]
        other = idx[voxel_class[idx] != voxel_class[v[0]]]
        if other.size:
            votes = np.bincount(voxel_class[other], weights=voxel_points[other].astype(np.float64))
            out[v] = int(np.argmax(votes))
    return out
