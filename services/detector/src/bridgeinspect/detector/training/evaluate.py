"""Evaluate an exported detector on full detector-val frames through the service's own pipeline.

COCO AP50, AP75 and AP50:95 per class (pycocotools), a PR-curve PNG, the learning curve of the run, a
Table-5-style table, an error analysis after Hoiem et al. (2012) as seed 002 uses it (C75, C50, Loc, Oth, BG,
FN) and a breakdown of false positives and misses at the operating threshold; writes the model card.

    python -m bridgeinspect.detector.training.evaluate model.onnx /data/detector-val --run runs/v1
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from ..boxes import pairwise_iou
from ..engine import Layout, check_graph, open_session
from ..images import decode_rgb
from ..pipeline import DetectSettings, ModelRun, detect
from .coco_metrics import CocoResult, ImageBoxes, coco_evaluate
from .data import CLASSES, read_yolo_labels
from .reports import error_breakdown, table5_markdown, write_curves, write_model_card

OPERATING_SCORE = 0.3  # seed 002's evaluation threshold


def load_ground_truth(root: Path, limit: int | None) -> list[tuple[Path, ImageBoxes]]:
    out = []
    for img in sorted((root / "images").glob("*.jpg"))[:limit]:
        rgb_size = decode_rgb(img.read_bytes()).shape[:2]
        boxes, cls = read_yolo_labels(root / "labels_yolo" / f"{img.stem}.txt", rgb_size[1], rgb_size[0])
        out.append((img, ImageBoxes(boxes, cls)))
    return out


def run_model(model_path: Path, images: list[Path], settings: DetectSettings, *, threads: int = 0
              ) -> tuple[list[ImageBoxes], float]:
    """Detections (all scores >= 0.001, per-class NMS 0.7, <= 300 per image) and images per second."""
    graph = check_graph(open_session(model_path.read_bytes(), device="cpu", threads=threads), layout=Layout.YOLOV8,
                        nc=len(CLASSES), input_width=640, input_height=640, device="cpu")
    run = ModelRun("builtin", graph, tuple(range(len(CLASSES))), np.full(len(CLASSES), 0.001, np.float32), 0.7, 300,
                   frozenset(range(len(CLASSES))))
    t0 = time.perf_counter()
    results = list(detect(((p.name, decode_rgb(p.read_bytes())) for p in images), [run], settings))
    dt = time.perf_counter() - t0
    return [ImageBoxes(r.boxes, r.class_ids, r.scores) for r in results], len(images) / dt


def with_small_ignored(gt: list[ImageBoxes], min_side_px: float) -> list[ImageBoxes]:
    """Ground truth whose longer side is below min_side_px becomes 'ignore' (matched, never counted)."""
    out = []
    for g in gt:
        side = np.maximum(g.boxes[:, 2] - g.boxes[:, 0], g.boxes[:, 3] - g.boxes[:, 1])
        out.append(ImageBoxes(g.boxes, g.classes, ignore=side < min_side_px))
    return out


def hoiem_curves(gt: list[ImageBoxes], det: list[ImageBoxes], nc: int) -> dict[str, np.ndarray]:
    """AP per class under the error analysis' relaxations: C75, C50, Loc (IoU 0.1), Oth (class confusion
    forgiven: detections on another class's object dropped), BG (every remaining false positive dropped: the
    recall reached at IoU 0.1), FN (1)."""
    c75 = coco_evaluate(gt, det, nc).ap75
    c50 = coco_evaluate(gt, det, nc).ap50
    loc = _ap_at(gt, det, nc, 0.1)
    oth_det = []
    for g, d in zip(gt, det, strict=True):
        keep = np.ones(len(d.boxes), bool)
        if len(d.boxes) and len(g.boxes):
            iou = pairwise_iou(d.boxes, g.boxes)
            other = (iou >= 0.1) & (d.classes[:, None] != g.classes[None, :])
            same = (iou >= 0.1) & (d.classes[:, None] == g.classes[None, :])
            keep = ~(other.any(1) & ~same.any(1))
        oth_det.append(ImageBoxes(d.boxes[keep], d.classes[keep], d.scored()[keep]))
    oth = _ap_at(gt, oth_det, nc, 0.1)
    bg = np.zeros(nc)
    for k in range(nc):
        found = total = 0
        for g, d in zip(gt, oth_det, strict=True):
            gk, dk = g.boxes[g.classes == k], d.boxes[d.classes == k]
            total += len(gk)
            if len(gk) and len(dk):
                found += int((pairwise_iou(gk, dk).max(1) >= 0.1).sum())
        bg[k] = found / total if total else np.nan
    return {"C75": c75, "C50": c50, "Loc": loc, "Oth": np.maximum(oth, loc), "BG": np.maximum(bg, oth),
            "FN": np.ones(nc)}


def _ap_at(gt: list[ImageBoxes], det: list[ImageBoxes], nc: int, iou: float) -> np.ndarray:
    return coco_evaluate(gt, det, nc, iou_thresholds=[iou]).ap50


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="evaluate-detector", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model", type=Path)
    ap.add_argument("val_dir", type=Path)
    ap.add_argument("--limit", type=int)
    ap.add_argument("--run", type=Path, help="training run folder (history.csv, config.json)")
    ap.add_argument("--models-dir", type=Path, help="write the ONNX, manifest entry and model card here")
    ap.add_argument("--docs-dir", type=Path, help="copy the PR and learning curves here")
    ap.add_argument("--tile", type=int, default=640, help="tile side in original pixels for the main figures")
    ap.add_argument("--compare-images", type=int, default=20, help="images for the tile-size comparison (0: none)")
    ap.add_argument("--min-side-px", type=float, default=12.0, help="the second table ignores smaller objects")
    ap.add_argument("--summary", type=Path, help="an earlier run's evaluation.json: write the card and tables "
                    "from it instead of running the model again (the PR curve PNG must be in --run already)")
    a = ap.parse_args(argv)
    out = a.run or a.model.parent
    if a.summary:
        return _report(json.loads(a.summary.read_text()), a, out)
    nc = len(CLASSES)
    pairs = load_ground_truth(a.val_dir, a.limit)
    paths, gt = [p for p, _ in pairs], [g for _, g in pairs]
    settings = DetectSettings(tile_px=a.tile, overlap=0.2, batch_size=4)
    det, ips = run_model(a.model, paths, settings)
    res = coco_evaluate(gt, det, nc)
    res_big = coco_evaluate(with_small_ignored(gt, a.min_side_px), det, nc)
    curves = hoiem_curves(gt, det, nc)
    breakdown = error_breakdown(gt, det, nc, score=OPERATING_SCORE)
    compare: dict[str, dict[str, float]] = {}
    if a.compare_images:
        sub = slice(0, a.compare_images)
        for tile in (0, 320, 640):
            d, speed = (det[sub], None) if tile == a.tile else run_model(a.model, paths[sub], DetectSettings(tile_px=tile))
            r = coco_evaluate(gt[sub], d, nc)
            compare[f"tile_{tile}"] = {"bolt_ap50": float(r.ap50[0]), "defect_map50": float(np.nanmean(r.ap50[1:])),
                                       "images_per_s": float(speed) if speed else float("nan")}
    summary = summarise(res, res_big, curves, breakdown, compare, a, len(paths), ips)
    (out / "evaluation.json").write_text(json.dumps(summary, indent=1))
    write_curves(res, out / "pr_curve.png", out / "history.csv" if a.run else None, out / "learning_curve.png")
    return _report(summary, a, out)


def _report(summary: dict, a: argparse.Namespace, out: Path) -> int:
    if a.models_dir:
        write_model_card(a.model, summary, a.run, a.models_dir, a.docs_dir or a.models_dir)
    table = table5_markdown(summary)
    (out / "table5.md").write_text(table + "\n")
    print(table)
    print(json.dumps({"images": summary["images"], "bolt_ap50": summary["bolt_ap50"],
                      "defect_map50": summary["defect_map50"],
                      "ap50": {n: round(v["ap50"], 4) for n, v in summary["per_class"].items()},
                      "ap50_95": {n: round(v["ap50_95"], 4) for n, v in summary["per_class"].items()},
                      "images_per_second": round(summary["images_per_second"], 3),
                      "tile_comparison": summary["tile_comparison"]}))
    return 0


def summarise(res: CocoResult, res_big: CocoResult, curves: dict[str, np.ndarray], breakdown: dict,
              compare: dict, a: argparse.Namespace, n_images: int, ips: float) -> dict:
    per_class = {name: {"instances": int(res.instances[k]), "ap50": float(res.ap50[k]), "ap75": float(res.ap75[k]),
                        "ap50_95": float(res.ap[k]), f"ap50_ge{int(a.min_side_px)}px": float(res_big.ap50[k]),
                        f"instances_ge{int(a.min_side_px)}px": int(res_big.instances[k]),
                        "hoiem": {c: float(v[k]) for c, v in curves.items()}, "errors": breakdown[name]}
                 for k, name in enumerate(CLASSES)}
    return {"images": n_images, "val_dir": str(a.val_dir), "tile_px": a.tile, "overlap": 0.2,
            "images_per_second": ips, "bolt_ap50": float(res.ap50[0]), "defect_map50": float(np.nanmean(res.ap50[1:])),
            "bolt_ap50_95": float(res.ap[0]), "defect_map50_95": float(np.nanmean(res.ap[1:])),
            f"bolt_ap50_ge{int(a.min_side_px)}px": float(res_big.ap50[0]),
            f"defect_map50_ge{int(a.min_side_px)}px": float(np.nanmean(res_big.ap50[1:])),
            "per_class": per_class, "tile_comparison": compare}


if __name__ == "__main__":
    raise SystemExit(main())
