"""SegmentComponents' two methods, seed 001's SC-Transformer (the bundled model, or --model) and its
region-growing baseline (RG), on the same held-back random twins: quality-sim's `random_params(family="val")`
(spans, widths, heights, girder counts and pier shapes outside the training family's ranges; the model never saw
a val twin), each sampled on its faces (`twin_cloud`: 2 mm noise, faces in contact with another solid left out).
Per twin and on average: point IoU of girders, deck, cross-frames (with diaphragms), piers (with caps),
bearings, their mean (mIoU), instance precision and recall (point IoU >= 0.5), centre RMSE, and seconds per
million points on this machine (state `uptime` with them).

    python services/mapper/bench/segmentation_study.py [--twins 4] [--first-seed 1001] [--spacing 0.05]
        [--voxel 0.03] [--methods sc,rg] [--model file.onnx] [--json out.json]
    python services/mapper/bench/segmentation_study.py --merge a.json b.json ... [--json out.json]

(--cache DIR: each twin's classes up to the voxel refiner, pickled, reused by later runs: the v1 and v2 files share
their graph network, so v2 finishes from v1's supervoxels and probabilities in seconds.)

(--merge: the table and summary of earlier runs' --json files together, e.g. one process per twin on a shared
machine, where each process gets its own share of the cores.)

The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from twin_cloud import twin_cloud  # noqa: E402

from bridgeinspect.mapper.recognition import RecognitionParams, classify, finish  # noqa: E402
from bridgeinspect.mapper.scmodel import BUILTIN, SCModel  # noqa: E402
from bridgeinspect.mapper.segmentation_eval import CLASS_NAMES, EVAL_CLASSES, evaluate, truth_from_twin  # noqa: E402
from bridgeinspect.mapper.supervoxels import SupervoxelParams  # noqa: E402

CACHE: Path | None = None  # --cache: where each twin's classes (up to the refiner) are kept between runs


def one(seed: int, spacing_m: float, voxel_m: float, models: dict[str, SCModel | None]) -> dict[str, dict]:
    from bridgeinspect.quality_sim.twin.bridges import random_params

    p = random_params(np.random.default_rng(seed), family="val")
    pts, nrm, col, eid, bridge = twin_cloud(p, seed, spacing_m=spacing_m)
    return {name: score(seed, p, pts, nrm, col, eid, bridge, voxel_m, m) for name, m in models.items()}


def score(seed: int, p: object, pts: np.ndarray, nrm: np.ndarray, col: np.ndarray, eid: np.ndarray, bridge: object,
          voxel_m: float, model: SCModel | None) -> dict:
    sp = SupervoxelParams(voxel_size_m=voxel_m) if model is None else model.graph.supervoxels
    params = RecognitionParams(supervoxels=sp, model=model)
    key = CACHE / f"twin-{seed}-{'rg' if model is None else 'sc'}.pkl" if CACHE is not None else None
    if key is not None and key.exists():
        cls = pickle.loads(key.read_bytes())
    else:
        cls = classify(pts, nrm, col, params=params)
        if key is not None:
            key.parent.mkdir(parents=True, exist_ok=True)
            key.write_bytes(pickle.dumps(cls))
    rec = finish(cls, pts, params=params)
    secs = rec.seconds["total"]  # a cached twin's classify time is the run's that made it
    truth = truth_from_twin(eid, {e.id: e.type for e in bridge.elements})
    ev = evaluate(rec.point_class, rec.instances, truth, pts, min_points=params.min_instance_points)
    extra = {}
    if model is not None and model.refiner is not None and rec.supervoxel_point_class is not None:
        # the same run's supervoxel classes before the refiner: the graph network alone, per-class IoU only
        sv = evaluate(rec.supervoxel_point_class, [], truth, pts)
        extra["before_refiner"] = {"iou": {CLASS_NAMES[c]: round(sv.iou.get(c, float("nan")), 3) for c in EVAL_CLASSES
                                           if sv.points.get(c, 0)}, "miou": round(sv.miou, 3)}
    return {**extra, "seed": seed, "structure": p.structure, "spans_m": [round(s, 1) for s in p.span_lengths],
            "girders": p.girder_count, "pier_shape": p.pier_shape if len(p.span_lengths) > 1 else None,
            "points": len(pts), "supervoxels": len(rec.supervoxels),
            "iou": {CLASS_NAMES[c]: round(ev.iou.get(c, float("nan")), 3) for c in EVAL_CLASSES if ev.points.get(c, 0)},
            "miou": round(ev.miou, 3), "precision": round(ev.precision, 3), "recall": round(ev.recall, 3),
            "instances": [ev.predicted, ev.ground_truth], "position_rmse_m": round(ev.position_rmse_m, 3),
            "seconds": round(secs, 2), "s_per_million_points": round(secs / len(pts) * 1e6, 2),
            "stage_seconds": {k: round(v, 2) for k, v in rec.seconds.items()}}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--twins", type=int, default=4)
    ap.add_argument("--first-seed", type=int, default=1001)
    ap.add_argument("--spacing", type=float, default=0.05)
    ap.add_argument("--voxel", type=float, default=0.03)
    ap.add_argument("--methods", default="sc,rg")
    ap.add_argument("--model", default=str(BUILTIN))
    ap.add_argument("--json", default="")
    ap.add_argument("--merge", nargs="*", default=[])
    ap.add_argument("--cache", default="", help="keep each twin's voxels, supervoxels and graph-network "
                    "probabilities here and reuse them: valid across models that share the graph network (v1, v2)")
    a = ap.parse_args()
    global CACHE
    CACHE = Path(a.cache) if a.cache else None
    if a.merge:
        parts = [json.loads(Path(f).read_text()) for f in a.merge]
        rows = {m: [r for p in parts for r in p["rows"].get(m, [])] for m in parts[0]["rows"]}
        report(rows, sum(p["twins"] for p in parts), a.spacing, a.json)
        return
    models = {m: (SCModel.load(Path(a.model).read_bytes()) if m == "sc" else None) for m in a.methods.split(",")}
    rows: dict[str, list[dict]] = {m: [] for m in models}
    for s in range(a.first_seed, a.first_seed + a.twins):
        for m, r in one(s, a.spacing, a.voxel, models).items():
            rows[m].append(r)
            print(json.dumps({"method": m, **r}), file=sys.stderr)
    report(rows, a.twins, a.spacing, a.json)


def report(rows: dict[str, list[dict]], twins: int, spacing_m: float, json_path: str) -> None:
    out = {"twins": twins, "family": "val (held back)", "spacing_m": spacing_m,
           "methods": {m: summary(m, r) for m, r in rows.items()},
           "load_average": [round(x, 2) for x in os.getloadavg()], "cpus": os.cpu_count()}
    if {"sc", "rg"} <= set(rows):
        out["miou_sc_over_rg"] = round(out["methods"]["sc"]["miou"] / max(out["methods"]["rg"]["miou"], 1e-9), 3)
    if json_path:
        Path(json_path).write_text(json.dumps({**out, "rows": rows}, indent=1))
    print(json.dumps(out))


def summary(method: str, rows: list[dict]) -> dict:
    names = [CLASS_NAMES[c] for c in EVAL_CLASSES]
    mean_iou = {n: round(float(np.mean([r["iou"][n] for r in rows if n in r["iou"]])), 3)
                for n in names if any(n in r["iou"] for r in rows)}
    print(f"== {method}", file=sys.stderr)
    print(f"{'twin':>6} {'type':>18} " + " ".join(f"{n:>11}" for n in names) + "   mIoU     P     R  s/Mpt",
          file=sys.stderr)
    for r in rows:
        print(f"{r['seed']:>6} {r['structure']:>18} " + " ".join(f"{r['iou'].get(n, float('nan')):>11.3f}" for n in names)
              + f"  {r['miou']:.3f} {r['precision']:.3f} {r['recall']:.3f} {r['s_per_million_points'] or float('nan'):6.1f}", file=sys.stderr)
    return {"method": "sc_transformer" if method == "sc" else "region_growing", "twins": len(rows),
            "mean_iou": mean_iou, "miou": round(float(np.mean([r["miou"] for r in rows])), 3),
            "precision": round(float(np.mean([r["precision"] for r in rows])), 3),
            "recall": round(float(np.mean([r["recall"] for r in rows])), 3),
            # a row whose time is not valid (its process was paused) carries None and is left out of the mean
            "s_per_million_points": round(float(np.mean([r["s_per_million_points"] for r in rows
                                                         if r["s_per_million_points"] is not None] or [np.nan])), 2)}


if __name__ == "__main__":
    main()
