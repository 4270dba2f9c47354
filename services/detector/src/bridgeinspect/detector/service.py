"""detector service, gRPC layer: Detect (a long-running operation) and the model registry (unary RPCs).

The servicer checks each request; Detect's handler reads images lazily from the store, runs the pipeline
(`pipeline.detect`) with graphs from a per-process cache, writes the artifacts and fills the response.
Conversions live in `requests` and `responses`; algorithms know no gRPC.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import timestamp_pb2

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.errors import ServiceError, bad_field
from bridgeinspect.core.names import InspectionName
from bridgeinspect.core.operations import OperationContext, OperationSpec
from bridgeinspect.core.server import TENANT_HEADER, Runtime, ServiceDefinition, metadata_of
from bridgeinspect.core.servicer import start_operation
from bridgeinspect.core.storage import ArtifactNotFound
from bridgeinspect.core.validation import Violations, check_request
from bridgeinspect.detector.v1 import detector_pb2 as pb
from bridgeinspect.detector.v1 import detector_pb2_grpc

from . import requests, responses
from .catalog import Catalog
from .drawing import annotate
from .engine import GraphError, providers_for
from .images import DEFAULT_MAX_PIXELS, ImageError, decode_rgb
from .pipeline import detect
from .registry import RegistryError
from .settings import DetectorSettings

SERVICE = "detector"
MAX_IMAGE_BYTES = 256 * 2**20
_CODES = {"not_found": grpc.StatusCode.NOT_FOUND, "already_exists": grpc.StatusCode.ALREADY_EXISTS,
          "permission": grpc.StatusCode.PERMISSION_DENIED, "aborted": grpc.StatusCode.ABORTED}


def _raise(exc: RegistryError) -> ServiceError:
    if exc.kind == "invalid":
        return bad_field(exc.field or "request", exc.message, service=SERVICE)
    reason = {"not_found": "MODEL_NOT_FOUND", "already_exists": "MODEL_ALREADY_EXISTS",
              "permission": "MODEL_READ_ONLY", "aborted": "ETAG_MISMATCH"}[exc.kind]
    return ServiceError(_CODES[exc.kind], reason, exc.message, SERVICE)


def _now() -> timestamp_pb2.Timestamp:
    t = timestamp_pb2.Timestamp()
    t.GetCurrentTime()
    return t


def tenant_of(context: grpc.ServicerContext) -> str:
    return metadata_of(context).get(TENANT_HEADER, "")


class DetectorServicer(detector_pb2_grpc.DetectorServiceServicer):
    """Validates each request; Detect goes to the operation manager, the registry answers at once."""

    def __init__(self, runtime: Runtime, catalog: Catalog) -> None:
        self.runtime, self.catalog = runtime, catalog

    def Detect(self, request: pb.DetectRequest, context: grpc.ServicerContext) -> lro.Operation:
        v = check_request(request, service=SERVICE)
        requests.check_detect(request, v)
        v.raise_if_any()
        tenant = InspectionName.parse(request.inspection).tenant
        header = tenant_of(context)
        if header and header != tenant:
            raise bad_field("inspection", f"belongs to tenant {tenant!r}, not the caller's", service=SERVICE)
        if requests.device_name(request) == "cuda":
            try:
                providers_for("cuda")
            except GraphError as exc:
                raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "CUDA_UNAVAILABLE", str(exc), SERVICE) from None
        self.catalog.models_for(tenant, request)  # unknown models answer NOT_FOUND before any work starts
        return start_operation(self.runtime, request, service=SERVICE)

    def RegisterModel(self, request: pb.RegisterModelRequest, context: grpc.ServicerContext
                      ) -> pb.RegisterModelResponse:
        v = check_request(request, service=SERVICE)
        requests.check_model(request.model, v)
        v.raise_if_any()
        tenant = tenant_of(context)
        reg = self.catalog.registry()
        try:
            prior = reg.prior_request(tenant, request.request_id)
            if prior is not None:
                return pb.RegisterModelResponse(model=prior)
            model_id = reg.new_id(tenant, request.model_id)
            if not request.validate_only:
                reg._writable(tenant, f"models/{model_id}")
        except RegistryError as exc:
            raise _raise(exc) from None
        self.catalog.check_weights(tenant, request.model)
        if request.validate_only:
            m = pb.Model()
            m.CopyFrom(request.model)
            m.name = f"models/{model_id}"
            m.state = m.state or pb.MODEL_STATE_ACTIVE
            return pb.RegisterModelResponse(model=m)
        try:
            return pb.RegisterModelResponse(model=reg.create(tenant, request.model, model_id,
                                                             request_id=request.request_id, now=_now()))
        except RegistryError as exc:
            raise _raise(exc) from None

    def GetModel(self, request: pb.GetModelRequest, context: grpc.ServicerContext) -> pb.GetModelResponse:
        check_request(request, service=SERVICE).raise_if_any()
        try:
            return pb.GetModelResponse(model=self.catalog.registry().get(tenant_of(context), request.name))
        except RegistryError as exc:
            raise _raise(exc) from None

    def ListModels(self, request: pb.ListModelsRequest, context: grpc.ServicerContext) -> pb.ListModelsResponse:
        v = check_request(request, service=SERVICE)
        v.check(request.page_size >= 0, "page_size", "must be >= 0")
        v.raise_if_any()
        try:
            page = self.catalog.registry().list(tenant_of(context), page_size=request.page_size,
                                                page_token=request.page_token, filter_text=request.filter,
                                                order_by=request.order_by)
        except RegistryError as exc:
            raise _raise(exc) from None
        return pb.ListModelsResponse(models=page.models, next_page_token=page.next_page_token,
                                     total_size=page.total_size)

    def UpdateModel(self, request: pb.UpdateModelRequest, context: grpc.ServicerContext) -> pb.UpdateModelResponse:
        # Not check_request: a partial update leaves the model's REQUIRED-at-creation fields (weights) unset.
        v = Violations(SERVICE)
        v.check(request.HasField("model") and bool(request.model.name), "model.name", "is required")
        paths = list(request.update_mask.paths)
        if paths == ["*"]:
            paths = list(requests.MUTABLE_FIELDS)
        elif not paths:  # AIP-134: no mask means every populated field
            paths = [f.name for f, _ in request.model.ListFields() if f.name not in ("name", "etag")]
        for p in paths:
            if p in requests.IMMUTABLE_FIELDS or p in ("create_time", "update_time", "name", "etag"):
                v.add(f"update_mask.paths[{paths.index(p)}]", f"{p!r} cannot be changed after registration")
            elif p not in requests.MUTABLE_FIELDS:
                v.add(f"update_mask.paths[{paths.index(p)}]", f"{p!r} is not a field of Model")
        requests.check_update(request.model, paths, v)
        v.raise_if_any()
        try:
            return pb.UpdateModelResponse(model=self.catalog.registry().update(tenant_of(context), request.model,
                                                                               paths, now=_now()))
        except RegistryError as exc:
            raise _raise(exc) from None

    def DeleteModel(self, request: pb.DeleteModelRequest, context: grpc.ServicerContext) -> pb.DeleteModelResponse:
        check_request(request, service=SERVICE).raise_if_any()
        try:
            self.catalog.registry().delete(tenant_of(context), request.name, etag=request.etag,
                                           allow_missing=request.allow_missing)
        except RegistryError as exc:
            raise _raise(exc) from None
        return pb.DeleteModelResponse()


# -- the Detect operation --------------------------------------------------------------------------------------
def _read_images(ctx: OperationContext, req: pb.DetectRequest, max_pixels: int) -> Iterator[tuple[str, object]]:
    """(image_id, RGB array) per image, or (image_id, reason) for one that cannot be read or decoded."""
    for im in req.images:
        try:
            ref = ctx.store.stat(im.image.key)
            if ref is None:
                raise ArtifactNotFound(im.image.key)
            if ref.size_bytes > MAX_IMAGE_BYTES:
                yield im.image_id, f"file of {ref.size_bytes:,} bytes exceeds {MAX_IMAGE_BYTES:,}"
                continue
            data = ctx.store.get_bytes(im.image.key)
        except ArtifactNotFound:
            yield im.image_id, f"artifact {im.image.key!r} not found in the store"
            continue
        try:
            yield im.image_id, decode_rgb(data, max_pixels=max_pixels)
        except ImageError as exc:
            yield im.image_id, exc.reason
        finally:
            del data


def run_detect(ctx: OperationContext, req: pb.DetectRequest, catalog: Catalog) -> pb.DetectResponse:
    meta: pb.DetectMetadata = ctx.metadata
    tenant = InspectionName.parse(req.inspection).tenant
    meta.images_total = len(req.images)
    ctx.progress("loading", 1, "loading models")
    resolved = catalog.models_for(tenant, req)
    device = requests.device_name(req)
    runs, used = [], "cpu"
    for r in resolved:
        graph = catalog.graph(r.model, device)
        used = graph.device
        runs.append(requests.model_run(r, graph))
    settings = requests.settings(req)
    refs = {im.image_id: im.image for im in req.images}
    images: list[domain_pb2.ImageDetections] = []
    failed: list[pb.FailedImage] = []
    annotated: list[common_pb2.ArtifactRef] = []
    rgb_for_drawing: dict[str, object] = {}

    def source() -> Iterator[tuple[str, object]]:
        for image_id, rgb in _read_images(ctx, req, catalog.max_pixels):
            ctx.check_cancelled()
            if req.options.write_annotated_images and not isinstance(rgb, str):
                rgb_for_drawing[image_id] = rgb
            yield image_id, rgb

    t0 = time.perf_counter()
    for processed, res in enumerate(detect(source(), runs, settings), start=1):  # type: ignore[arg-type]
        meta.images_done = processed
        if res.error:
            failed.append(pb.FailedImage(image_id=res.image_id, message=res.error))
        else:
            msg = responses.image_detections(res, refs[res.image_id])
            images.append(msg)
            meta.detections += len(msg.detections)
            rgb = rgb_for_drawing.pop(res.image_id, None)
            if rgb is not None:
                jpeg = annotate(rgb, res.boxes, [responses.class_name(c) for c in res.class_ids], res.scores)  # type: ignore[arg-type]
                annotated.append(ctx.put_bytes(jpeg, f"annotated/{processed:05d}.jpg", role="annotated_image",
                                               media_type="image/jpeg"))
        ctx.progress("detecting", 2 + 93 * processed / max(len(req.images), 1),
                     f"{res.image_id}: {res.error or f'{len(res.boxes)} detections'}", done=processed,
                     total=len(req.images))
    elapsed = time.perf_counter() - t0
    if not images:
        raise bad_field("images", "no image could be processed: " + "; ".join(
            f"{f.image_id}: {f.message}" for f in failed[:5]), service=SERVICE)
    ctx.progress("artifacts", 96, "writing detections")
    response = pb.DetectResponse(images=images, counts=responses.counts(images), models=[r.key for r in runs],
                                 annotated_images=annotated, failed_images=failed,
                                 images_per_second=len(images) / elapsed if elapsed > 0 else 0.0,
                                 device=pb.DEVICE_CUDA if used == "cuda" else pb.DEVICE_CPU)
    response.inference_duration.CopyFrom(responses.duration(elapsed))
    response.detections_json.CopyFrom(ctx.put_json(responses.detections_document(images), "detections.json",
                                                   role="detections"))
    response.detections_coco.CopyFrom(ctx.put_json(responses.coco_document(images), "detections_coco.json",
                                                   role="detections_coco"))
    return response


def register(server: grpc.Server, runtime: Runtime) -> None:
    cfg = runtime.settings
    catalog = Catalog(runtime.store, service=SERVICE,
                      max_pixels=getattr(cfg, "detector_max_image_pixels", DEFAULT_MAX_PIXELS),
                      threads=getattr(cfg, "detector_intra_op_threads", 0))
    runtime.shared["detector_catalog"] = catalog
    runtime.operations.register(OperationSpec(
        pb.DetectRequest, pb.DetectResponse, pb.DetectMetadata, lambda ctx, req: run_detect(ctx, req, catalog),
    ))
    detector_pb2_grpc.add_DetectorServiceServicer_to_server(DetectorServicer(runtime, catalog), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["DetectorService"].full_name,),
    register=register,
    settings_type=DetectorSettings,
)
