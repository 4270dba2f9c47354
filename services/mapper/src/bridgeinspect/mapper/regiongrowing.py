"""Seed 001's region-growing (RG) baseline: smooth regions grown on the voxel cloud, classed by rules on each
region's geometry in a bridge frame estimated from the cloud. No model.

Growing (PCL's smoothness-constrained region growing, vectorised): voxels link to their k nearest within reach
when their PCA normals differ by less than the angle; only voxels below the curvature limit propagate, so a
region is a connected component of smooth voxels, and each edge voxel joins the region of its nearest smooth
neighbour.

The bridge frame (`estimate_frame`): the deck soffit is the heaviest level of downward-facing points, the girder
bottom the highest such level 0.4-2.5 m below it with a quarter of the heaviest's weight (bottom flanges; seats
and cap bottoms lie lower), the deck top the heaviest upward-facing level within 0.6 m
above it, the ground the 2nd percentile of upward-facing points; the axis is perpendicular to the dominant
horizontal normal of vertical surfaces between girder bottom and soffit (girder webs, beam sides).

Rules (`classify_regions`, first match wins; u along the axis, v across, z up; margins in metres):
  1. above the deck top and within 0.6 of a deck edge: railing;
  2. centroid between soffit - 0.08 and deck top + 0.1, inside the deck's length: deck;
  3. beyond 2.4 past a deck end: ground;
  4. reaching from below the girder bottom (by 0.15) to above it (by 0.2): abutment near a deck end (2.6), else
     pier (abutment backwalls and pier walls are tall, girders and bracing are not);
  5. centroid between girder bottom - 0.05 and soffit - 0.08: bracing (cross-frame) when its normal runs along
     the axis (|n_u| > 0.7) or it is short along the axis (< 1.0) and long across (> 0.25), else girder;
  6. below: ground when horizontal (|n_z| > 0.8) within 0.25 of the ground, bearing when small (< 0.7 across
     its two horizontal extents) within 0.45 of the girder bottom, abutment near a deck end, else pier;
  7. per voxel, after the regions: a voxel in the 12 cm layer under the girder bottom that is not level
     (|n_z| < 0.8) is a bearing (bearings' short sides are edge voxels that rule 6 never sees as regions).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .supervoxels import FloatArray, IntArray, VoxelCloud

# Class codes are bridgeinspect.common.v1.ComponentType values (kept numeric so this module needs no protobuf).
UNSPECIFIED, DECK, GIRDER, CROSS_FRAME, PIER, BEARING, ABUTMENT, RAILING, GROUND = 0, 1, 2, 3, 5, 7, 8, 12, 13


BEARING_LAYER_M = 0.12  # bearings (the twin's: 5-8 cm pads, 3 cm sole plates) fill this layer under girders


@dataclass(frozen=True)
class GrowParams:
    """Region growing limits."""

    angle_deg: float = 10.0  # largest normal difference between linked voxels
    curvature_max: float = 0.03  # voxels above it join regions but do not propagate them
    neighbors: int = 12
    reach_voxels: float = 2.5  # link reach in voxel sizes


def grow_regions(vc: VoxelCloud, voxel_size_m: float, params: GrowParams = GrowParams()) -> IntArray:
    """Region label per voxel (module docstring)."""
    n = len(vc)
    k = min(params.neighbors + 1, n)
    tree = cKDTree(vc.centres)
    dist, idx = tree.query(vc.centres, k=k, distance_upper_bound=params.reach_voxels * voxel_size_m)
    dist, idx = dist.reshape(n, k)[:, 1:], idx.reshape(n, k)[:, 1:]
    src = np.repeat(np.arange(n), k - 1)
    dst, d = idx.ravel(), dist.ravel()
    ok = np.isfinite(d)
    src, dst = src[ok], dst[ok]
    cos = np.abs(np.sum(vc.pca_normals[src] * vc.pca_normals[dst], axis=1))
    smooth = vc.curvature <= params.curvature_max
    keep = (cos >= np.cos(np.radians(params.angle_deg))) & smooth[src] & smooth[dst]
    g = coo_matrix((np.ones(int(keep.sum())), (src[keep], dst[keep])), shape=(n, n))
    _, label = connected_components(g, directed=False)
    label = label.astype(np.int64)
    rough = np.flatnonzero(~smooth)
    if rough.size and smooth.any():
        sm = np.flatnonzero(smooth)
        _, near = cKDTree(vc.centres[sm]).query(vc.centres[rough])
        label[rough] = label[sm[near]]
    _, label = np.unique(label, return_inverse=True)
    return label.ravel()


@dataclass(frozen=True)
class BridgeFrame:
    """Axis and levels of the bridge found in the cloud (local ENU metres)."""

    axis: FloatArray  # (3,) unit, horizontal, along the bridge
    across: FloatArray  # (3,) unit, horizontal, left of the axis
    origin: FloatArray  # (3,) u = v = 0 at the deck's start and centre line
    deck_length: float
    half_width: float
    ground_z: float
    girder_bottom_z: float
    soffit_z: float
    deck_top_z: float

    def local(self, p: FloatArray) -> FloatArray:
        """Points (N, 3) -> (u, v, z)."""
        d = np.asarray(p, np.float64) - self.origin
        return np.stack([d @ self.axis, d @ self.across, np.asarray(p)[:, 2]], 1)


def _level(z: FloatArray, w: FloatArray, lo: float, hi: float, bin_m: float = 0.05, *, highest: float = 0.0
           ) -> float | None:
    """Weighted mean height of the heaviest 5 cm level in [lo, hi]; with `highest`, of the highest level
    holding at least that share of the heaviest's weight."""
    sel = (z >= lo) & (z <= hi)
    if w[sel].sum() <= 0:
        return None
    edges = np.arange(lo, hi + bin_m, bin_m)
    h, e = np.histogram(z[sel], edges, weights=w[sel])
    b = int(np.argmax(h))
    if highest > 0:
        b = int(np.flatnonzero(h >= highest * h[b]).max())
    inb = sel & (z >= e[b]) & (z < e[b + 1])
    return float(np.average(z[inb], weights=w[inb])) if inb.any() else float(0.5 * (e[b] + e[b + 1]))


def estimate_frame(vc: VoxelCloud) -> BridgeFrame:
    """The bridge's axis and levels from oriented normals (module docstring)."""
    c, n, w = vc.centres, vc.normals, vc.counts.astype(np.float64)
    z = c[:, 2]
    zmin, zmax = float(z.min()), float(z.max())
    down, up = n[:, 2] < -0.8, n[:, 2] > 0.8
    soffit = _level(z, w * down, zmin, zmax) if down.any() else None
    soffit = zmax - 0.3 if soffit is None else soffit
    girder = _level(z, w * down, soffit - 2.5, soffit - 0.4, highest=0.25)
    girder = soffit - 1.2 if girder is None else girder
    top = _level(z, w * up, soffit + 0.05, soffit + 0.6)
    top = soffit + 0.25 if top is None else top
    ground = float(np.percentile(z[up], 2)) if up.sum() > 10 else zmin
    band = (np.abs(n[:, 2]) < 0.3) & (z > girder) & (z < soffit)
    if band.sum() < 10:
        band = np.abs(n[:, 2]) < 0.3
    ang = np.mod(np.arctan2(n[band, 1], n[band, 0]), np.pi)
    h, e = np.histogram(ang, np.linspace(0, np.pi, 181), weights=w[band])
    h = h + np.roll(h, 1) + np.roll(h, -1)  # the peak may straddle a bin edge (and 0 = pi)
    phi = float(0.5 * (e[np.argmax(h)] + e[np.argmax(h) + 1]))
    across = np.array([np.cos(phi), np.sin(phi), 0.0])
    axis = np.array([across[1], -across[0], 0.0])
    across = np.cross([0.0, 0.0, 1.0], axis)
    sof = down & (np.abs(z - soffit) < 0.1)
    sp = c[sof] if sof.sum() > 10 else c
    u, v = sp @ axis, sp @ across
    u0, u1 = np.percentile(u, [0.5, 99.5])
    v0, v1 = np.percentile(v, [0.5, 99.5])
    origin = u0 * axis + 0.5 * (v0 + v1) * across
    return BridgeFrame(axis, across, np.array([origin[0], origin[1], 0.0]), float(u1 - u0), float(0.5 * (v1 - v0)),
                       ground, girder, soffit, top)


@dataclass
class Regions:
    """Per-region geometry in the bridge frame."""

    centroid: FloatArray  # (R, 3) u, v, z
    lo: FloatArray  # (R, 3) 2nd percentile-like robust minimum (here: min) in u, v, z
    hi: FloatArray  # (R, 3)
    normal: FloatArray  # (R, 3) mean |PCA normal| components in u, v, z
    points: IntArray  # (R,)


def describe_regions(vc: VoxelCloud, label: IntArray, frame: BridgeFrame) -> Regions:
    n = int(label.max()) + 1
    loc = frame.local(vc.centres)
    w = vc.counts.astype(np.float64)
    cnt = np.bincount(label, weights=w, minlength=n)
    cen = np.stack([np.bincount(label, weights=w * loc[:, j], minlength=n) for j in range(3)], 1) / cnt[:, None]
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    for j in range(3):
        np.minimum.at(lo[:, j], label, loc[:, j])
        np.maximum.at(hi[:, j], label, loc[:, j])
    pn = vc.pca_normals
    nl = np.abs(np.stack([pn @ frame.axis, pn @ frame.across, pn[:, 2]], 1))
    nrm = np.stack([np.bincount(label, weights=w * nl[:, j], minlength=n) for j in range(3)], 1) / cnt[:, None]
    return Regions(cen, lo, hi, nrm, cnt.astype(np.int64))


def classify_regions(r: Regions, f: BridgeFrame) -> IntArray:
    """Component class per region by the rules of the module docstring."""
    u, v, z = r.centroid.T
    ext = r.hi - r.lo
    near_end = (np.abs(u) < 2.6) | (np.abs(u - f.deck_length) < 2.6)
    in_length = (u > -0.3) & (u < f.deck_length + 0.3)
    beyond = (u < -2.4) | (u > f.deck_length + 2.4)
    tall = (r.lo[:, 2] < f.girder_bottom_z - 0.15) & (r.hi[:, 2] > f.girder_bottom_z + 0.2)
    out = np.full(len(u), PIER, np.int64)
    rules = [
        ((z > f.deck_top_z + 0.05) & (np.abs(v) > f.half_width - 0.6), RAILING),
        ((z >= f.soffit_z - 0.08) & (z <= f.deck_top_z + 0.1) & in_length, DECK),
        (beyond, GROUND),
        (tall & near_end, ABUTMENT),
        (tall, PIER),
        ((z >= f.girder_bottom_z - 0.05) & (z < f.soffit_z - 0.08)
         & ((r.normal[:, 0] > 0.7) | ((ext[:, 0] < 1.0) & (ext[:, 1] > 0.25))), CROSS_FRAME),
        ((z >= f.girder_bottom_z - 0.05) & (z < f.soffit_z - 0.08), GIRDER),
        ((r.normal[:, 2] > 0.8) & (z < f.ground_z + 0.25), GROUND),
        ((np.maximum(ext[:, 0], ext[:, 1]) < 0.7) & (z > f.girder_bottom_z - 0.45), BEARING),
        (near_end, ABUTMENT),
    ]
    done = np.zeros(len(u), bool)
    for cond, cls in rules:
        hit = cond & ~done
        out[hit] = cls
        done |= hit
    return out


def region_growing_classes(vc: VoxelCloud, voxel_size_m: float, params: GrowParams = GrowParams()
                           ) -> tuple[IntArray, IntArray, BridgeFrame]:
    """Per-voxel component class, per-voxel region, and the bridge frame (the RG baseline end to end)."""
    label = grow_regions(vc, voxel_size_m, params)
    frame = estimate_frame(vc)
    cls = classify_regions(describe_regions(vc, label, frame), frame)
    vcls = cls[label]
    # Bearings sit between the seat and the girder bottom: their visible faces are short sides that region
    # growing leaves as edge voxels of the seat or the girder; a voxel in that layer that is not level is one.
    z = vc.centres[:, 2]
    layer = (z > frame.girder_bottom_z - BEARING_LAYER_M) & (z < frame.girder_bottom_z - 0.012)
    vcls[layer & (np.abs(vc.pca_normals[:, 2]) < 0.8) & (vcls != DECK)] = BEARING
    return vcls, label, frame
