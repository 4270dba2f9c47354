"""Detector throughput at 1024 x 768 on this machine: our onnxruntime pipeline against OpenCV DNN running the
same ONNX graph on the same images with the same letterbox, tiles, decoding and NMS (only the engine differs),
untiled and tiled, batched and one image at a time; peak resident memory of each run.

    uv run --frozen --no-sync python services/detector/bench/bench_detector.py [--images N]

Images: BENCH_DETECTOR_IMAGES (a folder of JPEGs) or the first N frames of the twin's detector-val, rendered
into a temporary folder. Model: the built-in graph (BENCH_DETECTOR_MODEL overrides). Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import tempfile
import time
from dataclasses import replace
from importlib import resources
from pathlib import Path

import cv2
import numpy as np

from bridgeinspect.detector.engine import DetectorGraph, Layout, check_graph, open_session
from bridgeinspect.detector.images import decode_rgb
from bridgeinspect.detector.layouts import RawDetections, decode_yolov8
from bridgeinspect.detector.pipeline import DetectSettings, ModelRun, detect

THREADS = 2


class OpenCvGraph(DetectorGraph):
    """The same graph run by cv2.dnn (the peer): one forward per batch, decoding as ours."""

    def __init__(self, base: DetectorGraph, path: Path) -> None:
        super().__init__(base.session, base.layout, base.nc, base.input_width, base.input_height, base.max_batch,
                         "cpu")
        self.net = cv2.dnn.readNetFromONNX(str(path))

    def run(self, batch: np.ndarray, thresholds: np.ndarray) -> list[RawDetections]:
        self.net.setInput(np.ascontiguousarray(batch))
        y = self.net.forward()
        return [decode_yolov8(o, thresholds) for o in y]


def peak_rss_mib() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def reset_peak() -> None:
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")  # Linux: resets VmHWM to the current RSS


def images_from(args: argparse.Namespace) -> list[tuple[str, np.ndarray]]:
    folder = os.environ.get("BENCH_DETECTOR_IMAGES")
    if not folder:
        from bridgeinspect.quality_sim.datasets import generate

        folder = str(Path(tempfile.mkdtemp(prefix="bench-detector-")) / "val")
        generate("detector-val", Path(folder), workers=2, limit=args.images)
        folder = str(Path(folder) / "images")
    paths = sorted(Path(folder).glob("*.jpg"))[: args.images]
    return [(p.name, decode_rgb(p.read_bytes())) for p in paths]


def model_path() -> Path:
    env = os.environ.get("BENCH_DETECTOR_MODEL")
    if env:
        return Path(env)
    return Path(str(resources.files("bridgeinspect.detector") / "models" / "builtin-yolov8n-bridge6.onnx"))


def timed(images: list[tuple[str, np.ndarray]], run: ModelRun, settings: DetectSettings, repeats: int) -> dict[str, float]:
    list(detect(images[:1], [run], settings))  # warm-up: first-run allocations are not throughput
    reset_peak()
    best = float("inf")
    n = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = list(detect(images, [run], settings))
        best = min(best, time.perf_counter() - t0)
        n = sum(len(r.boxes) for r in res)
    return {"images_per_s": round(len(images) / best, 3), "seconds": round(best, 3), "detections": n,
            "peak_rss_mib": round(peak_rss_mib(), 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--images", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=2)
    a = ap.parse_args(argv)
    cv2.setNumThreads(THREADS)
    path = model_path()
    images = images_from(a)
    h, w = images[0][1].shape[:2]
    ours = check_graph(open_session(path.read_bytes(), device="cpu", threads=THREADS), layout=Layout.YOLOV8, nc=6,
                       input_width=640, input_height=640, device="cpu")
    peer = OpenCvGraph(ours, path)
    run = ModelRun("builtin", ours, tuple(range(1, 7)), np.full(6, 0.25, np.float32), 0.7, 300, frozenset(range(1, 7)))
    out: dict[str, object] = {"images": len(images), "width": w, "height": h, "threads": THREADS,
                              "load_average": os.getloadavg()[0], "model": path.name}
    for mode, tile in (("untiled", 0), ("tiled", 640)):
        batched = DetectSettings(tile_px=tile, overlap=0.2, batch_size=4)
        single = replace(batched, batch_size=1)
        r_ours = timed(images, run, batched, a.repeats)
        r_single = timed(images, run, single, a.repeats)
        r_cv = timed(images, replace(run, graph=peer), batched, a.repeats)
        out[mode] = {"onnxruntime_batch4": r_ours, "onnxruntime_single_image_loop": r_single, "opencv_dnn_batch4": r_cv,
                     "ratio_vs_opencv": round(r_ours["images_per_s"] / r_cv["images_per_s"], 3),
                     "ratio_vs_single_loop": round(r_ours["images_per_s"] / r_single["images_per_s"], 3)}
        print(f"{mode:8s} onnxruntime {r_ours['images_per_s']:.2f} img/s (batch 4), "
              f"{r_single['images_per_s']:.2f} img/s (one at a time), OpenCV DNN {r_cv['images_per_s']:.2f} img/s; "
              f"x{out[mode]['ratio_vs_opencv']} vs OpenCV, x{out[mode]['ratio_vs_single_loop']} vs single loop; "
              f"peak RSS {r_ours['peak_rss_mib']:.0f} MiB", flush=True)
    out["load_average_end"] = os.getloadavg()[0]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
