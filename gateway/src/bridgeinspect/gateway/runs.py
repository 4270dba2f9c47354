"""Runs of an inspection: create (a long-running operation of the gateway), get, list, cancel."""

from __future__ import annotations

import grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import duration_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.names import valid_id
from bridgeinspect.core.operations import OperationManager
from bridgeinspect.core.validation import Violations, check_request
from bridgeinspect.gateway import records, storage_usage
from bridgeinspect.gateway.limits import exhausted
from bridgeinspect.gateway.pipeline import BY_STAGE, ORDER, default_stages
from bridgeinspect.gateway.resources import (
    GatewayContext,
    check_common,
    check_id,
    get_bridge_doc,
    get_inspection_doc,
    new_id,
    now,
)
from bridgeinspect.gateway.tenancy import SERVICE
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

# One empty object per run that may still be pending or running, keyed by the run's name, so a tenant's
# entries share a prefix; entries of finished or deleted runs are dropped when the tenant's count is taken.
ACTIVE_RUNS = "_gateway/active-runs/"
_ACTIVE_STATES = (common_pb2.OPERATION_STATE_UNSPECIFIED, common_pb2.OPERATION_STATE_PENDING,
                  common_pb2.OPERATION_STATE_RUNNING)


def active_runs(ctx: GatewayContext, tenant: str) -> list[str]:
    """The tenant's runs still pending or running (its index entries, pruned of finished runs)."""
    out = []
    for key in list(ctx.store.list(f"{ACTIVE_RUNS}tenants/{tenant}/")):
        run = records.load(ctx.store, gw.Run, key[len(ACTIVE_RUNS):])
        if run is None or run.state not in _ACTIVE_STATES:
            ctx.store.delete(key)
        else:
            out.append(run.name)
    return out


def _check_run_quota(ctx: GatewayContext, tenant: str) -> None:
    """RESOURCE_EXHAUSTED when the tenant already has max_tenant_concurrent_runs runs unfinished.

    Two runs created at the same instant may both pass (a soft limit): the count is read, not reserved.
    """
    limit = ctx.settings.max_tenant_concurrent_runs
    active = active_runs(ctx, tenant)
    if len(active) >= limit:
        raise exhausted("TENANT_CONCURRENT_RUNS", "max_tenant_concurrent_runs", limit,
                        f"the tenant has {len(active)} runs pending or running; wait for one to finish or "
                        "cancel one", retry_after_s=30, active_runs=str(len(active)))


MAX_STAGE_DEADLINE_S = 24 * 3600
MAX_DEADLINE_RETRIES = 10


def _check_deadlines(v: Violations, spec: gw.RunSpec) -> None:
    """RunSpec.stage_deadline(s): each between 1 s and 24 h, each stage once, retries 0..10."""
    def check(field: str, d: duration_pb2.Duration) -> None:
        seconds = d.ToTimedelta().total_seconds()
        if not 1.0 <= seconds <= MAX_STAGE_DEADLINE_S:
            v.add(field, f"must be between 1 s and {MAX_STAGE_DEADLINE_S} s (got {seconds:g} s)")

    if spec.HasField("stage_deadline"):
        check("run.spec.stage_deadline", spec.stage_deadline)
    if not 0 <= spec.stage_deadline_retries <= MAX_DEADLINE_RETRIES:
        v.add("run.spec.stage_deadline_retries", f"must be between 0 and {MAX_DEADLINE_RETRIES}")
    seen: set[int] = set()
    for i, item in enumerate(spec.stage_deadlines):
        if item.stage not in BY_STAGE:
            v.add(f"run.spec.stage_deadlines[{i}].stage", "unknown pipeline stage")
        elif item.stage in seen:
            v.add(f"run.spec.stage_deadlines[{i}].stage", "each stage at most once")
        seen.add(item.stage)
        check(f"run.spec.stage_deadlines[{i}].deadline", item.deadline)


def create_run(ctx: GatewayContext, ops: OperationManager, tenant: str, req: gw.CreateRunRequest) -> lro.Operation:
    inspection = get_inspection_doc(ctx, tenant, req.parent)
    if inspection.state == gw.INSPECTION_STATE_ARCHIVED:
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "INSPECTION_ARCHIVED",
                           f"{inspection.name} is archived", SERVICE)
    v = check_request(req, service=SERVICE)
    check_id(v, "run_id", req.run_id)
    check_common(v, "run", req.run)
    for i, stage in enumerate(req.run.spec.stages):
        if stage not in BY_STAGE:
            v.add(f"run.spec.stages[{i}]", "unknown pipeline stage")
    _check_deadlines(v, req.run.spec)
    spec = req.run.spec
    if spec.capture_path not in gw.CapturePath.values():
        v.add("run.spec.capture_path", "unknown capture path")
    elif spec.capture_along_flight_plan and spec.capture_path == gw.CAPTURE_PATH_BUILT_IN:
        v.add("run.spec.capture_path", "CAPTURE_PATH_BUILT_IN contradicts capture_along_flight_plan = true")
    for i, upload in enumerate(req.run.spec.uploads):
        # Another tenant's or inspection's upload is refused by name before anything is read.
        prefix, _, upload_id = upload.partition(f"{inspection.name}/uploads/")
        if prefix or not valid_id(upload_id):
            v.add(f"run.spec.uploads[{i}]", "must be an upload of this inspection")
    v.raise_if_any()
    if req.request_id:
        replay = f"_gateway/requests/{tenant}/run/{req.request_id}"
        if ctx.store.exists(replay):
            run = records.load(ctx.store, gw.Run, ctx.store.get_bytes(replay).decode())
            if run is not None:
                return ops.get(run.operation)
    if inspection.state == gw.INSPECTION_STATE_PROCESSING and inspection.latest_run:
        latest = records.load(ctx.store, gw.Run, inspection.latest_run)
        if latest is not None and latest.state in (common_pb2.OPERATION_STATE_PENDING,
                                                   common_pb2.OPERATION_STATE_RUNNING):
            raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "RUN_IN_PROGRESS",
                               f"{latest.name} is still running; wait for it or cancel it", SERVICE,
                               {"run": latest.name})
    bridge = get_bridge_doc(ctx, tenant, inspection.name.rsplit("/inspections/", 1)[0])
    _check_run_quota(ctx, tenant)
    storage_usage.check(ctx.store, tenant, ctx.settings.max_tenant_storage_bytes, 0, what="a run's artifacts")
    run = gw.Run()
    run.CopyFrom(req.run)
    run.name = f"{inspection.name}/runs/{req.run_id or new_id()}"
    if records.load(ctx.store, gw.Run, run.name) is not None:
        raise ServiceError(grpc.StatusCode.ALREADY_EXISTS, "RUN_EXISTS", f"{run.name} exists", SERVICE)
    stages = sorted(run.spec.stages, key=ORDER.__getitem__) or default_stages(bridge, inspection.image_count > 0)
    del run.stages[:]
    for stage in stages:
        run.stages.add(stage=stage, state=common_pb2.OPERATION_STATE_PENDING, service=BY_STAGE[stage].service)
    run.state = common_pb2.OPERATION_STATE_PENDING
    run.create_time.CopyFrom(now())
    records.save(ctx.store, run)
    ctx.store.put_bytes(b"", f"{ACTIVE_RUNS}{run.name}", media_type="text/plain")
    op = ops.start(gw.CreateRunRequest(parent=req.parent, run=gw.Run(name=run.name)),
                   inspection=inspection.name, request_id=req.request_id,
                   initial_metadata=gw.RunMetadata(run=run.name, stages=run.stages,
                                                   stages_total=len(run.stages)))
    run.operation = op.name
    records.save(ctx.store, run)
    if req.request_id:
        ctx.store.put_bytes(run.name.encode(), f"_gateway/requests/{tenant}/run/{req.request_id}",
                            media_type="text/plain")
    return ops.get(op.name)


def get_run_doc(ctx: GatewayContext, tenant: str, name: str) -> gw.Run:
    return records.get_owned(ctx.store, tenant, gw.Run, name, what="run")


def get_run(ctx: GatewayContext, tenant: str, req: gw.GetRunRequest) -> gw.GetRunResponse:
    return gw.GetRunResponse(run=get_run_doc(ctx, tenant, req.name))


def list_runs(ctx: GatewayContext, tenant: str, req: gw.ListRunsRequest) -> gw.ListRunsResponse:
    get_inspection_doc(ctx, tenant, req.parent)
    runs, token, total = records.list_children(ctx.store, gw.Run, req.parent, "runs", req.page_size,
                                               req.page_token)
    return gw.ListRunsResponse(runs=runs, next_page_token=token, total_size=total)


def cancel_run(ctx: GatewayContext, ops: OperationManager, tenant: str, req: gw.CancelRunRequest
               ) -> gw.CancelRunResponse:
    run = get_run_doc(ctx, tenant, req.name)
    if run.operation:
        ops.cancel(run.operation)
    return gw.CancelRunResponse(run=get_run_doc(ctx, tenant, req.name))
