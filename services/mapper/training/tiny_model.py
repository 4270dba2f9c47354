"""The tiny untrained SC-Transformer the unit tests run (services/mapper/tests/data/sc-tiny.onnx): the real
network and export with d = 8 and two layers, seeded weights; it says nothing about bridges, only
whether the runtime feeds, tiles and reads a graph right.

    python services/mapper/training/tiny_model.py services/mapper/tests/data/sc-tiny.onnx
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from network import SCTransformer  # noqa: E402
from train import export  # noqa: E402

from bridgeinspect.mapper.scmodel import CLASSES  # noqa: E402
from bridgeinspect.mapper.supervoxelgraph import NODE_FEATURES  # noqa: E402

if __name__ == "__main__":
    torch.manual_seed(0)
    model = SCTransformer(len(NODE_FEATURES), len(CLASSES), d=8, heads=2, layers=2, freqs=2).eval()
    export(model, Path(sys.argv[1]), 2, "sc-tiny")
