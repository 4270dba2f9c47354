"""Export a trained network to ONNX in the YOLOv8 layout Ultralytics' exporter writes.

Input "images" [B, 3, H, W] float32 RGB in [0, 1] (batch dynamic, H and W fixed); output "output0"
[B, 4 + nc, N] (centre x, centre y, width, height in input pixels, then sigmoid class scores); metadata
properties stride, task, batch, imgsz and names as Ultralytics writes them, so tools that read those keys
read ours, and an agency's own Ultralytics export registers the same way.

    python -m bridgeinspect.detector.training.export runs/v1/last.pt out.onnx --imgsz 640 640
"""

from __future__ import annotations

import argparse
from pathlib import Path

import onnx
import torch

from .network import NetworkSpec, YoloV8


def export_onnx(model: torch.nn.Module, path: Path, *, names: tuple[str, ...], height: int, width: int,
                extra_metadata: dict[str, str] | None = None, dynamic_batch: bool = True) -> Path:
    """Writes a network whose eval-mode output is [B, 4 + len(names), N] to `path` with Ultralytics' tensor
    names, shapes and metadata keys; returns the path."""
    model = model.eval()
    x = torch.zeros(1, 3, height, width)
    axes = {"images": {0: "batch"}, "output0": {0: "batch"}} if dynamic_batch else None
    torch.onnx.export(model, (x,), str(path), opset_version=17, input_names=["images"], output_names=["output0"],
                      dynamic_axes=axes, do_constant_folding=True, dynamo=False)
    graph = onnx.load(str(path))
    # The tracer leaves the output's class and anchor dims symbolic; Ultralytics' files state them.
    n = sum((height // s) * (width // s) for s in (8, 16, 32))
    dims = graph.graph.output[0].type.tensor_type.shape.dim
    dims[1].dim_value, dims[2].dim_value = 4 + len(names), n
    meta = {"description": "bridgeinspect built-in YOLOv8-style detector", "author": "bridgeinspect",
            "license": "Apache-2.0", "stride": "32", "task": "detect", "batch": "1",
            "imgsz": f"[{height}, {width}]", "names": str(dict(enumerate(names)))} | (extra_metadata or {})
    del graph.metadata_props[:]
    for k, v in meta.items():
        graph.metadata_props.add(key=k, value=v)
    onnx.checker.check_model(graph)
    onnx.save(graph, str(path))
    return path


def load_checkpoint(path: Path, *, use_ema: bool = True) -> tuple[YoloV8, tuple[str, ...]]:
    st = torch.load(path, weights_only=False, map_location="cpu")
    model = YoloV8(NetworkSpec(**st["spec"]))
    model.load_state_dict(st["ema" if use_ema else "model"])
    return model.eval(), tuple(st["classes"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="export-detector", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--imgsz", type=int, nargs=2, default=(640, 640), metavar=("H", "W"))
    a = ap.parse_args(argv)
    model, names = load_checkpoint(a.checkpoint)
    export_onnx(model, a.out, names=names, height=a.imgsz[0], width=a.imgsz[1])
    print(a.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
