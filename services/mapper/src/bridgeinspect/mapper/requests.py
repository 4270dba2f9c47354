"""LocateObjects and MapDetections requests to library inputs: request rules, every option default in one place,
cameras (sfm's cameras JSON, quality-sim's cameras_ground_truth JSON, or inline ImageViews and Cameras) to
Views, detections (a detections JSON or inline ImageDetections) to Detections.

Rules that need the stored inputs (an image the cameras lack, a box outside its image) are checked in the
operation before any work, and fail it with INVALID_ARGUMENT naming the field; nothing is written then.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from google.protobuf import json_format

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.cameras_document import ColmapLens, Lens, parse_cameras_document
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.validation import Violations
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from .boxes import SOURCE_GROUND_TRUTH, SOURCE_PREDICTED, Detections
from .cameras import Intrinsics, Views, rotation_from_quaternion
from .locate import LocateOptions
from .mapping import MappingOptions

C = common_pb2
BOLT_CLASSES = (C.OBJECT_CLASS_BOLT, C.OBJECT_CLASS_MISSING_BOLT)
DEFECT_CLASSES = (C.OBJECT_CLASS_CRACK, C.OBJECT_CLASS_SPALL, C.OBJECT_CLASS_EXPOSED_REBAR,
                  C.OBJECT_CLASS_EFFLORESCENCE, C.OBJECT_CLASS_CORROSION)
ALL_CLASSES = (*DEFECT_CLASSES, *BOLT_CLASSES)
BOX_TOLERANCE_PX = 1.0  # boxes may overhang their image by this much (labels padded by half a pixel)
LOSSES = {pb.ROBUST_LOSS_UNSPECIFIED: "huber", pb.ROBUST_LOSS_NONE: "none", pb.ROBUST_LOSS_HUBER: "huber",
          pb.ROBUST_LOSS_CAUCHY: "cauchy"}
_MODELS = {C.CAMERA_MODEL_PINHOLE: "PINHOLE", C.CAMERA_MODEL_SIMPLE_RADIAL: "SIMPLE_RADIAL",
           C.CAMERA_MODEL_RADIAL: "RADIAL", C.CAMERA_MODEL_OPENCV: "OPENCV", C.CAMERA_MODEL_FULL_OPENCV: "FULL_OPENCV"}


class InputError(ValueError):
    """A stored input breaks a rule; `field` is its path in the request."""

    def __init__(self, field_path: str, rule: str) -> None:
        super().__init__(f"{field_path}: {rule}")
        self.field = field_path
        self.rule = rule


# -- request rules --------------------------------------------------------------------------------------------
def _check_ref(v: Violations, ref: common_pb2.ArtifactRef, path: str) -> None:
    if not ref.key:
        v.add(f"{path}.key", "is required: the object key of the artifact in the store")


def _check_camera_set(v: Violations, cams: pb.CameraSet, path: str) -> None:
    if cams.HasField("cameras_json"):
        _check_ref(v, cams.cameras_json, f"{path}.cameras_json")
        return
    if not len(cams.images):
        v.add(path, "needs cameras_json or inline images with poses")
        return
    lenses = {c.camera_id for c in cams.cameras}
    seen: set[str] = set()
    for i, im in enumerate(cams.images):
        f = f"{path}.images[{i}]"
        if not im.image_id:
            v.add(f"{f}.image_id", "is required")
        elif im.image_id in seen:
            v.add(f"{f}.image_id", f"{im.image_id!r} is given twice")
        seen.add(im.image_id)
        if not im.HasField("pose"):
            v.add(f"{f}.pose", "is required: a pose (rotation and translation or centre)")
        elif not any((im.pose.rotation.w, im.pose.rotation.x, im.pose.rotation.y, im.pose.rotation.z)):
            v.add(f"{f}.pose.rotation", "must be a unit quaternion (all zero given)")
        if im.camera_id not in lenses:
            v.add(f"{f}.camera_id", f"{im.camera_id!r} names none of {path}.cameras")
    for i, c in enumerate(cams.cameras):
        try:
            intrinsics_of(c)
        except ValueError as exc:
            v.add(f"{path}.cameras[{i}].intrinsics", str(exc))
    if cams.HasField("georeference"):
        _check_georeference(v, cams.georeference, f"{path}.georeference")


def _check_georeference(v: Violations, g: common_pb2.GeoReference, path: str) -> None:
    v.check(-90 <= g.origin.latitude_deg <= 90, f"{path}.origin.latitude_deg", "must be in [-90, 90]")
    v.check(-180 <= g.origin.longitude_deg <= 180, f"{path}.origin.longitude_deg", "must be in [-180, 180]")


def _check_detection_set(v: Violations, d: pb.DetectionSet, path: str, inline_images: set[str] | None) -> None:
    if d.HasField("detections_json"):
        _check_ref(v, d.detections_json, f"{path}.detections_json")
        return
    for i, im in enumerate(d.images):
        f = f"{path}.images[{i}]"
        if not im.image_id:
            v.add(f"{f}.image_id", "is required")
        elif inline_images is not None and im.image_id not in inline_images and len(d.images) and not any(
                x.image_id in inline_images for x in d.images):
            v.add(f"{f}.image_id", f"{im.image_id!r}: the cameras hold none of the images the detections name")
        for k, det in enumerate(im.detections):
            b = det.box
            if not (b.x_max_px > b.x_min_px and b.y_max_px > b.y_min_px):
                v.add(f"{f}.detections[{k}].box", "x_max_px must exceed x_min_px and y_max_px y_min_px")
            if not 0 <= det.score <= 1:
                v.add(f"{f}.detections[{k}].score", "must be in [0, 1]")
            if len(det.polyline_px) % 2:
                v.add(f"{f}.detections[{k}].polyline_px", "must hold x, y pairs (an even count)")
        if im.width_px < 0 or im.height_px < 0:
            v.add(f"{f}.width_px", "must be >= 0")


def _inline_ids(cams: pb.CameraSet) -> set[str] | None:
    return None if cams.HasField("cameras_json") else {im.image_id for im in cams.images}


def _check_classes(v: Violations, classes: Iterable[int], path: str, allowed: tuple[int, ...]) -> None:
    for i, c in enumerate(classes):
        if c not in allowed:
            v.add(f"{path}[{i}]", f"unknown or unsupported ObjectClass {c}")


def _check_unit(v: Violations, value: float, path: str, *, open_zero: bool = False) -> None:
    v.check(0 <= value <= 1, path, "must be in [0, 1]" if not open_zero else "must be in (0, 1] (0: default)")


def check_locate_objects(req: pb.LocateObjectsRequest, v: Violations) -> None:
    """LocateObjects' own rules (the contract's, REQUIRED fields and finite numbers, are checked by core)."""
    if req.HasField("cameras"):
        _check_camera_set(v, req.cameras, "cameras")
    if req.HasField("detections"):
        _check_detection_set(v, req.detections, "detections", _inline_ids(req.cameras))
        if not req.detections.HasField("detections_json") and not len(req.detections.images):
            v.add("detections", "needs detections_json or inline images")
    o = req.options
    _check_classes(v, o.classes, "options.classes", ALL_CLASSES)
    _check_unit(v, o.min_score, "options.min_score")
    v.check(o.min_views >= 0, "options.min_views", "must be >= 0 (0: 3)")
    for name in ("association_distance_m", "max_reprojection_error_px", "robust_loss_scale_px",
                 "connection_link_distance_m", "connection_margin_m"):
        v.check(getattr(o, name) >= 0, f"options.{name}", "must be >= 0 (0: the default)")
    v.check(0 <= o.min_triangulation_angle_deg < 90, "options.min_triangulation_angle_deg", "must be in [0, 90)")
    if o.robust_loss not in LOSSES:
        v.add("options.robust_loss", f"unknown RobustLoss {o.robust_loss}")
    if o.HasField("surface"):
        _check_ref(v, o.surface, "options.surface")


def check_map_detections(req: pb.MapDetectionsRequest, v: Violations) -> None:
    """MapDetections' own rules."""
    if req.HasField("cameras"):
        _check_camera_set(v, req.cameras, "cameras")
    if req.HasField("surface"):
        _check_ref(v, req.surface, "surface")
    if req.HasField("element_mesh"):
        _check_ref(v, req.element_mesh, "element_mesh")
    for name in ("components_cloud", "components"):
        if req.HasField(name):
            _check_ref(v, getattr(req, name), name)
    if req.HasField("components_cloud") != req.HasField("components"):
        v.add("components" if req.HasField("components_cloud") else "components_cloud",
              "components_cloud and components go together (SegmentComponents' labelled cloud and its instances)")
    given = False
    for name in ("detections", "ground_truth"):
        if req.HasField(name):
            d = getattr(req, name)
            _check_detection_set(v, d, name, _inline_ids(req.cameras))
            given |= d.HasField("detections_json") or bool(len(d.images))
    if not given:
        v.add("detections", "detections or ground_truth must hold detections (a JSON or inline images)")
    o = req.options
    _check_classes(v, o.classes, "options.classes", DEFECT_CLASSES)
    for name in ("iou_threshold", "nms_iou_threshold", "evaluation_iou_threshold"):
        _check_unit(v, getattr(o, name), f"options.{name}", open_zero=True)
    for name in ("min_score", "evaluation_score_threshold"):
        _check_unit(v, getattr(o, name), f"options.{name}")
    for name in ("max_camera_distance_m", "occlusion_tolerance_m"):
        v.check(getattr(o, name) >= 0, f"options.{name}", "must be >= 0 (0: the default)")
    v.check(0 <= o.max_camera_angle_deg <= 180, "options.max_camera_angle_deg", "must be in [0, 180] (0: 60)")
    v.check(o.reprojection_count_threshold >= 0, "options.reprojection_count_threshold", "must be >= 0 (0: 2)")


# -- options ----------------------------------------------------------------------------------------------------
def locate_options(req: pb.LocateObjectsRequest) -> LocateOptions:
    """Library options with every contract default applied (proto comments)."""
    o = req.options
    classes = tuple(dict.fromkeys(o.classes)) or BOLT_CLASSES
    dist = {c: o.association_distance_m or (0.02 if c in BOLT_CLASSES else 0.25) for c in classes}
    return LocateOptions(
        classes=classes, association_distance_m=dist, min_score=o.min_score or 0.25,
        min_views=max(2, o.min_views or 3), max_reprojection_error_px=o.max_reprojection_error_px or 4.0,
        robust_loss=LOSSES[o.robust_loss], robust_scale_px=o.robust_loss_scale_px or 1.5,
        min_triangulation_angle_deg=o.min_triangulation_angle_deg or 2.0, estimate_boxes=not o.centres_only,
    )


@dataclass(frozen=True)
class ConnectionOptions:
    link_m: float
    margin_m: float


def connection_options(req: pb.LocateObjectsRequest) -> ConnectionOptions:
    o = req.options
    return ConnectionOptions(o.connection_link_distance_m or 0.2, o.connection_margin_m or 0.08)


def mapping_options(req: pb.MapDetectionsRequest) -> MappingOptions:
    o = req.options
    return MappingOptions(
        classes=tuple(dict.fromkeys(o.classes)) or DEFECT_CLASSES, iou_threshold=o.iou_threshold or 0.3,
        max_camera_distance_m=o.max_camera_distance_m or 10.0, max_camera_angle_deg=o.max_camera_angle_deg or 60.0,
        reprojection_count_threshold=o.reprojection_count_threshold or 2, nms_iou_threshold=o.nms_iou_threshold or 0.2,
        min_score=o.min_score or 0.3, occlusion_tolerance_m=o.occlusion_tolerance_m or 0.05,
        paper_rules=o.paper_rules,
    )


def evaluation_thresholds(req: pb.MapDetectionsRequest) -> tuple[float, float]:
    """(IoU, score) thresholds of the AP evaluation; seed 002's 0.5 and 0.3 by default."""
    o = req.options
    return o.evaluation_iou_threshold or 0.5, o.evaluation_score_threshold or 0.3


# -- cameras ------------------------------------------------------------------------------------------------
def intrinsics_of(cam: common_pb2.Camera) -> Intrinsics:
    """Intrinsics of a Camera message; ValueError when it gives none or an unknown model."""
    i = cam.intrinsics
    if not (i.fx_px > 0 and i.width_px > 0 and i.height_px > 0):
        raise ValueError(f"camera {cam.camera_id!r} needs explicit intrinsics (width, height, focal length)")
    model = _MODELS.get(i.model or C.CAMERA_MODEL_PINHOLE)
    if model is None:
        raise ValueError(f"camera {cam.camera_id!r}: unknown CameraModel {i.model}")
    fy = i.fy_px or i.fx_px
    got = Intrinsics(i.width_px, i.height_px, i.fx_px, fy, i.cx_px or i.width_px / 2, i.cy_px or i.height_px / 2,
                     (i.k1, i.k2, i.p1, i.p2, i.k3, 0.0, 0.0, 0.0))
    problem = got.check()
    if problem:
        raise ValueError(f"camera {cam.camera_id!r}: {problem}")
    return got


@dataclass
class CameraInput:
    """Posed views, the georeference frame when known, and views refused one by one (image id -> reason)."""

    views: Views
    frame: LocalFrame | None
    images: dict[str, common_pb2.ArtifactRef] = field(default_factory=dict)
    refused: dict[str, str] = field(default_factory=dict)


def views_from_inline(cams: pb.CameraSet) -> CameraInput:
    lenses = {c.camera_id: intrinsics_of(c) for c in cams.cameras}
    order = list(lenses)
    ids, lens, rs, ts, refs = [], [], [], [], {}
    for im in cams.images:
        q = im.pose.rotation
        r = rotation_from_quaternion(q.w, q.x, q.y, q.z)
        if im.pose.HasField("translation"):
            t = np.array([im.pose.translation.x, im.pose.translation.y, im.pose.translation.z])
        else:
            c = im.pose.centre_enu
            t = -r @ np.array([c.x, c.y, c.z])
        ids.append(im.image_id)
        lens.append(order.index(im.camera_id))
        rs.append(r)
        ts.append(t)
        if im.HasField("image"):
            refs[im.image_id] = im.image
    frame = LocalFrame.from_geo_point(cams.georeference.origin) if cams.HasField("georeference") else None
    return CameraInput(Views(ids, [lenses[k] for k in order], np.array(lens), np.array(rs).reshape(-1, 3, 3),
                             np.array(ts).reshape(-1, 3)), frame, refs)


def _intrinsics(lens: Lens) -> Intrinsics:
    if isinstance(lens, ColmapLens):
        i = Intrinsics.from_colmap(lens.model, lens.width, lens.height, list(lens.params))
        problem = i.check()
        if problem:
            raise ValueError(problem)
        return i
    return intrinsics_of(lens)


def views_from_document(doc: object) -> CameraInput:
    """Views from a cameras document (sfm's or quality-sim's; `core.cameras_document`). Raises ValueError when
    the document is neither; refuses images one by one when their camera is unusable."""
    read = parse_cameras_document(doc, _intrinsics)
    order = list(read.lenses)
    views = Views([im.image_id for im in read.images], [read.lenses[k] for k in order],
                  np.array([order.index(im.camera_id) for im in read.images]),
                  np.array([im.rotation for im in read.images]).reshape(-1, 3, 3),
                  np.array([im.translation for im in read.images]).reshape(-1, 3))
    return CameraInput(views, read.frame, {}, read.refused)


# -- detections -----------------------------------------------------------------------------------------------
def image_detections_from_json(data: bytes) -> list[domain_pb2.ImageDetections]:
    """A detections JSON: protobuf JSON of {"images": [ImageDetections]} (the detector's DetectResponse), or a
    bare list of ImageDetections. Raises ValueError when it is neither."""
    doc = json.loads(data)
    items = doc.get("images") if isinstance(doc, dict) else doc
    if not isinstance(items, list):
        raise ValueError("expected a JSON object with an 'images' list of ImageDetections")
    return [json_format.ParseDict(x, domain_pb2.ImageDetections(), ignore_unknown_fields=True) for x in items]


@dataclass
class DetectionInput:
    detections: Detections
    images: dict[str, common_pb2.ArtifactRef]
    refused: dict[str, str]  # image id -> reason its detections were not used


def detections_from(images: list[domain_pb2.ImageDetections], views: Views, *, path: str, inline: bool,
                    ground_truth: bool = False) -> DetectionInput:
    """Detections of the images the views hold; an image the views lack is refused (per-image), unless the views
    hold none of them (the inputs do not belong together: InputError). A box outside its image, or images of a
    size other than their camera's, raise InputError naming the field."""
    if images and not any(views.index(im.image_id) >= 0 for im in images if len(im.detections)) \
            and any(len(im.detections) for im in images):
        raise InputError(f"{path}.images" if inline else f"{path}.detections_json",
                         "the cameras hold none of the images the detections name "
                         f"(for example {next(im.image_id for im in images if len(im.detections))!r})")
    sizes = views.sizes
    rows: list[tuple] = []
    ids: list[str] = []
    polys: list[np.ndarray | None] = []
    refs: dict[str, common_pb2.ArtifactRef] = {}
    refused: dict[str, str] = {}
    for i, im in enumerate(images):
        f = f"{path}.images[{i}]" if inline else f"{path}.detections_json (image {im.image_id!r})"
        vi = views.index(im.image_id)
        if vi < 0:
            if len(im.detections):
                refused[im.image_id] = "the cameras do not hold this image (not registered); its detections are unused"
            continue
        if im.HasField("image"):
            refs[im.image_id] = im.image
        w, h = sizes[vi]
        if (im.width_px and im.width_px != int(w)) or (im.height_px and im.height_px != int(h)):
            raise InputError(f"{f}.width_px", f"the detections are for a {im.width_px}x{im.height_px} image; its "
                             f"camera is {int(w)}x{int(h)}")
        for k, d in enumerate(im.detections):
            b = d.box
            if not (b.x_max_px > b.x_min_px and b.y_max_px > b.y_min_px):
                raise InputError(f"{f}.detections[{k}].box", "x_max_px must exceed x_min_px and y_max_px y_min_px")
            if b.x_min_px < -BOX_TOLERANCE_PX or b.y_min_px < -BOX_TOLERANCE_PX or \
                    b.x_max_px > w + BOX_TOLERANCE_PX or b.y_max_px > h + BOX_TOLERANCE_PX:
                raise InputError(f"{f}.detections[{k}].box",
                                 f"({b.x_min_px:g}, {b.y_min_px:g}, {b.x_max_px:g}, {b.y_max_px:g}) lies outside "
                                 f"the {int(w)}x{int(h)} image")
            if not all(math.isfinite(x) for x in (b.x_min_px, b.y_min_px, b.x_max_px, b.y_max_px, d.score)):
                raise InputError(f"{f}.detections[{k}]", "box and score must be finite")
            src = d.source or (SOURCE_GROUND_TRUTH if ground_truth else SOURCE_PREDICTED)
            score = d.score if d.score > 0 or not ground_truth else 1.0
            rows.append((vi, d.object_class, b.x_min_px, b.y_min_px, b.x_max_px, b.y_max_px, score, src))
            ids.append(d.detection_id or f"{im.image_id}/{k}")
            polys.append(np.asarray(d.polyline_px, float).reshape(-1, 2) if len(d.polyline_px) >= 4 else None)
    arr = np.array(rows, float).reshape(-1, 8)
    det = Detections(arr[:, 0], arr[:, 1], arr[:, 2:6], arr[:, 6], ids, arr[:, 7].astype(np.int64), polys)
    det.box[:] = np.clip(det.box, 0, np.tile(sizes[det.view], 2))
    return DetectionInput(det, refs, refused)
