"""COCO-style AP per class with pycocotools on in-memory ground truth and detections (the `train` group)."""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from typing import Any

import numpy as np
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval


@dataclass
class ImageBoxes:
    """Boxes (K, 4) xyxy pixels and 0-based classes (K,) of one image; scores (K,) for detections."""

    boxes: np.ndarray
    classes: np.ndarray
    scores: np.ndarray | None = None
    ignore: np.ndarray | None = None  # ground truth matched without counting (too small to score), (K,) bool

    def scored(self) -> np.ndarray:
        """The scores of detections (ground truth has none)."""
        if self.scores is None:
            raise ValueError("detections without scores")
        return self.scores


@dataclass
class CocoResult:
    """AP50, AP75, AP50:95 and instance counts per class; precision[T, R, K] (IoU 0.5:0.95, 101 recall points)."""

    ap50: np.ndarray
    ap75: np.ndarray
    ap: np.ndarray
    instances: np.ndarray
    precision: np.ndarray
    recall_points: np.ndarray


class _IgnoringCOCOeval(COCOeval):
    """COCOeval whose ground truth marked "small" is matched without counting. pycocotools' _prepare sets each
    ground truth's "ignore" from "iscrowd" alone (an "ignore" key of our own is overwritten), and iscrowd would
    also switch the IoU to intersection over the detection's area; so the flag is restored after _prepare."""

    def _prepare(self) -> None:
        super()._prepare()
        for gts in self._gts.values():
            for g in gts:
                g["ignore"] = int(bool(g["ignore"]) or bool(g.get("small", 0)))


def coco_evaluate(gt: list[ImageBoxes], det: list[ImageBoxes], nc: int, *, max_dets: int = 300,
                  iou_thresholds: list[float] | None = None) -> CocoResult:
    """Evaluates detections against ground truth image by image (same order) with COCOeval ("bbox"); other
    IoU thresholds than COCO's 0.5:0.95 make ap50 the AP at the first of them."""
    images = [{"id": i + 1, "width": 1, "height": 1} for i in range(len(gt))]
    anns: list[dict[str, Any]] = []
    instances = np.zeros(nc, np.int64)
    for i, g in enumerate(gt):
        ign = g.ignore if g.ignore is not None else np.zeros(len(g.classes), bool)
        for b, c, z in zip(g.boxes, g.classes, ign, strict=True):
            w, h = float(b[2] - b[0]), float(b[3] - b[1])
            anns.append({"id": len(anns) + 1, "image_id": i + 1, "category_id": int(c) + 1,
                         "bbox": [float(b[0]), float(b[1]), w, h], "area": w * h, "iscrowd": 0, "small": int(z)})
            instances[int(c)] += 0 if z else 1
    cats = [{"id": k + 1, "name": str(k)} for k in range(nc)]
    results = [{"image_id": i + 1, "category_id": int(c) + 1, "score": float(s),
                "bbox": [float(b[0]), float(b[1]), float(b[2] - b[0]), float(b[3] - b[1])]}
               for i, d in enumerate(det) for b, c, s in zip(d.boxes, d.classes, d.scored(), strict=True)]
    with contextlib.redirect_stdout(io.StringIO()):
        coco_gt = COCO()
        coco_gt.dataset = {"images": images, "annotations": anns, "categories": cats}
        coco_gt.createIndex()
        coco_dt = coco_gt.loadRes(results) if results else COCO()
        if not results:
            coco_dt.dataset = {"images": images, "annotations": [], "categories": cats}
            coco_dt.createIndex()
        ev = _IgnoringCOCOeval(coco_gt, coco_dt, "bbox")
        ev.params.maxDets = [1, 10, max_dets]
        # One area range: the twin's small bolts are the point, not a separate bucket.
        ev.params.areaRng = [[0, 1e10]]
        ev.params.areaRngLbl = ["all"]
        if iou_thresholds is not None:
            ev.params.iouThrs = np.asarray(iou_thresholds, float)
        ev.evaluate()
        ev.accumulate()
    prec = ev.eval["precision"][:, :, :, 0, -1]  # (T, R, K)

    def ap_at(t: slice | int) -> np.ndarray:
        p = prec[t]
        p = p[None] if p.ndim == 2 else p
        out = np.full(nc, np.nan)
        for k in range(nc):
            v = p[:, :, k]
            v = v[v > -1]
            out[k] = float(v.mean()) if v.size else np.nan
        return out

    t75 = 5 if prec.shape[0] > 5 else 0
    return CocoResult(ap50=ap_at(0), ap75=ap_at(t75), ap=ap_at(slice(None)), instances=instances,
                      precision=prec, recall_points=np.asarray(ev.params.recThrs))
