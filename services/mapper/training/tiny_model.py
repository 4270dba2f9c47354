"""The tiny untrained SC-Transformers the unit tests run: services/mapper/tests/data/sc-tiny.onnx (the real
network and export with d = 8 and two layers, seeded weights) and, with --refined, sc-tiny-refined.onnx (the same
graph network packed with a seeded untrained voxel refiner of 8 hidden units). They say nothing about bridges,
only whether the runtime feeds, tiles and reads a graph and a refiner right.

    python services/mapper/training/tiny_model.py services/mapper/tests/data/sc-tiny.onnx
    python services/mapper/training/tiny_model.py services/mapper/tests/data/sc-tiny-refined.onnx \
        --refined services/mapper/tests/data/sc-tiny.onnx
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from network import SCTransformer  # noqa: E402
from train import export  # noqa: E402
from train_refiner import VoxelMLP, pack  # noqa: E402

from bridgeinspect.mapper.scmodel import CLASSES  # noqa: E402
from bridgeinspect.mapper.supervoxelgraph import NODE_FEATURES  # noqa: E402
from bridgeinspect.mapper.voxelrefine import REFINE_FEATURES  # noqa: E402

if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--refined", default="", help="pack a tiny refiner into this graph model's file")
    a = ap.parse_args()
    torch.manual_seed(0)
    if a.refined:
        pack(VoxelMLP(len(REFINE_FEATURES), len(CLASSES), 8).eval(), Path(a.refined), Path(a.out), "sc-tiny-refined")
    else:
        model = SCTransformer(len(NODE_FEATURES), len(CLASSES), d=8, heads=2, layers=2, freqs=2).eval()
        export(model, Path(a.out), 2, "sc-tiny")
