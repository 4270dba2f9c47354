"""The HTTP API for people and scripts (FastAPI; OpenAPI at /openapi.json, docs at /docs).

Bodies are the protobuf-JSON form (snake_case field names) of the bridgeinspect.gateway.v1 messages, so
HTTP and gRPC clients see one model. Every error is an RFC 9457 problem document carrying the same reason and
field violations as the gRPC status, and the request id of the response's X-Request-Id header: a refused
parameter is a 400 naming it, an unknown route a 404, and an unexpected failure a 500 whose stack trace is
logged under that id. No error leaves as a bare page.
"""

from __future__ import annotations

import logging
import re
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import grpc
from fastapi import Body, FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException

from bridgeinspect.core.errors import HTTP_STATUS, FieldViolation, ServiceError, invalid_argument
from bridgeinspect.core.operations import OperationManager
from bridgeinspect.gateway.http_routes import add_resource_routes
from bridgeinspect.gateway.key_routes import key_router
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.tenancy import SERVICE, api_key_of, unauthenticated
from bridgeinspect.gateway.viewer import Viewer
from bridgeinspect.gateway.viewer_routes import viewer_routers

log = logging.getLogger(__name__)
STATIC = Path(__file__).resolve().parent / "static"
VIEWER = STATIC / "viewer.html"
PROBLEM = "application/problem+json"
REQUEST_ID = re.compile(r"^[A-Za-z0-9._-]{8,64}$")
# JSON bodies are small documents; chunk bodies (PUT .../chunks/{i}) are streamed and bounded by the upload.
MAX_JSON_BODY = 1024 * 1024


def problem(err: ServiceError, request_id: str) -> JSONResponse:
    body = err.with_service(SERVICE).to_problem()
    body["request_id"] = request_id
    headers = {"X-Request-Id": request_id}
    if "retry_after_s" in err.metadata:
        headers["Retry-After"] = str(err.metadata["retry_after_s"])
    return JSONResponse(body, status_code=HTTP_STATUS.get(err.code, 500), media_type=PROBLEM, headers=headers)


def _request_id(request: Request) -> str:
    rid = getattr(request.state, "request_id", "")
    return rid or uuid.uuid4().hex


def _field_of(loc: tuple[Any, ...]) -> str:
    """"page_size" from FastAPI's ("query", "page_size"); "body.bridge_id" style for nested body errors."""
    parts = [str(p) for p in loc]
    if parts and parts[0] in ("query", "path", "header", "cookie"):
        parts = parts[1:]
    return ".".join(parts) or "request"


def create_app(gctx: GatewayContext, ops: OperationManager) -> FastAPI:
    """The FastAPI application over the gateway's resources."""
    app = FastAPI(title="bridgeinspect gateway", version="1.0.0",
                  description="Bridges, inspections, chunked uploads, pipeline runs, events and artifacts of a "
                              "tenant. Authenticate with `x-api-key: <key>` or `Authorization: Bearer <key>`.")
    metrics = getattr(ops, "metrics", None)

    @app.exception_handler(ServiceError)
    async def service_error(request: Request, exc: ServiceError) -> JSONResponse:
        return problem(exc, _request_id(request))

    @app.exception_handler(RequestValidationError)
    async def validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
        violations = [FieldViolation(_field_of(tuple(e.get("loc", ()))), str(e.get("msg", "is not valid")))
                      for e in exc.errors()]
        return problem(invalid_argument(violations, service=SERVICE), _request_id(request))

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        code = next((c for c, status in HTTP_STATUS.items() if status == exc.status_code),
                    grpc.StatusCode.INVALID_ARGUMENT)
        reason = {404: "ROUTE_NOT_FOUND", 405: "METHOD_NOT_ALLOWED"}.get(exc.status_code, "BAD_REQUEST")
        err = ServiceError(code, reason, f"{request.method} {request.url.path}: {exc.detail}", SERVICE)
        response = problem(err, _request_id(request))
        response.status_code = exc.status_code
        return response

    @app.middleware("http")
    async def guard(request: Request, call_next: Callable[..., Any]) -> Response:
        supplied = request.headers.get("x-request-id", "")
        request.state.request_id = supplied if REQUEST_ID.fullmatch(supplied) else uuid.uuid4().hex
        length = request.headers.get("content-length", "")
        if "/chunks/" not in request.url.path and length.isdigit() and int(length) > MAX_JSON_BODY:
            response: Response = problem(ServiceError(
                grpc.StatusCode.INVALID_ARGUMENT, "BODY_TOO_LARGE",
                f"request bodies are at most {MAX_JSON_BODY} bytes (chunks go to .../chunks/{{index}})", SERVICE,
                {"limit_bytes": str(MAX_JSON_BODY)}), request.state.request_id)
            response.status_code = 413
        else:
            try:
                response = await call_next(request)
            except Exception as exc:  # the last resort: logged with its trace, answered as a problem document
                log.error("unhandled error in %s %s", request.method, request.url.path, exc_info=exc,
                          extra={"fields": {"request_id": request.state.request_id}})
                response = problem(ServiceError(
                    grpc.StatusCode.INTERNAL, "INTERNAL",
                    f"internal error (request id {request.state.request_id}); the request may be retried",
                    SERVICE, {"request_id": request.state.request_id}), request.state.request_id)
        response.headers["X-Request-Id"] = request.state.request_id
        # Uploaded files are served back (viewer photos, files): a JPEG that is also a ZIP or an HTML page must
        # be taken for what its Content-Type says, never sniffed into something a browser would run.
        response.headers["X-Content-Type-Options"] = "nosniff"
        if metrics is not None:
            route = request.scope.get("route")
            path = getattr(route, "path", "unmatched")
            metrics.http_total.labels(SERVICE, path, request.method, str(response.status_code)).inc()
        return response

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    def viewer() -> HTMLResponse:
        """The web viewer: bridges, inspections, runs with stage states, photos, artifacts, live events."""
        return HTMLResponse(VIEWER.read_text(encoding="utf-8"))

    @app.get("/healthz", tags=["system"])
    def healthz() -> dict[str, Any]:
        alive = gctx.bus.alive_instances(timeout_s=0.5) if gctx.bus is not None else {}
        return {"status": "ok" if gctx.store.healthy() else "degraded", "store": gctx.store.healthy(),
                "services": alive}

    @app.post("/v1/tenants", status_code=201, tags=["tenants"])
    def create_tenant(request: Request, body: dict[str, Any] = Body(...)) -> dict[str, str]:
        key = api_key_of({k.lower(): v for k, v in request.headers.items()})
        if not gctx.tenancy.is_admin(key):
            raise unauthenticated("creating tenants needs the admin key")
        return gctx.tenancy.create_tenant(str(body.get("tenant_id", ""))[:100],
                                          str(body.get("display_name", ""))[:200])

    add_resource_routes(app, gctx, ops)
    app.include_router(key_router(gctx))
    for router in viewer_routers(Viewer(gctx, ops)):
        app.include_router(router)
    # The viewer's modules and its vendored libraries (deploy/local/setup.sh): code only, no tenant data.
    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    return app
