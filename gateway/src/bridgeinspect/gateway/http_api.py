"""The HTTP API for people and scripts (FastAPI; OpenAPI at /openapi.json, docs at /docs).

Bodies are the protobuf-JSON form (snake_case field names) of the bridgeinspect.gateway.v1 messages, so
HTTP and gRPC clients see one model. Errors are RFC 9457 problem documents carrying the same reason and
field violations as the gRPC status.
"""

from __future__ import annotations

import asyncio
import json
import tempfile
from collections.abc import AsyncIterator, Callable
from pathlib import Path
from typing import Any

import grpc
from fastapi import Body, FastAPI, Header, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response, StreamingResponse
from google.protobuf import field_mask_pb2, json_format
from google.protobuf import message as pb_message

from bridgeinspect.core.errors import HTTP_STATUS, ServiceError, bad_field
from bridgeinspect.core.operations import OperationManager
from bridgeinspect.gateway import artifacts, resources, runs, uploads
from bridgeinspect.gateway.events import EventFeed
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.tenancy import SERVICE, require_in_tenant, unauthenticated
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

SPOOL_BYTES = 1024 * 1024
VIEWER = Path(__file__).resolve().parent / "static" / "viewer.html"
PROBLEM = "application/problem+json"


def to_json(msg: pb_message.Message) -> dict[str, Any]:
    return json_format.MessageToDict(msg, preserving_proto_field_name=True)


def parse(body: dict[str, Any] | None, cls: type[pb_message.Message], field: str) -> pb_message.Message:
    try:
        return json_format.ParseDict(body or {}, cls())
    except json_format.ParseError as exc:
        raise bad_field(field, f"is not a valid {cls.DESCRIPTOR.full_name}: {exc}", service=SERVICE) from None


def create_app(gctx: GatewayContext, ops: OperationManager) -> FastAPI:
    """The FastAPI application over the gateway's resources."""
    app = FastAPI(title="bridgeinspect gateway", version="1.0.0",
                  description="Bridges, inspections, chunked uploads, pipeline runs, events and artifacts of a "
                              "tenant. Authenticate with `x-api-key: <key>` or `Authorization: Bearer <key>`.")
    metrics = getattr(ops, "metrics", None)

    @app.exception_handler(ServiceError)
    async def service_error(_: Request, exc: ServiceError) -> JSONResponse:
        return JSONResponse(exc.with_service(SERVICE).to_problem(), status_code=HTTP_STATUS.get(exc.code, 500),
                            media_type=PROBLEM)

    @app.middleware("http")
    async def count(request: Request, call_next: Callable[..., Any]) -> Response:
        response: Response = await call_next(request)
        if metrics is not None:
            route = request.scope.get("route")
            path = getattr(route, "path", "unmatched")
            metrics.http_total.labels(SERVICE, path, request.method, str(response.status_code)).inc()
        return response

    def tenant_of(x_api_key: str | None, authorization: str | None) -> str:
        key = x_api_key or (authorization[7:].strip() if authorization and authorization.lower().startswith(
            "bearer ") else "")
        if not key:
            raise unauthenticated()
        return gctx.tenancy.authenticate(key)

    Key = Header(default=None, alias="x-api-key")
    Auth = Header(default=None, alias="authorization")

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    def viewer() -> HTMLResponse:
        """The web viewer: bridges, inspections, runs with stage states, photos, artifacts, live events."""
        return HTMLResponse(VIEWER.read_text(encoding="utf-8"))

    @app.get("/healthz", tags=["system"])
    def healthz() -> dict[str, Any]:
        alive = gctx.bus.alive_instances(timeout_s=0.5) if gctx.bus is not None else {}
        return {"status": "ok" if gctx.store.healthy() else "degraded", "store": gctx.store.healthy(),
                "services": alive}

    # -- tenants (admin) ---------------------------------------------------------------------------------
    @app.post("/v1/tenants", status_code=201, tags=["tenants"])
    def create_tenant(body: dict[str, Any] = Body(...), x_api_key: str | None = Key,
                      authorization: str | None = Auth) -> dict[str, str]:
        key = x_api_key or (authorization or "").removeprefix("Bearer ").strip()
        if not gctx.tenancy.is_admin(key):
            raise unauthenticated("creating tenants needs the admin key")
        return gctx.tenancy.create_tenant(str(body.get("tenant_id", "")), str(body.get("display_name", "")))

    # -- bridges -----------------------------------------------------------------------------------------
    base = "/v1/tenants/{tenant}"

    @app.post(base + "/bridges", status_code=201, tags=["bridges"])
    def create_bridge(tenant: str, body: dict[str, Any] = Body(...), bridge_id: str = "", request_id: str = "",
                      validate_only: bool = False, x_api_key: str | None = Key, authorization: str | None = Auth
                      ) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        req = gw.CreateBridgeRequest(parent=f"tenants/{tenant}", bridge=parse(body, gw.Bridge, "bridge"),
                                     bridge_id=bridge_id, request_id=request_id, validate_only=validate_only)
        return to_json(resources.create_bridge(gctx, t, req).bridge)

    @app.get(base + "/bridges", tags=["bridges"])
    def list_bridges(tenant: str, page_size: int = 0, page_token: str = "", x_api_key: str | None = Key,
                     authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        return to_json(resources.list_bridges(gctx, t, gw.ListBridgesRequest(
            parent=f"tenants/{tenant}", page_size=page_size, page_token=page_token)))

    bridge_path = base + "/bridges/{bridge}"

    @app.get(bridge_path, tags=["bridges"])
    def get_bridge(tenant: str, bridge: str, x_api_key: str | None = Key, authorization: str | None = Auth
                   ) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        return to_json(resources.get_bridge(gctx, t, gw.GetBridgeRequest(
            name=f"tenants/{tenant}/bridges/{bridge}")).bridge)

    @app.patch(bridge_path, tags=["bridges"])
    def update_bridge(tenant: str, bridge: str, body: dict[str, Any] = Body(...), update_mask: str = "",
                      x_api_key: str | None = Key, authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        msg = parse(body, gw.Bridge, "bridge")
        msg.name = f"tenants/{tenant}/bridges/{bridge}"  # type: ignore[attr-defined]
        mask = field_mask_pb2.FieldMask(paths=[p for p in update_mask.split(",") if p])
        return to_json(resources.update_bridge(gctx, t, gw.UpdateBridgeRequest(bridge=msg, update_mask=mask)
                                               ).bridge)

    @app.delete(bridge_path, status_code=204, tags=["bridges"])
    def delete_bridge(tenant: str, bridge: str, force: bool = False, etag: str = "", x_api_key: str | None = Key,
                      authorization: str | None = Auth) -> Response:
        t = tenant_of(x_api_key, authorization)
        resources.delete_bridge(gctx, t, gw.DeleteBridgeRequest(name=f"tenants/{tenant}/bridges/{bridge}",
                                                                force=force, etag=etag))
        return Response(status_code=204)

    # -- inspections -------------------------------------------------------------------------------------
    @app.post(bridge_path + "/inspections", status_code=201, tags=["inspections"])
    def create_inspection(tenant: str, bridge: str, body: dict[str, Any] = Body(...), inspection_id: str = "",
                          request_id: str = "", x_api_key: str | None = Key, authorization: str | None = Auth
                          ) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        req = gw.CreateInspectionRequest(parent=f"tenants/{tenant}/bridges/{bridge}",
                                         inspection=parse(body, gw.Inspection, "inspection"),
                                         inspection_id=inspection_id, request_id=request_id)
        return to_json(resources.create_inspection(gctx, t, req).inspection)

    @app.get(bridge_path + "/inspections", tags=["inspections"])
    def list_inspections(tenant: str, bridge: str, page_size: int = 0, page_token: str = "",
                         x_api_key: str | None = Key, authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        return to_json(resources.list_inspections(gctx, t, gw.ListInspectionsRequest(
            parent=f"tenants/{tenant}/bridges/{bridge}", page_size=page_size, page_token=page_token)))

    insp = bridge_path + "/inspections/{inspection}"

    def insp_name(tenant: str, bridge: str, inspection: str) -> str:
        return f"tenants/{tenant}/bridges/{bridge}/inspections/{inspection}"

    @app.get(insp, tags=["inspections"])
    def get_inspection(tenant: str, bridge: str, inspection: str, x_api_key: str | None = Key,
                       authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        return to_json(resources.get_inspection(gctx, t, gw.GetInspectionRequest(
            name=insp_name(tenant, bridge, inspection))).inspection)

    @app.patch(insp, tags=["inspections"])
    def update_inspection(tenant: str, bridge: str, inspection: str, body: dict[str, Any] = Body(...),
                          update_mask: str = "", x_api_key: str | None = Key, authorization: str | None = Auth
                          ) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        msg = parse(body, gw.Inspection, "inspection")
        msg.name = insp_name(tenant, bridge, inspection)  # type: ignore[attr-defined]
        mask = field_mask_pb2.FieldMask(paths=[p for p in update_mask.split(",") if p])
        return to_json(resources.update_inspection(gctx, t, gw.UpdateInspectionRequest(
            inspection=msg, update_mask=mask)).inspection)

    @app.delete(insp, status_code=204, tags=["inspections"])
    def delete_inspection(tenant: str, bridge: str, inspection: str, force: bool = False,
                          x_api_key: str | None = Key, authorization: str | None = Auth) -> Response:
        t = tenant_of(x_api_key, authorization)
        resources.delete_inspection(gctx, t, gw.DeleteInspectionRequest(
            name=insp_name(tenant, bridge, inspection), force=force))
        return Response(status_code=204)

    # -- uploads -----------------------------------------------------------------------------------------
    @app.post(insp + "/uploads", status_code=201, tags=["uploads"])
    def create_upload(tenant: str, bridge: str, inspection: str, body: dict[str, Any] = Body(...),
                      upload_id: str = "", request_id: str = "", x_api_key: str | None = Key,
                      authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        req = gw.CreateUploadRequest(parent=insp_name(tenant, bridge, inspection),
                                     upload=parse(body, gw.Upload, "upload"), upload_id=upload_id,
                                     request_id=request_id)
        return to_json(uploads.create_upload(gctx, t, req).upload)

    @app.get(insp + "/uploads", tags=["uploads"])
    def list_uploads(tenant: str, bridge: str, inspection: str, page_size: int = 0, page_token: str = "",
                     x_api_key: str | None = Key, authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        return to_json(uploads.list_uploads(gctx, t, gw.ListUploadsRequest(
            parent=insp_name(tenant, bridge, inspection), page_size=page_size, page_token=page_token)))

    upload_path = insp + "/uploads/{upload}"

    @app.post(upload_path + ":commit", tags=["uploads"])
    def commit_upload(tenant: str, bridge: str, inspection: str, upload: str, x_api_key: str | None = Key,
                      authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        name = f"{insp_name(tenant, bridge, inspection)}/uploads/{upload}"
        return to_json(uploads.commit_upload(gctx, t, gw.CommitUploadRequest(name=name)).upload)

    @app.get(upload_path, tags=["uploads"])
    def get_upload(tenant: str, bridge: str, inspection: str, upload: str, x_api_key: str | None = Key,
                   authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        name = f"{insp_name(tenant, bridge, inspection)}/uploads/{upload}"
        return to_json(uploads.get_upload(gctx, t, gw.GetUploadRequest(name=name)).upload)

    @app.put(upload_path + "/chunks/{index}", tags=["uploads"])
    async def put_chunk(tenant: str, bridge: str, inspection: str, upload: str, index: int, request: Request,
                        content_length: int | None = Header(default=None), x_api_key: str | None = Key,
                        authorization: str | None = Auth) -> dict[str, Any]:
        """Upload one chunk as the raw request body (Content-Length required); spooled, never held whole."""
        t = await run_in_threadpool(tenant_of, x_api_key, authorization)
        name = f"{insp_name(tenant, bridge, inspection)}/uploads/{upload}"
        require_in_tenant(t, name, what="upload")
        if content_length is None:
            raise bad_field("Content-Length", "is required for a chunk", service=SERVICE)
        with tempfile.SpooledTemporaryFile(max_size=SPOOL_BYTES) as spool:
            async for piece in request.stream():
                spool.write(piece)
            size = spool.tell()
            spool.seek(0)
            result = await run_in_threadpool(uploads.put_chunk, gctx, t, name, index, spool, size)
        return to_json(result)

    # -- runs ----------------------------------------------------------------------------------------------
    @app.post(insp + "/runs", status_code=202, tags=["runs"])
    def create_run(tenant: str, bridge: str, inspection: str, body: dict[str, Any] = Body(default={}),
                   run_id: str = "", request_id: str = "", x_api_key: str | None = Key,
                   authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        req = gw.CreateRunRequest(parent=insp_name(tenant, bridge, inspection), run=parse(body, gw.Run, "run"),
                                  run_id=run_id, request_id=request_id)
        op = runs.create_run(gctx, ops, t, req)
        meta = gw.RunMetadata()
        op.metadata.Unpack(meta)
        run = runs.get_run_doc(gctx, t, meta.run) if meta.run else None
        return {"operation": op.name, "run": to_json(run) if run is not None else None}

    @app.get(insp + "/runs", tags=["runs"])
    def list_runs(tenant: str, bridge: str, inspection: str, page_size: int = 0, page_token: str = "",
                  x_api_key: str | None = Key, authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        return to_json(runs.list_runs(gctx, t, gw.ListRunsRequest(
            parent=insp_name(tenant, bridge, inspection), page_size=page_size, page_token=page_token)))

    run_path = insp + "/runs/{run}"

    @app.post(run_path + ":cancel", tags=["runs"])
    def cancel_run(tenant: str, bridge: str, inspection: str, run: str, x_api_key: str | None = Key,
                   authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        name = f"{insp_name(tenant, bridge, inspection)}/runs/{run}"
        return to_json(runs.cancel_run(gctx, ops, t, gw.CancelRunRequest(name=name)).run)

    @app.get(run_path, tags=["runs"])
    def get_run(tenant: str, bridge: str, inspection: str, run: str, x_api_key: str | None = Key,
                authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        name = f"{insp_name(tenant, bridge, inspection)}/runs/{run}"
        return to_json(runs.get_run(gctx, t, gw.GetRunRequest(name=name)).run)

    # -- events (Server-Sent Events fed from Zenoh) ----------------------------------------------------------
    @app.get(insp + "/events", tags=["events"])
    async def events(tenant: str, bridge: str, inspection: str, request: Request,
                     heartbeat_s: float = Query(default=15.0, ge=1, le=300), max_events: int = Query(default=0, ge=0),
                     x_api_key: str | None = Key, authorization: str | None = Auth) -> StreamingResponse:
        t = await run_in_threadpool(tenant_of, x_api_key, authorization)
        name = insp_name(tenant, bridge, inspection)
        await run_in_threadpool(resources.get_inspection_doc, gctx, t, name)
        if gctx.bus is None:
            raise ServiceError(grpc.StatusCode.UNAVAILABLE, "EVENTS_UNAVAILABLE",
                               "the event bus is not configured", SERVICE)
        feed = EventFeed(gctx.bus, name)

        async def stream() -> AsyncIterator[bytes]:
            sent, idle = 0, 0.0
            try:
                yield b": connected\n\n"
                while not await request.is_disconnected():
                    event = await asyncio.to_thread(feed.get, 0.5)
                    if event is None:
                        idle += 0.5
                        if idle >= heartbeat_s:
                            idle = 0.0
                            yield b": heartbeat\n\n"
                        continue
                    idle = 0.0
                    kind = event.WhichOneof("event") or "event"
                    data = json.dumps(to_json(event))
                    yield f"event: {kind}\ndata: {data}\n\n".encode()
                    sent += 1
                    if max_events and sent >= max_events:
                        return
            finally:
                feed.close()

        return StreamingResponse(stream(), media_type="text/event-stream",
                                 headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"})

    # -- artifacts -------------------------------------------------------------------------------------------
    @app.get(insp + "/artifacts", tags=["artifacts"])
    def list_artifacts(tenant: str, bridge: str, inspection: str, page_size: int = 0, page_token: str = "",
                       filter: str = "", x_api_key: str | None = Key, authorization: str | None = Auth  # noqa: A002
                       ) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        return to_json(artifacts.list_artifacts(gctx, t, gw.ListArtifactsRequest(
            parent=insp_name(tenant, bridge, inspection), page_size=page_size, page_token=page_token,
            filter=filter)))

    art_path = insp + "/artifacts/{artifact}"

    @app.get(art_path + ":download", tags=["artifacts"])
    def download_artifact(tenant: str, bridge: str, inspection: str, artifact: str, x_api_key: str | None = Key,
                          authorization: str | None = Auth) -> RedirectResponse:
        t = tenant_of(x_api_key, authorization)
        name = f"{insp_name(tenant, bridge, inspection)}/artifacts/{artifact}"
        resp = artifacts.get_artifact(gctx, t, gw.GetArtifactRequest(name=name))
        return RedirectResponse(resp.download_url, status_code=307)

    @app.get(art_path, tags=["artifacts"])
    def get_artifact(tenant: str, bridge: str, inspection: str, artifact: str, x_api_key: str | None = Key,
                     authorization: str | None = Auth) -> dict[str, Any]:
        t = tenant_of(x_api_key, authorization)
        name = f"{insp_name(tenant, bridge, inspection)}/artifacts/{artifact}"
        return to_json(artifacts.get_artifact(gctx, t, gw.GetArtifactRequest(name=name)))

    return app
