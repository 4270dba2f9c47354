"""Multimodal supervoxels (seed 001 §3.1.1): a voxel grid with per-voxel geometry (PCA normal, curvature),
density, colour and an optional structural response, grouped into supervoxels by a similarity of those
features; per-supervoxel feature vectors (centroid, PCA eigenvalues and axes, means).

Seed 001 grows supervoxels point by point from seeds and lets a point join when the similarity (its eq. 11)
exceeds a threshold; its formulas are not in the text we have, so the terms here are ours, each in [0, 1]:
spatial 1 - d/R (R the seed resolution), normal |n_a . n_b| times the curvature agreement
1 - |c_a - c_b| / (c_max - c_min) (the paper's global curvature extrema), density 1 - |rho_a - rho_b|, colour
1 - |rgb_a - rgb_b| / sqrt(3), response 1 - |s_a - s_b|; S is their weighted mean. Growth is done as a few rounds
of SLIC-like assignment: each voxel joins the most similar seed within reach whose S passes the threshold, voxels
no seed takes seed a new round, seeds move to their members' means.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

CANDIDATES = 8  # nearest seeds a voxel is compared with


@dataclass(frozen=True)
class SupervoxelParams:
    """Seed 001's supervoxel parameters (metres); weights are relative, normalised by their sum."""

    voxel_size_m: float = 0.02
    seed_resolution_m: float = 0.15
    normal_neighbors: int = 20
    density_radius_m: float = 0.05
    weight_spatial: float = 0.4
    weight_normal: float = 0.3
    weight_density: float = 0.2
    weight_response: float = 0.1
    weight_color: float = 0.1
    similarity_threshold: float = 0.6
    rounds: int = 3


@dataclass
class VoxelCloud:
    """Points averaged on a voxel grid, with the per-voxel features supervoxels are grown on."""

    centres: FloatArray  # (V, 3) metres
    normals: FloatArray  # (V, 3) PCA normal oriented as most of the cloud's own normals (towards the sensor); zeros if none
    pca_normals: FloatArray  # (V, 3) smallest-eigenvalue axis of the k nearest voxels (unoriented)
    curvature: FloatArray  # (V,) lambda_min / (lambda_1 + lambda_2 + lambda_3)
    density: FloatArray  # (V,) points within the density radius (a cube, `local_density`), normalised to [0, 1]
    colors: FloatArray  # (V, 3) in [0, 1]; 0.5 grey when the cloud has none
    response: FloatArray | None  # (V,) normalised structural response, or None
    counts: IntArray  # (V,) points per voxel
    point_voxel: IntArray  # (N,) voxel of each input point

    def __len__(self) -> int:
        return int(self.centres.shape[0])


def _mean_by(index: IntArray, values: np.ndarray, counts: np.ndarray) -> FloatArray:
    cols = [np.bincount(index, weights=values[:, j].astype(np.float64), minlength=counts.size) for j in range(values.shape[1])]
    return np.stack(cols, 1) / np.maximum(counts, 1)[:, None]


def cell_keys(points: FloatArray, size: float) -> IntArray:
    """One int64 per grid cell of edge `size` (1D keys: np.unique on rows is many times slower)."""
    c = np.floor((points - points.min(0)) / size).astype(np.int64)
    dims = c.max(0) + 1
    return (c[:, 0] * dims[1] + c[:, 1]) * dims[2] + c[:, 2]


def local_geometry(centres: FloatArray, k: int) -> tuple[FloatArray, FloatArray]:
    """PCA normal (unit, unoriented) and curvature lambda_min / sum(lambda) from the k nearest neighbours.

    open3d's covariances and normals (threaded C++); lambda_min is n^T C n for the normal n of C."""
    import open3d as o3d

    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(centres, np.float64)))
    search = o3d.geometry.KDTreeSearchParamKNN(max(3, min(k, centres.shape[0])))
    pc.estimate_covariances(search)
    pc.estimate_normals(search)  # reuses the covariances
    cov, nrm = np.asarray(pc.covariances), np.asarray(pc.normals).copy()
    curv = np.einsum("ni,nij,nj->n", nrm, cov, nrm) / np.maximum(np.trace(cov, axis1=1, axis2=2), 1e-12)
    return nrm, np.clip(curv, 0.0, 1.0 / 3.0)


def local_density(points: FloatArray, centres: FloatArray, radius: float) -> FloatArray:
    """Points within a cube of side 2 r around each centre (a sphere's stand-in on a grid of r*2/3 cells)."""
    cell = 2.0 * radius / 3.0
    lo = np.minimum(points.min(0), centres.min(0)) - 2 * cell
    cp = np.floor((points - lo) / cell).astype(np.int64)
    cc = np.floor((centres - lo) / cell).astype(np.int64)
    dims = np.maximum(cp.max(0), cc.max(0)) + 2
    key = (cp[:, 0] * dims[1] + cp[:, 1]) * dims[2] + cp[:, 2]
    uk, cnt = np.unique(key, return_counts=True)
    out = np.zeros(centres.shape[0])
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                q = ((cc[:, 0] + dx) * dims[1] + cc[:, 1] + dy) * dims[2] + cc[:, 2] + dz
                i = np.minimum(np.searchsorted(uk, q), uk.size - 1)
                out += np.where(uk[i] == q, cnt[i], 0)
    return out


def voxelize(points: FloatArray, *, normals: FloatArray | None = None, colors: np.ndarray | None = None,
             response: FloatArray | None = None, params: SupervoxelParams = SupervoxelParams()) -> VoxelCloud:
    """Average points (N, 3) on the voxel grid and compute the per-voxel features (colours uint8 or [0, 1])."""
    pts = np.asarray(points, np.float64)
    _, inv, counts = np.unique(cell_keys(pts, params.voxel_size_m), return_inverse=True, return_counts=True)
    inv = inv.ravel()
    centres = _mean_by(inv, pts, counts)
    if colors is None:
        col = np.full_like(centres, 0.5)
    else:
        c = np.asarray(colors, np.float64)
        col = _mean_by(inv, c / 255.0 if c.max(initial=0) > 1.0 else c, counts)
    resp = None
    if response is not None:
        r = _mean_by(inv, np.asarray(response, np.float64)[:, None], counts)[:, 0]
        resp = (r - r.min()) / max(float(np.ptp(r)), 1e-6)
    pca, curv = local_geometry(centres, params.normal_neighbors)
    nrm = np.zeros_like(centres)
    if normals is not None:
        # The PCA normal turned to the side most of the voxel's own normals face: averaging the normals instead
        # would cancel on thin plates (a 12 mm web seen from both sides falls in one voxel).
        agree = np.bincount(inv, weights=np.sum(np.asarray(normals, np.float64) * pca[inv], axis=1), minlength=counts.size)
        nrm = pca * np.where(agree < 0, -1.0, 1.0)[:, None]
    near = local_density(pts, centres, params.density_radius_m)
    dens = (near - near.min()) / (near.max() - near.min() + 1e-6)  # seed 001: normalised count, epsilon 1e-6
    return VoxelCloud(centres, nrm, pca, curv, dens, col, resp, counts.astype(np.int64), inv.astype(np.int64))


@dataclass
class Supervoxels:
    """Voxels grouped into supervoxels, with seed 001's per-supervoxel feature vector parts."""

    voxel_label: IntArray  # (V,) supervoxel of each voxel
    centroids: FloatArray  # (S, 3) point-weighted centroids, metres
    point_counts: IntArray  # (S,)
    eigenvalues: FloatArray  # (S, 3) PCA eigenvalues, largest first, m^2
    axes: FloatArray  # (S, 3, 3) PCA axes as columns, largest first
    normals: FloatArray  # (S, 3) mean oriented normal of the cloud (zeros without normals)
    curvature: FloatArray  # (S,)
    density: FloatArray  # (S,)
    colors: FloatArray  # (S, 3)

    def __len__(self) -> int:
        return int(self.centroids.shape[0])


def similarity(vc: VoxelCloud, a: IntArray, b: IntArray, feats: dict[str, np.ndarray], params: SupervoxelParams,
               c_range: float) -> FloatArray:
    """Seed 001 eq. 11 (our terms, module docstring) between voxels a and seed feature rows b."""
    d = np.linalg.norm(vc.centres[a] - feats["centres"][b], axis=-1)
    spatial = np.clip(1.0 - d / params.seed_resolution_m, 0.0, 1.0)
    normal = np.abs(np.sum(vc.pca_normals[a] * feats["normals"][b], axis=-1))
    normal *= np.clip(1.0 - np.abs(vc.curvature[a] - feats["curvature"][b]) / c_range, 0.0, 1.0)
    dens = 1.0 - np.abs(vc.density[a] - feats["density"][b])
    color = 1.0 - np.linalg.norm(vc.colors[a] - feats["colors"][b], axis=-1) / np.sqrt(3.0)
    w = [params.weight_spatial, params.weight_normal, params.weight_density, params.weight_color]
    s = w[0] * spatial + w[1] * normal + w[2] * dens + w[3] * color
    total = sum(w)
    if vc.response is not None and params.weight_response > 0:
        s = s + params.weight_response * (1.0 - np.abs(vc.response[a] - feats["response"][b]))
        total += params.weight_response
    return s / max(total, 1e-12)


def _grid_seeds(centres: FloatArray, members: IntArray, res: float) -> IntArray:
    """One voxel per seed-resolution cell: the one nearest its cell's centre."""
    p = centres[members]
    cell = np.floor(p / res).astype(np.int64)
    _, inv = np.unique(cell_keys(p, res), return_inverse=True)
    inv = inv.ravel()
    off = np.linalg.norm(p - (cell + 0.5) * res, axis=1)
    order = np.lexsort((off, inv))
    first = np.r_[True, inv[order][1:] != inv[order][:-1]]
    return members[order[first]]


def _seed_features(vc: VoxelCloud, members: IntArray, label: IntArray, n: int) -> dict[str, np.ndarray]:
    """Point-weighted mean features of n seeds from the voxels `members` with seed `label`."""
    w = vc.counts[members].astype(np.float64)
    cnt = np.maximum(np.bincount(label, weights=w, minlength=n), 1e-12)

    def mean(x: np.ndarray) -> np.ndarray:
        x2 = x[members][:, None] if x.ndim == 1 else x[members]
        out = np.stack([np.bincount(label, weights=w * x2[:, j], minlength=n) for j in range(x2.shape[1])], 1) / cnt[:, None]
        return out[:, 0] if x.ndim == 1 else out

    # normals are unoriented: align each to its seed's first voxel's before averaging
    first = np.zeros(n, np.int64)
    first[label[::-1]] = members[::-1]
    pn = vc.pca_normals
    sgn = np.where(np.sum(pn[members] * pn[first[label]], axis=1) < 0, -1.0, 1.0)
    nrm = np.stack([np.bincount(label, weights=w * sgn * pn[members, j], minlength=n) for j in range(3)], 1)
    nrm = nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)
    f = {"centres": mean(vc.centres), "normals": nrm, "curvature": mean(vc.curvature), "density": mean(vc.density),
         "colors": mean(vc.colors)}
    if vc.response is not None:
        f["response"] = mean(vc.response)
    return f


def grow_supervoxels(vc: VoxelCloud, params: SupervoxelParams = SupervoxelParams()) -> IntArray:
    """Supervoxel label per voxel (module docstring for the procedure)."""
    n = len(vc)
    c_range = max(float(np.ptp(vc.curvature)), 1e-6)
    label = np.full(n, -1, np.int64)
    seeds = _grid_seeds(vc.centres, np.arange(n), params.seed_resolution_m)
    feats = {"centres": vc.centres[seeds], "normals": vc.pca_normals[seeds], "curvature": vc.curvature[seeds],
             "density": vc.density[seeds], "colors": vc.colors[seeds]}
    if vc.response is not None:
        feats["response"] = vc.response[seeds]
    reach = params.seed_resolution_m * np.sqrt(3.0)
    for rnd in range(params.rounds + 1):
        last = rnd == params.rounds
        tree = cKDTree(feats["centres"])
        k = min(CANDIDATES, feats["centres"].shape[0])
        dist, idx = tree.query(vc.centres, k=k, distance_upper_bound=reach if not last else np.inf)
        dist, idx = dist.reshape(n, k), idx.reshape(n, k)
        valid = np.isfinite(dist)
        safe = np.where(valid, idx, 0)
        s = similarity(vc, np.repeat(np.arange(n)[:, None], k, 1), safe, feats, params, c_range)
        s = np.where(valid, s, -np.inf)
        best = np.argmax(s, axis=1)
        bs = s[np.arange(n), best]
        take = bs >= (params.similarity_threshold if not last else -np.inf)
        label = np.where(take, safe[np.arange(n), best], -1)
        if last or (~take).sum() == 0:
            break
        # voxels no seed took start new supervoxels; every seed moves to its members' means
        used, compact = np.unique(label[take], return_inverse=True)
        fresh = _grid_seeds(vc.centres, np.flatnonzero(~take), params.seed_resolution_m)
        members = np.r_[np.flatnonzero(take), fresh]
        lab = np.r_[compact.ravel(), used.size + np.arange(fresh.size)]
        feats = _seed_features(vc, members, lab, used.size + fresh.size)
    _, label = np.unique(label, return_inverse=True)
    return label.ravel().astype(np.int64)


def describe(vc: VoxelCloud, voxel_label: IntArray) -> Supervoxels:
    """Seed 001's supervoxel feature parts: point-weighted centroid, PCA eigenvalues and axes, means."""
    n = int(voxel_label.max()) + 1 if voxel_label.size else 0
    w = vc.counts.astype(np.float64)
    cnt = np.bincount(voxel_label, weights=w, minlength=n)
    safe = np.maximum(cnt, 1e-12)

    def mean(x: np.ndarray) -> FloatArray:
        return np.stack([np.bincount(voxel_label, weights=w * x[:, j], minlength=n) for j in range(x.shape[1])], 1) / safe[:, None]

    cen = mean(vc.centres)
    d = vc.centres - cen[voxel_label]
    outer = (d[:, :, None] * d[:, None, :]).reshape(-1, 9)
    cov = mean(outer).reshape(n, 3, 3)
    ev, ax = np.linalg.eigh(cov)
    nrm = mean(vc.normals)
    return Supervoxels(voxel_label, cen, cnt.astype(np.int64), ev[:, ::-1], ax[:, :, ::-1], nrm,
                       mean(vc.curvature[:, None])[:, 0], mean(vc.density[:, None])[:, 0], mean(vc.colors))


def supervoxels(vc: VoxelCloud, params: SupervoxelParams = SupervoxelParams()) -> Supervoxels:
    """Grow supervoxels on a voxel cloud and describe them."""
    return describe(vc, grow_supervoxels(vc, params))
