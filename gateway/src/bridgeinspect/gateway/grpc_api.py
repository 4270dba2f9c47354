"""The agency-facing gRPC front: bridgeinspect.gateway.v1 services over the same functions as the HTTP API."""

from __future__ import annotations

import functools
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import grpc
from google.protobuf import timestamp_pb2

from bridgeinspect.core.operations import OperationManager
from bridgeinspect.gateway import artifacts, resources, runs, uploads
from bridgeinspect.gateway.events import EventFeed
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.tenancy import require_in_tenant, unauthenticated
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.gateway.v1 import gateway_pb2_grpc as gw_grpc


def api_key_of(metadata: Any) -> str:
    """The API key from "x-api-key" or "authorization: Bearer ..." metadata."""
    md = {k.lower(): v for k, v in (metadata or ())}
    if md.get("x-api-key"):
        return str(md["x-api-key"])
    auth = str(md.get("authorization", ""))
    return auth[7:].strip() if auth.lower().startswith("bearer ") else ""


def _tenant(gctx: GatewayContext, context: grpc.ServicerContext) -> str:
    key = api_key_of(context.invocation_metadata())
    if not key:
        raise unauthenticated()
    return gctx.tenancy.authenticate(key)


def _bind(gctx: GatewayContext, fn: Callable[..., Any], *extra: Any) -> Callable[..., Any]:
    def method(self: Any, request: Any, context: grpc.ServicerContext) -> Any:
        return fn(gctx, *extra, _tenant(gctx, context), request)

    return method


def _servicer(base: type, gctx: GatewayContext, methods: dict[str, tuple[Callable[..., Any], tuple[Any, ...]]]) -> Any:
    attrs = {name: _bind(gctx, fn, *extra) for name, (fn, extra) in methods.items()}
    return type(f"{base.__name__}Impl", (base,), attrs)()


def add_gateway_services(server: grpc.Server, gctx: GatewayContext, ops: OperationManager) -> tuple[str, ...]:
    """Register the five gateway services; returns their full names."""
    gw_grpc.add_BridgeServiceServicer_to_server(_servicer(gw_grpc.BridgeServiceServicer, gctx, {
        "CreateBridge": (resources.create_bridge, ()), "GetBridge": (resources.get_bridge, ()),
        "ListBridges": (resources.list_bridges, ()), "UpdateBridge": (resources.update_bridge, ()),
        "DeleteBridge": (resources.delete_bridge, ()),
    }), server)
    gw_grpc.add_InspectionServiceServicer_to_server(_servicer(gw_grpc.InspectionServiceServicer, gctx, {
        "CreateInspection": (resources.create_inspection, ()), "GetInspection": (resources.get_inspection, ()),
        "ListInspections": (resources.list_inspections, ()),
        "UpdateInspection": (resources.update_inspection, ()),
        "DeleteInspection": (resources.delete_inspection, ()),
    }), server)
    gw_grpc.add_UploadServiceServicer_to_server(_servicer(gw_grpc.UploadServiceServicer, gctx, {
        "CreateUpload": (uploads.create_upload, ()), "GetUpload": (uploads.get_upload, ()),
        "CommitUpload": (uploads.commit_upload, ()), "ListUploads": (uploads.list_uploads, ()),
    }), server)
    run_servicer = _servicer(gw_grpc.RunServiceServicer, gctx, {
        "CreateRun": (runs.create_run, (ops,)), "GetRun": (runs.get_run, ()), "ListRuns": (runs.list_runs, ()),
        "CancelRun": (runs.cancel_run, (ops,)),
    })
    run_servicer.WatchInspectionEvents = functools.partial(watch_inspection_events, gctx)  # type: ignore[attr-defined]
    gw_grpc.add_RunServiceServicer_to_server(run_servicer, server)
    gw_grpc.add_ArtifactServiceServicer_to_server(_servicer(gw_grpc.ArtifactServiceServicer, gctx, {
        "ListArtifacts": (artifacts.list_artifacts, ()), "GetArtifact": (artifacts.get_artifact, ()),
    }), server)
    return tuple(gw.DESCRIPTOR.services_by_name[n].full_name
                 for n in ("BridgeService", "InspectionService", "UploadService", "RunService", "ArtifactService"))


def watch_inspection_events(gctx: GatewayContext, request: gw.WatchInspectionEventsRequest,
                            context: grpc.ServicerContext) -> Iterator[gw.WatchInspectionEventsResponse]:
    tenant = _tenant(gctx, context)
    require_in_tenant(tenant, request.inspection, what="inspection", field="inspection")
    resources.get_inspection_doc(gctx, tenant, request.inspection)
    if gctx.bus is None:
        return
    heartbeat = request.heartbeat_interval.seconds if request.HasField("heartbeat_interval") else 15
    heartbeat = max(1, heartbeat)
    stop = threading.Event()
    context.add_callback(stop.set)
    feed = EventFeed(gctx.bus, request.inspection, kinds=set(request.kinds), services=set(request.services))
    try:
        last = time.monotonic()
        while not stop.is_set():
            event = feed.get(timeout_s=0.5)
            if event is not None:
                last = time.monotonic()
                yield event
            elif time.monotonic() - last >= heartbeat:
                last = time.monotonic()
                beat = timestamp_pb2.Timestamp()
                beat.GetCurrentTime()
                yield gw.WatchInspectionEventsResponse(heartbeat_time=beat, inspection=request.inspection)
    finally:
        feed.close()
