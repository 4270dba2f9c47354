"""Library results to LocateObjects and MapDetections messages and artifact documents (metres stay metres;
the contract's millimetres where it says so), and per-image problems as google.rpc.Status."""

from __future__ import annotations

import grpc
import numpy as np
from google.protobuf import json_format

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.proto_enums import enum_value
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from . import exports
from .boxes import Detections
from .cameras import Views, quaternion_from_rotation
from .connections import Connection
from .defectcomponents import Components
from .defects3d import Defect3D
from .evaluation import ClassAP
from .locate import Located

CLASS_NAMES = {v: k.removeprefix("OBJECT_CLASS_").lower() for k, v in common_pb2.ObjectClass.items()}


def vec3(v: np.ndarray) -> common_pb2.Vector3:
    x, y, z = (float(a) for a in np.asarray(v, float)[:3])
    return common_pb2.Vector3(x=x, y=y, z=z)


def geo(frame: LocalFrame | None, p: np.ndarray) -> common_pb2.GeoPoint | None:
    if frame is None:
        return None
    lat, lon, h = frame.enu_to_geodetic(np.asarray(p, float)[None])[0]
    return common_pb2.GeoPoint(latitude_deg=float(lat), longitude_deg=float(lon), altitude_m=float(h))


def box3d(centre: np.ndarray, axes: np.ndarray, half: np.ndarray) -> common_pb2.BoundingBox3D:
    w, x, y, z = quaternion_from_rotation(axes)
    return common_pb2.BoundingBox3D(centre=vec3(centre), half_extents_m=vec3(half),
                                    rotation=common_pb2.Quaternion(w=w, x=x, y=y, z=z))


def image_issue(image_id: str, code: grpc.StatusCode, reason: str, message: str, *, service: str) -> pb.ImageIssue:
    err = ServiceError(code, reason, message, service, {"image_id": image_id})
    return pb.ImageIssue(image_id=image_id, error=err.to_status())


def class_counts(classes: list[int]) -> list[domain_pb2.ObjectClassCount]:
    vals, counts = np.unique(np.asarray(classes, np.int64), return_counts=True)
    return [domain_pb2.ObjectClassCount(object_class=enum_value(common_pb2.ObjectClass, int(c)), instances=int(n)) for c, n in zip(vals, counts, strict=True)]


# -- LocateObjects ----------------------------------------------------------------------------------------------
def class_ids(classes: list[int]) -> list[str]:
    """Ids numbered per class in the order given: "bolt-0001", "crack-0003", ..."""
    seen: dict[int, int] = {}
    out = []
    for c in classes:
        seen[c] = seen.get(c, 0) + 1
        out.append(f"{CLASS_NAMES.get(c, 'object').replace('_', '-')}-{seen[c]:04d}")
    return out


def located_message(o: Located, object_id: str, det: Detections, frame: LocalFrame | None,
                    element_ids: dict[int, str]) -> domain_pb2.LocatedObject:
    sigma = o.sigma
    msg = domain_pb2.LocatedObject(
        object_id=object_id, object_class=enum_value(common_pb2.ObjectClass, o.cls), centre_enu=vec3(o.centre),
        centre_sigma_m=vec3(np.where(np.isfinite(sigma), sigma, 0.0)), rms_reprojection_error_px=o.rms_px,
        view_count=len(o.views), detection_ids=[det.ids[i] for i in o.detections], confidence=o.confidence,
        element_id=element_ids.get(o.element, str(o.element) if o.element >= 0 else ""),
        max_triangulation_angle_deg=o.max_angle_deg,
    )
    g = geo(frame, o.centre)
    if g is not None:
        msg.centre_wgs84.CopyFrom(g)
    if o.box_axes is not None and o.box_half is not None:
        msg.box.CopyFrom(box3d(o.centre, o.box_axes, o.box_half))
    return msg


def connection_message(c: Connection, connection_id: str, ids: list[str], element_ids: dict[int, str]
                       ) -> domain_pb2.ConnectionRegion:
    msg = domain_pb2.ConnectionRegion(
        connection_id=connection_id, region=box3d(c.centre, c.axes, c.half_extents), plate_normal=vec3(c.normal),
        bolt_object_ids=[ids[m] for m in c.members],
        element_id=element_ids.get(c.element, str(c.element) if c.element >= 0 else ""),
    )
    g = c.grid
    if g is not None:
        msg.grid.CopyFrom(domain_pb2.BoltGrid(
            rows=g.rows, columns=g.columns, pitch_mm=g.pitch_m * 1e3, gauge_mm=g.gauge_m * 1e3,
            origin_enu=vec3(g.origin), column_axis=vec3(g.column_axis), row_axis=vec3(g.row_axis),
            rms_residual_mm=g.rms_m * 1e3))
    return msg


def grid_extras(c: Connection, connection_id: str) -> dict:
    """What the BoltGrid message cannot hold: the (unevenly spaced) line positions and the empty sites."""
    g = c.grid
    if g is None:
        return {"connection_id": connection_id, "bolts": len(c.members)}
    return {"connection_id": connection_id, "bolts": len(c.members), "column_lines_m": g.column_lines.round(4).tolist(),
            "row_lines_m": g.row_lines.round(4).tolist(), "lines_filled": g.filled_lines,
            "empty_sites": [{"row": r, "column": k, "centre_enu": g.site_position(r, k).round(4).tolist()}
                            for r, k in g.empty_sites()]}


def locate_geojson(resp: pb.LocateObjectsResponse, frame: LocalFrame) -> dict:
    feats = []
    for o in resp.objects:
        c = o.centre_enu
        feats.append(exports.feature("Point", np.array([c.x, c.y, c.z]), frame.enu_to_lon_lat_h, {
            "object_id": o.object_id, "class": CLASS_NAMES.get(o.object_class, ""), "view_count": o.view_count,
            "rms_reprojection_error_px": round(o.rms_reprojection_error_px, 3), "connection_id": o.connection_id,
            "element_id": o.element_id}))
    for c in resp.connections:
        r = c.region
        axes = _axes_of(r.rotation)
        half = np.array([r.half_extents_m.x, r.half_extents_m.y, 0.0])
        centre = np.array([r.centre.x, r.centre.y, r.centre.z])
        ring = np.array([centre + axes @ (half * s) for s in ([-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0])])
        feats.append(exports.feature("Polygon", ring, frame.enu_to_lon_lat_h, {
            "connection_id": c.connection_id, "bolts": len(c.bolt_object_ids),
            "rows": c.grid.rows, "columns": c.grid.columns}))
    return exports.collection(feats)


def _axes_of(q: common_pb2.Quaternion) -> np.ndarray:
    from .cameras import rotation_from_quaternion

    return rotation_from_quaternion(q.w, q.x, q.y, q.z)


def locate_ply(objects: list[Located]) -> bytes:
    return exports.boxes_ply((o.centre, o.box_axes, o.box_half, o.cls) for o in objects)


def message_dict(msg: object) -> dict:
    return json_format.MessageToDict(msg, preserving_proto_field_name=True)


# -- MapDetections ----------------------------------------------------------------------------------------------
def image_detections(views: Views, det: Detections, refs: dict[str, common_pb2.ArtifactRef]
                     ) -> list[domain_pb2.ImageDetections]:
    """Detections per image (views order, descending score), with each image's size and artifact."""
    out = []
    for v in np.unique(det.view):
        rows = np.flatnonzero(det.view == v)
        rows = rows[np.argsort(-det.score[rows], kind="stable")]
        image_id = views.image_ids[int(v)]
        w, h = views.sizes[int(v)]
        msg = domain_pb2.ImageDetections(image_id=image_id, width_px=int(w), height_px=int(h))
        if image_id in refs:
            msg.image.CopyFrom(refs[image_id])
        for r in rows:
            b = det.box[r]
            d = msg.detections.add(detection_id=det.ids[r], object_class=int(det.cls[r]), score=float(det.score[r]),
                                   source=int(det.source[r]),
                                   box=common_pb2.BoundingBox2D(x_min_px=b[0], y_min_px=b[1], x_max_px=b[2],
                                                                y_max_px=b[3]))
            poly = det.polylines[r]
            if poly is not None:
                d.polyline_px.extend(poly.ravel().tolist())
        out.append(msg)
    return out


def mapping_counts(counts: dict[int, tuple[int, int, int]]) -> list[pb.MappingCounts]:
    return [pb.MappingCounts(object_class=enum_value(common_pb2.ObjectClass, c), kept=k, added=a, removed=r)
            for c, (k, a, r) in sorted(counts.items())]


def evaluation_message(before: ClassAP, after: ClassAP, after_raw: ClassAP) -> pb.MappingEvaluation:
    return pb.MappingEvaluation(object_class=enum_value(common_pb2.ObjectClass, before.cls),
                                instances=after.instances, ap_before=before.ap, ap_after=after.ap,
                                ap_after_raw_ground_truth=after_raw.ap, raw_instances=before.instances)


def evaluation_document(rows: list[tuple[ClassAP, ClassAP, ClassAP]], iou_threshold: float,
                        score_threshold: float) -> dict:
    def ap(x: ClassAP) -> dict:
        return {"ap": round(x.ap, 4), "instances": x.instances, "detections": x.detections,
                "true_positives": x.true_positives, "recall": round(x.recall, 4), "precision": round(x.precision, 4)}

    return {"iou_threshold": iou_threshold, "score_threshold": score_threshold,
            "interpolation": "COCO 101-point", "classes": [
                {"class": CLASS_NAMES.get(b.cls, ""), "before": ap(b), "after_vs_mapped_ground_truth": ap(a),
                 "after_vs_raw_ground_truth": ap(r)} for b, a, r in rows]}


def defect_message(d: Defect3D, defect_id: str, final: Detections, views: Views, frame: LocalFrame | None,
                   element_ids: dict[int, str], components: Components | None = None) -> domain_pb2.Defect3D:
    msg = domain_pb2.Defect3D(
        defect_id=defect_id, object_class=enum_value(common_pb2.ObjectClass, d.cls), outline=common_pb2.Polyline3D(
            vertices=[vec3(p) for p in d.outline], closed=d.closed), centroid_enu=vec3(np.nan_to_num(d.centroid)),
        area_m2=d.area_m2, length_m=d.length_m, max_width_mm=d.max_width_mm, mean_width_mm=d.mean_width_mm,
        depth_mm=d.depth_mm, element_id=element_ids.get(d.element, str(d.element) if d.element >= 0 else ""),
        confidence=d.confidence, image_ids=[views.image_ids[int(v)] for v in d.views],
        detection_ids=[final.ids[m] for m in d.members], surface_normal=vec3(d.normal),
    )
    if components is not None and d.component >= 0:
        msg.component_id = components.ids[d.component]
        msg.component_type = enum_value(domain_pb2.ComponentType, components.types[d.component])
    if np.isfinite(d.centroid).all():
        g = geo(frame, d.centroid)
        if g is not None:
            msg.centroid_wgs84.CopyFrom(g)
    return msg


def defects_geojson(defects: list[domain_pb2.Defect3D], frame: LocalFrame) -> dict:
    feats = []
    for d in defects:
        pts = np.array([[v.x, v.y, v.z] for v in d.outline.vertices]).reshape(-1, 3)
        props = {"defect_id": d.defect_id, "class": CLASS_NAMES.get(d.object_class, ""), "area_m2": d.area_m2,
                 "length_m": d.length_m, "max_width_mm": d.max_width_mm, "mean_width_mm": d.mean_width_mm,
                 "depth_mm": d.depth_mm, "element_id": d.element_id, "component_id": d.component_id,
                 "confidence": round(d.confidence, 3)}
        if d.outline.closed and len(pts) >= 3:
            feats.append(exports.feature("Polygon", pts, frame.enu_to_lon_lat_h, props))
        elif len(pts) >= 2:
            feats.append(exports.feature("LineString", pts, frame.enu_to_lon_lat_h, props))
        else:
            c = d.centroid_enu
            feats.append(exports.feature("Point", np.array([c.x, c.y, c.z]), frame.enu_to_lon_lat_h, props))
    return exports.collection(feats)


def defects_ply(defects: list[Defect3D]) -> bytes:
    return exports.line_set_ply(((d.outline, d.closed, d.cls) for d in defects if len(d.outline) >= 2),
                                ((d.centroid, d.cls) for d in defects if np.isfinite(d.centroid).all()))
