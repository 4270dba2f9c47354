"""The recognised component each mapped defect lies on: SegmentComponents' labelled cloud (per point, the index
of its component instance) queried at the defect's surface points; the instance most of them fall nearest to
wins. A defect on an element the segmentation left unlabelled (or far from any labelled point) gets none."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

MAX_DISTANCE_M = 0.15  # a defect point farther from every labelled point says nothing (a few cloud spacings)
MAX_QUERY_POINTS = 400


@dataclass
class Components:
    """A labelled cloud (local ENU metres): points, instance index per point (-1: none), and per instance index
    its id and ComponentType value."""

    points: FloatArray
    instance: IntArray
    ids: list[str]
    types: list[int]
    _tree: cKDTree | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        keep = (self.instance >= 0) & (self.instance < len(self.ids))
        self.points, self.instance = self.points[keep], self.instance[keep]
        self._tree = cKDTree(self.points) if len(self.points) else None

    def instance_at(self, points: FloatArray, max_distance_m: float = MAX_DISTANCE_M) -> int:
        """The instance index most of `points` lie nearest to (within max_distance_m), -1 when none."""
        if self._tree is None or not len(points):
            return -1
        sample = points[np.linspace(0, len(points) - 1, min(len(points), MAX_QUERY_POINTS)).astype(int)]
        dist, idx = self._tree.query(sample, distance_upper_bound=max_distance_m)
        hit = np.isfinite(dist)
        if not hit.any():
            return -1
        vals, counts = np.unique(self.instance[idx[hit]], return_counts=True)
        return int(vals[np.argmax(counts)])


def defect_points(outline: FloatArray, centroid: FloatArray) -> FloatArray:
    """A mapped defect's surface points to query: its outline (polygon or centreline) and centroid."""
    pts = [np.asarray(outline, float).reshape(-1, 3)]
    if np.isfinite(centroid).all():
        pts.append(np.asarray(centroid, float).reshape(1, 3))
    return np.concatenate(pts)
