"""Output layouts of detector graphs and their decoding into boxes, scores and class indices (numpy only).

YOLOv8: one output [B, 4 + nc, N] (centre x, centre y, width, height in network-input pixels, then per-class
scores after the sigmoid), as Ultralytics' exporter writes it and as ours does. Faster R-CNN (seed 002, as
torchvision's exporter writes it): outputs boxes [K, 4] x1 y1 x2 y2 in input pixels, labels [K] (1-based with
0 the background) and scores [K], one image per run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .boxes import xywh_to_xyxy


@dataclass
class RawDetections:
    """Detections of one network input before NMS: boxes (K, 4) xyxy in input pixels, scores, class indices."""

    boxes: np.ndarray
    scores: np.ndarray
    classes: np.ndarray

    @staticmethod
    def empty() -> RawDetections:
        return RawDetections(np.zeros((0, 4), np.float32), np.zeros(0, np.float32), np.zeros(0, np.int64))

    def take(self, idx: np.ndarray) -> RawDetections:
        return RawDetections(self.boxes[idx], self.scores[idx], self.classes[idx])


def decode_yolov8(out: np.ndarray, thresholds: np.ndarray) -> RawDetections:
    """One image's [4 + nc, N] output to candidates: each anchor's best class, kept when its score reaches that
    class's threshold (thresholds: (nc,), in [0, 1])."""
    nc = out.shape[0] - 4
    scores = out[4:]
    cls = scores.argmax(0)
    best = scores[cls, np.arange(scores.shape[1])]
    keep = best >= thresholds[cls]
    keep &= best > 0
    if nc == 0 or not keep.any():
        return RawDetections.empty()
    boxes = xywh_to_xyxy(out[:4, keep].T.astype(np.float32))
    return RawDetections(boxes, best[keep].astype(np.float32), cls[keep].astype(np.int64))


def decode_faster_rcnn(boxes: np.ndarray, labels: np.ndarray, scores: np.ndarray,
                       thresholds: np.ndarray) -> RawDetections:
    """torchvision-style outputs to candidates with 0-based class indices (background dropped)."""
    cls = labels.astype(np.int64) - 1
    nc = len(thresholds)
    ok = (cls >= 0) & (cls < nc)
    ok[ok] &= scores[ok] >= thresholds[cls[ok]]
    return RawDetections(boxes[ok].astype(np.float32).reshape(-1, 4), scores[ok].astype(np.float32), cls[ok])
