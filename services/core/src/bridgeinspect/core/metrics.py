"""Prometheus metrics shared by every service, served on a per-service HTTP port."""

from __future__ import annotations

from prometheus_client import CollectorRegistry, Counter, Gauge, Histogram, start_http_server

LATENCY_BUCKETS = (0.001, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60)
STAGE_BUCKETS = (0.1, 0.5, 1, 5, 10, 30, 60, 120, 300, 600, 1800, 3600, 7200)


class Metrics:
    """The metric families; one instance per process, on its own registry."""

    def __init__(self, service: str, registry: CollectorRegistry | None = None) -> None:
        self.service = service
        self.registry = registry or CollectorRegistry(auto_describe=True)
        self.rpc_total = Counter(
            "bridgeinspect_rpc_total", "RPCs handled, by method and status code.",
            ["service", "method", "code"], registry=self.registry,
        )
        self.rpc_seconds = Histogram(
            "bridgeinspect_rpc_seconds", "RPC latency in seconds, by method and status code.",
            ["service", "method", "code"], buckets=LATENCY_BUCKETS, registry=self.registry,
        )
        self.rpc_in_flight = Gauge(
            "bridgeinspect_rpc_in_flight", "RPCs being handled now.", ["service", "method"],
            registry=self.registry,
        )
        self.operations_total = Counter(
            "bridgeinspect_operations_total", "Operations finished, by request type and final state.",
            ["service", "type", "state"], registry=self.registry,
        )
        self.operations_in_flight = Gauge(
            "bridgeinspect_operations_in_flight", "Operations accepted and not yet finished.",
            ["service"], registry=self.registry,
        )
        self.stage_seconds = Histogram(
            "bridgeinspect_operation_stage_seconds", "Time spent per operation stage in seconds.",
            ["service", "type", "stage"], buckets=STAGE_BUCKETS, registry=self.registry,
        )
        self.http_total = Counter(
            "bridgeinspect_http_requests_total", "HTTP requests, by route and status.",
            ["service", "route", "method", "status"], registry=self.registry,
        )

    def serve(self, port: int, host: str = "127.0.0.1") -> int:
        """Serve /metrics on `port` (0 picks a free one); returns the bound port."""
        server, _thread = start_http_server(port, addr=host, registry=self.registry)
        self._server = server
        return int(server.server_port)

    def stop(self) -> None:
        server = getattr(self, "_server", None)
        if server is not None:
            server.shutdown()
            server.server_close()
