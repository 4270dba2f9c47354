"""The gateway process: the agency gRPC front, the HTTP API, and the pipeline runner."""

from __future__ import annotations

import logging
import signal
import threading

import grpc
import uvicorn

from bridgeinspect.core.bus import BusConfig, EventBus
from bridgeinspect.core.logs import configure_logging
from bridgeinspect.core.operations import OperationSpec
from bridgeinspect.core.server import (
    Runtime,
    ServiceApp,
    ServiceDefinition,
    _retry,
    build_server,
    settings_or_exit,
)
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.gateway.grpc_api import add_gateway_services
from bridgeinspect.gateway.http_api import create_app
from bridgeinspect.gateway.pipeline import PipelineRunner
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.settings import GatewaySettings
from bridgeinspect.gateway.tenancy import SERVICE, Tenancy
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

log = logging.getLogger(__name__)
GRPC_SERVICES = tuple(gw.DESCRIPTOR.services_by_name[n].full_name
                      for n in ("BridgeService", "InspectionService", "UploadService", "RunService",
                                "ArtifactService"))


class Channels:
    """One long-lived gRPC channel per downstream service."""

    def __init__(self, settings: GatewaySettings) -> None:
        self.settings = settings
        self._channels: dict[str, grpc.Channel] = {}
        self._lock = threading.Lock()

    def __call__(self, service: str) -> grpc.Channel:
        with self._lock:
            if service not in self._channels:
                self._channels[service] = grpc.insecure_channel(
                    self.settings.target(service),
                    options=[("grpc.max_receive_message_length", self.settings.max_message_bytes)],
                )
            return self._channels[service]

    def close(self) -> None:
        with self._lock:
            for channel in self._channels.values():
                channel.close()
            self._channels.clear()


def gateway_context(runtime: Runtime) -> GatewayContext:
    settings: GatewaySettings = runtime.settings  # type: ignore[assignment]
    return GatewayContext(settings=settings, store=runtime.store, bus=runtime.bus,
                          tenancy=Tenancy(runtime.store, settings.admin_key))


def register(server: grpc.Server, runtime: Runtime) -> None:
    gctx = gateway_context(runtime)
    channels = Channels(gctx.settings)
    runtime.operations.register(OperationSpec(gw.CreateRunRequest, gw.Run, gw.RunMetadata,
                                              PipelineRunner(gctx, channels), resumable=True))
    add_gateway_services(server, gctx, runtime.operations)


DEFINITION = ServiceDefinition(
    name=SERVICE, grpc_services=GRPC_SERVICES, register=register, settings_type=GatewaySettings,
    default_grpc_port=50060, default_metrics_port=9160,
)


def build_http(app: ServiceApp) -> uvicorn.Server:
    settings: GatewaySettings = app.runtime.settings  # type: ignore[assignment]
    api = create_app(gateway_context(app.runtime), app.runtime.operations)
    config = uvicorn.Config(api, host=settings.http_host, port=settings.http_port, log_level="warning",
                            access_log=False, lifespan="off")
    return uvicorn.Server(config)


def run(argv: list[str] | None = None) -> int:
    """Serve gRPC and HTTP until SIGTERM; in-flight calls finish, runs resume on the next start."""
    settings = settings_or_exit(DEFINITION)
    configure_logging(SERVICE, settings.instance_id, settings.log_level)
    store = ArtifactStore.from_settings(settings)
    _retry("object store", store.ensure_bucket)
    bus = EventBus(BusConfig.from_settings(settings))
    app = build_server(DEFINITION, settings, store=store, bus=bus)
    http = build_http(app)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    http_thread = threading.Thread(target=http.run, name="http", daemon=True)
    http_thread.start()
    app.start()
    log.info("http serving", extra={"fields": {"http": f"{settings.http_host}:{settings.http_port}"}})
    stop.wait()
    http.should_exit = True
    app.stop()
    http_thread.join(10)
    bus.close()
    return 0


