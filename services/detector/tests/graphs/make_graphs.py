"""Writes the small ONNX graphs the tests load (run with the `train` group; the files are committed):

    uv run --frozen --no-sync python services/detector/tests/graphs/make_graphs.py

`red_squares_*`: a detector with no learned weights that finds pure-red squares aligned to its 32 px grid:
each stride-32 cell scores sigmoid(40 (redness - 0.5)) for class 0, boxes are the cells. It is written by our
exporter in Ultralytics' YOLOv8 layout ([B, 4 + nc, N], names/imgsz metadata), so tests check positions through
letterbox, tiles and merging exactly. Variants: wrong class count, anchors-first output, fixed batch 1, and a
Faster R-CNN layout (boxes, labels, scores for one [3, H, W] image).
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "src"))
from bridgeinspect.detector.training.export import export_onnx  # noqa: E402

HERE = Path(__file__).resolve().parent
STRIDES = (8, 16, 32)


def redness(x: torch.Tensor) -> torch.Tensor:
    return x[:, 0:1] - torch.maximum(x[:, 1:2], x[:, 2:3])


class RedSquares(nn.Module):
    """YOLOv8 layout: scores only on the stride-32 level; two classes where class 1 never fires."""

    def __init__(self, nc: int = 2, transpose: bool = False) -> None:
        super().__init__()
        self.nc, self.transpose = nc, transpose

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, _, h, w = x.shape
        parts = []
        for s in STRIDES:
            gh, gw = h // s, w // s
            ys, xs = torch.meshgrid(torch.arange(gh, dtype=x.dtype), torch.arange(gw, dtype=x.dtype), indexing="ij")
            cx = ((xs + 0.5) * s).reshape(1, 1, -1).expand(b, 1, -1)
            cy = ((ys + 0.5) * s).reshape(1, 1, -1).expand(b, 1, -1)
            size = torch.full_like(cx, float(s))
            if s == 32:
                r = nn.functional.avg_pool2d(redness(x), s).reshape(b, 1, -1)
                score = torch.sigmoid(40 * (r - 0.5))
            else:
                score = torch.zeros_like(cx)
            cls = torch.cat([score] + [torch.zeros_like(score)] * (self.nc - 1), 1)
            parts.append(torch.cat((cx, cy, size, size, cls), 1))
        y = torch.cat(parts, 2)
        return y.transpose(1, 2) if self.transpose else y


class RedSquaresRcnn(nn.Module):
    """Faster R-CNN layout for one [3, H, W] image: the reddest stride-32 cell, label 1, its score."""

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        r = nn.functional.avg_pool2d(redness(x[None]), 32)[0, 0]
        gw = r.shape[1]
        flat = r.reshape(-1)
        i = torch.argmax(flat)
        row, col = i // gw, i % gw
        box = torch.stack((col * 32, row * 32, col * 32 + 32, row * 32 + 32)).to(x.dtype).reshape(1, 4)
        return box, torch.ones(1, dtype=torch.int64), torch.sigmoid(40 * (flat[i:i + 1] - 0.5))


def main() -> None:
    names = ("bolt", "crack")
    export_onnx(RedSquares(), HERE / "red_squares_yolov8.onnx", names=names, height=256, width=256)
    export_onnx(RedSquares(), HERE / "red_squares_yolov8_batch1.onnx", names=names, height=256, width=256,
                dynamic_batch=False)
    export_onnx(RedSquares(nc=3), HERE / "red_squares_yolov8_3cls.onnx", names=(*names, "spall"), height=256,
                width=256)
    torch.onnx.export(RedSquares(transpose=True), (torch.zeros(1, 3, 256, 256),),
                      str(HERE / "red_squares_anchors_first.onnx"), opset_version=17, input_names=["images"],
                      output_names=["output0"], dynamo=False)
    torch.onnx.export(RedSquaresRcnn(), (torch.zeros(3, 256, 256),), str(HERE / "red_squares_faster_rcnn.onnx"),
                      opset_version=17, input_names=["image"], output_names=["boxes", "labels", "scores"],
                      dynamo=False)
    (HERE / "not_a_graph.onnx").write_bytes(b"this is not an ONNX protobuf")
    for p in sorted(HERE.glob("*.onnx")):
        print(p.name, p.stat().st_size)


if __name__ == "__main__":
    main()
