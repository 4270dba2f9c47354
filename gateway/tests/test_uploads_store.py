"""Uploads against a real MinIO: expired uploads are swept, the in-flight sum follows them, and the HTTP and
gRPC fronts answer an unexpected failure with an error id instead of a bare 500 page."""

from __future__ import annotations

import hashlib
import time

import grpc
import httpx
import pytest
from fastapi.testclient import TestClient
from grpc_health.v1 import health_pb2, health_pb2_grpc

from bridgeinspect.core.config import ServiceSettings
from bridgeinspect.core.metrics import Metrics
from bridgeinspect.core.operations import OperationManager
from bridgeinspect.core.server import ServiceDefinition, build_server
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.gateway import open_uploads, records, resources, uploads
from bridgeinspect.gateway.http_api import create_app
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.settings import GatewaySettings
from bridgeinspect.gateway.tenancy import Tenancy
from bridgeinspect.gateway.v1 import gateway_pb2 as gw


@pytest.fixture
def gctx(store: ArtifactStore) -> GatewayContext:
    return GatewayContext(settings=GatewaySettings(upload_expiry_s=3600), store=store, bus=None,
                          tenancy=Tenancy(store, "admin"))


def _inspection(gctx: GatewayContext, tenant: str) -> str:
    gctx.tenancy.create_tenant(tenant)
    bridge = resources.create_bridge(gctx, tenant, gw.CreateBridgeRequest(
        parent=f"tenants/{tenant}", bridge_id="b", bridge=gw.Bridge(display_name="B"))).bridge
    return resources.create_inspection(gctx, tenant, gw.CreateInspectionRequest(
        parent=bridge.name, inspection_id="i", inspection=gw.Inspection(display_name="I"))).inspection.name


def test_expired_uploads_are_swept_and_stop_counting(gctx: GatewayContext) -> None:
    inspection = _inspection(gctx, "acme")
    data = b"\xff\xd8\xff" + b"j" * 200
    created = uploads.create_upload(gctx, "acme", gw.CreateUploadRequest(parent=inspection, upload=gw.Upload(
        file_name="a.jpg", size_bytes=len(data), sha256=hashlib.sha256(data).hexdigest(),
        media_type="image/jpeg"))).upload
    chunk = created.chunks[0]
    assert httpx.put(chunk.put_url, content=data, headers=dict(chunk.put_headers)).status_code == 200
    kept = uploads.create_upload(gctx, "acme", gw.CreateUploadRequest(parent=inspection, upload=gw.Upload(
        file_name="b.jpg", size_bytes=10, sha256="0" * 64, media_type="image/jpeg"))).upload
    assert open_uploads.bytes_in_flight(gctx.store, "acme") == len(data) + 10
    assert uploads.sweep_expired(gctx) == []  # nothing expired yet

    later = time.time() + 2 * 3600
    swept = uploads.sweep_expired(gctx, now_s=later)
    assert sorted(swept) == sorted([created.name, kept.name])
    assert list(gctx.store.list(f"{created.name}/chunks/")) == []
    doc = records.load(gctx.store, gw.Upload, created.name)
    assert doc is not None and doc.state == gw.UPLOAD_STATE_EXPIRED
    assert open_uploads.bytes_in_flight(gctx.store, "acme") == 0
    assert list(gctx.store.list(open_uploads.INDEX)) == []


def test_deleting_an_inspection_drops_its_open_uploads(gctx: GatewayContext) -> None:
    inspection = _inspection(gctx, "beta")
    uploads.create_upload(gctx, "beta", gw.CreateUploadRequest(parent=inspection, upload=gw.Upload(
        file_name="b.jpg", size_bytes=1000, sha256="0" * 64, media_type="image/jpeg")))
    assert open_uploads.bytes_in_flight(gctx.store, "beta") == 1000
    resources.delete_inspection(gctx, "beta", gw.DeleteInspectionRequest(name=inspection, force=True))
    assert open_uploads.bytes_in_flight(gctx.store, "beta") == 0


def test_http_last_resort_answers_a_problem_with_the_request_id(gctx: GatewayContext) -> None:
    app = create_app(gctx, OperationManager(service="gateway", store=gctx.store, bus=None, instance_id="t"))

    @app.get("/boom")
    def boom() -> None:
        raise RuntimeError("a bug")

    client = TestClient(app, raise_server_exceptions=False)
    resp = client.get("/boom", headers={"x-request-id": "req-12345678"})
    assert resp.status_code == 500 and resp.headers["content-type"] == "application/problem+json"
    body = resp.json()
    assert body["reason"] == "INTERNAL" and body["request_id"] == "req-12345678" == resp.headers["x-request-id"]
    assert "a bug" not in resp.text  # the trace goes to the log, not to the caller


class _Broken(health_pb2_grpc.HealthServicer):
    def Check(self, request: health_pb2.HealthCheckRequest, context: grpc.ServicerContext
              ) -> health_pb2.HealthCheckResponse:
        raise KeyError("a bug")


def test_grpc_last_resort_answers_internal_with_an_error_id(store: ArtifactStore) -> None:
    def register(server: grpc.Server, runtime: object) -> None:
        # A second Health servicer name would clash; serve the broken one under a distinct service name.
        handler = grpc.method_handlers_generic_handler("test.Broken", {
            "Check": grpc.unary_unary_rpc_method_handler(
                _Broken().Check, request_deserializer=health_pb2.HealthCheckRequest.FromString,
                response_serializer=health_pb2.HealthCheckResponse.SerializeToString)})
        server.add_generic_rpc_handlers((handler,))

    definition = ServiceDefinition(name="broken", grpc_services=(), register=register)
    settings = ServiceSettings(grpc_port=0, metrics_port=0)
    app = build_server(definition, settings, store=store, bus=None, metrics=Metrics("broken"))
    app.server.start()
    try:
        with grpc.insecure_channel(app.address) as channel:
            call = channel.unary_unary("/test.Broken/Check",
                                       request_serializer=health_pb2.HealthCheckRequest.SerializeToString,
                                       response_deserializer=health_pb2.HealthCheckResponse.FromString)
            with pytest.raises(grpc.RpcError) as err:
                call(health_pb2.HealthCheckRequest(), timeout=10)
        assert err.value.code() == grpc.StatusCode.INTERNAL
        assert "error id" in err.value.details() and "a bug" not in err.value.details()
    finally:
        app.server.stop(0)

