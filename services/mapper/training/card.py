"""The bundled SC-Transformer's model card from a training run: data (family, twins, seeds), recipe, training
time and machine, the held-back val twins' scores for it and the region-growing baseline (segmentation_study.py).

    python services/mapper/training/card.py .data/segmenter-run services/mapper/src/bridgeinspect/mapper/models/sc-transformer-v1.card.json
    python services/mapper/training/card.py .data/segmenter-run-v2 services/mapper/src/bridgeinspect/mapper/models/sc-transformer-v2.card.json \
        --v1-card services/mapper/src/bridgeinspect/mapper/models/sc-transformer-v1.card.json

A run with a refiner_summary.json (train_refiner.py) gives the v2 card: v1's graph network and data (from v1's
card), the refiner's data and training, and the val study of the packed file.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
from pathlib import Path

MACHINE = {"cpus": os.cpu_count(), "platform": platform.platform(),
           "note": "shared with other engineers' jobs; see load_average"}


def v1_card(run: Path) -> dict:
    train = json.loads((run / "train_summary.json").read_text())
    study = json.loads((run / "study.json").read_text())
    recipe = json.loads((run / "recipe.json").read_text()) if (run / "recipe.json").exists() else None
    onnx = run / "model.onnx"
    return {
        "name": "sc-transformer-v1",
        "file": "sc-transformer-v1.onnx",
        "bytes": onnx.stat().st_size,
        "sha256": hashlib.sha256(onnx.read_bytes()).hexdigest(),
        "method": "seed 001 SC-Transformer: multimodal supervoxels, graph over supervoxels, graph Transformer "
                  "classifying supervoxels; instances as connected sets of one class's voxels, NMS",
        "data": {"generator": "quality-sim random_params(family='train') twins, sampled on their faces "
                              "(twin_cloud: 5 cm spacing, 2 mm noise), 3 cm voxels",
                 "train_twins": train["train_twins"], "train_nodes": train["train_nodes"],
                 "holdout_train_family": list(train["holdout_iou"]), "graph_recipe": recipe},
        "training": {k: train[k] for k in ("train_minutes", "steps", "crop_nodes", "seed", "threads", "d", "layers",
                                           "parameters")},
        "holdout_train_family_iou": train["holdout_iou"],
        "val": {"twins": "quality-sim random_params(family='val'), seeds 1001-1004 (never trained on)",
                **{k: v for k, v in study.items() if k != "rows"}},
        "machine": MACHINE,
    }


def v2_card(run: Path, v1: dict) -> dict:
    ref = json.loads((run / "refiner_summary.json").read_text())
    study = json.loads((run / "study.json").read_text())
    onnx = run / "model.onnx"
    return {
        "name": "sc-transformer-v2",
        "file": "sc-transformer-v2.onnx",
        "bytes": onnx.stat().st_size,
        "sha256": hashlib.sha256(onnx.read_bytes()).hexdigest(),
        "method": v1["method"] + "; then each voxel's class from a per-voxel refiner (voxelrefine.py: its own and "
                                 "nearby supervoxels' probabilities, its normal, heights and colour; an MLP)",
        "graph_network": {"from": "sc-transformer-v1 (same weights)", "sha256_v1_file": v1["sha256"],
                          "data": v1["data"], "training": v1["training"]},
        "refiner": {"data": "make_voxels.py: twins' voxels with v1's supervoxel probabilities, 3 cm voxels, "
                            "targets the voxel's valid points' majority class",
                    **{k: ref[k] for k in ("train_twins", "voxels", "refiner_minutes", "steps", "batch", "hidden",
                                           "seed", "threads", "parameters")},
                    "voxel_iou_on_its_twins": ref["voxel_iou"]},
        "val": {"twins": "quality-sim random_params(family='val'), seeds 1001-1004 (never trained on)",
                **{k: v for k, v in study.items() if k != "rows"}},
        "machine": MACHINE,
    }


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("out")
    ap.add_argument("--v1-card", default="")
    a = ap.parse_args()
    run = Path(a.run)
    card = v2_card(run, json.loads(Path(a.v1_card).read_text())) if a.v1_card else v1_card(run)
    Path(a.out).write_text(json.dumps(card, indent=1) + "\n")
    print(json.dumps(card))
