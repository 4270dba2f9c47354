"""The one list of bridgeinspect's services: name, module, gRPC service and default ports.

Read by every service's ServiceDefinition (default ports), the gateway (where each service listens and which
gRPC service a stage calls), the local stack (what to start), the Makefile (`make bench`) and the deploy
files. Adding a service is one entry here plus its own folder.

    python -m bridgeinspect.core.registry names      # planner quality-sim ... (the Makefile reads this)
"""

from __future__ import annotations

import sys
from dataclasses import dataclass


@dataclass(frozen=True)
class ServiceEntry:
    """One deployable service."""

    name: str  # "quality-sim": logs, metrics, events, operation prefixes
    module: str  # "quality_sim": python -m bridgeinspect.<module>, BRIDGEINSPECT_<MODULE>_TARGET
    grpc_service: str  # full name of its main gRPC service
    grpc_port: int  # default gRPC port (fixed-port local stack, container port)
    metrics_port: int  # default Prometheus port
    http_port: int = 0  # the gateway's HTTP API; 0 for the services

    @property
    def target_env(self) -> str:
        """The gateway's variable holding where this service listens."""
        return f"BRIDGEINSPECT_{self.module.upper()}_TARGET"

    @property
    def default_target(self) -> str:
        return f"127.0.0.1:{self.grpc_port}"


SERVICES: tuple[ServiceEntry, ...] = (
    ServiceEntry("planner", "planner", "bridgeinspect.planner.v1.PlannerService", 50061, 9161),
    ServiceEntry("quality-sim", "quality_sim", "bridgeinspect.quality_sim.v1.QualitySimService", 50062, 9162),
    ServiceEntry("sfm", "sfm", "bridgeinspect.sfm.v1.SfmService", 50063, 9163),
    ServiceEntry("detector", "detector", "bridgeinspect.detector.v1.DetectorService", 50064, 9164),
    ServiceEntry("mapper", "mapper", "bridgeinspect.mapper.v1.MapperService", 50065, 9165),
    ServiceEntry("bolt-tda", "bolt_tda", "bridgeinspect.bolt_tda.v1.BoltTdaService", 50066, 9166),
    ServiceEntry("reporter", "reporter", "bridgeinspect.reporter.v1.ReporterService", 50067, 9167),
)
GATEWAY = ServiceEntry("gateway", "gateway", "bridgeinspect.gateway.v1.RunService", 50060, 9160, 8080)
BY_NAME: dict[str, ServiceEntry] = {s.name: s for s in (*SERVICES, GATEWAY)}


def entry(name: str) -> ServiceEntry:
    """The registry entry of a service by name; KeyError naming the known ones otherwise."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise KeyError(f"unknown service {name!r}; known: {', '.join(BY_NAME)}") from None


def main(argv: list[str]) -> int:
    if argv[:1] == ["names"]:
        print(" ".join(s.name for s in (*SERVICES, GATEWAY)))
        return 0
    print("usage: python -m bridgeinspect.core.registry names", file=sys.stderr)
    return 2


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
