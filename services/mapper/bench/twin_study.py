"""Issue #17's acceptance figures on the digital twin, through the service's operation handlers (in-process, a
local store), with the twin's labels and a simulated detector (25 % of true boxes dropped, 5 % edge jitter,
12 % false boxes, noisy scores; seeded):

1. LocateObjects on the pipeline's capture (SimulateCapture of the default twin, seed 7, 159 images) with the
   twin's true cameras and mesh: bolt errors against the centre of each bolt's visible end, share of ends
   labelled in >= 3 images that were located, grid shapes of the spliced connections.
2. The same with sfm's reconstructed cameras and meshes (the pipeline's path: one call per sfm model), errors
   as given (GPS-georegistered frame) and after a similarity of the model's cameras onto the true ones.
3. MapDetections on the defect-rich twin (318 images, 3 detector draws), seed 002's rules and ours: AP50
   before and after per class (Table 5), the share of dropped boxes recovered.
4. 3D defect measures against the twin's defects (one draw): crack length, areas, element.

    python services/mapper/bench/twin_study.py [--skip-sfm] [--size 640x480]

Captures and sfm's reconstruction are cached (BRIDGEINSPECT_MAPPER_CACHE); sfm's takes about an hour once on
a loaded 2-core machine. The last printed line is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import defect_capture as dcap  # noqa: E402
import twin_capture as tc  # noqa: E402
import twin_truth as tt  # noqa: E402
from simulated_detector import DetectorErrors, simulate  # noqa: E402

from bridgeinspect.common.v1 import common_pb2  # noqa: E402
from bridgeinspect.mapper import requests as rq  # noqa: E402
from bridgeinspect.mapper.boxes import SOURCE_ADDED, Detections, iou  # noqa: E402
from bridgeinspect.mapper.cameras import Views  # noqa: E402
from bridgeinspect.mapper.connections import build_connections  # noqa: E402
from bridgeinspect.mapper.evaluation import average_precision  # noqa: E402
from bridgeinspect.mapper.locate import locate_objects  # noqa: E402
from bridgeinspect.mapper.mapping import MappingOptions, map_set  # noqa: E402
from bridgeinspect.mapper.surface import Surface, load_surface  # noqa: E402
from bridgeinspect.mapper.v1 import mapper_pb2 as pb  # noqa: E402

BOLT = common_pb2.OBJECT_CLASS_BOLT
ERRORS = DetectorErrors()
NAMES = {v: k.removeprefix("OBJECT_CLASS_").lower() for k, v in common_pb2.ObjectClass.items()}


def _log(*a: object) -> None:
    print(*a, file=sys.stderr, flush=True)


def _locate(views: Views, det: Detections, surface: Surface) -> tuple:
    opts = rq.locate_options(pb.LocateObjectsRequest())
    t0 = time.perf_counter()
    res = locate_objects(views, det, opts, surface=surface)
    seconds = time.perf_counter() - t0
    bolts = [o for o in res.objects if o.cls == BOLT]
    conns = build_connections(np.array([o.centre for o in bolts]).reshape(-1, 3),
                              np.array([o.facing for o in bolts]).reshape(-1, 3), link_m=0.2, margin_m=0.08)
    return res, bolts, conns, seconds


def locate_true_cameras(width: int, height: int) -> dict:
    cap = tc.capture(width, height)
    views = rq.views_from_inline(pb.CameraSet(images=[si.view for si in cap.images],
                                              cameras=[cap.response.camera])).views
    gt = tt.gt_detections(cap.images, views, {BOLT})
    surface = load_surface(cap.mesh_ply())
    out = {}
    for name, surf in (("with_twin_mesh", surface), ("no_surface", None)):
        for source in ("labels", "simulated_detector"):
            det = gt
            if source != "labels":
                det, _, truth = simulate(gt, views.sizes, ERRORS, seed=3)
                det.truth = np.array([gt.truth[t] if t >= 0 else "false" for t in truth])  # type: ignore[attr-defined]
            res, bolts, conns, seconds = _locate(views, det, surf)
            row = tt.bolt_scores(cap.bridge, bolts, det, views)
            shapes = tt.connection_scores(cap.bridge, bolts, conns, det)
            row.update(seconds=round(seconds, 1), rms_reprojection_px=round(res.rms_px, 3),
                       connections_formed=len(conns), spliced_connections_evaluated=shapes["evaluated"],
                       grid_shape_right=shapes["shape_right"], grid_rows=shapes["rows"])
            out[f"{name}/{source}"] = row
            _log(f"locate {width}x{height} {name}/{source}:", json.dumps({k: v for k, v in row.items()
                                                                            if k != "grid_rows"}))
    return out


def _umeyama(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """Similarity (s, R, t) with dst ~ s R src + t, least squares."""
    ms, md = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - ms, dst - md
    u, d, vt = np.linalg.svd(b.T @ a / len(src))
    s_ = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s_[2, 2] = -1
    r = u @ s_ @ vt
    scale = float(np.trace(np.diag(d) @ s_) / a.var(axis=0).sum())
    return scale, r, md - scale * r @ ms


def locate_sfm_cameras(width: int, height: int) -> dict:
    cap = tc.capture(width, height)
    rec = tc.reconstruction(width, height)
    truth_views = rq.views_from_inline(pb.CameraSet(images=[si.view for si in cap.images],
                                                    cameras=[cap.response.camera])).views
    models = []
    seen_total = found_total = 0
    for m in rec.response.models:  # type: ignore[attr-defined]
        doc = json.loads(rec.store.get_bytes(m.cameras_json.key))  # type: ignore[attr-defined]
        views = rq.views_from_document(doc).views
        gt = tt.gt_detections(cap.images, views, {BOLT})
        surface = load_surface(rec.store.get_bytes(m.mesh_ply.key)) if m.HasField("mesh_ply") else None  # type: ignore[attr-defined]
        res, bolts, conns, seconds = _locate(views, gt, surface)
        raw = tt.bolt_scores(cap.bridge, bolts, gt, views)
        k = [truth_views.index(i) for i in views.image_ids]
        est, true = views.centres, truth_views.centres[k]
        # One flight line's centres are collinear: the points 3 m along each optical axis fix the roll about it.
        s, r, t = _umeyama(np.vstack([est, est + 3.0 * views.axes]), np.vstack([true, true + 3.0 * truth_views.axes[k]]))
        cam_err = np.linalg.norm((s * est @ r.T + t) - true, axis=1)
        for o in bolts:
            o.centre = s * r @ o.centre + t
        aligned = tt.bolt_scores(cap.bridge, bolts, gt, views)
        shapes = tt.connection_scores(cap.bridge, bolts, build_connections(
            np.array([o.centre for o in bolts]).reshape(-1, 3), np.array([o.facing for o in bolts]).reshape(-1, 3),
            link_m=0.2, margin_m=0.08), gt)
        row = {"images": len(views), "located": len(bolts), "seconds": round(seconds, 1),
               "ends_seen_3_views": raw["ends_seen_3_views"], "located_of_seen": raw["located_of_seen"],
               "median_error_mm_as_georegistered": raw["median_error_mm"],
               "median_error_mm_after_camera_similarity": aligned["median_error_mm"],
               "p95_error_mm_after_camera_similarity": aligned["p95_error_mm"],
               "camera_rmse_after_similarity_m": round(float(np.sqrt((cam_err ** 2).mean())), 4),
               "spliced_connections_evaluated": shapes["evaluated"], "grid_shape_right": shapes["shape_right"]}
        models.append(row)
        seen_total += raw["ends_seen_3_views"]
        found_total += raw["located_of_seen"]
        _log("locate sfm model:", json.dumps(row))
    return {"models": models, "share_located": found_total / max(seen_total, 1)}


def _recovered(gt: Detections, dropped: np.ndarray, final: Detections) -> int:
    added = final.subset(final.source == SOURCE_ADDED)
    n = 0
    for g in np.flatnonzero(dropped):
        sel = (added.view == gt.view[g]) & (added.cls == gt.cls[g])
        if sel.any() and iou(gt.box[g][None], added.box[sel]).max() >= 0.5:
            n += 1
    return n


def map_detections_table(seeds: tuple[int, ...] = (5, 6, 7)) -> dict:
    cap = dcap.defect_capture(640, 480)
    views = cap.views
    classes = tuple(rq.DEFECT_CLASSES)
    gt = cap.labels(set(classes))
    surface = load_surface(cap.mesh_ply())
    out: dict = {"images": len(views), "ground_truth_boxes": dict(sorted(Counter(NAMES[c] for c in gt.cls).items())),
                 "detector": ERRORS.__dict__, "draws": list(seeds)}
    for rules in ("ours", "seed002"):
        opts = MappingOptions(classes=classes, paper_rules=rules == "seed002")
        acc: dict[int, list] = {c: [] for c in classes}
        dropped_n = recovered_n = 0
        seconds = 0.0
        for seed in seeds:
            det, dropped, _ = simulate(gt, views.sizes, ERRORS, seed=seed)
            t0 = time.perf_counter()
            rd = map_set(views, det, surface, opts, ground_truth=False)
            rg = map_set(views, gt, surface, opts, ground_truth=True)
            seconds += time.perf_counter() - t0
            dropped_n += int(dropped.sum())
            recovered_n += _recovered(gt, dropped, rd.final)
            for c in classes:
                acc[c].append((average_precision(det, gt, c).ap, average_precision(rd.final, rg.final, c).ap,
                               average_precision(rd.final, gt, c).ap))
        table = {NAMES[c]: {"ap_before": round(float(np.mean([a[0] for a in v])), 4),
                            "ap_after_vs_mapped_gt": round(float(np.mean([a[1] for a in v])), 4),
                            "ap_after_vs_raw_gt": round(float(np.mean([a[2] for a in v])), 4)} for c, v in acc.items()}
        out[rules] = {"table": table, "dropped": dropped_n, "recovered": recovered_n,
                      "recovered_share": round(recovered_n / max(dropped_n, 1), 3),
                      "seconds_per_draw": round(seconds / len(seeds), 1)}
        _log(f"map {rules}:", json.dumps(out[rules]))
    return out


def defect_measures(seed: int = 5) -> dict:
    out = tt.defect_scores(dcap.defect_capture(640, 480), seed=seed, errors=ERRORS)
    _log("defects:", json.dumps(out))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--skip-sfm", action="store_true")
    ap.add_argument("--size", default="640x480")
    ap.add_argument("--parts", default="locate,sfm,map,defects")
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.split("x"))
    parts = set(a.parts.split(","))
    out: dict = {"load_1min_start": os.getloadavg()[0]}
    if "locate" in parts:
        out["locate_true_cameras"] = locate_true_cameras(w, h)
    if "sfm" in parts and not a.skip_sfm:
        out["locate_sfm_cameras"] = locate_sfm_cameras(w, h)
    if "map" in parts:
        out["map_detections"] = map_detections_table()
    if "defects" in parts:
        out["defect_measures"] = defect_measures()
    out["load_1min_end"] = os.getloadavg()[0]
    print(json.dumps(out, default=float))


if __name__ == "__main__":
    main()
