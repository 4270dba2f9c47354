"""Validation after each epoch: loss and COCO AP50 on fixed native-resolution crops of the val set."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from ..boxes import nms
from ..layouts import decode_yolov8
from .coco_metrics import ImageBoxes, coco_evaluate
from .data import CLASSES, CropPolicy, CropSampler, collate, load_dataset
from .loss import DetectionLoss
from .network import decode


class QuickValidation:
    def __init__(self, root: Path, policy: CropPolicy, *, crops: int, seed: int) -> None:
        fixed = replace(policy, scale_min=1.0, scale_max=1.0, hsv_gain=(0.0, 0.0, 0.0), flip=0.0)
        sampler = CropSampler(load_dataset(root), fixed, seed=seed)
        self.samples = [sampler.sample() for _ in range(crops)]

    @torch.no_grad()
    def run(self, model: torch.nn.Module, loss_fn: DetectionLoss, batch: int = 16) -> dict[str, float]:
        model.eval()
        nc = len(CLASSES)
        parts, dets = torch.zeros(3), []
        for i in range(0, len(self.samples), batch):
            chunk = self.samples[i:i + batch]
            x, t = collate(chunk)
            maps = model.head(model.features(torch.from_numpy(x)))
            parts += loss_fn(maps, torch.from_numpy(t))[1] * len(chunk)
            out = decode(maps, model.head.dfl, nc).numpy()
            for o in out:
                raw = decode_yolov8(o, np.full(nc, 0.001, np.float32))
                keep = nms(raw.boxes, raw.scores, 0.7, groups=raw.classes, max_keep=300)
                r = raw.take(keep)
                dets.append(ImageBoxes(r.boxes, r.classes, r.scores))
        gt = [ImageBoxes(b, c) for _, b, c in self.samples]
        res = coco_evaluate(gt, dets, nc)
        row = dict(zip(("val_box", "val_cls", "val_dfl"), (parts / len(self.samples)).tolist(), strict=True))
        row |= {f"ap50_{n}": float(v) for n, v in zip(CLASSES, res.ap50, strict=True)}
        row["map50_defects"] = float(np.nanmean(res.ap50[1:]))
        return row
