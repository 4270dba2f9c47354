"""Average precision of detections against ground truth, per class, as seed 002 scores it (a box is correct
when its IoU with a ground-truth box of its class in its image is over 0.5 and its score is above 0.3), with
COCO's 101-point interpolated precision (pycocotools' rule) over the score-ranked detections."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .boxes import Detections, iou

FloatArray = NDArray[np.float64]
RECALL_POINTS = np.linspace(0.0, 1.0, 101)


@dataclass
class ClassAP:
    """AP of one class, with the counts behind it."""

    cls: int
    ap: float
    instances: int  # ground-truth boxes
    detections: int  # detections above the score threshold
    true_positives: int
    recall: float
    precision: float


def match(det: Detections, gt: Detections, *, iou_threshold: float) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """Greedy matching by descending score within each image and class: per detection, true positive or not,
    and the ground-truth row it took (-1)."""
    tp = np.zeros(len(det), bool)
    took = np.full(len(det), -1, np.int64)
    used = np.zeros(len(gt), bool)
    order = np.argsort(-det.score, kind="stable")
    gkey = gt.view * 1000 + gt.cls
    by_key: dict[int, NDArray[np.int64]] = {}
    for k in np.unique(gkey):
        by_key[int(k)] = np.flatnonzero(gkey == k)
    for i in order:
        cand = by_key.get(int(det.view[i] * 1000 + det.cls[i]))
        if cand is None:
            continue
        cand = cand[~used[cand]]
        if not len(cand):
            continue
        ov = iou(det.box[i][None], gt.box[cand])[0]
        j = int(np.argmax(ov))
        if ov[j] >= iou_threshold:
            tp[i] = True
            took[i] = cand[j]
            used[cand[j]] = True
    return tp, took


def average_precision(det: Detections, gt: Detections, cls: int, *, iou_threshold: float = 0.5,
                      score_threshold: float = 0.3) -> ClassAP:
    """AP of class `cls`; 0 with no ground truth and detections, 1 with neither."""
    d = det.subset((det.cls == cls) & (det.score > score_threshold))
    g = gt.subset(gt.cls == cls)
    if not len(g):
        return ClassAP(cls, 0.0 if len(d) else 1.0, 0, len(d), 0, 1.0, 0.0 if len(d) else 1.0)
    tp, _ = match(d, g, iou_threshold=iou_threshold)
    order = np.argsort(-d.score, kind="stable")
    tps = np.cumsum(tp[order])
    fps = np.cumsum(~tp[order])
    recall = tps / len(g) if len(d) else np.zeros(0)
    precision = tps / np.maximum(tps + fps, 1) if len(d) else np.zeros(0)
    # Monotone precision envelope, sampled at 101 recall levels.
    env = np.maximum.accumulate(precision[::-1])[::-1] if len(precision) else precision
    idx = np.searchsorted(recall, RECALL_POINTS, side="left")
    sampled = np.where(idx < len(env), env[np.minimum(idx, len(env) - 1)] if len(env) else 0.0, 0.0)
    n_tp = int(tp.sum())
    return ClassAP(cls, float(np.mean(sampled)), len(g), len(d), n_tp, n_tp / len(g),
                   n_tp / len(d) if len(d) else 1.0)
