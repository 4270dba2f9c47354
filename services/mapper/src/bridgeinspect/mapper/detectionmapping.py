"""MapDetections' operation (seed 002 Algorithm 1): detections (and ground truth) mapped through the surface,
AP before and after, 3D defects measured on the surface, overlays and documents written."""

from __future__ import annotations

import json
import time

import numpy as np

from bridgeinspect.core.operations import OperationContext
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from . import requests, responses
from .defectcomponents import defect_points
from .defects3d import build_defects
from .evaluation import average_precision
from .inputs import _cameras, _components, _detections, _Images, _issues, _progress, _scratch, _surface
from .mapping import SetResult, map_set
from .overlays import overlay_png


def _map_detections(ctx: OperationContext, req: pb.MapDetectionsRequest) -> pb.MapDetectionsResponse:
    t0 = time.perf_counter()
    meta: pb.MapDetectionsMetadata = ctx.metadata
    ctx.progress("loading", 1, "reading cameras, detections and the surface")
    cams = _cameras(ctx, req.cameras, "cameras")
    given = [(n, getattr(req, n)) for n in ("detections", "ground_truth") if req.HasField(n)]
    inputs = {n: _detections(ctx, d, n, cams, ground_truth=n == "ground_truth") for n, d in given}
    surface = _surface(ctx, req.surface, "surface")
    elements = _surface(ctx, req.element_mesh, "element_mesh") if req.HasField("element_mesh") else None
    components = _components(ctx, req)
    views = cams.views
    meta.images_total = len(views)
    opts = requests.mapping_options(req)
    pairs = views.neighbour_pairs(max_distance_m=opts.max_camera_distance_m, max_angle_deg=opts.max_camera_angle_deg)
    pairs_of = views.neighbours_of(pairs)
    results = {}
    spans = {"detections": (5, 45), "ground_truth": (45, 70)} if len(inputs) == 2 else {n: (5, 70) for n in inputs}
    for name, d in inputs.items():
        lo, hi = spans[name]
        ctx.progress("raycast", lo, f"{name}: {len(d.detections)} boxes")
        results[name] = map_set(views, d.detections, surface, opts, ground_truth=name == "ground_truth",
                                pairs_of=pairs_of, progress=_progress(ctx, lo, hi))
        meta.images_projected = len(views)
        meta.clusters_resolved += len(results[name].final)
    refs = dict(cams.images)
    for d in inputs.values():
        for k, r in d.images.items():
            refs.setdefault(k, r)
    resp = pb.MapDetectionsResponse()
    rd, rg = results.get("detections"), results.get("ground_truth")
    if rd is not None:
        resp.detections.extend(responses.image_detections(views, rd.final, refs))
        resp.prediction_counts.extend(responses.mapping_counts(rd.counts))
    if rg is not None:
        resp.ground_truth.extend(responses.image_detections(views, rg.final, refs))
        resp.ground_truth_counts.extend(responses.mapping_counts(rg.counts))
    rows = []
    if rd is not None and rg is not None:
        ctx.progress("evaluation", 72, "AP before and after mapping")
        iou_t, score_t = requests.evaluation_thresholds(req)
        raw_det, raw_gt = rd.work, inputs["ground_truth"].detections
        raw_gt = raw_gt.subset(np.isin(raw_gt.cls, opts.classes))
        for c in opts.classes:
            kw = {"iou_threshold": iou_t, "score_threshold": score_t}
            rows.append((average_precision(raw_det, raw_gt, c, **kw), average_precision(rd.final, rg.final, c, **kw),
                         average_precision(rd.final, raw_gt, c, **kw)))
        resp.evaluation.extend(responses.evaluation_message(*r) for r in rows)
    images = _Images(ctx, views, refs)
    defects = []
    if rd is not None and not req.options.skip_defects_3d and len(rd.final):
        ctx.progress("defects", 75, "measuring defects on the surface")
        footprints = _footprints(rd)
        defects = build_defects(views, rd.final, rd.groups, footprints, surface, images, element_surface=elements,
                                progress=lambda k, n: ctx.progress("defects", 75 + 15 * k / n, f"defect {k} of {n}"))
        if components is not None:
            for found in defects:
                found.component = components.instance_at(defect_points(found.outline, found.centroid))
        ids = responses.class_ids([d.cls for d in defects])
        resp.defects.extend(responses.defect_message(d, i, rd.final, views, cams.frame, {}, components)
                            for d, i in zip(defects, ids, strict=True))
    if req.options.write_overlays and rd is not None:
        ctx.progress("overlays", 90, "drawing overlays")
        for v in np.unique(np.r_[rd.work.view, rd.final.view]).tolist():
            img = images(int(v))
            if img is None:
                continue
            png = overlay_png(img, rd, int(v))
            resp.overlays.append(ctx.put_bytes(png, f"overlays/{views.image_ids[int(v)]}.png",
                                               role="mapping_overlay", media_type="image/png"))
    resp.image_errors.extend([*_issues(cams, *inputs.values()), *images.issues.values()])
    ctx.progress("artifacts", 94, "writing JSON, GeoJSON and PLY")
    doc = {"detections": [responses.message_dict(m) for m in resp.detections],
           "ground_truth": [responses.message_dict(m) for m in resp.ground_truth],
           "prediction_counts": [responses.message_dict(m) for m in resp.prediction_counts],
           "ground_truth_counts": [responses.message_dict(m) for m in resp.ground_truth_counts]}
    resp.detections_json.CopyFrom(ctx.put_json(doc, "mapped_detections.json", role="mapped_detections"))
    if rd is not None and not req.options.skip_defects_3d:
        ddoc = {"frame": "local ENU metres", "defects": [
            {**responses.message_dict(m), "measured_from": d.measured_from, "views_measured": d.views_measured,
             "notes": d.notes} for m, d in zip(resp.defects, defects, strict=True)]}
        resp.defects_json.CopyFrom(ctx.put_json(ddoc, "defects_3d.json", role="defects_3d"))
        resp.defects_ply.CopyFrom(ctx.put_bytes(responses.defects_ply(defects), "defects_3d.ply", role="defects_ply",
                                                media_type="application/vnd.ply"))
        if cams.frame is not None:
            geo = json.dumps(responses.defects_geojson(list(resp.defects), cams.frame)).encode()
            resp.defects_geojson.CopyFrom(ctx.put_bytes(geo, "defects_3d.geojson", role="defects_geojson",
                                                        media_type="application/geo+json"))
    if rows:
        iou_t, score_t = requests.evaluation_thresholds(req)
        edoc = responses.evaluation_document(rows, iou_t, score_t)
        edoc["seconds"] = round(time.perf_counter() - t0, 3)
        resp.evaluation_json.CopyFrom(ctx.put_json(edoc, "mapping_evaluation.json", role="mapping_evaluation"))
    return resp


def _footprints(rd: SetResult) -> list[np.ndarray]:
    """Per final box, the surface points of its ray-cast footprint (an added box: its sources')."""
    out = []
    for f in range(len(rd.final)):
        rows = [int(rd.origin[f])] if rd.origin[f] >= 0 else rd.added_sources[f].tolist()
        pts = [rd.patches.points[r][rd.patches.valid[r]] for r in rows]
        out.append(np.concatenate(pts) if pts else np.zeros((0, 3)))
    return out


map_detections = _scratch(_map_detections)
