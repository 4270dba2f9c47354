"""Which image pairs to match: exhaustive, sequential, spatial, and seed 002's GPS-clustered method.

All functions take images in capture order (index 0 first) and return sorted pairs (i, j) with i < j.
GPS-clustered matching (seed 002, "Image-Based 3D Modeling"): images are grouped into clusters by their GPS
positions; each image is matched with the next `window` images in capture order and with the images of its
own cluster; pairs that cross clusters are kept only between neighbouring clusters, so tracks link
neighbouring clusters and never jump across the bridge to a similar-looking girder elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from scipy.cluster.vq import kmeans2
from scipy.spatial import cKDTree

Pair = tuple[int, int]


class Strategy(StrEnum):
    AUTO = "auto"
    SEQUENTIAL = "sequential"
    SPATIAL = "spatial"
    GPS_CLUSTERED = "gps_clustered"
    EXHAUSTIVE = "exhaustive"
    VOCAB_TREE = "vocab_tree"


EXHAUSTIVE_BELOW = 60  # images
GPS_SHARE_FOR_CLUSTERED = 0.8
WITHIN_CLUSTER_EXHAUSTIVE_MAX = 80  # images; larger clusters match their spatial neighbours only
# Spatial neighbours per image inside a large cluster (on top of the capture-order window): bounds the
# matching time of a long flight (a 160-image span: about 2,000 pairs instead of 3,400 with 30).
LARGE_CLUSTER_NEIGHBORS = 12


@dataclass(frozen=True)
class PairingOptions:
    window: int = 10
    cluster_count: int = 0  # 0: from the GPS positions
    spatial_neighbors: int = 30
    spatial_max_distance_m: float = 50.0


def resolve(strategy: Strategy, n_images: int, gps_share: float) -> Strategy:
    """The concrete strategy AUTO stands for (the contract's rule)."""
    if strategy is not Strategy.AUTO:
        return strategy
    if n_images < EXHAUSTIVE_BELOW:
        return Strategy.EXHAUSTIVE
    if gps_share >= GPS_SHARE_FOR_CLUSTERED:
        return Strategy.GPS_CLUSTERED
    return Strategy.SEQUENTIAL


def _norm(pairs: set[Pair]) -> list[Pair]:
    return sorted({(min(i, j), max(i, j)) for i, j in pairs if i != j})


def exhaustive_pairs(n: int) -> list[Pair]:
    return [(i, j) for i in range(n) for j in range(i + 1, n)]


def sequential_pairs(n: int, window: int) -> list[Pair]:
    return [(i, j) for i in range(n) for j in range(i + 1, min(n, i + 1 + window))]


def spatial_pairs(positions: np.ndarray, *, neighbors: int, max_distance_m: float) -> list[Pair]:
    """Each image with its nearest `neighbors` by GPS within max_distance_m; images without GPS skipped."""
    ok = np.flatnonzero(np.isfinite(positions).all(axis=1))
    if len(ok) < 2:
        return []
    tree = cKDTree(positions[ok])
    k = min(neighbors + 1, len(ok))
    dist, idx = tree.query(positions[ok], k=k)
    pairs: set[Pair] = set()
    for a, (drow, irow) in enumerate(zip(np.atleast_2d(dist), np.atleast_2d(idx), strict=True)):
        for d, b in zip(drow, irow, strict=True):
            if b != a and d <= max_distance_m:
                pairs.add((int(ok[a]), int(ok[b])))
    return _norm(pairs)


def gps_clusters(positions: np.ndarray, count: int = 0, *, gap_m: float | None = None) -> np.ndarray:
    """Cluster label per image, numbered in order along the capture's principal axis (so that clusters k and
    k + 1 are neighbours). count > 0 gives k-means with that many clusters; count == 0 cuts the sorted
    positions along the principal axis at gaps wider than gap_m (default: 5 x the median spacing, at
    least 3 m), one cluster per span-sized gap. Images without GPS join the cluster of the previous image
    in capture order."""
    n = len(positions)
    ok = np.isfinite(positions).all(axis=1)
    labels = np.zeros(n, dtype=int)
    if ok.sum() < 2:
        return labels
    p = positions[ok][:, :2]  # horizontal: GPS height is the least accurate component
    centre = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - centre, full_matrices=False)
    axis = (p - centre) @ vt[0]
    if count > 1:
        k = min(count, int(ok.sum()))
        _, lab = kmeans2(p, k, seed=0, minit="++")
    else:
        order = np.argsort(axis)
        steps = np.diff(axis[order])
        nn, _ = cKDTree(p).query(p, k=2)
        spacing = float(np.median(nn[:, 1])) if len(p) > 1 else 1.0
        gap = gap_m if gap_m is not None else max(5.0 * spacing, 3.0)
        lab = np.empty(len(p), dtype=int)
        lab[order] = np.concatenate([[0], np.cumsum(steps > gap)])
    # Renumber along the principal axis.
    means = {c: axis[lab == c].mean() for c in np.unique(lab)}
    rank = {c: r for r, c in enumerate(sorted(means, key=lambda c: means[c]))}
    labels[ok] = [rank[c] for c in lab]
    last = labels[np.flatnonzero(ok)[0]]
    for i in range(n):
        if ok[i]:
            last = labels[i]
        else:
            labels[i] = last
    return labels


def gps_clustered_pairs(positions: np.ndarray, labels: np.ndarray, *, window: int, spatial_neighbors: int = 30,
                        spatial_max_distance_m: float = 50.0) -> list[Pair]:
    """Seed 002's pairs: a sliding window in capture order plus all pairs within each cluster (spatial
    neighbours within a large cluster), dropping any pair whose clusters are not the same or adjacent."""
    n = len(positions)
    pairs = set(sequential_pairs(n, window))
    for c in np.unique(labels):
        members = np.flatnonzero(labels == c)
        if len(members) <= WITHIN_CLUSTER_EXHAUSTIVE_MAX:
            pairs.update((int(members[a]), int(members[b])) for a, b in exhaustive_pairs(len(members)))
        else:
            local = spatial_pairs(positions[members], neighbors=min(spatial_neighbors, LARGE_CLUSTER_NEIGHBORS),
                                  max_distance_m=spatial_max_distance_m)
            pairs.update((int(members[a]), int(members[b])) for a, b in local)
    # Neighbouring clusters also get their spatially closest cross pairs, so tracks link them.
    for c in np.unique(labels)[:-1]:
        a, b = np.flatnonzero(labels == c), np.flatnonzero(labels == c + 1)
        both = np.concatenate([a, b])
        for i, j in spatial_pairs(positions[both], neighbors=min(spatial_neighbors, 10), max_distance_m=spatial_max_distance_m):
            pairs.add((int(both[i]), int(both[j])))
    return [(i, j) for i, j in _norm(pairs) if abs(int(labels[i]) - int(labels[j])) <= 1]


def plan_pairs(strategy: Strategy, positions: np.ndarray, options: PairingOptions,
               labels: np.ndarray | None = None) -> tuple[list[Pair], np.ndarray]:
    """Pairs for a concrete strategy (not AUTO or VOCAB_TREE) and the GPS cluster labels used."""
    n = len(positions)
    if labels is None:
        labels = gps_clusters(positions, options.cluster_count)
    if strategy is Strategy.EXHAUSTIVE:
        return exhaustive_pairs(n), labels
    if strategy is Strategy.SEQUENTIAL:
        return sequential_pairs(n, options.window), labels
    if strategy is Strategy.SPATIAL:
        pairs = set(spatial_pairs(positions, neighbors=options.spatial_neighbors,
                                  max_distance_m=options.spatial_max_distance_m))
        pairs.update(sequential_pairs(n, 2))  # images without GPS still get their capture neighbours
        return _norm(pairs), labels
    if strategy is Strategy.GPS_CLUSTERED:
        return gps_clustered_pairs(positions, labels, window=options.window, spatial_neighbors=options.spatial_neighbors,
                                   spatial_max_distance_m=options.spatial_max_distance_m), labels
    raise ValueError(f"no pair plan for {strategy}")
