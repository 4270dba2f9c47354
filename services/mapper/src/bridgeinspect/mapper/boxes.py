"""2D detections as flat arrays, and the box geometry both RPCs share: IoU, greedy NMS, clipping.

Boxes are (x_min, y_min, x_max, y_max) in image-frame pixels. Classes are the contract's ObjectClass numbers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

# DetectionSource numbers of the contract.
SOURCE_PREDICTED = 1
SOURCE_GROUND_TRUTH = 2
SOURCE_ADDED = 3


@dataclass
class Detections:
    """N detections: view index, class, box, score, source, id and (cracks) a centreline in pixels."""

    view: IntArray
    cls: IntArray
    box: FloatArray
    score: FloatArray
    ids: list[str]
    source: IntArray = field(default_factory=lambda: np.zeros(0, np.int64))
    polylines: list[FloatArray | None] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.view = np.asarray(self.view, np.int64).reshape(-1)
        self.cls = np.asarray(self.cls, np.int64).reshape(-1)
        self.box = np.asarray(self.box, np.float64).reshape(-1, 4)
        self.score = np.asarray(self.score, np.float64).reshape(-1)
        if len(self.source) != len(self.view):
            self.source = np.full(len(self.view), SOURCE_PREDICTED, np.int64)
        if len(self.polylines) != len(self.view):
            self.polylines = [None] * len(self.view)

    def __len__(self) -> int:
        return len(self.view)

    @property
    def centres(self) -> FloatArray:
        return 0.5 * (self.box[:, :2] + self.box[:, 2:])

    def subset(self, mask: NDArray[np.bool_] | IntArray) -> Detections:
        idx = np.flatnonzero(mask) if np.asarray(mask).dtype == bool else np.asarray(mask, np.int64)
        return Detections(self.view[idx], self.cls[idx], self.box[idx], self.score[idx], [self.ids[i] for i in idx],
                          self.source[idx], [self.polylines[i] for i in idx])

    @staticmethod
    def empty() -> Detections:
        return Detections(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 4)), np.zeros(0), [])

    @staticmethod
    def concat(parts: list[Detections]) -> Detections:
        parts = [p for p in parts if len(p)]
        if not parts:
            return Detections.empty()
        return Detections(np.concatenate([p.view for p in parts]), np.concatenate([p.cls for p in parts]),
                          np.concatenate([p.box for p in parts]), np.concatenate([p.score for p in parts]),
                          [i for p in parts for i in p.ids], np.concatenate([p.source for p in parts]),
                          [x for p in parts for x in p.polylines])


def _overlap(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Intersection areas (len(a), len(b)) and the boxes' own areas."""
    a = np.asarray(a, float).reshape(-1, 4)
    b = np.asarray(b, float).reshape(-1, 4)
    x0 = np.maximum(a[:, None, 0], b[None, :, 0])
    y0 = np.maximum(a[:, None, 1], b[None, :, 1])
    x1 = np.minimum(a[:, None, 2], b[None, :, 2])
    y1 = np.minimum(a[:, None, 3], b[None, :, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area_a = np.clip(a[:, 2] - a[:, 0], 0, None) * np.clip(a[:, 3] - a[:, 1], 0, None)
    area_b = np.clip(b[:, 2] - b[:, 0], 0, None) * np.clip(b[:, 3] - b[:, 1], 0, None)
    return inter, area_a, area_b


def iou(a: FloatArray, b: FloatArray) -> FloatArray:
    """(len(a), len(b)) intersection over union of two box sets."""
    inter, area_a, area_b = _overlap(a, b)
    union = area_a[:, None] + area_b[None, :] - inter
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(union > 0, inter / union, 0.0)


def coverage(a: FloatArray, b: FloatArray) -> FloatArray:
    """(len(a), len(b)) share of each box of `a` that each box of `b` covers (intersection over a's area)."""
    inter, area_a, _ = _overlap(a, b)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(area_a[:, None] > 0, inter / area_a[:, None], 0.0)


def greedy_nms(boxes: FloatArray, scores: FloatArray, iou_threshold: float) -> IntArray:
    """Indices kept by greedy non-maximum suppression, best score first."""
    order = np.argsort(-np.asarray(scores, float), kind="stable")
    keep: list[int] = []
    boxes = np.asarray(boxes, float).reshape(-1, 4)
    suppressed = np.zeros(len(boxes), bool)
    overlaps = iou(boxes, boxes)
    for i in order:
        if suppressed[i]:
            continue
        keep.append(int(i))
        suppressed |= overlaps[i] > iou_threshold
    return np.array(keep, np.int64)


def clip_boxes(boxes: FloatArray, width: FloatArray | float, height: FloatArray | float) -> FloatArray:
    """Boxes clipped to [0, width] x [0, height] (per-row sizes allowed)."""
    out = np.asarray(boxes, float).copy().reshape(-1, 4)
    w = np.broadcast_to(np.asarray(width, float), (len(out),))
    h = np.broadcast_to(np.asarray(height, float), (len(out),))
    out[:, 0] = np.clip(out[:, 0], 0, w)
    out[:, 2] = np.clip(out[:, 2], 0, w)
    out[:, 1] = np.clip(out[:, 1], 0, h)
    out[:, 3] = np.clip(out[:, 3], 0, h)
    return out


def components(n: int, edges: IntArray) -> IntArray:
    """Connected-component label (0..k-1, in order of first appearance) of n nodes joined by (E, 2) edges."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    if n == 0:
        return np.zeros(0, np.int64)
    edges = np.asarray(edges, np.int64).reshape(-1, 2)
    g = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    _, lab = connected_components(g, directed=False)
    _, first = np.unique(lab, return_index=True)
    remap = np.empty(lab.max() + 1, np.int64)
    remap[lab[np.sort(first)]] = np.arange(len(first))
    return remap[lab]
