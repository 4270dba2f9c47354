"""An in-process gateway on the session's real MinIO and Zenoh: its gRPC server on a free loopback port and
its FastAPI app behind a TestClient, sharing one GatewayContext, as `python -m bridgeinspect.gateway` wires
them. In-process so that hundreds of fuzzed requests cost milliseconds each on a 2-core machine."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import grpc
import pytest
from fastapi.testclient import TestClient

from bridgeinspect.core.bus import EventBus
from bridgeinspect.core.metrics import Metrics
from bridgeinspect.core.server import ServiceApp, build_server
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.gateway.http_api import create_app
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.service import DEFINITION, gateway_context
from bridgeinspect.gateway.settings import GatewaySettings
from tests.contract.gateway.test_gateway_security import blackhole  # noqa: F401  (the shared fixture)

ADMIN = "security-admin-key"


@dataclass
class Gateway:
    app: ServiceApp
    gctx: GatewayContext
    channel: grpc.Channel
    http: Callable[[str | None], TestClient]

    def new_tenant(self, tenant: str) -> str:
        resp = self.http(ADMIN).post("/v1/tenants", json={"tenant_id": tenant})
        assert resp.status_code == 201, resp.text
        return str(resp.json()["api_key"])


@pytest.fixture
def start_gateway(store: ArtifactStore, bus: EventBus, tmp_path: Path) -> Iterator[Callable[..., Gateway]]:
    started: list[Gateway] = []

    def start(**overrides: object) -> Gateway:
        settings = GatewaySettings(grpc_port=0, metrics_port=0, admin_key=ADMIN, work_dir=tmp_path / "work",
                                   **overrides)
        app = build_server(DEFINITION, settings, store=store, bus=bus, metrics=Metrics("gateway"))
        app.server.start()
        gctx = gateway_context(app.runtime)
        api = create_app(gctx, app.runtime.operations)

        def http(key: str | None) -> TestClient:
            return TestClient(api, raise_server_exceptions=False, headers={"x-api-key": key} if key else {})

        gw = Gateway(app, gctx, grpc.insecure_channel(app.address), http)
        started.append(gw)
        return gw

    yield start
    for gw in started:
        gw.channel.close()
        gw.app.runtime.operations.shutdown(grace_s=0)
        gw.app.server.stop(0)
