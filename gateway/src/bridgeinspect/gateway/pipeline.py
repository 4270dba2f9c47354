"""The pipeline runner: chains the stages of an inspection through the services' gRPC operations.

A run is a long-running operation of the gateway. Its state lives in the run document in the object store
(stage by stage: the service operation it started, the outputs it produced), so a gateway restarted mid-run
resumes the run: finished stages are not repeated, a stage whose service operation is still running is
re-attached, and one whose operation was interrupted starts again. Each stage's request is built from the
bridge, the inspection's images and earlier stages' responses; a stage whose inputs are absent, or whose
service answers UNIMPLEMENTED, is recorded as skipped with the reason, never faked.
"""

from __future__ import annotations

import logging
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field

import grpc
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import duration_pb2, symbol_database
from google.protobuf import message as pb_message

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError, from_rpc_error, from_status
from bridgeinspect.core.operations import OperationCancelled, OperationContext
from bridgeinspect.detector.v1 import detector_pb2
from bridgeinspect.events.v1 import events_pb2
from bridgeinspect.gateway import records
from bridgeinspect.gateway.resources import GatewayContext, now, set_inspection_fields
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.mapper.v1 import mapper_pb2
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs
from bridgeinspect.reporter.v1 import reporter_pb2
from bridgeinspect.sfm.v1 import sfm_pb2

log = logging.getLogger(__name__)
State = common_pb2.OperationState
Stage = gw.PipelineStage
DONE_STATES = {State.OPERATION_STATE_SUCCEEDED, State.OPERATION_STATE_SKIPPED}
POLL_S = 1.0


@dataclass
class Skip:
    """A stage that does not run, and why."""

    reason: str


@dataclass
class StageInputs:
    """What a stage's request is built from."""

    inspection: gw.Inspection
    bridge: gw.Bridge
    spec: gw.RunSpec
    images: list[common_pb2.ImageView]
    outputs: dict[int, pb_message.Message] = field(default_factory=dict)
    request_id: str = ""

    def output(self, stage: int) -> pb_message.Message | None:
        return self.outputs.get(stage)


Builder = Callable[[StageInputs], "pb_message.Message | Skip"]


@dataclass(frozen=True)
class StageDef:
    stage: int
    service: str
    method: str
    build: Builder


def _geo(inputs: StageInputs) -> common_pb2.GeoReference | None:
    geometry = inputs.bridge.geometry
    if geometry.HasField("georeference"):
        return geometry.georeference
    if inputs.bridge.synthetic_twin.HasField("georeference"):
        return inputs.bridge.synthetic_twin.georeference
    twin = inputs.output(Stage.PIPELINE_STAGE_GENERATE_TWIN)
    if twin is not None and twin.summary.geometry.HasField("georeference"):  # type: ignore[attr-defined]
        return twin.summary.geometry.georeference  # type: ignore[attr-defined]
    return None


def _twin_source(inputs: StageInputs) -> qs.TwinSource | Skip:
    """The bridge's twin by its spec: quality-sim rebuilds it deterministically (and caches it)."""
    if not inputs.bridge.HasField("synthetic_twin"):
        return Skip("the bridge is not a synthetic digital twin")
    return qs.TwinSource(spec=inputs.bridge.synthetic_twin)


def _flight_plan(inputs: StageInputs) -> common_pb2.FlightPlan | None:
    plan = inputs.output(Stage.PIPELINE_STAGE_PLAN_FLIGHT)
    return plan.plan if plan is not None and plan.HasField("plan") else None  # type: ignore[attr-defined]


def _views(inputs: StageInputs) -> list[common_pb2.ImageView]:
    """Registered images when sfm ran, else uploaded and simulated images."""
    recon = inputs.output(Stage.PIPELINE_STAGE_RECONSTRUCT)
    if recon is not None and len(recon.registered_images):  # type: ignore[attr-defined]
        return list(recon.registered_images)  # type: ignore[attr-defined]
    views = list(inputs.images)
    sim = inputs.output(Stage.PIPELINE_STAGE_SIMULATE_CAPTURE)
    if sim is not None:
        for i, image in enumerate(sim.images):  # type: ignore[attr-defined]
            view = common_pb2.ImageView()
            if image.HasField("view"):
                view.CopyFrom(image.view)
            else:
                view.image_id = f"sim-{i:05d}"
            views.append(view)
    return views


def _camera_set(inputs: StageInputs) -> mapper_pb2.CameraSet | None:
    recon = inputs.output(Stage.PIPELINE_STAGE_RECONSTRUCT)
    if recon is None or not len(recon.models):  # type: ignore[attr-defined]
        return None
    cameras = mapper_pb2.CameraSet(cameras_json=recon.models[0].cameras_json,  # type: ignore[attr-defined]
                                   images=recon.registered_images, cameras=recon.cameras)  # type: ignore[attr-defined]
    geo = _geo(inputs)
    if geo is not None:
        cameras.georeference.CopyFrom(geo)
    return cameras


def _dense_cloud(inputs: StageInputs) -> common_pb2.ArtifactRef | None:
    """sfm's dense cloud; for a twin, the cloud sampled from it (in the twin's exact frame) comes first.

    A cloud georegistered from EXIF GPS is off by the GPS error (metres), so the twin's connection regions
    would not line up with it; until sfm's clouds are registered to the twin, the sampled one is used.
    """
    sampled = inputs.output(Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD)
    if sampled is not None and sampled.HasField("point_cloud"):  # type: ignore[attr-defined]
        return sampled.point_cloud  # type: ignore[attr-defined]
    recon = inputs.output(Stage.PIPELINE_STAGE_RECONSTRUCT)
    if recon is not None:
        for model in recon.models:  # type: ignore[attr-defined]
            if model.HasField("dense_ply"):
                return model.dense_ply
    return None


def _mesh(inputs: StageInputs) -> common_pb2.ArtifactRef | None:
    recon = inputs.output(Stage.PIPELINE_STAGE_RECONSTRUCT)
    if recon is not None:
        for model in recon.models:  # type: ignore[attr-defined]
            if model.HasField("mesh_ply"):
                return model.mesh_ply
    return None


def build_generate_twin(inputs: StageInputs) -> pb_message.Message | Skip:
    if not inputs.bridge.HasField("synthetic_twin"):
        return Skip("the bridge is not a synthetic digital twin")
    return qs.GenerateTwinRequest(spec=inputs.bridge.synthetic_twin)


def build_plan_flight(inputs: StageInputs) -> pb_message.Message | Skip:
    """The bridge's geometry, or for a synthetic twin without one the outline GENERATE_TWIN derived from it."""
    geometry = inputs.bridge.geometry
    if not len(geometry.region.vertices):
        twin = inputs.output(Stage.PIPELINE_STAGE_GENERATE_TWIN)
        if twin is not None and len(twin.summary.geometry.region.vertices):  # type: ignore[attr-defined]
            geometry = twin.summary.geometry  # type: ignore[attr-defined]
        else:
            return Skip("the bridge has no geometry (region polygon) to plan over, and no twin outline")
    return planner_pb2.PlanFlightRequest(geometry=geometry, options=inputs.spec.plan_flight)


def build_evaluate_plan(inputs: StageInputs) -> pb_message.Message | Skip:
    """The planned flight against the twin (by its spec) for synthetic bridges, else the plan's block model."""
    plan = _flight_plan(inputs)
    if plan is None:
        return Skip("no flight plan from the plan_flight stage")
    req = qs.EvaluatePlanRequest(flight_plan=plan, options=inputs.spec.evaluate_plan)
    if inputs.bridge.HasField("synthetic_twin"):
        req.prior_model.twin.CopyFrom(qs.TwinSource(spec=inputs.bridge.synthetic_twin))
    return req


def build_simulate_capture(inputs: StageInputs) -> pb_message.Message | Skip:
    """Along the planned flight when the run asks for it; else the twin's built-in one-span path."""
    source = _twin_source(inputs)
    if isinstance(source, Skip):
        return source
    req = qs.SimulateCaptureRequest(twin=source, options=inputs.spec.simulate_capture)
    plan = _flight_plan(inputs)
    if plan is not None and inputs.spec.capture_along_flight_plan:
        req.flight_plan.CopyFrom(plan)
    return req


def build_sample_point_cloud(inputs: StageInputs) -> pb_message.Message | Skip:
    source = _twin_source(inputs)
    if isinstance(source, Skip):
        return source
    req = qs.SamplePointCloudRequest(twin=source, options=inputs.spec.sample_point_cloud)
    twin = inputs.output(Stage.PIPELINE_STAGE_GENERATE_TWIN)
    if not len(req.options.element_ids) and not req.options.HasField("crop") and twin is not None:
        # Photogrammetry-density clouds of a whole bridge are huge: by default sample the bolted plates,
        # which is what bolt-tda and the mapper's connection work need.
        req.options.element_ids.extend(sorted({c.element_id for c in twin.summary.connections}))  # type: ignore[attr-defined]
    sim = inputs.output(Stage.PIPELINE_STAGE_SIMULATE_CAPTURE)
    plan = _flight_plan(inputs)
    if sim is not None and sim.HasField("cameras_ground_truth"):  # type: ignore[attr-defined]
        req.cameras.CopyFrom(sim.cameras_ground_truth)  # type: ignore[attr-defined]
    elif plan is not None:
        req.flight_plan.CopyFrom(plan)
    return req


def build_reconstruct(inputs: StageInputs) -> pb_message.Message | Skip:
    views = _views(inputs)
    if not views:
        return Skip("the inspection has no images (upload them, or simulate a capture of a twin)")
    req = sfm_pb2.ReconstructRequest(images=views, options=inputs.spec.reconstruct)
    if inputs.inspection.HasField("camera"):
        req.cameras.append(inputs.inspection.camera)
    sim = inputs.output(Stage.PIPELINE_STAGE_SIMULATE_CAPTURE)
    if sim is not None and sim.HasField("camera"):  # type: ignore[attr-defined]
        req.cameras.append(sim.camera)  # type: ignore[attr-defined]
    geo = _geo(inputs)
    if geo is not None:
        req.georeference.CopyFrom(geo)
    plan = _flight_plan(inputs)
    if plan is not None:
        req.flight_plan.CopyFrom(plan)
    return req


def build_detect(inputs: StageInputs) -> pb_message.Message | Skip:
    views = _views(inputs)
    if not views:
        return Skip("the inspection has no images")
    return detector_pb2.DetectRequest(images=views, models=inputs.spec.detector_models,
                                      options=inputs.spec.detect)


def _detections(inputs: StageInputs) -> mapper_pb2.DetectionSet | None:
    det = inputs.output(Stage.PIPELINE_STAGE_DETECT)
    if det is None:
        return None
    return mapper_pb2.DetectionSet(detections_json=det.detections_json, images=det.images)  # type: ignore[attr-defined]


def build_locate_objects(inputs: StageInputs) -> pb_message.Message | Skip:
    cameras, detections = _camera_set(inputs), _detections(inputs)
    if cameras is None or detections is None:
        return Skip("needs camera poses from reconstruct and detections from detect")
    return mapper_pb2.LocateObjectsRequest(cameras=cameras, detections=detections,
                                           options=inputs.spec.locate_objects)


def build_map_detections(inputs: StageInputs) -> pb_message.Message | Skip:
    cameras, detections, surface = _camera_set(inputs), _detections(inputs), _mesh(inputs) or _dense_cloud(inputs)
    if cameras is None or detections is None or surface is None:
        return Skip("needs camera poses and a surface from reconstruct and detections from detect")
    return mapper_pb2.MapDetectionsRequest(cameras=cameras, detections=detections, surface=surface,
                                           options=inputs.spec.map_detections)


def build_segment_components(inputs: StageInputs) -> pb_message.Message | Skip:
    cloud = _dense_cloud(inputs)
    if cloud is None:
        return Skip("needs a point cloud from reconstruct or sample_point_cloud")
    return mapper_pb2.SegmentComponentsRequest(point_cloud=cloud, options=inputs.spec.segment_components)


def build_find_missing_bolts(inputs: StageInputs) -> pb_message.Message | Skip:
    cloud = _dense_cloud(inputs)
    if cloud is None:
        return Skip("needs a point cloud from reconstruct or sample_point_cloud")
    req = bolt_tda_pb2.FindMissingBoltsRequest(point_cloud=cloud, options=inputs.spec.find_missing_bolts)
    geo = _geo(inputs)
    if geo is not None:
        req.georeference.CopyFrom(geo)
    located = inputs.output(Stage.PIPELINE_STAGE_LOCATE_OBJECTS)
    if located is not None:
        req.connections.extend(located.connections)  # type: ignore[attr-defined]
        req.bolts.extend(o for o in located.objects  # type: ignore[attr-defined]
                         if o.object_class == common_pb2.OBJECT_CLASS_BOLT)
    sampled = inputs.output(Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD)
    if located is None and sampled is not None and cloud == sampled.point_cloud:  # type: ignore[attr-defined]
        req.connections.extend(sampled.connections)  # type: ignore[attr-defined]
    return req


def build_render_orthoview(inputs: StageInputs) -> pb_message.Message | Skip:
    surface = _mesh(inputs)
    if surface is None:
        return Skip("needs a mesh from reconstruct")
    if not len(inputs.spec.orthoviews):
        return Skip("the run spec names no orthoviews")
    req = mapper_pb2.RenderOrthoviewRequest(surface=surface, views=inputs.spec.orthoviews)
    cameras = _camera_set(inputs)
    if cameras is not None:
        req.cameras.CopyFrom(cameras)
    return req


def build_report(inputs: StageInputs) -> pb_message.Message | Skip:
    b = inputs.bridge
    req = reporter_pb2.BuildReportRequest(
        bridge=reporter_pb2.BridgeInfo(bridge_id=b.structure_number or b.name.rsplit("/", 1)[-1],
                                       name=b.display_name, road_name=b.road_name, jurisdiction=b.jurisdiction,
                                       bridge_code=b.bridge_code, span_count=b.span_count,
                                       year_built=b.year_built),
        inspection_info=reporter_pb2.InspectionInfo(type=inputs.inspection.type,
                                                    inspection_time=inputs.inspection.inspection_time,
                                                    inspectors=inputs.inspection.inspectors,
                                                    conditions=inputs.inspection.conditions),
        options=inputs.spec.build_report,
    )
    bolts = inputs.output(Stage.PIPELINE_STAGE_FIND_MISSING_BOLTS)
    if bolts is not None:
        req.missing_bolts.extend(bolts.missing_bolts)  # type: ignore[attr-defined]
    mapped = inputs.output(Stage.PIPELINE_STAGE_MAP_DETECTIONS)
    if mapped is not None and hasattr(mapped, "defects"):
        req.defects.extend(mapped.defects)  # type: ignore[attr-defined]
    cameras = _camera_set(inputs)
    if cameras is not None:
        req.cameras.CopyFrom(cameras)
    if inputs.inspection.previous_inspection:
        req.previous_inspection = inputs.inspection.previous_inspection
    return req


STAGES: tuple[StageDef, ...] = (
    StageDef(Stage.PIPELINE_STAGE_GENERATE_TWIN, "quality-sim", "GenerateTwin", build_generate_twin),
    StageDef(Stage.PIPELINE_STAGE_PLAN_FLIGHT, "planner", "PlanFlight", build_plan_flight),
    StageDef(Stage.PIPELINE_STAGE_EVALUATE_PLAN, "quality-sim", "EvaluatePlan", build_evaluate_plan),
    StageDef(Stage.PIPELINE_STAGE_SIMULATE_CAPTURE, "quality-sim", "SimulateCapture", build_simulate_capture),
    StageDef(Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD, "quality-sim", "SamplePointCloud", build_sample_point_cloud),
    StageDef(Stage.PIPELINE_STAGE_RECONSTRUCT, "sfm", "Reconstruct", build_reconstruct),
    StageDef(Stage.PIPELINE_STAGE_DETECT, "detector", "Detect", build_detect),
    StageDef(Stage.PIPELINE_STAGE_LOCATE_OBJECTS, "mapper", "LocateObjects", build_locate_objects),
    StageDef(Stage.PIPELINE_STAGE_MAP_DETECTIONS, "mapper", "MapDetections", build_map_detections),
    StageDef(Stage.PIPELINE_STAGE_SEGMENT_COMPONENTS, "mapper", "SegmentComponents", build_segment_components),
    StageDef(Stage.PIPELINE_STAGE_FIND_MISSING_BOLTS, "bolt-tda", "FindMissingBolts", build_find_missing_bolts),
    StageDef(Stage.PIPELINE_STAGE_RENDER_ORTHOVIEW, "mapper", "RenderOrthoview", build_render_orthoview),
    StageDef(Stage.PIPELINE_STAGE_BUILD_REPORT, "reporter", "BuildReport", build_report),
)
BY_STAGE = {s.stage: s for s in STAGES}
GRPC_SERVICE = {
    "planner": "bridgeinspect.planner.v1.PlannerService",
    "quality-sim": "bridgeinspect.quality_sim.v1.QualitySimService",
    "sfm": "bridgeinspect.sfm.v1.SfmService",
    "detector": "bridgeinspect.detector.v1.DetectorService",
    "mapper": "bridgeinspect.mapper.v1.MapperService",
    "bolt-tda": "bridgeinspect.bolt_tda.v1.BoltTdaService",
    "reporter": "bridgeinspect.reporter.v1.ReporterService",
}


def stage_name(stage: int) -> str:
    return Stage.Name(stage).removeprefix("PIPELINE_STAGE_").lower()


def _stage_request_id(run: str, stage: int, attempt: int) -> str:
    """Deterministic per run, stage and attempt, so a resumed runner re-attaches instead of duplicating."""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"{run}#{stage}#{attempt}"))


class PipelineRunner:
    """Runs one pipeline run to its end (an operation handler of the gateway)."""

    def __init__(self, gctx: GatewayContext, channels: Callable[[str], grpc.Channel]) -> None:
        self.g = gctx
        self.channels = channels

    # -- persistence and events ---------------------------------------------------------------------------
    def _save(self, run: gw.Run, ctx: OperationContext) -> None:
        records.save(self.g.store, run)
        meta = ctx.metadata
        meta.run = run.name  # type: ignore[attr-defined]
        del meta.stages[:]  # type: ignore[attr-defined]
        meta.stages.extend(run.stages)  # type: ignore[attr-defined]
        meta.stages_total = len(run.stages)  # type: ignore[attr-defined]
        meta.stages_done = sum(1 for s in run.stages if s.state in DONE_STATES)  # type: ignore[attr-defined]

    def _event(self, run: gw.Run, status: gw.StageStatus, message: str) -> None:
        if self.g.bus is None:
            return
        inspection = run.name.rsplit("/runs/", 1)[0]
        self.g.bus.publish_event(
            service="gateway", event="run", inspection=inspection,
            message=events_pb2.RunEvent(run=run.name, stage=stage_name(status.stage), stage_state=status.state,
                                        progress=run.progress, message=message, event_time=now()),
        )

    def _progress(self, ctx: OperationContext, run: gw.Run, index: int, inner: float, message: str) -> None:
        total = max(1, len(run.stages))
        percent = 100.0 * (index + max(0.0, min(1.0, inner))) / total
        run.progress.CopyFrom(common_pb2.Progress(stage=stage_name(run.stages[index].stage), percent=percent,
                                                  message=message, stage_done=index, stage_total=total))
        ctx.metadata.current_stage = run.stages[index].stage  # type: ignore[attr-defined]
        self._save(run, ctx)
        ctx.progress(stage_name(run.stages[index].stage), percent, message, done=index, total=total)

    # -- the run ------------------------------------------------------------------------------------------
    def __call__(self, ctx: OperationContext, request: gw.CreateRunRequest) -> gw.Run:
        run = records.load(self.g.store, gw.Run, request.run.name)
        if run is None:
            raise ServiceError(grpc.StatusCode.NOT_FOUND, "RUN_NOT_FOUND", f"{request.run.name} vanished", "gateway")
        inspection_name = run.name.rsplit("/runs/", 1)[0]
        inspection = records.load(self.g.store, gw.Inspection, inspection_name)
        bridge = records.load(self.g.store, gw.Bridge, inspection_name.rsplit("/inspections/", 1)[0])
        if inspection is None or bridge is None:
            raise ServiceError(grpc.StatusCode.NOT_FOUND, "INSPECTION_NOT_FOUND",
                               f"{inspection_name} was deleted", "gateway")
        if ctx.attempt > 1:
            run.resume_count = ctx.attempt - 1
        run.state = State.OPERATION_STATE_RUNNING
        if not run.HasField("start_time"):
            run.start_time.CopyFrom(now())
        set_inspection_fields(self.g, inspection_name, state=gw.INSPECTION_STATE_PROCESSING, latest_run=run.name)
        images = self._images(inspection_name, run.spec)
        inputs = StageInputs(inspection=inspection, bridge=bridge, spec=run.spec, images=images)
        try:
            for index, status in enumerate(run.stages):
                ctx.check_cancelled()
                self._run_stage(ctx, run, index, status, inputs)
        except BaseException as exc:
            if isinstance(exc, OperationCancelled) and ctx.shutting_down:
                records.save(self.g.store, run)  # left RUNNING: the next gateway start resumes it
                raise
            cancelled = isinstance(exc, OperationCancelled)
            run.state = State.OPERATION_STATE_CANCELLED if cancelled else State.OPERATION_STATE_FAILED
            if isinstance(exc, ServiceError):
                run.error.CopyFrom(exc.to_status())
            run.end_time.CopyFrom(now())
            records.save(self.g.store, run)
            set_inspection_fields(self.g, inspection_name, state=gw.INSPECTION_STATE_FAILED)
            raise
        run.state = State.OPERATION_STATE_SUCCEEDED
        run.end_time.CopyFrom(now())
        run.progress.percent = 100.0
        report = inputs.output(Stage.PIPELINE_STAGE_BUILD_REPORT)
        if report is not None and report.HasField("report_pdf"):  # type: ignore[attr-defined]
            run.report.CopyFrom(report.report_pdf)  # type: ignore[attr-defined]
        self._save(run, ctx)
        set_inspection_fields(self.g, inspection_name, state=gw.INSPECTION_STATE_COMPLETED)
        return run

    def _images(self, inspection: str, spec: gw.RunSpec) -> list[common_pb2.ImageView]:
        wanted = set(spec.uploads)
        views = []
        for name in records.child_names(self.g.store, inspection, "uploads"):
            if wanted and name not in wanted:
                continue
            upload = records.load(self.g.store, gw.Upload, name)
            if upload is None or upload.state != gw.UPLOAD_STATE_COMMITTED or upload.purpose not in (
                    gw.UPLOAD_PURPOSE_IMAGE, gw.UPLOAD_PURPOSE_UNSPECIFIED):
                continue
            view = common_pb2.ImageView(image_id=upload.file_name, image=upload.artifact)
            if upload.image_info.HasField("capture_time"):
                view.capture_time.CopyFrom(upload.image_info.capture_time)
            if upload.image_info.HasField("gps_position"):
                view.recorded_position.CopyFrom(upload.image_info.gps_position)
            views.append(view)
        views.sort(key=lambda v: (v.capture_time.seconds, v.capture_time.nanos, v.image_id))
        return views

    def _run_stage(self, ctx: OperationContext, run: gw.Run, index: int, status: gw.StageStatus,
                   inputs: StageInputs) -> None:
        definition = BY_STAGE[status.stage]
        if status.state == State.OPERATION_STATE_SUCCEEDED and status.operation:
            response = self._fetch_response(definition, status.operation)
            if response is not None:
                inputs.outputs[status.stage] = response
                return
        if status.state == State.OPERATION_STATE_SKIPPED:
            return
        if status.state == State.OPERATION_STATE_RUNNING and status.operation:
            self._follow(ctx, run, index, status, definition, inputs)  # re-attach after a gateway restart
            return
        status.attempt += 1
        inputs.request_id = _stage_request_id(run.name, status.stage, status.attempt)
        built = definition.build(inputs)
        if isinstance(built, Skip):
            self._finish(ctx, run, index, status, State.OPERATION_STATE_SKIPPED, skip=built.reason)
            return
        built.inspection = inputs.inspection.name  # type: ignore[attr-defined]
        built.request_id = inputs.request_id  # type: ignore[attr-defined]
        status.service = definition.service
        status.start_time.CopyFrom(now())
        try:
            op = self._call(ctx, definition, built)
        except ServiceError as err:
            if err.code == grpc.StatusCode.UNIMPLEMENTED:
                self._finish(ctx, run, index, status, State.OPERATION_STATE_SKIPPED, skip=err.message)
                return
            status.error.CopyFrom(err.to_status())
            self._finish(ctx, run, index, status, State.OPERATION_STATE_FAILED)
            raise ServiceError(err.code, "STAGE_FAILED", f"{stage_name(status.stage)}: {err.message}", "gateway",
                               {"stage": stage_name(status.stage), "service": definition.service}) from None
        status.operation = op.name
        status.state = State.OPERATION_STATE_RUNNING
        self._event(run, status, f"{definition.service} {op.name} started")
        self._progress(ctx, run, index, 0.0, f"{definition.service} started")
        self._follow(ctx, run, index, status, definition, inputs)

    def _stub(self, service: str) -> operations_grpc_pb2.OperationsStub:
        return operations_grpc_pb2.OperationsStub(self.channels(service))

    def _call(self, ctx: OperationContext, definition: StageDef, request: pb_message.Message) -> lro.Operation:
        channel = self.channels(definition.service)
        method = channel.unary_unary(f"/{GRPC_SERVICE[definition.service]}/{definition.method}",
                                     request_serializer=type(request).SerializeToString,
                                     response_deserializer=lro.Operation.FromString)
        for attempt in range(5):
            try:
                return method(request, timeout=60)
            except grpc.RpcError as err:
                if err.code() == grpc.StatusCode.UNAVAILABLE and attempt < 4:  # type: ignore[attr-defined]
                    for _ in range(2 * (1 + attempt)):  # back off, but stay responsive to cancel
                        ctx.check_cancelled()
                        time.sleep(0.5)
                    continue
                raise from_rpc_error(err) from None
        raise AssertionError("unreachable")

    def _fetch_response(self, definition: StageDef, op_name: str) -> pb_message.Message | None:
        try:
            op = self._stub(definition.service).GetOperation(lro.GetOperationRequest(name=op_name), timeout=30)
        except grpc.RpcError:
            return None
        return _unpack(op.response) if op.done and op.HasField("response") else None

    def _follow(self, ctx: OperationContext, run: gw.Run, index: int, status: gw.StageStatus,
                definition: StageDef, inputs: StageInputs) -> None:
        stub = self._stub(definition.service)
        wait = duration_pb2.Duration(seconds=int(POLL_S))
        while True:
            try:
                ctx.check_cancelled()
            except OperationCancelled:
                if ctx.shutting_down:
                    raise  # the gateway is stopping: the service keeps working, the next start re-attaches
                try:
                    stub.CancelOperation(lro.CancelOperationRequest(name=status.operation), timeout=10)
                finally:
                    status.state = State.OPERATION_STATE_CANCELLED
                    status.end_time.CopyFrom(now())
                    self._save(run, ctx)
                raise
            try:
                op = stub.WaitOperation(lro.WaitOperationRequest(name=status.operation, timeout=wait),
                                        timeout=POLL_S + 30)
            except grpc.RpcError as err:
                if err.code() in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED):  # type: ignore[attr-defined]
                    time.sleep(POLL_S)
                    continue
                raise from_rpc_error(err) from None
            meta = _unpack(op.metadata) if op.HasField("metadata") else None
            if meta is not None and hasattr(meta, "info"):
                status.progress.CopyFrom(meta.info.progress)
            if not op.done:
                self._progress(ctx, run, index, status.progress.percent / 100.0,
                               f"{definition.service}: {status.progress.stage} {status.progress.message}".strip())
                continue
            if op.HasField("response"):
                inputs.outputs[status.stage] = _unpack(op.response)
                status.ClearField("outputs")
                status.outputs.extend(_artifact_refs(inputs.outputs[status.stage]))
                self._finish(ctx, run, index, status, State.OPERATION_STATE_SUCCEEDED)
                return
            failure = from_status(op.error)
            if (failure.reason == "OPERATION_INTERRUPTED" and failure.metadata.get("retryable") == "true"
                    and status.attempt < 3):
                status.state = State.OPERATION_STATE_PENDING  # the service restarted: run the stage again
                status.operation = ""
                self._save(run, ctx)
                self._run_stage(ctx, run, index, status, inputs)
                return
            status.error.CopyFrom(op.error)
            self._finish(ctx, run, index, status, State.OPERATION_STATE_FAILED)
            raise ServiceError(failure.code, "STAGE_FAILED", f"{stage_name(status.stage)}: {failure.message}",
                               "gateway", {"stage": stage_name(status.stage), "service": definition.service})

    def _finish(self, ctx: OperationContext, run: gw.Run, index: int, status: gw.StageStatus, state: int, *,
                skip: str = "") -> None:
        status.state = state
        if skip:
            status.skip_reason = skip
        status.end_time.CopyFrom(now())
        word = {State.OPERATION_STATE_SKIPPED: "skipped", State.OPERATION_STATE_SUCCEEDED: "succeeded"}.get(
            state, "failed")
        message = f"{stage_name(status.stage)} {word}" + (f": {skip}" if skip else "")
        self._event(run, status, message)
        self._progress(ctx, run, index, 1.0, message)
        log.info("stage %s", message)


def _unpack(packed: object) -> pb_message.Message:
    cls = symbol_database.Default().GetSymbol(packed.TypeName())  # type: ignore[attr-defined]
    msg = cls()
    packed.Unpack(msg)  # type: ignore[attr-defined]
    return msg


def _artifact_refs(msg: pb_message.Message, depth: int = 0) -> list[common_pb2.ArtifactRef]:
    """Every ArtifactRef a stage response names (its outputs), in field order."""
    out: list[common_pb2.ArtifactRef] = []
    if isinstance(msg, common_pb2.ArtifactRef):
        return [msg] if msg.key else []
    if depth > 4:
        return out
    for fd, value in msg.ListFields():
        if fd.message_type is None:
            continue
        items = value if fd.is_repeated else [value]
        for item in items:
            if isinstance(item, pb_message.Message):
                out.extend(_artifact_refs(item, depth + 1))
    return out


def default_stages(bridge: gw.Bridge, has_images: bool) -> list[int]:
    """Stages a run performs when its spec names none."""
    stages = [s.stage for s in STAGES]
    if not bridge.HasField("synthetic_twin"):
        stages = [s for s in stages if s not in (Stage.PIPELINE_STAGE_GENERATE_TWIN,
                                                  Stage.PIPELINE_STAGE_SIMULATE_CAPTURE,
                                                  Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD)]
    if not len(bridge.geometry.region.vertices) and not bridge.HasField("synthetic_twin") and has_images:
        stages = [s for s in stages if s not in (Stage.PIPELINE_STAGE_PLAN_FLIGHT, Stage.PIPELINE_STAGE_EVALUATE_PLAN)]
    return stages
