"""The gateway process: the agency gRPC front, the HTTP API, and the pipeline runner."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Mapping

import grpc
import uvicorn

from bridgeinspect.core.channels import open_channel
from bridgeinspect.core.operations import OperationSpec
from bridgeinspect.core.server import (
    Companion,
    Companions,
    Runtime,
    ServiceApp,
    ServiceDefinition,
    run_service,
)
from bridgeinspect.gateway.grpc_api import add_gateway_services
from bridgeinspect.gateway.http_api import create_app
from bridgeinspect.gateway.limits import RateLimiter
from bridgeinspect.gateway.pipeline import PipelineRunner
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.settings import GatewaySettings
from bridgeinspect.gateway.tenancy import SERVICE, Tenancy
from bridgeinspect.gateway.tiles import TileBuilder
from bridgeinspect.gateway.uploads import UploadSweeper
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

log = logging.getLogger(__name__)
GRPC_SERVICES = tuple(gw.DESCRIPTOR.services_by_name[n].full_name
                      for n in ("BridgeService", "InspectionService", "UploadService", "RunService",
                                "ArtifactService", "PinService"))


class Channels:
    """One long-lived gRPC channel per downstream service (mutual TLS when outbound_tls_* is set)."""

    def __init__(self, settings: GatewaySettings) -> None:
        self.settings = settings
        self._channels: dict[str, grpc.Channel] = {}
        self._lock = threading.Lock()

    def __call__(self, service: str) -> grpc.Channel:
        with self._lock:
            if service not in self._channels:
                self._channels[service] = open_channel(
                    self.settings.target(service), self.settings,
                    options=[("grpc.max_receive_message_length", self.settings.max_message_bytes)],
                )
            return self._channels[service]

    def close(self) -> None:
        with self._lock:
            for channel in self._channels.values():
                channel.close()
            self._channels.clear()


def gateway_context(runtime: Runtime) -> GatewayContext:
    """The one GatewayContext of a process (shared by gRPC, HTTP and the authenticator, so one key cache)."""
    if "gateway" not in runtime.shared:
        settings = runtime.settings
        assert isinstance(settings, GatewaySettings)
        limiter = RateLimiter(settings.tenant_rate_limit_per_s, settings.tenant_rate_burst)
        tenancy = Tenancy(runtime.store, settings.admin_key, settings.api_key_secret, admit=limiter)
        runtime.shared["gateway"] = GatewayContext(settings=settings, store=runtime.store, bus=runtime.bus,
                                                   tenancy=tenancy)
    gctx: GatewayContext = runtime.shared["gateway"]
    return gctx


def authenticator(runtime: Runtime) -> Callable[[Mapping[str, str]], str]:
    """The API-key check and rate limit of every gRPC call the gateway serves (health and reflection excepted).

    The Operations servicers call it again to scope their answers, so an Operations call costs two units.
    """
    return gateway_context(runtime).tenancy.admit_headers


def register(server: grpc.Server, runtime: Runtime) -> None:
    gctx = gateway_context(runtime)
    channels = Channels(gctx.settings)
    runtime.operations.register(OperationSpec(gw.CreateRunRequest, gw.Run, gw.RunMetadata,
                                              PipelineRunner(gctx, channels), resumable=True))
    # The viewer's tile builds (BuildCloudTilesRequest): rerunning one from the start is safe.
    runtime.operations.register(OperationSpec(gw.BuildCloudTilesRequest, gw.CloudTiles, gw.BuildCloudTilesMetadata,
                                              TileBuilder(), resumable=True))
    add_gateway_services(server, gctx, runtime.operations)


DEFINITION = ServiceDefinition(
    name=SERVICE, grpc_services=GRPC_SERVICES, register=register, settings_type=GatewaySettings,
    authenticator=authenticator,
)


class HttpApi(Companion):
    """The HTTP API and web viewer, served by uvicorn on its own thread beside the gRPC server."""

    def __init__(self, app: ServiceApp) -> None:
        settings = app.runtime.settings
        assert isinstance(settings, GatewaySettings)
        api = create_app(gateway_context(app.runtime), app.runtime.operations)
        config = uvicorn.Config(api, host=settings.http_host, port=settings.http_port, log_level="warning",
                                access_log=False, lifespan="off")
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, name="http", daemon=True)
        self.address = f"{settings.http_host}:{settings.http_port}"

    def start(self) -> None:
        self.thread.start()
        log.info("http serving", extra={"fields": {"http": self.address}})

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(10)


def companions(app: ServiceApp) -> Companion:
    """What runs beside the gateway's gRPC server: the HTTP API and the sweeper of expired uploads."""
    gctx = gateway_context(app.runtime)
    return Companions(HttpApi(app), UploadSweeper(gctx, gctx.settings.upload_sweep_interval_s))


def run(argv: list[str] | None = None) -> int:
    """Serve gRPC and HTTP until SIGTERM; in-flight calls finish, runs resume on the next start."""
    return run_service(DEFINITION, argv, companion=companions)
