"""HTTP routes of the tenant resources, one router per resource, over the same functions as the gRPC front.

Every route takes the caller's tenant through one dependency (`Tenant`, from x-api-key or a Bearer token);
the resource functions check each name built from the path against its AIP-122 grammar and the tenant
before anything reaches storage.
"""

from __future__ import annotations

import tempfile
from typing import Annotated, Any, TypeVar

import grpc
from fastapi import APIRouter, Body, Depends, FastAPI, Header, Query, Request, Security
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import RedirectResponse, Response, StreamingResponse
from fastapi.security import APIKeyHeader, HTTPBearer
from google.protobuf import field_mask_pb2, json_format
from google.protobuf import message as pb_message

from bridgeinspect.core.errors import ServiceError, bad_field
from bridgeinspect.core.operations import OperationManager
from bridgeinspect.gateway import artifacts, pins, resources, runs, uploads
from bridgeinspect.gateway.events import EventFeed, check_last_event_id, sse_stream
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.tenancy import SERVICE, require_in_tenant
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

M = TypeVar("M", bound=pb_message.Message)
L = TypeVar("L", bound=pb_message.Message)

SPOOL_BYTES = 1024 * 1024
MAX_PAGE_SIZE = 1000
API_KEY = APIKeyHeader(name="x-api-key", auto_error=False, description="The tenant's API key.")
BEARER = HTTPBearer(auto_error=False, description="The tenant's API key as a Bearer token.")
# AIP-158: negative sizes are refused (400 naming page_size); sizes over the maximum are coerced to it.
PageSize = Annotated[int, Query(ge=0, description="Most items to return; 0 means the default; at most 1,000 "
                                                  "(larger values are coerced).")]
INSPECTION = "/v1/tenants/{tenant}/bridges/{bridge}/inspections/{inspection}"


def to_json(msg: pb_message.Message) -> dict[str, Any]:
    return json_format.MessageToDict(msg, preserving_proto_field_name=True)


def parse(body: dict[str, Any] | None, cls: type[M], field: str) -> M:
    try:
        return json_format.ParseDict(body or {}, cls())
    except (json_format.ParseError, ValueError, TypeError) as exc:
        raise bad_field(field, f"is not a valid {cls.DESCRIPTOR.full_name}: {exc}", service=SERVICE) from None


def clamp_page(value: int) -> int:
    return min(value, MAX_PAGE_SIZE)


def page(cls: type[L], parent: str, page_size: int, page_token: str, **fields: str) -> L:
    """A List request (AIP-132) of `parent`, the page size coerced to the maximum (AIP-158)."""
    return cls(parent=parent, page_size=clamp_page(page_size), page_token=page_token, **fields)


def mask(update_mask: str) -> field_mask_pb2.FieldMask:
    return field_mask_pb2.FieldMask(paths=[p for p in update_mask.split(",") if p])


def insp_name(tenant: str, bridge: str, inspection: str) -> str:
    return f"tenants/{tenant}/bridges/{bridge}/inspections/{inspection}"


def caller_tenant(request: Request, _key: str | None = Security(API_KEY), _bearer: object = Security(BEARER)
                  ) -> str:
    """The caller's tenant from its API key (x-api-key or Bearer); UNAUTHENTICATED (401) otherwise, 429 past
    the tenant's rate limit."""
    gctx: GatewayContext = request.app.state.gateway
    return gctx.tenancy.admit_headers({k.lower(): v for k, v in request.headers.items()})


# The one dependency every tenant route takes.
Tenant = Annotated[str, Depends(caller_tenant)]


def inspection_path(tenant: str, bridge: str, inspection: str) -> str:
    """The resource name of the inspection a route's path names (the parent of its uploads, runs, ...)."""
    return insp_name(tenant, bridge, inspection)


# The one dependency of every route under an inspection.
InspectionPath = Annotated[str, Depends(inspection_path)]


def add_resource_routes(app: FastAPI, gctx: GatewayContext, ops: OperationManager) -> None:
    """Mount the bridge, inspection, upload, run, event and artifact routers on `app`."""
    app.state.gateway = gctx
    for router in (_bridges(gctx), _inspections(gctx), _uploads(gctx), _runs(gctx, ops), _events(gctx),
                   _artifacts(gctx), _pins(gctx)):
        app.include_router(router)


def _bridges(gctx: GatewayContext) -> APIRouter:
    r = APIRouter(prefix="/v1/tenants/{tenant}/bridges", tags=["bridges"])

    @r.post("", status_code=201)
    def create_bridge(t: Tenant, tenant: str, body: dict[str, Any] = Body(...), bridge_id: str = "",
                      request_id: str = "", validate_only: bool = False) -> dict[str, Any]:
        req = gw.CreateBridgeRequest(parent=f"tenants/{tenant}", bridge=parse(body, gw.Bridge, "bridge"),
                                     bridge_id=bridge_id, request_id=request_id, validate_only=validate_only)
        return to_json(resources.create_bridge(gctx, t, req).bridge)

    @r.get("")
    def list_bridges(t: Tenant, tenant: str, page_size: PageSize = 0, page_token: str = "") -> dict[str, Any]:
        req = page(gw.ListBridgesRequest, f"tenants/{tenant}", page_size, page_token)
        return to_json(resources.list_bridges(gctx, t, req))

    @r.get("/{bridge}")
    def get_bridge(t: Tenant, tenant: str, bridge: str) -> dict[str, Any]:
        return to_json(resources.get_bridge(gctx, t, gw.GetBridgeRequest(
            name=f"tenants/{tenant}/bridges/{bridge}")).bridge)

    @r.patch("/{bridge}")
    def update_bridge(t: Tenant, tenant: str, bridge: str, body: dict[str, Any] = Body(...),
                      update_mask: str = "") -> dict[str, Any]:
        msg = parse(body, gw.Bridge, "bridge")
        msg.name = f"tenants/{tenant}/bridges/{bridge}"
        return to_json(resources.update_bridge(gctx, t, gw.UpdateBridgeRequest(
            bridge=msg, update_mask=mask(update_mask))).bridge)

    @r.delete("/{bridge}", status_code=204)
    def delete_bridge(t: Tenant, tenant: str, bridge: str, force: bool = False, etag: str = "",
                      allow_missing: bool = False) -> Response:
        resources.delete_bridge(gctx, t, gw.DeleteBridgeRequest(name=f"tenants/{tenant}/bridges/{bridge}",
                                                                force=force, etag=etag,
                                                                allow_missing=allow_missing))
        return Response(status_code=204)

    return r


def _inspections(gctx: GatewayContext) -> APIRouter:
    r = APIRouter(prefix="/v1/tenants/{tenant}/bridges/{bridge}/inspections", tags=["inspections"])

    @r.post("", status_code=201)
    def create_inspection(t: Tenant, tenant: str, bridge: str, body: dict[str, Any] = Body(...),
                          inspection_id: str = "", request_id: str = "") -> dict[str, Any]:
        req = gw.CreateInspectionRequest(parent=f"tenants/{tenant}/bridges/{bridge}",
                                         inspection=parse(body, gw.Inspection, "inspection"),
                                         inspection_id=inspection_id, request_id=request_id)
        return to_json(resources.create_inspection(gctx, t, req).inspection)

    @r.get("")
    def list_inspections(t: Tenant, tenant: str, bridge: str, page_size: PageSize = 0, page_token: str = ""
                         ) -> dict[str, Any]:
        req = page(gw.ListInspectionsRequest, f"tenants/{tenant}/bridges/{bridge}", page_size, page_token)
        return to_json(resources.list_inspections(gctx, t, req))

    @r.get("/{inspection}")
    def get_inspection(t: Tenant, tenant: str, bridge: str, inspection: str) -> dict[str, Any]:
        return to_json(resources.get_inspection(gctx, t, gw.GetInspectionRequest(
            name=insp_name(tenant, bridge, inspection))).inspection)

    @r.patch("/{inspection}")
    def update_inspection(t: Tenant, tenant: str, bridge: str, inspection: str, body: dict[str, Any] = Body(...),
                          update_mask: str = "") -> dict[str, Any]:
        msg = parse(body, gw.Inspection, "inspection")
        msg.name = insp_name(tenant, bridge, inspection)
        return to_json(resources.update_inspection(gctx, t, gw.UpdateInspectionRequest(
            inspection=msg, update_mask=mask(update_mask))).inspection)

    @r.delete("/{inspection}", status_code=204)
    def delete_inspection(t: Tenant, tenant: str, bridge: str, inspection: str, force: bool = False,
                          allow_missing: bool = False) -> Response:
        resources.delete_inspection(gctx, t, gw.DeleteInspectionRequest(
            name=insp_name(tenant, bridge, inspection), force=force, allow_missing=allow_missing))
        return Response(status_code=204)

    return r


def _uploads(gctx: GatewayContext) -> APIRouter:
    r = APIRouter(prefix=INSPECTION + "/uploads", tags=["uploads"])

    @r.post("", status_code=201)
    def create_upload(t: Tenant, parent: InspectionPath, body: dict[str, Any] = Body(...),
                      upload_id: str = "", request_id: str = "") -> dict[str, Any]:
        req = gw.CreateUploadRequest(parent=parent, upload=parse(body, gw.Upload, "upload"), upload_id=upload_id,
                                     request_id=request_id)
        return to_json(uploads.create_upload(gctx, t, req).upload)

    @r.get("")
    def list_uploads(t: Tenant, parent: InspectionPath, page_size: PageSize = 0,
                     page_token: str = "") -> dict[str, Any]:
        req = page(gw.ListUploadsRequest, parent, page_size, page_token)
        return to_json(uploads.list_uploads(gctx, t, req))

    @r.post("/{upload}:commit")
    def commit_upload(t: Tenant, parent: InspectionPath, upload: str) -> dict[str, Any]:
        name = f"{parent}/uploads/{upload}"
        return to_json(uploads.commit_upload(gctx, t, gw.CommitUploadRequest(name=name)).upload)

    @r.get("/{upload}")
    def get_upload(t: Tenant, parent: InspectionPath, upload: str) -> dict[str, Any]:
        name = f"{parent}/uploads/{upload}"
        return to_json(uploads.get_upload(gctx, t, gw.GetUploadRequest(name=name)).upload)

    @r.put("/{upload}/chunks/{index}")
    async def put_chunk(t: Tenant, parent: InspectionPath, upload: str, index: int,
                        request: Request, content_length: int | None = Header(default=None)) -> dict[str, Any]:
        """Upload one chunk as the raw request body (Content-Length required); spooled, never held whole."""
        name = f"{parent}/uploads/{upload}"
        require_in_tenant(t, name, what="upload")
        if content_length is None:
            raise bad_field("Content-Length", "is required for a chunk", service=SERVICE)
        # The declared length is checked before the body is read, so an oversized body is never spooled.
        doc = await run_in_threadpool(uploads.get_upload_doc, gctx, t, name)
        uploads.check_chunk_length(doc, index, content_length)
        with tempfile.SpooledTemporaryFile(max_size=SPOOL_BYTES) as spool:
            received = 0
            async for piece in request.stream():
                received += len(piece)
                if received > content_length:
                    raise bad_field("body", f"is longer than its Content-Length {content_length}",
                                    service=SERVICE)
                spool.write(piece)
            spool.seek(0)
            result = await run_in_threadpool(uploads.put_chunk, gctx, t, name, index, spool, received)
        return to_json(result)

    return r


def _runs(gctx: GatewayContext, ops: OperationManager) -> APIRouter:
    r = APIRouter(prefix=INSPECTION + "/runs", tags=["runs"])

    @r.post("", status_code=202)
    def create_run(t: Tenant, parent: InspectionPath, body: dict[str, Any] = Body(default={}),
                   run_id: str = "", request_id: str = "") -> dict[str, Any]:
        req = gw.CreateRunRequest(parent=parent, run=parse(body, gw.Run, "run"),
                                  run_id=run_id, request_id=request_id)
        op = runs.create_run(gctx, ops, t, req)
        meta = gw.RunMetadata()
        op.metadata.Unpack(meta)
        run = runs.get_run_doc(gctx, t, meta.run) if meta.run else None
        return {"operation": op.name, "run": to_json(run) if run is not None else None}

    @r.get("")
    def list_runs(t: Tenant, parent: InspectionPath, page_size: PageSize = 0,
                  page_token: str = "") -> dict[str, Any]:
        req = page(gw.ListRunsRequest, parent, page_size, page_token)
        return to_json(runs.list_runs(gctx, t, req))

    @r.post("/{run}:cancel")
    def cancel_run(t: Tenant, parent: InspectionPath, run: str) -> dict[str, Any]:
        name = f"{parent}/runs/{run}"
        return to_json(runs.cancel_run(gctx, ops, t, gw.CancelRunRequest(name=name)).run)

    @r.get("/{run}")
    def get_run(t: Tenant, parent: InspectionPath, run: str) -> dict[str, Any]:
        name = f"{parent}/runs/{run}"
        return to_json(runs.get_run(gctx, t, gw.GetRunRequest(name=name)).run)

    return r


def _events(gctx: GatewayContext) -> APIRouter:
    r = APIRouter(prefix=INSPECTION, tags=["events"])

    @r.get("/events")
    async def events(t: Tenant, parent: InspectionPath, request: Request,
                     heartbeat_s: float = Query(default=15.0, ge=1, le=300),
                     max_events: int = Query(default=0, ge=0),
                     last_event_id: str = Header(default="", alias="Last-Event-ID")) -> StreamingResponse:
        """Server-Sent Events of the inspection, fed from Zenoh; run events carry ids and are replayed from the
        stored log after a reconnect's Last-Event-ID (gateway.events)."""
        await run_in_threadpool(resources.get_inspection_doc, gctx, t, parent)
        last = check_last_event_id(last_event_id)
        if gctx.bus is None:
            raise ServiceError(grpc.StatusCode.UNAVAILABLE, "EVENTS_UNAVAILABLE",
                               "the event bus is not configured", SERVICE)
        stream = sse_stream(gctx.store, EventFeed(gctx.bus, parent), last_id=last, heartbeat_s=heartbeat_s,
                            max_events=max_events, disconnected=request.is_disconnected, render=to_json)
        return StreamingResponse(stream, media_type="text/event-stream",
                                 headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})

    return r


def _artifacts(gctx: GatewayContext) -> APIRouter:
    r = APIRouter(prefix=INSPECTION + "/artifacts", tags=["artifacts"])

    @r.get("")
    def list_artifacts(t: Tenant, parent: InspectionPath, page_size: PageSize = 0,
                       page_token: str = "", filter: str = "") -> dict[str, Any]:  # noqa: A002
        req = page(gw.ListArtifactsRequest, parent, page_size, page_token,
                   filter=filter)
        return to_json(artifacts.list_artifacts(gctx, t, req))

    @r.get("/{artifact}:download")
    def download_artifact(t: Tenant, parent: InspectionPath, artifact: str) -> RedirectResponse:
        name = f"{parent}/artifacts/{artifact}"
        resp = artifacts.get_artifact(gctx, t, gw.GetArtifactRequest(name=name))
        return RedirectResponse(resp.download_url, status_code=307)

    @r.get("/{artifact}")
    def get_artifact(t: Tenant, parent: InspectionPath, artifact: str) -> dict[str, Any]:
        name = f"{parent}/artifacts/{artifact}"
        return to_json(artifacts.get_artifact(gctx, t, gw.GetArtifactRequest(name=name)))

    return r



def _pins(gctx: GatewayContext) -> APIRouter:
    r = APIRouter(prefix=INSPECTION + "/pins", tags=["pins"])

    @r.post("", status_code=201)
    def create_pin(t: Tenant, parent: InspectionPath, body: dict[str, Any] = Body(...),
                   pin_id: str = "", request_id: str = "", validate_only: bool = False) -> dict[str, Any]:
        req = gw.CreatePinRequest(parent=parent, pin=parse(body, gw.Pin, "pin"),
                                  pin_id=pin_id, request_id=request_id, validate_only=validate_only)
        return to_json(pins.create_pin(gctx, t, req).pin)

    @r.get("")
    def list_pins(t: Tenant, parent: InspectionPath, page_size: PageSize = 0,
                  page_token: str = "") -> dict[str, Any]:
        req = page(gw.ListPinsRequest, parent, page_size, page_token)
        return to_json(pins.list_pins(gctx, t, req))

    @r.get("/{pin}")
    def get_pin(t: Tenant, parent: InspectionPath, pin: str) -> dict[str, Any]:
        name = f"{parent}/pins/{pin}"
        return to_json(pins.get_pin(gctx, t, gw.GetPinRequest(name=name)).pin)

    @r.patch("/{pin}")
    def update_pin(t: Tenant, parent: InspectionPath, pin: str, body: dict[str, Any] = Body(...),
                   update_mask: str = "", validate_only: bool = False) -> dict[str, Any]:
        msg = parse(body, gw.Pin, "pin")
        msg.name = f"{parent}/pins/{pin}"
        return to_json(pins.update_pin(gctx, t, gw.UpdatePinRequest(pin=msg, update_mask=mask(update_mask),
                                                                    validate_only=validate_only)).pin)

    @r.delete("/{pin}", status_code=204)
    def delete_pin(t: Tenant, parent: InspectionPath, pin: str, etag: str = "",
                   allow_missing: bool = False) -> Response:
        name = f"{parent}/pins/{pin}"
        pins.delete_pin(gctx, t, gw.DeletePinRequest(name=name, etag=etag, allow_missing=allow_missing))
        return Response(status_code=204)

    return r
