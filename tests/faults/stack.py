"""A private stack for one fault test: its own MinIO and Zenoh router (so a test may stop them), the services a
short run needs, and the gateway, all on loopback; plus the short pipeline and the checks every fault ends with.

Private infrastructure, not the session's: stopping the shared MinIO would break every other test. Ports stay
fixed across a restart of any process (a restarted MinIO or router must be found where the others look).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import signal
import time
import uuid
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import grpc
import httpx
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import symbol_database

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2  # noqa: F401
from bridgeinspect.core.localstack import MinioServer, ServiceProcess, ZenohRouter, free_port, infra_env
from bridgeinspect.core.storage import ArtifactStore, StoreConfig
from bridgeinspect.planner.v1 import planner_pb2  # noqa: F401  (registers the metadata types unpacked below)
from bridgeinspect.quality_sim.v1 import quality_sim_pb2  # noqa: F401
from tests.contract.gateway_helpers import ADMIN, http_of, new_tenant

# The short pipeline of issue #22: twin, plan, evaluate, a small capture, sample, bolt-tda.
SHORT_STAGES = ["PIPELINE_STAGE_GENERATE_TWIN", "PIPELINE_STAGE_PLAN_FLIGHT", "PIPELINE_STAGE_EVALUATE_PLAN",
                "PIPELINE_STAGE_SIMULATE_CAPTURE", "PIPELINE_STAGE_SAMPLE_POINT_CLOUD",
                "PIPELINE_STAGE_FIND_MISSING_BOLTS"]
# Small on purpose: a coarse ray grid, no renders and one worker keep EVALUATE_PLAN to seconds on 2 cores.
# The twin's built-in path (the capture these tests were sized with), not the plan's default share.
SHORT_SPEC: dict = {"stages": SHORT_STAGES, "simulate_capture": {"width_px": 160, "height_px": 120},
                    "capture_path": "CAPTURE_PATH_BUILT_IN",
                    "plan_flight": {"front_overlap": 0.3, "side_overlap": 0.3},
                    "evaluate_plan": {"ray_grid_columns": 24, "skip_renders": True, "workers": 1},
                    "sample_point_cloud": {"point_spacing_mm": 6.0, "max_view_distance_m": 8.0}}
TWIN = {"preset": "TWIN_PRESET_STEEL_PLATE_GIRDER", "seed": "7"}
SERVICES = ("quality-sim", "planner", "bolt-tda")
TERMINAL = ("OPERATION_STATE_SUCCEEDED", "OPERATION_STATE_FAILED", "OPERATION_STATE_CANCELLED")
# Keys outside any inspection that the platform itself keeps: operation records, heartbeats, claims, the
# gateway's tenants, keys and indexes. Anything else outside an inspection's prefix is an orphan.
BOOKKEEPING = ("_operations/", "_gateway/", "_takeover/")
FAST = {"BRIDGEINSPECT_TAKEOVER_INTERVAL_S": "0.5", "BRIDGEINSPECT_SHUTDOWN_GRACE_S": "2"}


@dataclass
class FaultStack:
    """MinIO, a Zenoh router, the short pipeline's services and a gateway, each restartable on its ports."""

    root: Path
    bucket: str = field(default_factory=lambda: f"faults-{uuid.uuid4().hex[:10]}")
    minio: MinioServer | None = None
    router: ZenohRouter | None = None
    procs: dict[str, ServiceProcess] = field(default_factory=dict)
    extra: dict[str, dict[str, str]] = field(default_factory=dict)
    inspections: list[str] = field(default_factory=list)
    _store: ArtifactStore | None = None

    # -- processes ----------------------------------------------------------------------------------------
    def env(self) -> dict[str, str]:
        assert self.minio is not None and self.router is not None
        return {**infra_env(self.minio, self.router, self.bucket), "PYTHONUNBUFFERED": "1",
                "BRIDGEINSPECT_WORK_DIR": str(self.root / "work"), "PATH": os.environ.get("PATH", ""), **FAST}

    def up(self, services: Iterable[str] = SERVICES, **extra: dict[str, str]) -> FaultStack:
        """Start everything; `extra` maps a process name to environment variables of its own."""
        self.extra = dict(extra)
        self.minio = MinioServer(self.root / "minio").start()
        self.router = ZenohRouter(self.root / "logs").start()
        self.store.ensure_bucket()
        for name in services:
            self.start(name)
        self.start("gateway")
        return self

    def start(self, name: str, **env: str) -> ServiceProcess:
        """Start (or start again, on the same ports) one service or the gateway."""
        old = self.procs.get(name)
        base = {**self.env(), **self.extra.get(name, {}), **env}
        if name == "gateway":
            targets = {f"BRIDGEINSPECT_{n.upper().replace('-', '_')}_TARGET": p.address
                       for n, p in self.procs.items() if n != "gateway"}
            base = {**targets, "BRIDGEINSPECT_ADMIN_KEY": ADMIN, **base}
        proc = ServiceProcess(name, name.replace("-", "_"), self.root / "logs", base,
                              grpc_port=old.grpc_port if old else 0, metrics_port=old.metrics_port if old else 0,
                              http_port=(old.http_port if old else free_port()) if name == "gateway" else 0)
        self.procs[name] = proc.start(timeout_s=120)
        return proc

    def kill(self, name: str) -> None:
        self.procs[name].kill()

    def signal(self, name: str, sig: int) -> None:
        """Send `sig` (SIGSTOP freezes a process as a hang would; SIGCONT thaws it)."""
        proc = self.procs[name].process
        assert proc is not None and proc.proc is not None and proc.alive
        os.kill(proc.proc.pid, sig)

    def heal(self) -> None:
        """Bring back whatever an earlier test left stopped, frozen or reconfigured, so each test starts whole."""
        assert self.minio is not None and self.router is not None
        if not (self.minio.process and self.minio.process.alive):
            self.start_minio()
        if not (self.router.process and self.router.process.alive):
            self.router = ZenohRouter(self.root / "logs", port=self.router.port).start()
        for name in [n for n in self.procs if n != "gateway"] + ["gateway"]:
            proc = self.procs[name].process
            if proc is not None and proc.alive:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(proc.proc.pid, signal.SIGCONT)  # type: ignore[union-attr]
            if proc is None or not proc.alive or self.procs[name].env.get("BRIDGEINSPECT_WORK_DIR") != \
                    self.env()["BRIDGEINSPECT_WORK_DIR"]:
                self.procs[name].stop()
                self.start(name)

    def down(self) -> None:
        for proc in reversed(list(self.procs.values())):
            proc.stop()
        if self.router is not None:
            self.router.stop()
        if self.minio is not None:
            self.minio.stop()

    def restart_router(self, pause_s: float = 1.0) -> None:
        assert self.router is not None and self.router.process is not None
        self.router.process.kill()
        time.sleep(pause_s)
        self.router = ZenohRouter(self.root / "logs", port=self.router.port).start()

    def stop_minio(self) -> None:
        assert self.minio is not None and self.minio.process is not None
        self.minio.process.kill()

    def start_minio(self) -> None:
        assert self.minio is not None
        self.minio = MinioServer(self.root / "minio", port=self.minio.port,
                                 console_port=self.minio.console_port).start()

    @property
    def store(self) -> ArtifactStore:
        if self._store is None:
            assert self.minio is not None
            self._store = ArtifactStore(StoreConfig(self.minio.endpoint, self.minio.access_key,
                                                    self.minio.secret_key, self.bucket))
        return self._store

    @property
    def gateway(self) -> ServiceProcess:
        return self.procs["gateway"]

    def log_tail(self, name: str, lines: int = 60) -> str:
        proc = self.procs[name].process
        return proc.tail(lines) if proc else ""

    # -- the short pipeline -------------------------------------------------------------------------------
    def tenant(self) -> tuple[str, httpx.Client]:
        tenant, key = new_tenant(self.gateway)
        return tenant, http_of(self.gateway, key)

    def twin_inspection(self, client: httpx.Client, tenant: str, ident: str = "i") -> str:
        bridge = client.post(f"/v1/tenants/{tenant}/bridges", params={"bridge_id": f"twin-{ident}"},
                             json={"display_name": "Twin", "synthetic_twin": TWIN})
        assert bridge.status_code == 201, bridge.text
        insp = client.post(f"/v1/{bridge.json()['name']}/inspections", params={"inspection_id": ident},
                           json={"display_name": "Faults"})
        assert insp.status_code == 201, insp.text
        self.inspections.append(str(insp.json()["name"]))
        return self.inspections[-1]

    def start_run(self, client: httpx.Client, inspection: str, spec: dict | None = None) -> str:
        resp = client.post(f"/v1/{inspection}/runs", json={"spec": spec or SHORT_SPEC},
                           params={"request_id": str(uuid.uuid4())})
        assert resp.status_code == 202, resp.text
        return str(resp.json()["run"]["name"])


def get_json(client: httpx.Client, path: str, timeout_s: float = 60) -> dict:
    """GET that rides out a gateway restart or a store outage (connection refused, 503) until timeout_s."""
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            resp = client.get(path)
            if resp.status_code == 200:
                return dict(resp.json())
            if resp.status_code < 500 or time.monotonic() > deadline:
                raise AssertionError(f"GET {path}: {resp.status_code} {resp.text[:500]}")
        except httpx.TransportError:
            if time.monotonic() > deadline:
                raise
        time.sleep(0.5)


def wait_stage(client: httpx.Client, run: str, stage: str, states: tuple[str, ...], timeout_s: float = 300) -> dict:
    """Poll the run until `stage` is in one of `states` (RUNNING with percent > 0 when that is asked)."""
    deadline = time.monotonic() + timeout_s
    body: dict = {}
    while time.monotonic() < deadline:
        body = get_json(client, f"/v1/{run}")
        for s in body.get("stages", []):
            if s["stage"] == stage and s.get("state") in states:
                if "OPERATION_STATE_RUNNING" in states and s.get("state") == "OPERATION_STATE_RUNNING" \
                        and not s.get("operation"):
                    break
                return body
        if body.get("state") in TERMINAL:
            raise AssertionError(f"run ended before {stage} reached {states}: {body}")
        time.sleep(0.25)
    raise TimeoutError(f"{stage} not in {states} after {timeout_s} s: {body}")


def wait_run(client: httpx.Client, run: str, timeout_s: float = 600) -> dict:
    deadline = time.monotonic() + timeout_s
    body: dict = {}
    while time.monotonic() < deadline:
        body = get_json(client, f"/v1/{run}", timeout_s=120)
        if body.get("state") in TERMINAL:
            return body
        time.sleep(0.5)
    raise TimeoutError(f"{run} not finished after {timeout_s} s: {body}")


# -- the checks every fault ends with ---------------------------------------------------------------------
def listed_artifacts(client: httpx.Client, inspection: str, run: dict) -> list[dict]:
    """Every artifact the run's stages name as outputs plus every artifact the inspection lists."""
    out = [o for s in run.get("stages", []) for o in s.get("outputs", [])]
    page = get_json(client, f"/v1/{inspection}/artifacts?page_size=1000")
    out += [a.get("ref", a) for a in page.get("artifacts", [])]
    return out


def check_complete(store: ArtifactStore, refs: list[dict]) -> int:
    """Every listed artifact exists, its stored SHA-256 (recorded at write time) matches the reference and the
    bytes hash to it; returns how many were checked. Raises naming the first lost or partial one."""
    seen = set()
    for ref in refs:
        key = ref.get("key")
        if not key or key in seen:
            continue
        seen.add(key)
        stored = store.stat(key)
        assert stored is not None, f"artifact lost: {key}"
        assert stored.sha256, f"no sha256 recorded at write time: {key}"
        want = ref.get("sha256", "") or stored.sha256
        assert stored.sha256 == want, f"{key}: recorded {stored.sha256}, referenced {want}"
        sha, size = hashlib.sha256(), 0
        for chunk in store.iter_chunks(key):
            sha.update(chunk)
            size += len(chunk)
        assert sha.hexdigest() == stored.sha256, f"artifact partial or corrupt: {key}"
        assert int(ref.get("size_bytes", size) or size) == size, f"{key}: size {size} != {ref.get('size_bytes')}"
    return len(seen)


def orphans(store: ArtifactStore, inspections: Iterable[str], failed_prefixes: Iterable[str] = ()) -> list[str]:
    """Objects that no one owns: outside every inspection's prefix and the platform's bookkeeping, any leftover
    temporary object, and anything under the prefix of a failed or cancelled operation (deleted on failure)."""
    owned = tuple(f"{i}/" for i in inspections) + BOOKKEEPING
    failed = tuple(failed_prefixes)
    out = []
    for key in store.list(""):
        doc = key.startswith("tenants/") and key.endswith("/_resource.json")  # a tenant's bridge documents
        if key.startswith("_tmp/") or not (doc or key.startswith(owned)) or (failed and key.startswith(failed)):
            out.append(key)
    return out


def failed_operation_prefixes(stack: FaultStack, inspection: str) -> list[str]:
    """The artifact prefixes of every operation of `inspection` that a service ended failed or cancelled
    (interrupted attempts included: the run itself names only each stage's last operation)."""
    out = []
    for name, proc in stack.procs.items():
        if name == "gateway" or not proc.process or not proc.process.alive:
            continue
        with grpc.insecure_channel(proc.address) as channel:
            stub = operations_grpc_pb2.OperationsStub(channel)
            listed = stub.ListOperations(lro.ListOperationsRequest(filter=f'inspection="{inspection}"',
                                                                   page_size=500), timeout=30)
        for op in listed.operations:
            if op.done and op.HasField("error"):
                out.append(f"{inspection}/{name}/{op.name.split('/', 1)[1]}/")
    return out


def attempts_of(stack: FaultStack, service: str, inspection: str) -> list[int]:
    """The attempt count of each of the service's operations for `inspection` (2+: resumed after a restart)."""
    out = []
    for op in operations_of(stack, service, inspection):
        meta = symbol_database.Default().GetSymbol(op.metadata.TypeName())()
        op.metadata.Unpack(meta)
        out.append(int(meta.info.attempt))
    return out


def operations_of(stack: FaultStack, service: str, inspection: str) -> list[lro.Operation]:
    with grpc.insecure_channel(stack.procs[service].address) as channel:
        stub = operations_grpc_pb2.OperationsStub(channel)
        return list(stub.ListOperations(lro.ListOperationsRequest(filter=f'inspection="{inspection}"',
                                                                  page_size=500), timeout=30).operations)
