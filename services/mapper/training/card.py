"""The bundled SC-Transformer's model card from a training run: data (family, twins, seeds), recipe, training
time and machine, the held-back val twins' scores for it and the region-growing baseline (segmentation_study.py).

    python services/mapper/training/card.py .data/segmenter-run services/mapper/src/bridgeinspect/mapper/models/sc-transformer-v1.card.json
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import sys
from pathlib import Path

if __name__ == "__main__":
    run, out = Path(sys.argv[1]), Path(sys.argv[2])
    train = json.loads((run / "train_summary.json").read_text())
    study = json.loads((run / "study.json").read_text())
    recipe = json.loads((run / "recipe.json").read_text()) if (run / "recipe.json").exists() else None
    onnx = run / "model.onnx"
    card = {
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
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(),
                    "note": "shared with other engineers' jobs; see load_average"},
    }
    out.write_text(json.dumps(card, indent=1) + "\n")
    print(json.dumps(card))
