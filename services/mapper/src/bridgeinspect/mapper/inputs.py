"""What the mapper's operations share: reading artifacts and cameras, detections and surfaces from the store
(a bad one fails naming its field), image issues, progress spans, decoded images on demand, scratch cleanup."""

from __future__ import annotations

import json
import shutil
from collections import OrderedDict
from collections.abc import Callable
from typing import TypeVar

import cv2
import grpc
import numpy as np

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import bad_field
from bridgeinspect.core.operations import OperationContext
from bridgeinspect.core.storage import ArtifactNotFound, IntegrityError
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from . import requests, responses
from .cameras import Views
from .defectcomponents import Components
from .surface import Surface, SurfaceError, load_surface, read_ply

Req = TypeVar("Req")
Resp = TypeVar("Resp")

SERVICE = "mapper"
IMAGE_CACHE = 6  # decoded images kept while defects are measured (each defect reads up to 4)


def _read(ctx: OperationContext, ref: common_pb2.ArtifactRef, field: str) -> bytes:
    path = ctx.work_dir() / f"input-{field.replace('.', '-')}"
    try:
        ctx.store.download(ref, path)
        return path.read_bytes()
    except ArtifactNotFound:
        raise bad_field(field, f"artifact {ref.key!r} not found in the store", service=SERVICE) from None
    except IntegrityError as exc:
        raise bad_field(field, f"artifact {ref.key!r} does not match its sha256: {exc}", service=SERVICE) from None
    finally:
        path.unlink(missing_ok=True)


def _cameras(ctx: OperationContext, cams: pb.CameraSet, field: str) -> requests.CameraInput:
    if not cams.HasField("cameras_json"):
        got = requests.views_from_inline(cams)
    else:
        data = _read(ctx, cams.cameras_json, f"{field}.cameras_json")
        try:
            got = requests.views_from_document(json.loads(data))
        except ValueError as exc:  # JSONDecodeError and json_format.ParseError are ValueErrors
            raise bad_field(f"{field}.cameras_json", f"artifact {cams.cameras_json.key!r} is not a cameras JSON: "
                            f"{exc}", service=SERVICE) from None
        for im in cams.images:  # inline image refs complete a JSON (sfm's names only the files)
            if im.HasField("image"):
                got.images.setdefault(im.image_id, im.image)
        if cams.HasField("georeference"):
            from bridgeinspect.core.geodesy import LocalFrame

            got.frame = LocalFrame.from_geo_point(cams.georeference.origin)
    if not len(got.views):
        raise bad_field(field, "holds no posed image", service=SERVICE)
    return got


def _detections(ctx: OperationContext, d: pb.DetectionSet, field: str, cams: requests.CameraInput, *,
                ground_truth: bool = False) -> requests.DetectionInput:
    inline = not d.HasField("detections_json")
    if inline:
        images = list(d.images)
    else:
        data = _read(ctx, d.detections_json, f"{field}.detections_json")
        try:
            images = requests.image_detections_from_json(data)
        except ValueError as exc:
            raise bad_field(f"{field}.detections_json", f"artifact {d.detections_json.key!r} is not a detections "
                            f"JSON: {exc}", service=SERVICE) from None
    try:
        return requests.detections_from(images, cams.views, path=field, inline=inline, ground_truth=ground_truth)
    except requests.InputError as exc:
        raise bad_field(exc.field, exc.rule, service=SERVICE) from None


def _surface(ctx: OperationContext, ref: common_pb2.ArtifactRef, field: str) -> Surface:
    data = _read(ctx, ref, field)
    try:
        return load_surface(data)
    except SurfaceError as exc:
        raise bad_field(field, f"artifact {ref.key!r} is not a mesh or point cloud: {exc}", service=SERVICE) from None


def _components(ctx: OperationContext, req: pb.MapDetectionsRequest) -> Components | None:
    """SegmentComponents' labelled cloud and instances (MapDetections' components_cloud and components), or
    None when not given; a cloud without per-point instance ids or instances that are not components.json
    fail naming the field."""
    if not (req.HasField("components_cloud") and req.HasField("components")):
        return None
    from bridgeinspect.common.v1 import domain_pb2

    try:
        ply = read_ply(_read(ctx, req.components_cloud, "components_cloud"))
    except SurfaceError as exc:
        raise bad_field("components_cloud", f"not a PLY point cloud: {exc}", service=SERVICE) from None
    if "instance_id" not in ply.vertex_props:
        raise bad_field("components_cloud", "has no per-point instance_id (SegmentComponents' components_cloud.ply)",
                        service=SERVICE)
    try:
        doc = json.loads(_read(ctx, req.components, "components"))
        rows = doc["instances"]
        ids = [str(r["instance_id"]) for r in rows]
        types = [domain_pb2.ComponentType.Value(f"COMPONENT_TYPE_{str(r['type']).upper()}") for r in rows]
    except (ValueError, KeyError, TypeError) as exc:
        raise bad_field("components", f"artifact {req.components.key!r} is not SegmentComponents' components.json: "
                        f"{exc!r}", service=SERVICE) from None
    return Components(ply.vertices, np.asarray(ply.vertex_props["instance_id"], np.int64), ids, types)


def _issues(cams: requests.CameraInput, *dets: requests.DetectionInput) -> list[pb.ImageIssue]:
    out = [responses.image_issue(i, grpc.StatusCode.INVALID_ARGUMENT, "CAMERA_UNUSABLE", r, service=SERVICE)
           for i, r in cams.refused.items()]
    seen = set(cams.refused)
    for d in dets:
        for i, r in d.refused.items():
            if i not in seen:
                out.append(responses.image_issue(i, grpc.StatusCode.NOT_FOUND, "IMAGE_NOT_IN_CAMERAS", r,
                                                 service=SERVICE))
                seen.add(i)
    return out


def _progress(ctx: OperationContext, lo: float, hi: float) -> Callable[[str, float, str], None]:
    def report(stage: str, frac: float, msg: str) -> None:
        ctx.progress(stage, lo + (hi - lo) * min(max(frac, 0.0), 1.0), msg)

    return report


# -- LocateObjects ------------------------------------------------------------------------------------------
def _scratch(run: Callable[[OperationContext, Req], Resp]) -> Callable[[OperationContext, Req], Resp]:
    """An operation handler whose scratch folder is removed whatever the outcome."""
    def handler(ctx: OperationContext, req: Req) -> Resp:
        try:
            return run(ctx, req)
        finally:
            shutil.rmtree(ctx.work_dir(), ignore_errors=True)

    return handler


class _Images:
    """Decoded images by view, fetched on demand from the store; an unreadable one is recorded once."""

    def __init__(self, ctx: OperationContext, views: Views, refs: dict[str, common_pb2.ArtifactRef]) -> None:
        self.ctx, self.views, self.refs = ctx, views, refs
        self.cache: OrderedDict[int, np.ndarray | None] = OrderedDict()
        self.issues: dict[str, pb.ImageIssue] = {}

    def __call__(self, v: int) -> np.ndarray | None:
        if v in self.cache:
            self.cache.move_to_end(v)
            return self.cache[v]
        image_id = self.views.image_ids[v]
        ref = self.refs.get(image_id)
        img = None
        if ref is not None and image_id not in self.issues:
            try:
                data = self.ctx.store.get_bytes(ref.key)
                arr = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
                if arr is None:
                    raise ValueError("not a decodable image")
                w, h = self.views.sizes[v]
                if arr.shape[1] != int(w) or arr.shape[0] != int(h):
                    raise ValueError(f"{arr.shape[1]}x{arr.shape[0]} pixels, its camera {int(w)}x{int(h)}")
                img = cv2.cvtColor(arr, cv2.COLOR_BGR2RGB)
            except (ArtifactNotFound, IntegrityError, ValueError) as exc:
                self.issues[image_id] = responses.image_issue(
                    image_id, grpc.StatusCode.DATA_LOSS, "IMAGE_UNREADABLE",
                    f"image {ref.key!r} cannot be used for measurements: {exc}", service=SERVICE)
        self.cache[v] = img
        if len(self.cache) > IMAGE_CACHE:
            self.cache.popitem(last=False)
        return img
