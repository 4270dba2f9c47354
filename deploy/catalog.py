"""What deploying each service needs beyond the service registry: system libraries, resources, who calls it.

The registry (`bridgeinspect.core.registry`) knows each service's name, module, gRPC service and ports;
`deploy/render.py` joins it with the facts below to write the Containerfiles and the Kubernetes manifests,
and `tests/deploy` checks that the two agree. A service missing here runs with `Facts()`'s defaults; one named
here but not in the registry stops the render.

Resources are starting points sized from the services' measured figures where there are some (sfm's
2,067-image sparse run peaks at 1,057 MiB; bolt-tda caps each connection at 1 GiB by default; quality-sim
renders in 2 processes), not measurements of these pods: watch `container_memory_working_set_bytes` and adjust.
"""

from __future__ import annotations

from dataclasses import dataclass

from bridgeinspect.core.registry import GATEWAY, SERVICES, ServiceEntry

# open3d-cpu's wheel links libGL, libEGL, libgomp and libusb from the system (libEGL found missing by running the
# scratch-built bolt-tda image: the development machines have it through chromium).
OPEN3D_LIBS = ("libgomp1", "libgl1", "libegl1", "libusb-1.0-0")
IMAGE_REPOSITORY = "bridgeinspect"  # image names: bridgeinspect/<service>, registry set per overlay
IMAGE_TAG = "0.1.0"  # the distributions' version (every pyproject.toml)
UID = 10001  # the non-root user every container runs as (no name needed: nothing reads /etc/passwd)


@dataclass(frozen=True)
class Facts:
    """Deployment facts of one service that the registry does not hold."""

    apt: tuple[str, ...] = ()  # Debian runtime libraries its wheels need
    cpu: str = "500m"  # request (no CPU limit: throttling a gRPC server only adds latency)
    memory: str = "512Mi"  # request
    memory_limit: str = "1Gi"
    work_size: str = "2Gi"  # emptyDir for BRIDGEINSPECT_WORK_DIR (operation scratch)
    callers: tuple[str, ...] = ("gateway",)  # pods allowed to reach its gRPC port
    max_replicas: int = 4  # production HorizontalPodAutoscaler bound
    operation_workers: int = 2  # BRIDGEINSPECT_OPERATION_WORKERS: operations one replica runs at once
    # The variable that points a service's replicas at their own headless Service, for one that hands work to its
    # peers (sfm's split-merge sub-models, MapSubmodel); "" for the others.
    peer_target_env: str = ""


FACTS: dict[str, Facts] = {
    "planner": Facts(memory="512Mi", memory_limit="2Gi"),
    # The planner calls EvaluatePlan when a request asks options.optimize.
    "quality-sim": Facts(apt=OPEN3D_LIBS, cpu="2", memory="2Gi", memory_limit="6Gi", work_size="10Gi",
                         callers=("gateway", "planner"), max_replicas=8),
    # sfm's own replicas call it too: the coordinator hands sub-models to its peers (issue #21, MapSubmodel).
    "sfm": Facts(apt=OPEN3D_LIBS, cpu="2", memory="4Gi", memory_limit="12Gi", work_size="40Gi",
                 callers=("gateway", "sfm"), max_replicas=8, operation_workers=1,
                 peer_target_env="BRIDGEINSPECT_SFM_SUBMODEL_TARGET"),
    "detector": Facts(cpu="1", memory="1Gi", memory_limit="3Gi", work_size="10Gi"),
    "mapper": Facts(apt=OPEN3D_LIBS, cpu="1", memory="1Gi", memory_limit="4Gi", work_size="10Gi"),
    "bolt-tda": Facts(apt=OPEN3D_LIBS, cpu="2", memory="2Gi", memory_limit="6Gi", work_size="10Gi", max_replicas=6),
    "reporter": Facts(cpu="1", memory="1Gi", memory_limit="3Gi", work_size="5Gi"),
    "gateway": Facts(cpu="500m", memory="512Mi", memory_limit="2Gi", work_size="5Gi", callers=(), max_replicas=4),
}


def facts_of(name: str) -> Facts:
    """A service's deployment facts; a service not in FACTS runs with the defaults (no system libraries, a
    500m/512Mi request, called by the gateway), so a new service needs a row only where those do not fit."""
    return FACTS.get(name, Facts())


@dataclass(frozen=True)
class Deployable:
    """A registry entry joined with its deployment facts."""

    entry: ServiceEntry
    facts: Facts

    @property
    def name(self) -> str:
        return self.entry.name

    @property
    def package(self) -> str:
        """Its distribution in uv.lock."""
        return f"bridgeinspect-{self.entry.name}"

    @property
    def source_dir(self) -> str:
        """Its folder, relative to the repository root (where its Containerfile lives)."""
        return "gateway" if self.entry is GATEWAY else f"services/{self.entry.name}"

    @property
    def image(self) -> str:
        return f"{IMAGE_REPOSITORY}/{self.entry.name}"

    @property
    def command(self) -> list[str]:
        """The container's command: the locked environment's Python running the service module."""
        return ["/opt/venv/bin/python", "-m", f"bridgeinspect.{self.entry.module}"]

    @property
    def calls(self) -> tuple[str, ...]:
        """The services whose callers name this one: it needs a caller certificate, and their targets."""
        return tuple(s.name for s in SERVICES if self.name in facts_of(s.name).callers)


def deployables() -> list[Deployable]:
    """Every service of the registry, then the gateway, each with its facts."""
    entries = [*SERVICES, GATEWAY]
    names = {e.name for e in entries}
    unknown = set(FACTS) - names
    if unknown:
        raise KeyError(f"deploy/catalog.py FACTS names services the registry does not: {sorted(unknown)}")
    for name, facts in FACTS.items():
        bad = [c for c in facts.callers if c not in names]
        if bad:
            raise KeyError(f"{name}: callers {bad} are not services")
    return [Deployable(e, facts_of(e.name)) for e in entries]
