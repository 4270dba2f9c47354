"""mapper service, gRPC layer: LocateObjects (seed 000 §3.3.2), MapDetections (seed 002 Algorithm 1) and
RenderOrthoview (seed 002 Fig. 6 and 8c; its operation is rendering.py's).

The servicer checks each request and starts an operation; the handlers read the cameras, detections and
surfaces, check what only the stored inputs can show (an image the cameras lack, a box outside its image, a
file that is no mesh) before any work, run the library, write the artifacts and fill the response.
SegmentComponents lands with issue #19.
"""

from __future__ import annotations

import json
import shutil
import time
from collections import OrderedDict
from collections.abc import Callable

import cv2
import grpc
import numpy as np
from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import bad_field
from bridgeinspect.core.operations import OperationContext, OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, start_operation, with_pending
from bridgeinspect.core.storage import ArtifactNotFound, IntegrityError
from bridgeinspect.core.validation import check_request
from bridgeinspect.mapper.v1 import mapper_pb2 as pb
from bridgeinspect.mapper.v1 import mapper_pb2_grpc

from . import orthorequests, rendering, requests, responses
from .connections import build_connections
from .defects3d import build_defects
from .evaluation import average_precision
from .locate import locate_objects as locate
from .mapping import map_set
from .overlays import overlay_png
from .surface import Surface, SurfaceError, load_surface

SERVICE = "mapper"
PENDING = {
    "SegmentComponents": Pending("component recognition in point clouds (seed 001)", 19),
}
IMAGE_CACHE = 6  # decoded images kept while defects are measured (each defect reads up to 4)


class MapperServicer(with_pending(mapper_pb2_grpc.MapperServiceServicer, service=SERVICE, pending=PENDING)):  # type: ignore[misc]
    """Validates each request and hands it to the operation manager."""

    def __init__(self, runtime: Runtime) -> None:
        self.runtime = runtime

    def LocateObjects(self, request: pb.LocateObjectsRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        requests.check_locate_objects(request, v)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def MapDetections(self, request: pb.MapDetectionsRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        requests.check_map_detections(request, v)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def RenderOrthoview(self, request: pb.RenderOrthoviewRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        orthorequests.check_render_orthoview(request, v)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)


# -- inputs -------------------------------------------------------------------------------------------------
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
def _scratch(run: Callable[[OperationContext, object], object]) -> Callable[[OperationContext, object], object]:
    """An operation handler whose scratch folder is removed whatever the outcome."""
    def handler(ctx: OperationContext, req: object) -> object:
        try:
            return run(ctx, req)
        finally:
            shutil.rmtree(ctx.work_dir(), ignore_errors=True)

    return handler


def _locate_objects(ctx: OperationContext, req: pb.LocateObjectsRequest) -> pb.LocateObjectsResponse:
    meta: pb.LocateObjectsMetadata = ctx.metadata  # type: ignore[assignment]
    ctx.progress("loading", 1, "reading cameras and detections")
    cams = _cameras(ctx, req.cameras, "cameras")
    dets = _detections(ctx, req.detections, "detections", cams)
    surface = _surface(ctx, req.options.surface, "options.surface") if req.options.HasField("surface") else None
    opts = requests.locate_options(req)
    ctx.progress("association", 5, f"{len(dets.detections)} detections in {len(cams.views)} views")
    res = locate(cams.views, dets.detections, opts, surface=surface, progress=_progress(ctx, 5, 80))
    meta.tracks_built, meta.objects_located = res.tracks, len(res.objects)
    ctx.progress("connections", 82, f"{len(res.objects)} objects located; grouping bolts")
    ids = responses.class_ids([o.cls for o in res.objects])
    bolts = [k for k, o in enumerate(res.objects) if o.cls in requests.BOLT_CLASSES]
    conns = []
    if not req.options.skip_connections and len(bolts) >= 2:
        copts = requests.connection_options(req)
        conns = build_connections(np.array([res.objects[k].centre for k in bolts]),
                                  np.array([res.objects[k].facing for k in bolts]), link_m=copts.link_m,
                                  margin_m=copts.margin_m, elements=np.array([res.objects[k].element for k in bolts]))
    det = dets.detections
    resp = pb.LocateObjectsResponse(unassociated_detections=res.unassociated, rms_reprojection_error_px=res.rms_px)
    objs = [responses.located_message(o, i, det, cams.frame, {}) for o, i in zip(res.objects, ids, strict=True)]
    extras = []
    for n, c in enumerate(conns, start=1):
        cid = f"located-connection-{n:03d}"
        for m in c.members:
            objs[bolts[m]].connection_id = cid
        resp.connections.append(responses.connection_message(c, cid, [ids[b] for b in bolts], {}))
        extras.append(responses.grid_extras(c, cid))
    resp.objects.extend(objs)
    resp.counts.extend(responses.class_counts([o.cls for o in res.objects]))
    resp.image_errors.extend(_issues(cams, dets))
    ctx.progress("artifacts", 90, "writing JSON, GeoJSON and PLY")
    doc = responses.message_dict(resp)
    doc["connection_grids"] = extras
    doc["frame"] = "local ENU metres; centres of what the boxes bound (a bolt's head with washer, or its nut end)"
    resp.objects_json.CopyFrom(ctx.put_json(doc, "located_objects.json", role="located_objects"))
    resp.objects_ply.CopyFrom(ctx.put_bytes(responses.locate_ply(res.objects), "located_objects.ply",
                                            role="located_objects_ply", media_type="application/vnd.ply"))
    if cams.frame is not None:
        geo = json.dumps(responses.locate_geojson(resp, cams.frame)).encode()
        resp.objects_geojson.CopyFrom(ctx.put_bytes(geo, "located_objects.geojson", role="located_objects_geojson",
                                                    media_type="application/geo+json"))
    return resp


# -- MapDetections ------------------------------------------------------------------------------------------
class _Images:
    """Decoded images by view, fetched on demand from the store; an unreadable one is recorded once."""

    def __init__(self, ctx: OperationContext, views, refs: dict[str, common_pb2.ArtifactRef]) -> None:  # noqa: ANN001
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


def _map_detections(ctx: OperationContext, req: pb.MapDetectionsRequest) -> pb.MapDetectionsResponse:
    t0 = time.perf_counter()
    meta: pb.MapDetectionsMetadata = ctx.metadata  # type: ignore[assignment]
    ctx.progress("loading", 1, "reading cameras, detections and the surface")
    cams = _cameras(ctx, req.cameras, "cameras")
    given = [(n, getattr(req, n)) for n in ("detections", "ground_truth") if req.HasField(n)]
    inputs = {n: _detections(ctx, d, n, cams, ground_truth=n == "ground_truth") for n, d in given}
    surface = _surface(ctx, req.surface, "surface")
    elements = _surface(ctx, req.element_mesh, "element_mesh") if req.HasField("element_mesh") else None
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
        ids = responses.class_ids([d.cls for d in defects])
        resp.defects.extend(responses.defect_message(d, i, rd.final, views, cams.frame, {})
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


locate_objects = _scratch(_locate_objects)  # type: ignore[arg-type]
map_detections = _scratch(_map_detections)  # type: ignore[arg-type]
render_orthoview = _scratch(rendering.render_orthoview)  # type: ignore[arg-type]


def _footprints(rd) -> list[np.ndarray]:  # noqa: ANN001
    """Per final box, the surface points of its ray-cast footprint (an added box: its sources')."""
    out = []
    for f in range(len(rd.final)):
        rows = [int(rd.origin[f])] if rd.origin[f] >= 0 else rd.added_sources[f].tolist()
        pts = [rd.patches.points[r][rd.patches.valid[r]] for r in rows]
        out.append(np.concatenate(pts) if pts else np.zeros((0, 3)))
    return out


def register(server: grpc.Server, runtime: Runtime) -> None:
    runtime.operations.register(OperationSpec(
        pb.LocateObjectsRequest, pb.LocateObjectsResponse, pb.LocateObjectsMetadata, locate_objects))
    runtime.operations.register(OperationSpec(
        pb.MapDetectionsRequest, pb.MapDetectionsResponse, pb.MapDetectionsMetadata, map_detections))
    runtime.operations.register(OperationSpec(
        pb.RenderOrthoviewRequest, pb.RenderOrthoviewResponse, pb.RenderOrthoviewMetadata, render_orthoview))
    mapper_pb2_grpc.add_MapperServiceServicer_to_server(MapperServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["MapperService"].full_name,),
    register=register,
)
