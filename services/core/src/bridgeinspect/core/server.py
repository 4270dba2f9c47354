"""gRPC server bootstrap shared by every service.

``build_server(definition, settings, store=..., bus=...)`` returns a :class:`ServiceApp` with the
service's servicers plus: grpc.health.v1 (Watch included), server reflection, google.longrunning
Operations and the watch stream, Prometheus metrics, JSON logs, error mapping from
:class:`~bridgeinspect.core.errors.ServiceError` to rich google.rpc.Status, message-size limits and
optional TLS/mTLS (what each call passes through: core.interceptor). ``run_service`` is the process entry point: SIGTERM flips health to NOT_SERVING and lets
in-flight calls finish within the grace period.
"""

from __future__ import annotations

import logging
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import grpc
from grpc_health.v1 import health, health_pb2, health_pb2_grpc
from grpc_reflection.v1alpha import reflection

from bridgeinspect.core import registry
from bridgeinspect.core.bus import BusConfig, EventBus
from bridgeinspect.core.config import ConfigError, ServiceSettings, load_settings
from bridgeinspect.core.interceptor import (
    INSPECTION_HEADER,
    PUBLIC_SERVICES,
    TENANT_HEADER,
    Authenticator,
    ServerInterceptor,
    metadata_of,
)
from bridgeinspect.core.logs import configure_logging
from bridgeinspect.core.metrics import Metrics
from bridgeinspect.core.operation_api import add_operation_services
from bridgeinspect.core.operations import OperationManager
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.core.takeover import Heartbeats, TakeoverLoop

# Re-exported: the call-metadata names were defined here before core.interceptor held them.
__all__ = [
    "INSPECTION_HEADER",
    "PUBLIC_SERVICES",
    "TENANT_HEADER",
    "Authenticator",
    "Companion",
    "Companions",
    "InstanceIdInUse",
    "Runtime",
    "ServiceApp",
    "ServiceDefinition",
    "build_server",
    "metadata_of",
    "run_service",
    "settings_or_exit",
]

log = logging.getLogger(__name__)


@dataclass
class Runtime:
    """Collaborators a service's servicers are built with."""

    settings: ServiceSettings
    store: ArtifactStore
    bus: EventBus | None
    metrics: Metrics
    operations: OperationManager
    # Service-wide objects that the servicers, the authenticator and a companion share (built once).
    shared: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class ServiceDefinition:
    """What makes one service: its name, gRPC services and how to add its servicers.

    `authenticator`, when set, builds the check every non-public call passes before its handler runs (the
    gateway's API keys); the shared Operations servicers then show a caller only its tenant's operations.
    Internal services leave it unset: they are reached only by the gateway, over mTLS in secure mode.
    """

    name: str
    grpc_services: tuple[str, ...]
    register: Callable[[grpc.Server, Runtime], None]
    settings_type: type[ServiceSettings] = ServiceSettings
    authenticator: Callable[[Runtime], Authenticator] | None = None

    @property
    def default_grpc_port(self) -> int:
        """From the service registry (core.registry); 50051 for a service outside it (tests)."""
        known = registry.BY_NAME.get(self.name)
        return known.grpc_port if known is not None else 50051

    @property
    def default_metrics_port(self) -> int:
        known = registry.BY_NAME.get(self.name)
        return known.metrics_port if known is not None else 9100


def _credentials(settings: ServiceSettings) -> grpc.ServerCredentials | None:
    if settings.tls_cert_file is None:
        return None
    assert settings.tls_key_file is not None
    pair = [(settings.tls_key_file.read_bytes(), settings.tls_cert_file.read_bytes())]
    if settings.tls_client_ca_file is not None:
        return grpc.ssl_server_credentials(
            pair, root_certificates=settings.tls_client_ca_file.read_bytes(), require_client_auth=True
        )
    return grpc.ssl_server_credentials(pair)


@dataclass
class ServiceApp:
    """A built service: start it, stop it, find its ports."""

    definition: ServiceDefinition
    runtime: Runtime
    server: grpc.Server
    health: health.HealthServicer
    port: int
    metrics_port: int = 0
    _stopped: threading.Event = field(default_factory=threading.Event)
    _takeover: TakeoverLoop | None = None

    @property
    def address(self) -> str:
        return f"{self.runtime.settings.grpc_host}:{self.port}"

    def start(self) -> ServiceApp:
        self._refuse_duplicate_instance()
        self.server.start()
        self.metrics_port = self.runtime.metrics.serve(self.runtime.settings.metrics_port,
                                                       self.runtime.settings.grpc_host)
        if self.runtime.bus is not None:
            self.runtime.bus.declare_liveliness(self.definition.name, self.runtime.settings.instance_id)
        heartbeats = Heartbeats(self.runtime.store, self.definition.name, self.runtime.settings.instance_id)
        stale_s = 3 * self.runtime.settings.takeover_interval_s
        actions = self.runtime.operations.recover(self._live_tokens() | heartbeats.fresh(stale_s=stale_s))
        if actions:
            log.info("recovered operations", extra={"fields": {"actions": actions}})
        self._takeover = TakeoverLoop(heartbeats, self.runtime.operations.take_over, self._live_tokens,
                                      interval_s=self.runtime.settings.takeover_interval_s)
        self._takeover.start()
        for name in ("", *self.definition.grpc_services):
            self.health.set(name, health_pb2.HealthCheckResponse.SERVING)
        log.info(
            "serving",
            extra={"fields": {"grpc": self.address, "metrics_port": self.metrics_port}},
        )
        return self

    def _refuse_duplicate_instance(self, wait_s: float = 12.0) -> None:
        """Raise InstanceIdInUse while another live process holds this instance id's liveliness token.

        Its start-up recovery would otherwise take the live process's running operations for its own dead
        ones and fail (or rerun) them. A crashed process's token goes when the router sees its session end
        (at once for a killed process, within Zenoh's 10 s lease for a lost host), so the check waits that long.
        """
        me = self.runtime.settings.instance_id
        deadline = time.monotonic() + wait_s
        while me in self._live_tokens():
            if time.monotonic() >= deadline:
                raise InstanceIdInUse(f"instance id {me!r} of {self.definition.name} is already in use by a "
                                      "running process; give each replica its own BRIDGEINSPECT_INSTANCE_ID")
            time.sleep(0.5)

    def _live_tokens(self) -> set[str]:
        """Instances of this service whose Zenoh liveliness token is up (none known without a bus)."""
        if self.runtime.bus is None:
            return set()
        return set(self.runtime.bus.alive_instances(timeout_s=0.5).get(self.definition.name, []))

    def stop(self, grace_s: float | None = None) -> None:
        """Graceful stop: NOT_SERVING, in-flight calls finish within the grace, operations interrupted."""
        if self._stopped.is_set():
            return
        self._stopped.set()
        if self._takeover is not None:
            self._takeover.stop()
        grace = self.runtime.settings.shutdown_grace_s if grace_s is None else grace_s
        self.health.enter_graceful_shutdown()
        done = self.server.stop(grace)
        self.runtime.operations.shutdown(grace_s=min(grace, 2.0))
        done.wait(grace + 1)
        self.runtime.metrics.stop()
        log.info("stopped")

    def wait(self) -> None:
        self._stopped.wait()


class InstanceIdInUse(RuntimeError):
    """Another live process of the service runs under this instance id."""


def build_server(
    definition: ServiceDefinition,
    settings: ServiceSettings,
    *,
    store: ArtifactStore,
    bus: EventBus | None,
    metrics: Metrics | None = None,
) -> ServiceApp:
    """Build (not start) a service with the shared runtime around its servicers."""
    metrics = metrics or Metrics(definition.name)
    operations = OperationManager(
        service=definition.name, store=store, bus=bus, instance_id=settings.instance_id,
        workers=settings.operation_workers, metrics=metrics, work_dir=settings.work_dir,
    )
    runtime = Runtime(settings=settings, store=store, bus=bus, metrics=metrics, operations=operations)
    authenticator = definition.authenticator(runtime) if definition.authenticator is not None else None
    options = [
        ("grpc.max_receive_message_length", settings.max_message_bytes),
        ("grpc.max_send_message_length", settings.max_message_bytes),
        ("grpc.so_reuseport", 0),
    ]
    server = grpc.server(
        ThreadPoolExecutor(max_workers=settings.grpc_workers, thread_name_prefix=f"{definition.name}-rpc"),
        interceptors=[ServerInterceptor(definition.name, metrics, authenticator)],
        options=options,
    )
    health_servicer = health.HealthServicer(
        experimental_non_blocking=True,
        experimental_thread_pool=ThreadPoolExecutor(max_workers=2, thread_name_prefix="health"),
    )
    health_pb2_grpc.add_HealthServicer_to_server(health_servicer, server)
    for name in ("", *definition.grpc_services):
        health_servicer.set(name, health_pb2.HealthCheckResponse.NOT_SERVING)
    scope = None
    if authenticator is not None:
        auth = authenticator

        def scope(context: grpc.ServicerContext) -> str:
            return f"tenants/{auth(metadata_of(context))}/"

    op_services = add_operation_services(server, operations, scope=scope)
    definition.register(server, runtime)
    service_names = [
        *definition.grpc_services,
        *op_services,
        health_pb2.DESCRIPTOR.services_by_name["Health"].full_name,
        reflection.SERVICE_NAME,
    ]
    reflection.enable_server_reflection(service_names, server)
    address = f"{settings.grpc_host}:{settings.grpc_port}"
    creds = _credentials(settings)
    port = server.add_secure_port(address, creds) if creds else server.add_insecure_port(address)
    if port == 0:
        raise RuntimeError(f"could not bind gRPC to {address}")
    return ServiceApp(definition, runtime, server, health_servicer, port)


def settings_or_exit(definition: ServiceDefinition) -> ServiceSettings:
    """The service's settings; a bad value prints which variable and rule, then exits with status 2."""
    try:
        return load_settings(definition.settings_type, **_defaults(definition))
    except ConfigError as exc:
        print(f"{definition.name}: {exc.message}", file=sys.stderr)
        raise SystemExit(2) from None


class Companion:
    """Something a service process runs beside its gRPC server (the gateway's HTTP API, say)."""

    def start(self) -> None:
        raise NotImplementedError

    def stop(self) -> None:
        raise NotImplementedError


class Companions(Companion):
    """Several companions started in order and stopped in reverse."""

    def __init__(self, *parts: Companion) -> None:
        self.parts = parts

    def start(self) -> None:
        for part in self.parts:
            part.start()

    def stop(self) -> None:
        for part in reversed(self.parts):
            part.stop()


def run_service(definition: ServiceDefinition, argv: list[str] | None = None, *,
                companion: Callable[[ServiceApp], Companion] | None = None) -> int:
    """Process entry point: read settings, connect to storage and events, serve until SIGTERM.

    `companion` builds something to run beside the gRPC server; it starts first and stops first.
    """
    settings = settings_or_exit(definition)
    configure_logging(definition.name, settings.instance_id, settings.log_level)
    store = ArtifactStore.from_settings(settings)
    _retry("object store", store.ensure_bucket)
    bus = EventBus(BusConfig.from_settings(settings))
    app = build_server(definition, settings, store=store, bus=bus)
    extra = companion(app) if companion is not None else None
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    if extra is not None:
        extra.start()
    try:
        app.start()
    except InstanceIdInUse as exc:
        log.error(str(exc))
        print(f"{definition.name}: {exc}", file=sys.stderr)
        if extra is not None:
            extra.stop()
        bus.close()
        return 3
    stop.wait()
    if extra is not None:
        extra.stop()
    app.stop()
    bus.close()
    return 0


def _defaults(definition: ServiceDefinition) -> dict[str, object]:
    """Per-service defaults applied unless the environment sets them."""
    import os

    from bridgeinspect.core.config import ENV_PREFIX

    defaults: dict[str, object] = {"service_name": definition.name}
    if f"{ENV_PREFIX}GRPC_PORT" not in os.environ:
        defaults["grpc_port"] = definition.default_grpc_port
    if f"{ENV_PREFIX}METRICS_PORT" not in os.environ:
        defaults["metrics_port"] = definition.default_metrics_port
    return defaults


def _retry(what: str, fn: Callable[[], None], attempts: int = 30, delay_s: float = 1.0) -> None:
    for attempt in range(1, attempts + 1):
        try:
            fn()
            return
        except Exception as exc:
            if attempt == attempts:
                raise RuntimeError(f"{what} unreachable after {attempts} attempts: {exc}") from exc
            log.warning("%s not ready (%s); retrying", what, exc)
            time.sleep(delay_s)
