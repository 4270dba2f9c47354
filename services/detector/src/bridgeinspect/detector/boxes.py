"""Box arithmetic on numpy arrays: IoU, non-maximum suppression, merging detections from overlapping tiles.

Boxes are (N, 4) float arrays x_min, y_min, x_max, y_max in pixels.
"""

from __future__ import annotations

import numpy as np


def box_area(b: np.ndarray) -> np.ndarray:
    return np.maximum(b[:, 2] - b[:, 0], 0) * np.maximum(b[:, 3] - b[:, 1], 0)


def pairwise_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of every box of a (N, 4) with every box of b (M, 4): (N, M)."""
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.prod(np.clip(rb - lt, 0, None), axis=2)
    return inter / np.maximum(box_area(a)[:, None] + box_area(b)[None, :] - inter, 1e-12)


def nms(boxes: np.ndarray, scores: np.ndarray, iou_threshold: float, *, groups: np.ndarray | None = None,
        max_keep: int | None = None) -> np.ndarray:
    """Indices kept by greedy NMS in descending score, suppressing only within the same group (class, model)
    when groups is given. Groups are separated by offsetting each group's boxes far apart (one pass for all)."""
    if len(boxes) == 0:
        return np.zeros(0, np.int64)
    b = boxes.astype(np.float64)
    if groups is not None:
        _, g = np.unique(groups, return_inverse=True)
        span = float(b.max() - b.min()) + 1.0
        b = b + (g.astype(np.float64) * 2 * span)[:, None]
    order = np.argsort(-scores, kind="stable")
    areas = box_area(b)
    keep: list[int] = []
    while order.size:
        i = int(order[0])
        keep.append(i)
        if max_keep is not None and len(keep) >= max_keep:
            break
        rest = order[1:]
        xx1 = np.maximum(b[i, 0], b[rest, 0])
        yy1 = np.maximum(b[i, 1], b[rest, 1])
        xx2 = np.minimum(b[i, 2], b[rest, 2])
        yy2 = np.minimum(b[i, 3], b[rest, 3])
        inter = np.clip(xx2 - xx1, 0, None) * np.clip(yy2 - yy1, 0, None)
        iou = inter / np.maximum(areas[i] + areas[rest] - inter, 1e-12)
        order = rest[iou <= iou_threshold]
    return np.asarray(keep, np.int64)


def xywh_to_xyxy(b: np.ndarray) -> np.ndarray:
    """Centre x, centre y, width, height to corners."""
    half = b[:, 2:4] / 2
    return np.concatenate((b[:, :2] - half, b[:, :2] + half), 1)
