"""Detector requests to library arguments: every option default applied here, once; request checks that go
beyond the contract's field behaviours (which `core.validation.check_request` enforces)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.validation import Violations
from bridgeinspect.detector.v1 import detector_pb2 as pb

from .engine import Layout
from .pipeline import DetectSettings, ModelRun
from .registry import IMMUTABLE as IMMUTABLE_FIELDS
from .registry import MODEL_ID
from .registry import MUTABLE as MUTABLE_FIELDS

DEFAULT_TILE_OVERLAP = 0.2
DEFAULT_BATCH = 4
MAX_BATCH = 64
MAX_TILE_PX = 8192
MAX_IMAGES = 10_000
# Per-architecture defaults of Model's zero fields (the contract's comments): Faster R-CNN per seed 002.
FRCNN = (pb.MODEL_ARCHITECTURE_FASTER_RCNN_R50_FPN, pb.MODEL_ARCHITECTURE_FASTER_RCNN_R101_FPN)
DEVICE_NAMES = {pb.DEVICE_UNSPECIFIED: "auto", pb.DEVICE_AUTO: "auto", pb.DEVICE_CPU: "cpu", pb.DEVICE_CUDA: "cuda"}
DETECTABLE = tuple(c for c in common_pb2.ObjectClass.values() if c not in (common_pb2.OBJECT_CLASS_UNSPECIFIED,))


def layout_of(arch: int) -> Layout:
    return Layout.FASTER_RCNN if arch in FRCNN else Layout.YOLOV8


def model_score_threshold(m: pb.Model) -> float:
    return m.default_score_threshold or (0.3 if m.architecture in FRCNN else 0.25)


def model_nms_iou(m: pb.Model) -> float:
    return m.default_nms_iou_threshold or (0.2 if m.architecture in FRCNN else 0.7)


def model_max_detections(m: pb.Model) -> int:
    return m.default_max_detections or (80 if m.architecture in FRCNN else 300)


def check_unit(v: Violations, value: float, field: str, *, high: float = 1.0) -> None:
    v.check(0.0 <= value <= high, field, f"must be in [0, {high:g}], got {value:g}")


def check_detect(req: pb.DetectRequest, v: Violations) -> None:
    """Rules of DetectRequest beyond the contract's REQUIRED fields."""
    v.check(len(req.images) <= MAX_IMAGES, "images", f"at most {MAX_IMAGES:,} images per request")
    seen: set[str] = set()
    for i, im in enumerate(req.images):
        if im.image_id in seen:
            v.add(f"images[{i}].image_id", f"duplicate image id {im.image_id!r}")
        seen.add(im.image_id)
        if not im.image.key:
            v.add(f"images[{i}].image.key", "required")
    for i, name in enumerate(req.models):
        if not name.startswith("models/") or not MODEL_ID.match(name[len("models/"):]):
            v.add(f"models[{i}]", f"{name!r} is not a model name \"models/{{model}}\"")
    o = req.options
    check_unit(v, o.score_threshold, "options.score_threshold")
    check_unit(v, o.nms_iou_threshold, "options.nms_iou_threshold")
    check_unit(v, o.tile_overlap, "options.tile_overlap", high=0.5)
    v.check(o.max_detections_per_image >= 0, "options.max_detections_per_image", "must be >= 0")
    v.check(0 <= o.tile_size_px <= MAX_TILE_PX, "options.tile_size_px", f"must be in [0, {MAX_TILE_PX}]")
    v.check(o.tile_size_px > 0 or o.tile_overlap == 0, "options.tile_overlap", "applies only with tile_size_px")
    v.check(0 <= o.batch_size <= MAX_BATCH, "options.batch_size", f"must be in [0, {MAX_BATCH}]")
    for i, ct in enumerate(o.class_thresholds):
        v.check(ct.object_class != common_pb2.OBJECT_CLASS_UNSPECIFIED, f"options.class_thresholds[{i}].object_class",
                "required")
        check_unit(v, ct.score_threshold, f"options.class_thresholds[{i}].score_threshold")
    for i, c in enumerate(o.classes):
        v.check(c != common_pb2.OBJECT_CLASS_UNSPECIFIED, f"options.classes[{i}]", "must name a class")


def device_name(req: pb.DetectRequest) -> str:
    return DEVICE_NAMES.get(req.options.device, "auto")


def settings(req: pb.DetectRequest) -> DetectSettings:
    o = req.options
    return DetectSettings(tile_px=o.tile_size_px, overlap=(o.tile_overlap or DEFAULT_TILE_OVERLAP) if o.tile_size_px else 0.0,
                          batch_size=o.batch_size or DEFAULT_BATCH, class_agnostic=o.class_agnostic_nms,
                          agnostic_iou=o.nms_iou_threshold or 0.7)


@dataclass(frozen=True)
class ResolvedModel:
    """A registered model with the thresholds this request runs it with."""

    model: pb.Model
    thresholds: np.ndarray
    nms_iou: float
    max_detections: int
    wanted: frozenset[int]


def resolve(req: pb.DetectRequest, model: pb.Model) -> ResolvedModel:
    o = req.options
    base = o.score_threshold or model_score_threshold(model)
    per_class = {ct.object_class: ct.score_threshold for ct in o.class_thresholds}
    nc = len(model.classes)
    th = np.full(nc, base, np.float32)
    for c in model.classes:
        if 0 <= c.index < nc and c.object_class in per_class:
            th[c.index] = per_class[c.object_class]
    wanted = frozenset(o.classes) if o.classes else frozenset(c.object_class for c in model.classes)
    return ResolvedModel(model, th, o.nms_iou_threshold or model_nms_iou(model),
                         o.max_detections_per_image or model_max_detections(model), wanted)


def class_ids(model: pb.Model) -> tuple[int, ...]:
    """Output index -> ObjectClass value."""
    ids = [common_pb2.OBJECT_CLASS_UNSPECIFIED] * len(model.classes)
    for c in model.classes:
        ids[c.index] = c.object_class
    return tuple(ids)


def model_run(r: ResolvedModel, graph: object) -> ModelRun:
    return ModelRun(r.model.name, graph, class_ids(r.model), r.thresholds, r.nms_iou, r.max_detections,  # type: ignore[arg-type]
                    r.wanted)


def check_model(m: pb.Model, v: Violations, prefix: str = "model") -> None:
    """Rules of a Model to register beyond REQUIRED (weights)."""
    v.check(m.architecture != pb.MODEL_ARCHITECTURE_UNSPECIFIED, f"{prefix}.architecture", "required")
    v.check(m.format in (pb.MODEL_FORMAT_ONNX, pb.MODEL_FORMAT_UNSPECIFIED), f"{prefix}.format",
            "only MODEL_FORMAT_ONNX weights are served (TorchScript would need PyTorch in the service image)")
    v.check(bool(m.weights.key), f"{prefix}.weights.key", "required")
    v.check(len(m.classes) > 0, f"{prefix}.classes", "at least one class mapping")
    idx = sorted(c.index for c in m.classes)
    v.check(idx == list(range(len(idx))), f"{prefix}.classes",
            f"indices must be 0..{len(idx) - 1}, each once (got {idx})")
    for i, c in enumerate(m.classes):
        v.check(c.object_class != common_pb2.OBJECT_CLASS_UNSPECIFIED, f"{prefix}.classes[{i}].object_class", "required")
    for f in ("input_width_px", "input_height_px"):
        val = getattr(m, f)
        v.check(32 <= val <= MAX_TILE_PX, f"{prefix}.{f}", f"must be in [32, {MAX_TILE_PX}], got {val}")
        if m.architecture == pb.MODEL_ARCHITECTURE_YOLOV8:
            v.check(val % 32 == 0, f"{prefix}.{f}", f"a YOLOv8 input is a multiple of 32 px, got {val}")
    check_unit(v, m.default_score_threshold, f"{prefix}.default_score_threshold")
    check_unit(v, m.default_nms_iou_threshold, f"{prefix}.default_nms_iou_threshold")
    v.check(m.default_max_detections >= 0, f"{prefix}.default_max_detections", "must be >= 0")
    v.check(not (m.is_default and m.state == pb.MODEL_STATE_DEPRECATED), f"{prefix}.is_default",
            "a deprecated model cannot be a default model")


def check_update(m: pb.Model, paths: list[str], v: Violations) -> None:
    """Rules of the fields an UpdateModel changes."""
    for p in paths:
        if p in ("default_score_threshold", "default_nms_iou_threshold"):
            check_unit(v, getattr(m, p), f"model.{p}")
        elif p == "default_max_detections":
            v.check(m.default_max_detections >= 0, "model.default_max_detections", "must be >= 0")


__all__ = ["IMMUTABLE_FIELDS", "MUTABLE_FIELDS"]
