"""A packed model's voxel refiner scored on make_voxels.py data it was not trained on: point-weighted voxel IoU
per evaluated class, refined against the supervoxel classes it starts from (onnxruntime, no PyTorch).

    python services/mapper/training/score_refiner.py MODEL.onnx .data/refiner-voxels/twin-00021.npz ...

The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from bridgeinspect.mapper.scmodel import CLASSES, SCModel

EVAL = (1, 2, 3, 4, 5)  # indices in CLASSES of deck, girder, cross-frame, pier, bearing


def voxel_iou(target: np.ndarray, pred: np.ndarray, counts: np.ndarray) -> dict[str, float]:
    """Point-weighted IoU per evaluated class present (a voxel's points all take its class)."""
    out = {}
    for c in EVAL:
        t, p = target == c, pred == c
        if counts[t].sum():
            out[str(CLASSES[c])] = round(float(counts[t & p].sum() / counts[t | p].sum()), 4)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("voxels", nargs="+")
    a = ap.parse_args()
    m = SCModel.load(Path(a.model).read_bytes())
    assert m.refiner is not None, "the model carries no voxel refiner"
    out = {}
    for f in a.voxels:
        with np.load(f) as d:
            feats, target, counts, node = d["features"], d["target"], d["counts"], d["node_class"]
        pred = m.refiner.logits(feats).argmax(1)
        out[Path(f).stem] = {"refined": voxel_iou(target, pred, counts), "supervoxel": voxel_iou(target, node, counts)}
        print(json.dumps({Path(f).stem: out[Path(f).stem]}), flush=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
