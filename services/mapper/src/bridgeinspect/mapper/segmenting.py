"""SegmentComponents' operation: read the cloud (and ground truth) and the model when the method needs one,
recognise components (seed 001's SC-Transformer or its region-growing baseline), write the labelled cloud, the
supervoxels and the instances, answer per contract."""

from __future__ import annotations

import time

import numpy as np
from scipy.spatial.transform import Rotation

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.operations import OperationContext
from bridgeinspect.core.proto_enums import enum_value
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from . import segrequests
from .components import Instance
from .inputs import _progress, _read, _scratch
from .recognition import Recognition, recognise
from .segmentation_eval import EVAL_CLASSES, Evaluation, evaluate

PALETTE = {1: (190, 190, 190), 2: (220, 60, 40), 3: (250, 190, 30), 5: (60, 110, 230), 7: (160, 40, 200),
           8: (120, 80, 40), 12: (40, 190, 190), 13: (90, 140, 60)}  # ComponentType -> RGB for viewers
OTHER = (255, 255, 255)


def _type_name(t: int) -> str:
    return domain_pb2.ComponentType.Name(t).removeprefix("COMPONENT_TYPE_").lower()


def labelled_ply(points: np.ndarray, normals: np.ndarray, cls: np.ndarray, inst: np.ndarray, sv: np.ndarray) -> bytes:
    """Binary PLY: x y z, nx ny nz (float32), red green blue by class, component_type, instance_id (-1: none),
    element_id (= instance_id: MapDetections reads it, so this cloud as its element_mesh names each defect's
    component instance), supervoxel_id."""
    n = points.shape[0]
    props = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"), ("red", "u1"),
             ("green", "u1"), ("blue", "u1"), ("component_type", "<i4"), ("instance_id", "<i4"), ("element_id", "<i4"),
             ("supervoxel_id", "<i4")]
    a = np.empty(n, np.dtype(props))
    a["x"], a["y"], a["z"] = points.T
    a["nx"], a["ny"], a["nz"] = normals.T
    lut = np.array([PALETTE.get(k, OTHER) for k in range(max(int(cls.max(initial=0)), 13) + 1)], np.uint8)
    a["red"], a["green"], a["blue"] = lut[cls].T
    a["component_type"], a["instance_id"], a["element_id"], a["supervoxel_id"] = cls, inst, inst, sv
    kinds = {"<f4": "float", "u1": "uchar", "<i4": "int"}
    head = (f"ply\nformat binary_little_endian 1.0\ncomment bridgeinspect mapper SegmentComponents\n"
            f"element vertex {n}\n" + "".join(f"property {kinds[t]} {k}\n" for k, t in props) + "end_header\n")
    return head.encode() + a.tobytes()


def supervoxel_ply(points: np.ndarray, sv: np.ndarray) -> bytes:
    """Binary PLY of the points coloured per supervoxel (a fixed hash colour) with supervoxel_id."""
    n = points.shape[0]
    dt = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1"),
                   ("supervoxel_id", "<i4")])
    a = np.empty(n, dt)
    a["x"], a["y"], a["z"] = points.T
    h = (sv.astype(np.uint64) * np.uint64(2654435761)) & np.uint64(0xFFFFFF)
    a["red"], a["green"], a["blue"] = ((h >> 16) & 255).astype(np.uint8), ((h >> 8) & 255).astype(np.uint8), (h & 255).astype(np.uint8)
    a["supervoxel_id"] = sv
    head = (f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty int supervoxel_id\n"
            "end_header\n")
    return head.encode() + a.tobytes()


def box_message(ins: Instance) -> common_pb2.BoundingBox3D:
    x, y, z, w = Rotation.from_matrix(ins.box.rotation).as_quat()
    c, h = ins.box.centre, ins.box.half
    return common_pb2.BoundingBox3D(centre=common_pb2.Vector3(x=c[0], y=c[1], z=c[2]),
                                    half_extents_m=common_pb2.Vector3(x=h[0], y=h[1], z=h[2]),
                                    rotation=common_pb2.Quaternion(w=w, x=x, y=y, z=z))


def evaluation_message(ev: Evaluation) -> pb.SegmentationEvaluation:
    msg = pb.SegmentationEvaluation(miou=ev.miou, instance_accuracy=ev.instance_accuracy,
                                    position_rmse_m=ev.position_rmse_m, mean_rotation_error_deg=ev.rotation_error_deg,
                                    instance_precision=ev.precision, instance_recall=ev.recall,
                                    predicted_instances=ev.predicted, ground_truth_instances=ev.ground_truth)
    for t, q in sorted(ev.iou.items()):
        if t:
            msg.class_iou.append(pb.ComponentIoU(type=enum_value(domain_pb2.ComponentType, t), iou=q,
                                                 ground_truth_points=ev.points.get(t, 0)))
    return msg


def _document(rec: Recognition, ids: list[str], ev: Evaluation | None, n_points: int, kept: np.ndarray,
              model: str | None) -> dict:
    f = rec.frame
    return {
        "method": "sc_transformer" if model else "region_growing", "model": model, "frame": "local ENU metres",
        "points": n_points, "supervoxels": len(rec.supervoxels),
        "bridge_frame": {"axis": f.axis.round(5).tolist(), "origin": f.origin.round(4).tolist(),
                         "deck_length_m": round(f.deck_length, 3), "half_width_m": round(f.half_width, 3),
                         "ground_z": round(f.ground_z, 3), "girder_bottom_z": round(f.girder_bottom_z, 3),
                         "soffit_z": round(f.soffit_z, 3), "deck_top_z": round(f.deck_top_z, 3)},
        "seconds": {k: round(v, 3) for k, v in rec.seconds.items()},
        "instances": [{"instance_id": i, "type": _type_name(ins.cls), "confidence": ins.confidence,
                       "centre": ins.box.centre.round(4).tolist(), "half_extents_m": ins.box.half.round(4).tolist(),
                       "yaw_rad": round(ins.box.yaw, 5), "point_count": int(ins.points.size),
                       "supervoxel_count": ins.supervoxels,
                       "point_indices": ins.points.tolist(),  # into the labelled cloud
                       "input_point_indices": kept[ins.points].tolist() if kept.size != n_points else None}
                      for i, ins in zip(ids, rec.instances, strict=True)],
        "evaluation": None if ev is None else {
            "classes_in_miou": [_type_name(c) for c in EVAL_CLASSES], "miou": ev.miou,
            "iou": {_type_name(t): q for t, q in ev.iou.items() if t}, "precision": ev.precision, "recall": ev.recall,
            "instance_accuracy": ev.instance_accuracy, "position_rmse_m": ev.position_rmse_m,
            "rotation_error_deg": ev.rotation_error_deg, "predicted": ev.predicted, "ground_truth": ev.ground_truth,
            "matched": {ids[k]: e for k, e in ev.matched.items()}},
    }


def _segment_components(ctx: OperationContext, req: pb.SegmentComponentsRequest) -> pb.SegmentComponentsResponse:
    t0 = time.perf_counter()
    meta: pb.SegmentComponentsMetadata = ctx.metadata
    ctx.progress("loading", 1, "reading the point cloud")
    cloud = segrequests.read_cloud(_read(ctx, req.point_cloud, "point_cloud"), "point_cloud", need_normals=True)
    n_in = cloud.points.shape[0]
    cloud, kept = segrequests.downsample(cloud, req.options.downsample_voxel_m)
    truth = None
    if req.HasField("ground_truth"):
        truth = segrequests.read_truth(_read(ctx, req.ground_truth, "ground_truth"),
                                       _read(ctx, req.ground_truth_labels, "ground_truth_labels"), cloud.points)
    model = None
    if segrequests.method(req) == pb.SEGMENTATION_METHOD_SC_TRANSFORMER:
        ctx.progress("loading", 3, "loading the SC-Transformer")
        weights = _read(ctx, req.model_weights, "model_weights") if req.HasField("model_weights") else None
        model = segrequests.load_model(weights)
        segrequests.check_model_options(req, model)
    params = segrequests.recognition_params(req, model)
    assert cloud.normals is not None  # read_cloud(need_normals=True) refuses a cloud without them
    rec = recognise(cloud.points, cloud.normals, cloud.colors, params=params, progress=_progress(ctx, 5, 85))
    meta.points_done, meta.supervoxels = cloud.points.shape[0], len(rec.supervoxels)
    ids = [f"{_type_name(ins.cls)}-{k + 1:03d}" for k, ins in enumerate(rec.instances)]
    ev = None
    if truth is not None:
        ctx.progress("evaluation", 86, "scoring against the ground truth")
        ev = evaluate(rec.point_class, rec.instances, truth, cloud.points, min_points=params.min_instance_points)
    resp = pb.SegmentComponentsResponse(supervoxel_count=len(rec.supervoxels), method=segrequests.method(req))
    for k, (i, ins) in enumerate(zip(ids, rec.instances, strict=True)):
        m = pb.ComponentInstance(instance_id=i, type=enum_value(domain_pb2.ComponentType, ins.cls),
                                 confidence=ins.confidence, point_count=int(ins.points.size),
                                 supervoxel_count=ins.supervoxels)
        m.box.CopyFrom(box_message(ins))
        if ev is not None and k in ev.matched:
            m.matched_element_id = str(ev.matched[k])
        resp.instances.append(m)
    ctx.progress("artifacts", 90, "writing the labelled cloud, supervoxels and instances")
    resp.labelled_cloud.CopyFrom(ctx.put_bytes(
        labelled_ply(cloud.points, cloud.normals, rec.point_class, rec.point_instance, rec.point_supervoxel), "components_cloud.ply",
        role="components_cloud", media_type="application/vnd.ply"))
    resp.supervoxels.CopyFrom(ctx.put_bytes(supervoxel_ply(cloud.points, rec.point_supervoxel), "supervoxels.ply",
                                            role="supervoxels", media_type="application/vnd.ply"))
    doc = _document(rec, ids, ev, cloud.points.shape[0], kept, None if model is None else model.recipe.get("name"))
    doc["input_points"] = n_in
    resp.instances_json.CopyFrom(ctx.put_json(doc, "components.json", role="components"))
    if ev is not None:
        resp.evaluation.CopyFrom(evaluation_message(ev))
        secs = time.perf_counter() - t0
        edoc = {**doc["evaluation"], "seconds": round(secs, 3), "stage_seconds": doc["seconds"],
                "seconds_per_million_points": round(rec.seconds["total"] / max(cloud.points.shape[0], 1) * 1e6, 3)}
        resp.evaluation_json.CopyFrom(ctx.put_json(edoc, "components_evaluation.json", role="components_evaluation"))
    return resp


segment_components = _scratch(_segment_components)
