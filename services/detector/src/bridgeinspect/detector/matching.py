"""Detections against labelled boxes (the twin's ground truth): per-class counts of what was found, missed and
made up, by greedy one-to-one matching at an IoU threshold in descending score (as COCO matches)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .boxes import pairwise_iou


@dataclass
class ClassTally:
    """Counts for one class over all images: ground truth, detections, true positives."""

    ground_truth: int = 0
    detections: int = 0
    true_positives: int = 0

    @property
    def false_positives(self) -> int:
        return self.detections - self.true_positives

    @property
    def missed(self) -> int:
        return self.ground_truth - self.true_positives

    @property
    def precision(self) -> float:
        return self.true_positives / self.detections if self.detections else float("nan")

    @property
    def recall(self) -> float:
        return self.true_positives / self.ground_truth if self.ground_truth else float("nan")

    def as_dict(self) -> dict[str, float | int]:
        return {"ground_truth": self.ground_truth, "detections": self.detections, "true_positives": self.true_positives,
                "false_positives": self.false_positives, "missed": self.missed,
                "precision": round(self.precision, 4), "recall": round(self.recall, 4)}


def tally(gt: list[tuple[np.ndarray, np.ndarray]], det: list[tuple[np.ndarray, np.ndarray, np.ndarray]], *,
          iou_threshold: float = 0.5) -> dict[int, ClassTally]:
    """gt per image: (boxes (K, 4), classes (K,)); det per image: (boxes, classes, scores). Same image order."""
    out: dict[int, ClassTally] = {}
    for (gb, gc), (db, dc, ds) in zip(gt, det, strict=True):
        for c in set(np.asarray(gc).tolist()) | set(np.asarray(dc).tolist()):
            t = out.setdefault(int(c), ClassTally())
            g = gb[gc == c]
            sel = dc == c
            d, s = db[sel], ds[sel]
            t.ground_truth += len(g)
            t.detections += len(d)
            if not len(g) or not len(d):
                continue
            iou = pairwise_iou(d[np.argsort(-s, kind="stable")], g)
            free = np.ones(len(g), bool)
            for row in iou:
                cand = np.where(free, row, -1.0)
                j = int(cand.argmax())
                if cand[j] >= iou_threshold:
                    free[j] = False
                    t.true_positives += 1
    return out
