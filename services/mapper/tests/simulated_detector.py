"""A simulated detector: ground-truth boxes with the errors a real one makes (dropped boxes, jittered edges,
false boxes, noisy scores), seeded. The detections of the mapper's tests until the detector's own output."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bridgeinspect.mapper.boxes import SOURCE_PREDICTED, Detections


@dataclass(frozen=True)
class DetectorErrors:
    """Error model: share of true boxes dropped, edge jitter (share of the box size, 1 sigma), false boxes per
    kept true box, score distributions of true and false boxes (mean, sigma; clipped to (0.3, 1))."""

    drop: float = 0.25
    jitter: float = 0.05
    false_rate: float = 0.12
    true_score: tuple[float, float] = (0.75, 0.12)
    false_score: tuple[float, float] = (0.5, 0.12)


def simulate(gt: Detections, sizes: np.ndarray, errors: DetectorErrors, *, seed: int
             ) -> tuple[Detections, np.ndarray, np.ndarray]:
    """Detections from ground truth: (detections, dropped mask over gt, per detection the gt row or -1)."""
    rng = np.random.default_rng(seed)
    n = len(gt)
    dropped = rng.random(n) < errors.drop
    keep = np.flatnonzero(~dropped)
    box = gt.box[keep].copy()
    wh = np.column_stack([box[:, 2] - box[:, 0], box[:, 3] - box[:, 1]])
    box += rng.normal(0, errors.jitter, box.shape) * np.tile(wh, 2)
    lo = np.minimum(box[:, :2], box[:, 2:])
    hi = np.maximum(box[:, :2], box[:, 2:])
    box = np.column_stack([lo, hi])
    w, h = sizes[gt.view[keep], 0], sizes[gt.view[keep], 1]
    box = np.column_stack([np.clip(box[:, 0], 0, w), np.clip(box[:, 1], 0, h), np.clip(box[:, 2], 0, w),
                           np.clip(box[:, 3], 0, h)])
    score = np.clip(rng.normal(*errors.true_score, len(keep)), 0.301, 0.999)
    views, classes, boxes, scores = [gt.view[keep]], [gt.cls[keep]], [box], [score]
    for c in np.unique(gt.cls):
        rows = keep[gt.cls[keep] == c]
        m = int(round(errors.false_rate * len(rows)))
        if m == 0:
            continue
        ref = gt.box[rng.choice(np.flatnonzero(gt.cls == c), m)]
        fw, fh = ref[:, 2] - ref[:, 0], ref[:, 3] - ref[:, 1]
        fv = rng.choice(np.unique(gt.view), m)
        x0 = rng.uniform(0, 1, m) * np.maximum(sizes[fv, 0] - fw, 1)
        y0 = rng.uniform(0, 1, m) * np.maximum(sizes[fv, 1] - fh, 1)
        views.append(fv)
        classes.append(np.full(m, c))
        boxes.append(np.column_stack([x0, y0, x0 + fw, y0 + fh]))
        scores.append(np.clip(rng.normal(*errors.false_score, m), 0.301, 0.95))
    v = np.concatenate(views)
    det = Detections(v, np.concatenate(classes), np.concatenate(boxes), np.concatenate(scores),
                     [f"sim-{k}" for k in range(len(v))], np.full(len(v), SOURCE_PREDICTED))
    truth = np.r_[keep, np.full(len(v) - len(keep), -1)]
    return det, dropped, truth
