"""The agency-facing gRPC front: bridgeinspect.gateway.v1 services over the same functions as the HTTP API.

Authentication is one layer for the whole port: the server's interceptor (core.server) refuses every call
but health and reflection without a valid API key, before any handler runs, and the shared Operations
servicers show a key only its tenant's operations. The servicers below resolve the same key to the caller's
tenant (cached by Tenancy) and pass it to the resource functions, which scope every name to it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import grpc
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import timestamp_pb2

from bridgeinspect.core.operations import OperationManager
from bridgeinspect.core.server import metadata_of
from bridgeinspect.gateway import artifacts, pins, resources, runs, uploads
from bridgeinspect.gateway.events import EventFeed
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


class BridgeServicer(_Tenanted, gw_grpc.BridgeServiceServicer):
    def CreateBridge(self, request: gw.CreateBridgeRequest, context: grpc.ServicerContext
                     ) -> gw.CreateBridgeResponse:
        return resources.create_bridge(self.gctx, self.tenant(context), request)

    def GetBridge(self, request: gw.GetBridgeRequest, context: grpc.ServicerContext
                  ) -> gw.GetBridgeResponse:
        return resources.get_bridge(self.gctx, self.tenant(context), request)

    def ListBridges(self, request: gw.ListBridgesRequest, context: grpc.ServicerContext
                    ) -> gw.ListBridgesResponse:
        return resources.list_bridges(self.gctx, self.tenant(context), request)

    def UpdateBridge(self, request: gw.UpdateBridgeRequest, context: grpc.ServicerContext
                     ) -> gw.UpdateBridgeResponse:
        return resources.update_bridge(self.gctx, self.tenant(context), request)

    def DeleteBridge(self, request: gw.DeleteBridgeRequest, context: grpc.ServicerContext
                     ) -> gw.DeleteBridgeResponse:
        return resources.delete_bridge(self.gctx, self.tenant(context), request)


class InspectionServicer(_Tenanted, gw_grpc.InspectionServiceServicer):
    def CreateInspection(self, request: gw.CreateInspectionRequest, context: grpc.ServicerContext
                         ) -> gw.CreateInspectionResponse:
        return resources.create_inspection(self.gctx, self.tenant(context), request)

    def GetInspection(self, request: gw.GetInspectionRequest, context: grpc.ServicerContext
                      ) -> gw.GetInspectionResponse:
        return resources.get_inspection(self.gctx, self.tenant(context), request)

    def ListInspections(self, request: gw.ListInspectionsRequest, context: grpc.ServicerContext
                        ) -> gw.ListInspectionsResponse:
        return resources.list_inspections(self.gctx, self.tenant(context), request)

    def UpdateInspection(self, request: gw.UpdateInspectionRequest, context: grpc.ServicerContext
                         ) -> gw.UpdateInspectionResponse:
        return resources.update_inspection(self.gctx, self.tenant(context), request)

    def DeleteInspection(self, request: gw.DeleteInspectionRequest, context: grpc.ServicerContext
                         ) -> gw.DeleteInspectionResponse:
        return resources.delete_inspection(self.gctx, self.tenant(context), request)


class UploadServicer(_Tenanted, gw_grpc.UploadServiceServicer):
    def CreateUpload(self, request: gw.CreateUploadRequest, context: grpc.ServicerContext
                     ) -> gw.CreateUploadResponse:
        return uploads.create_upload(self.gctx, self.tenant(context), request)

    def GetUpload(self, request: gw.GetUploadRequest, context: grpc.ServicerContext
                  ) -> gw.GetUploadResponse:
        return uploads.get_upload(self.gctx, self.tenant(context), request)

    def CommitUpload(self, request: gw.CommitUploadRequest, context: grpc.ServicerContext
                     ) -> gw.CommitUploadResponse:
        return uploads.commit_upload(self.gctx, self.tenant(context), request)

    def ListUploads(self, request: gw.ListUploadsRequest, context: grpc.ServicerContext
                    ) -> gw.ListUploadsResponse:
        return uploads.list_uploads(self.gctx, self.tenant(context), request)


class RunServicer(_Tenanted, gw_grpc.RunServiceServicer):
    def __init__(self, gctx: GatewayContext, ops: OperationManager) -> None:
        super().__init__(gctx)
        self.ops = ops

    def CreateRun(self, request: gw.CreateRunRequest, context: grpc.ServicerContext
                  ) -> lro.Operation:
        return runs.create_run(self.gctx, self.ops, self.tenant(context), request)

    def GetRun(self, request: gw.GetRunRequest, context: grpc.ServicerContext) -> gw.GetRunResponse:
        return runs.get_run(self.gctx, self.tenant(context), request)

    def ListRuns(self, request: gw.ListRunsRequest, context: grpc.ServicerContext
                 ) -> gw.ListRunsResponse:
        return runs.list_runs(self.gctx, self.tenant(context), request)

    def CancelRun(self, request: gw.CancelRunRequest, context: grpc.ServicerContext
                  ) -> gw.CancelRunResponse:
        return runs.cancel_run(self.gctx, self.ops, self.tenant(context), request)

    def WatchInspectionEvents(self, request: gw.WatchInspectionEventsRequest,
                              context: grpc.ServicerContext) -> Iterator[gw.WatchInspectionEventsResponse]:
        tenant = self.tenant(context)
        require_in_tenant(tenant, request.inspection, what="inspection", field="inspection")
        resources.get_inspection_doc(self.gctx, tenant, request.inspection)
        if self.gctx.bus is None:
            return
        heartbeat = request.heartbeat_interval.seconds if request.HasField("heartbeat_interval") else 15
        heartbeat = max(1, heartbeat)
        stop = threading.Event()
        context.add_callback(stop.set)
        feed = EventFeed(self.gctx.bus, request.inspection, kinds=set(request.kinds),
                         services=set(request.services))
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


class ArtifactServicer(_Tenanted, gw_grpc.ArtifactServiceServicer):
    def ListArtifacts(self, request: gw.ListArtifactsRequest, context: grpc.ServicerContext
                      ) -> gw.ListArtifactsResponse:
        return artifacts.list_artifacts(self.gctx, self.tenant(context), request)

    def GetArtifact(self, request: gw.GetArtifactRequest, context: grpc.ServicerContext
                    ) -> gw.GetArtifactResponse:
        return artifacts.get_artifact(self.gctx, self.tenant(context), request)


class PinServicer(_Tenanted, gw_grpc.PinServiceServicer):
    def CreatePin(self, request: gw.CreatePinRequest, context: grpc.ServicerContext
                  ) -> gw.CreatePinResponse:
        return pins.create_pin(self.gctx, self.tenant(context), request)

    def GetPin(self, request: gw.GetPinRequest, context: grpc.ServicerContext) -> gw.GetPinResponse:
        return pins.get_pin(self.gctx, self.tenant(context), request)

    def ListPins(self, request: gw.ListPinsRequest, context: grpc.ServicerContext
                 ) -> gw.ListPinsResponse:
        return pins.list_pins(self.gctx, self.tenant(context), request)

    def UpdatePin(self, request: gw.UpdatePinRequest, context: grpc.ServicerContext
                  ) -> gw.UpdatePinResponse:
        return pins.update_pin(self.gctx, self.tenant(context), request)

    def DeletePin(self, request: gw.DeletePinRequest, context: grpc.ServicerContext
                  ) -> gw.DeletePinResponse:
        return pins.delete_pin(self.gctx, self.tenant(context), request)


def add_gateway_services(server: grpc.Server, gctx: GatewayContext, ops: OperationManager) -> tuple[str, ...]:
    """Register the six gateway services; returns their full names."""
    gw_grpc.add_BridgeServiceServicer_to_server(BridgeServicer(gctx), server)
    gw_grpc.add_InspectionServiceServicer_to_server(InspectionServicer(gctx), server)
    gw_grpc.add_UploadServiceServicer_to_server(UploadServicer(gctx), server)
    gw_grpc.add_RunServiceServicer_to_server(RunServicer(gctx, ops), server)
    gw_grpc.add_ArtifactServiceServicer_to_server(ArtifactServicer(gctx), server)
    gw_grpc.add_PinServiceServicer_to_server(PinServicer(gctx), server)
    return tuple(gw.DESCRIPTOR.services_by_name[n].full_name for n in SERVICE_NAMES)
