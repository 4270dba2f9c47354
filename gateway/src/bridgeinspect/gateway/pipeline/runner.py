"""The pipeline runner: chains the stages of a run through the services' gRPC operations.

A run is a long-running operation of the gateway. Its state lives in the run document in the object store
(stage by stage: the service operation it started, the outputs it produced), so a gateway restarted mid-run
resumes the run: finished stages are not repeated, a stage whose service operation is still running is
re-attached, and one whose operation was interrupted starts again. Each stage's request is built from the
bridge, the inspection's images and earlier stages' responses; a stage whose inputs are absent, or whose
service answers UNIMPLEMENTED, is recorded as skipped with the reason, never faked.
"""

from __future__ import annotations

import logging
import threading
import time
import uuid
from collections.abc import Callable

import grpc
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import any_pb2, duration_pb2, symbol_database
from google.protobuf import message as pb_message

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError, from_rpc_error, from_status
from bridgeinspect.core.operations import OperationCancelled, OperationContext
from bridgeinspect.events.v1 import events_pb2
from bridgeinspect.gateway import records, storage_usage
from bridgeinspect.gateway.events import store_run_event
from bridgeinspect.gateway.pins import report_pins
from bridgeinspect.gateway.pipeline.inputs import Fail, Skip, StageInputs
from bridgeinspect.gateway.pipeline.stages import BY_STAGE, StageDef, stage_name
from bridgeinspect.gateway.resources import GatewayContext, now, set_inspection_fields
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

log = logging.getLogger(__name__)
State = common_pb2.OperationState
Stage = gw.PipelineStage
DONE_STATES = {State.OPERATION_STATE_SUCCEEDED, State.OPERATION_STATE_SKIPPED}


def _stage_request_id(run: str, stage: int, attempt: int) -> str:
    """Deterministic per run, stage and attempt, so a resumed runner re-attaches instead of duplicating."""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"{run}#{stage}#{attempt}"))


class PipelineRunner:
    """Runs one pipeline run to its end (an operation handler of the gateway)."""

    def __init__(self, gctx: GatewayContext, channels: Callable[[str], grpc.Channel]) -> None:
        self.g = gctx
        self.channels = channels
        # Times each (run, stage) passed its deadline in this process (a resumed run starts counting again).
        self._deadline_hits: dict[tuple[str, int], int] = {}

    # -- persistence and events ---------------------------------------------------------------------------
    def _save(self, run: gw.Run, ctx: OperationContext) -> None:
        records.save(self.g.store, run)
        meta = _run_metadata(ctx)
        meta.run = run.name
        del meta.stages[:]
        meta.stages.extend(run.stages)
        meta.stages_total = len(run.stages)
        meta.stages_done = sum(1 for s in run.stages if s.state in DONE_STATES)

    def _event(self, run: gw.Run, status: gw.StageStatus, message: str) -> None:
        inspection = run.name.rsplit("/runs/", 1)[0]
        event = events_pb2.RunEvent(run=run.name, stage=stage_name(status.stage), stage_state=status.state,
                                    progress=run.progress, message=message, event_time=now())
        store_run_event(self.g.store, inspection, event)  # first: what the SSE feed replays (gateway.events)
        if self.g.bus is not None:
            self.g.bus.publish_event(service="gateway", event="run", inspection=inspection, message=event)

    def _progress(self, ctx: OperationContext, run: gw.Run, index: int, inner: float, message: str) -> None:
        total = max(1, len(run.stages))
        percent = 100.0 * (index + max(0.0, min(1.0, inner))) / total
        run.progress.CopyFrom(common_pb2.Progress(stage=stage_name(run.stages[index].stage), percent=percent,
                                                  message=message, stage_done=index, stage_total=total))
        _run_metadata(ctx).current_stage = run.stages[index].stage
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
        fresh = {"simulated_image_count": 0} if ctx.attempt == 1 else {}  # a resumed run keeps its count
        set_inspection_fields(self.g, inspection_name, state=gw.INSPECTION_STATE_PROCESSING, latest_run=run.name,
                              **fresh)
        images = self._images(inspection_name, run.spec)
        inputs = StageInputs(inspection=inspection, bridge=bridge, spec=run.spec, images=images,
                             stages=tuple(s.stage for s in run.stages),
                             pins=report_pins(self.g, inspection_name))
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
            # The inspection first: a client that sees the run finished then finds its inspection settled.
            set_inspection_fields(self.g, inspection_name, state=gw.INSPECTION_STATE_FAILED)
            records.save(self.g.store, run)
            raise
        run.state = State.OPERATION_STATE_SUCCEEDED
        run.end_time.CopyFrom(now())
        run.progress.percent = 100.0
        report = inputs.outputs.report()
        if report is not None and report.HasField("pdf"):
            run.report.CopyFrom(report.pdf)
        set_inspection_fields(self.g, inspection_name, state=gw.INSPECTION_STATE_COMPLETED)
        self._save(run, ctx)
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
        if isinstance(built, Fail):
            err = ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "STAGE_INPUT_MISSING", built.reason, "gateway",
                               {"stage": stage_name(status.stage)})
            status.error.CopyFrom(err.to_status())
            self._finish(ctx, run, index, status, State.OPERATION_STATE_FAILED)
            raise ServiceError(err.code, "STAGE_FAILED", f"{stage_name(status.stage)}: {built.reason}", "gateway",
                               {"stage": stage_name(status.stage), "service": definition.service})
        # Every stage request carries its inspection (events, artifact prefix) and an idempotency key.
        setattr(built, "inspection", inputs.inspection.name)  # noqa: B010 - set on a Message of any stage
        setattr(built, "request_id", inputs.request_id)  # noqa: B010
        status.service = definition.service
        status.start_time.CopyFrom(now())
        try:
            op = self._call(ctx, definition, built, self._remaining(run.spec, status))
        except ServiceError as err:
            left = self._remaining(run.spec, status)
            if err.code == grpc.StatusCode.DEADLINE_EXCEEDED and left is not None and left <= 1.0:
                self._deadline_passed(ctx, run, index, status, definition, inputs)
                return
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

    def _call(self, ctx: OperationContext, definition: StageDef, request: pb_message.Message,
              remaining_s: float | None = None) -> lro.Operation:
        channel = self.channels(definition.service)
        method = channel.unary_unary(definition.grpc_method, request_serializer=type(request).SerializeToString,
                                     response_deserializer=lro.Operation.FromString)
        policy = definition.policy
        give_up = None if remaining_s is None else time.monotonic() + remaining_s
        for attempt in range(policy.call_attempts):
            timeout = policy.call_timeout_s
            if give_up is not None:
                timeout = max(0.1, min(timeout, give_up - time.monotonic()))
            try:
                op: lro.Operation = method(request, timeout=timeout)
                return op
            except grpc.RpcError as err:
                if _code(err) == grpc.StatusCode.UNAVAILABLE and attempt < policy.call_attempts - 1:
                    waited, wait_s = 0.0, (1 + attempt) * policy.backoff_s
                    while waited < wait_s:  # back off, but stay responsive to cancel
                        ctx.check_cancelled()
                        time.sleep(0.5)
                        waited += 0.5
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
        poll_s = definition.policy.poll_s
        wait = duration_pb2.Duration(seconds=max(1, int(poll_s)))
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
            remaining = self._remaining(run.spec, status)
            if remaining is not None and remaining <= 0:
                self._deadline_passed(ctx, run, index, status, definition, inputs)
                return
            call_timeout = poll_s + 30 if remaining is None else max(0.5, min(poll_s + 30, remaining))
            try:
                op = stub.WaitOperation(lro.WaitOperationRequest(name=status.operation, timeout=wait),
                                        timeout=call_timeout)
            except grpc.RpcError as err:
                if _code(err) in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED):
                    time.sleep(min(poll_s, remaining) if remaining is not None else poll_s)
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
                if status.stage == Stage.PIPELINE_STAGE_SIMULATE_CAPTURE:
                    capture = inputs.outputs.capture()
                    set_inspection_fields(self.g, inputs.inspection.name,
                                          simulated_image_count=len(capture.images) if capture else 0)
                status.ClearField("outputs")
                status.outputs.extend(_artifact_refs(inputs.outputs[status.stage]))
                # Indexed before the stage is saved as done, so a gateway restarted in between indexes it again.
                storage_usage.record_prefix(self.g.store, inputs.inspection.name,
                                            f"{inputs.inspection.name}/{definition.service}/"
                                            f"{status.operation.split('/', 1)[1]}/")
                self._finish(ctx, run, index, status, State.OPERATION_STATE_SUCCEEDED)
                return
            failure = from_status(op.error)
            if (failure.reason == "OPERATION_INTERRUPTED" and failure.metadata.get("retryable") == "true"
                    and status.attempt < definition.policy.reruns):
                status.state = State.OPERATION_STATE_PENDING  # the service restarted: run the stage again
                status.operation = ""
                self._save(run, ctx)
                self._run_stage(ctx, run, index, status, inputs)
                return
            status.error.CopyFrom(op.error)
            self._finish(ctx, run, index, status, State.OPERATION_STATE_FAILED)
            # A retryable failure of the stage (a restart, a full disk) leaves the run retryable too.
            retry = {"retryable": "true"} if failure.metadata.get("retryable") == "true" else {}
            raise ServiceError(failure.code, "STAGE_FAILED", f"{stage_name(status.stage)}: {failure.message}",
                               "gateway", {"stage": stage_name(status.stage), "service": definition.service,
                                           **retry})

    # -- deadlines ----------------------------------------------------------------------------------------
    @staticmethod
    def _deadline_s(spec: gw.RunSpec, stage: int) -> float | None:
        for item in spec.stage_deadlines:
            if item.stage == stage:
                return item.deadline.ToTimedelta().total_seconds()
        return spec.stage_deadline.ToTimedelta().total_seconds() if spec.HasField("stage_deadline") else None

    def _remaining(self, spec: gw.RunSpec, status: gw.StageStatus) -> float | None:
        """Seconds left of this attempt's deadline (from its start_time, so a resumed run keeps it), or None."""
        deadline = self._deadline_s(spec, status.stage)
        if deadline is None or not status.HasField("start_time"):
            return None
        return deadline - (time.time() - status.start_time.ToDatetime().timestamp())

    def _deadline_passed(self, ctx: OperationContext, run: gw.Run, index: int, status: gw.StageStatus,
                         definition: StageDef, inputs: StageInputs) -> None:
        """Cancel the late attempt's operation (best effort: its service may be frozen), then start the stage
        again while stage_deadline_retries allow, else fail it and the run, retryable, naming the deadline."""
        deadline = self._deadline_s(run.spec, status.stage) or 0.0
        name = stage_name(status.stage)
        if status.operation:
            threading.Thread(target=self._abandon, args=(definition, status.operation, inputs.inspection.name),
                             name=f"abandon-{status.operation}", daemon=True).start()
        hits = self._deadline_hits.get((run.name, status.stage), 0) + 1
        self._deadline_hits[(run.name, status.stage)] = hits
        late = status.operation or "the call that starts its operation"
        if hits <= run.spec.stage_deadline_retries:
            self._event(run, status, f"{name} passed its {deadline:g} s deadline ({late}); starting it again "
                                     f"(retry {hits} of {run.spec.stage_deadline_retries})")
            status.state = State.OPERATION_STATE_PENDING
            status.operation = ""
            self._save(run, ctx)
            self._run_stage(ctx, run, index, status, inputs)
            return
        late_err = ServiceError(grpc.StatusCode.DEADLINE_EXCEEDED, "STAGE_DEADLINE_EXCEEDED",
                                f"{name}: no result within its {deadline:g} s deadline after {hits} attempt(s) "
                                f"({late} was cancelled); the stage may be retried", "gateway",
                                {"stage": name, "service": definition.service, "deadline_s": f"{deadline:g}",
                                 "attempts": str(hits), "retryable": "true"})
        status.error.CopyFrom(late_err.to_status())
        self._finish(ctx, run, index, status, State.OPERATION_STATE_FAILED)
        raise late_err

    def _abandon(self, definition: StageDef, operation: str, inspection: str, give_up_s: float = 600.0) -> None:
        """Cancel a late attempt's operation until its service answers (it may be frozen), and discard what it
        wrote if it finished anyway: the run names only the attempt that replaced it."""
        stub = self._stub(definition.service)
        stop = time.monotonic() + give_up_s
        while time.monotonic() < stop:
            try:
                stub.CancelOperation(lro.CancelOperationRequest(name=operation), timeout=5)
                op = stub.GetOperation(lro.GetOperationRequest(name=operation), timeout=5)
            except grpc.RpcError:
                time.sleep(2.0)
                continue
            if op.done:
                if op.HasField("response"):  # it finished before the cancel reached it
                    prefix = f"{inspection}/{definition.service}/{operation.split('/', 1)[1]}/"
                    removed = self.g.store.delete_prefix(prefix)
                    log.info("discarded the outputs of late %s (%d objects)", operation, removed)
                return
            time.sleep(1.0)
        log.warning("gave up cancelling late %s after %.0f s", operation, give_up_s)

    def _finish(self, ctx: OperationContext, run: gw.Run, index: int, status: gw.StageStatus, state: State, *,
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


def _unpack(packed: any_pb2.Any) -> pb_message.Message:
    cls = symbol_database.Default().GetSymbol(packed.TypeName())
    msg: pb_message.Message = cls()
    packed.Unpack(msg)
    return msg


def _code(err: grpc.RpcError) -> grpc.StatusCode:
    """The status code of a failed call (every RpcError a channel raises is also a grpc.Call)."""
    code = getattr(err, "code", None)
    result = code() if callable(code) else None
    return result if isinstance(result, grpc.StatusCode) else grpc.StatusCode.UNKNOWN


def _run_metadata(ctx: OperationContext) -> gw.RunMetadata:
    meta = ctx.metadata
    assert isinstance(meta, gw.RunMetadata), type(meta)
    return meta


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
