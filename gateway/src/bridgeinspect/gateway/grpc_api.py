"""The agency-facing gRPC front: bridgeinspect.gateway.v1 services over the same functions as the HTTP API.

Authentication is one layer for the whole port: the server's interceptor (core.server) refuses every call
but health and reflection without a valid API key, before any handler runs, and the shared Operations
servicers show a key only its tenant's operations. The servicers below resolve the same key to the caller's
tenant (cached by Tenancy) and pass it to the resource functions, which scope every name to it.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterator
from typing import TypeVar

import grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import message as pb_message

from bridgeinspect.core.operations import OperationManager
from bridgeinspect.core.server import metadata_of
from bridgeinspect.gateway import artifacts, pins, resources, runs, uploads
from bridgeinspect.gateway.events import EventFeed, check_last_event_id, newest_event_id, watch_stream
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.tenancy import require_in_tenant
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.gateway.v1 import gateway_pb2_grpc as gw_grpc

SERVICE_NAMES = ("BridgeService", "InspectionService", "UploadService", "RunService", "ArtifactService",
                 "PinService")


class _Tenanted:
    """Base of the gateway's servicers: the caller's tenant from its API key."""

    def __init__(self, gctx: GatewayContext) -> None:
        self.gctx = gctx

    def tenant(self, context: grpc.ServicerContext) -> str:
        return self.gctx.tenancy.authenticate_headers(metadata_of(context))


Req = TypeVar("Req", bound=pb_message.Message)
Resp = TypeVar("Resp", bound=pb_message.Message)


def tenanted(fn: Callable[[GatewayContext, str, Req], Resp]
             ) -> Callable[[_Tenanted, Req, grpc.ServicerContext], Resp]:
    """An RPC method over a resource function: the caller's tenant from its API key, then `fn`."""

    def method(self: _Tenanted, request: Req, context: grpc.ServicerContext) -> Resp:
        return fn(self.gctx, self.tenant(context), request)

    method.__doc__ = fn.__doc__
    return method


class BridgeServicer(_Tenanted, gw_grpc.BridgeServiceServicer):
    CreateBridge = tenanted(resources.create_bridge)
    GetBridge = tenanted(resources.get_bridge)
    ListBridges = tenanted(resources.list_bridges)
    UpdateBridge = tenanted(resources.update_bridge)
    DeleteBridge = tenanted(resources.delete_bridge)


class InspectionServicer(_Tenanted, gw_grpc.InspectionServiceServicer):
    CreateInspection = tenanted(resources.create_inspection)
    GetInspection = tenanted(resources.get_inspection)
    ListInspections = tenanted(resources.list_inspections)
    UpdateInspection = tenanted(resources.update_inspection)
    DeleteInspection = tenanted(resources.delete_inspection)


class UploadServicer(_Tenanted, gw_grpc.UploadServiceServicer):
    CreateUpload = tenanted(uploads.create_upload)
    GetUpload = tenanted(uploads.get_upload)
    CommitUpload = tenanted(uploads.commit_upload)
    ListUploads = tenanted(uploads.list_uploads)


class RunServicer(_Tenanted, gw_grpc.RunServiceServicer):
    def __init__(self, gctx: GatewayContext, ops: OperationManager) -> None:
        super().__init__(gctx)
        self.ops = ops

    def CreateRun(self, request: gw.CreateRunRequest, context: grpc.ServicerContext
                  ) -> lro.Operation:
        return runs.create_run(self.gctx, self.ops, self.tenant(context), request)

    GetRun = tenanted(runs.get_run)
    ListRuns = tenanted(runs.list_runs)

    def CancelRun(self, request: gw.CancelRunRequest, context: grpc.ServicerContext
                  ) -> gw.CancelRunResponse:
        return runs.cancel_run(self.gctx, self.ops, self.tenant(context), request)

    def WatchInspectionEvents(self, request: gw.WatchInspectionEventsRequest,
                              context: grpc.ServicerContext) -> Iterator[gw.WatchInspectionEventsResponse]:
        tenant = self.tenant(context)
        require_in_tenant(tenant, request.inspection, what="inspection", field="inspection")
        resources.get_inspection_doc(self.gctx, tenant, request.inspection)
        last = check_last_event_id(request.resume_after_event_id, "resume_after_event_id")
        if self.gctx.bus is None:
            return
        heartbeat = request.heartbeat_interval.seconds if request.HasField("heartbeat_interval") else 15
        heartbeat = max(1, heartbeat)
        # Where the stored run events start: after the client's last one, from the oldest, or from now.
        if not last and not request.replay_stored_events:
            last = newest_event_id(self.gctx.store, request.inspection)
        stop = threading.Event()
        context.add_callback(stop.set)
        feed = EventFeed(self.gctx.bus, request.inspection, kinds=set(request.kinds),
                         services=set(request.services))
        try:
            yield from watch_stream(self.gctx.store, feed, last_id=last, heartbeat_s=heartbeat,
                                    stopped=stop.is_set)
        finally:
            feed.close()


class ArtifactServicer(_Tenanted, gw_grpc.ArtifactServiceServicer):
    ListArtifacts = tenanted(artifacts.list_artifacts)
    GetArtifact = tenanted(artifacts.get_artifact)


class PinServicer(_Tenanted, gw_grpc.PinServiceServicer):
    CreatePin = tenanted(pins.create_pin)
    GetPin = tenanted(pins.get_pin)
    ListPins = tenanted(pins.list_pins)
    UpdatePin = tenanted(pins.update_pin)
    DeletePin = tenanted(pins.delete_pin)


def add_gateway_services(server: grpc.Server, gctx: GatewayContext, ops: OperationManager) -> tuple[str, ...]:
    """Register the six gateway services; returns their full names."""
    gw_grpc.add_BridgeServiceServicer_to_server(BridgeServicer(gctx), server)
    gw_grpc.add_InspectionServiceServicer_to_server(InspectionServicer(gctx), server)
    gw_grpc.add_UploadServiceServicer_to_server(UploadServicer(gctx), server)
    gw_grpc.add_RunServiceServicer_to_server(RunServicer(gctx, ops), server)
    gw_grpc.add_ArtifactServiceServicer_to_server(ArtifactServicer(gctx), server)
    gw_grpc.add_PinServiceServicer_to_server(PinServicer(gctx), server)
    return tuple(gw.DESCRIPTOR.services_by_name[n].full_name for n in SERVICE_NAMES)
