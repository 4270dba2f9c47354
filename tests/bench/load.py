"""Load on the real stack (issue #22): concurrent inspections of several tenants on the short pipeline and
concurrent uploads, with API latency, back-pressure and memory figures. A bench, not a test: it runs under
`make bench-faults` (tests/bench/bench_faults.py), never in `make test`.

Counts come from the environment so a shared 2-core machine can scale them down (the JSON says what ran):
LOAD_INSPECTIONS (20), LOAD_TENANTS (3), LOAD_UPLOADS (200), LOAD_RUN_TIMEOUT_S (3600).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import threading
import time
import uuid
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import grpc
import httpx
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import symbol_database

from tests.bench.rpc_load import percentile
from tests.contract.gateway_helpers import jpeg_bytes
from tests.faults.stack import SHORT_SPEC, TERMINAL, FaultStack, check_complete, listed_artifacts

GET_TARGET_P95_MS = 200.0


def _stats(lat_s: list[float]) -> dict[str, Any]:
    lat = sorted(lat_s)
    return {"calls": len(lat), "p50_ms": round(1000 * percentile(lat, 50), 1),
            "p95_ms": round(1000 * percentile(lat, 95), 1), "p99_ms": round(1000 * percentile(lat, 99), 1),
            "max_ms": round(1000 * lat[-1], 1) if lat else None}


class Timed:
    """HTTP clients (one per thread, as separate users would be) that record each call's latency by kind."""

    def __init__(self, base: str, key: str) -> None:
        self.base, self.key = base, key
        self.lat: dict[str, list[float]] = {}
        self.errors: Counter[str] = Counter()
        self._lock = threading.Lock()
        self._local = threading.local()

    @property
    def client(self) -> httpx.Client:
        if not hasattr(self._local, "client"):
            self._local.client = httpx.Client(base_url=self.base, headers={"x-api-key": self.key}, timeout=120)
        return self._local.client

    def call(self, kind: str, method: str, path: str, **kw: Any) -> httpx.Response:
        t0 = time.perf_counter()
        try:
            resp = self.client.request(method, path, **kw)
        except httpx.TransportError as exc:
            with self._lock:
                self.errors[f"{kind}:{type(exc).__name__}"] += 1
            raise
        dt = time.perf_counter() - t0
        with self._lock:
            if resp.status_code >= 400:  # counted, not timed: the figures are of answered calls
                self.errors[f"{kind}:{resp.status_code}"] += 1
            else:
                self.lat.setdefault(kind, []).append(dt)
        return resp


def _queue_sampler(stack: FaultStack, stop: threading.Event, out: dict[str, int]) -> None:
    """Most operations seen PENDING (queued behind busy workers) and RUNNING at once, per service."""
    channels = {n: grpc.insecure_channel(p.address) for n, p in stack.procs.items() if n != "gateway"}
    try:
        while not stop.wait(1.0):
            for name, ch in channels.items():
                try:
                    ops = operations_grpc_pb2.OperationsStub(ch).ListOperations(
                        lro.ListOperationsRequest(filter="done=false", page_size=500), timeout=10).operations
                except grpc.RpcError:
                    continue
                states: Counter[int] = Counter()
                for op in ops:
                    meta = symbol_database.Default().GetSymbol(op.metadata.TypeName())()
                    op.metadata.Unpack(meta)
                    states[int(meta.info.state)] += 1
                out[f"{name}_queued"] = max(out.get(f"{name}_queued", 0), states[1])  # OPERATION_STATE_PENDING
                out[f"{name}_running"] = max(out.get(f"{name}_running", 0), states[2])
    finally:
        for ch in channels.values():
            ch.close()


def _memory_sampler(stack: FaultStack, stop: threading.Event, out: dict[str, float]) -> None:
    """Peak resident memory (MiB) of each process of the stack, from /proc."""
    while not stop.wait(1.0):
        procs = {n: p.process for n, p in stack.procs.items()}
        procs["minio"] = stack.minio.process if stack.minio else None
        procs["zenoh-router"] = stack.router.process if stack.router else None
        for name, mp in procs.items():
            if mp is None or mp.proc is None:
                continue
            try:
                rss_kb = next(int(ln.split()[1]) for ln in Path(f"/proc/{mp.proc.pid}/status").read_text().splitlines()
                              if ln.startswith("VmRSS:"))
            except (OSError, StopIteration):
                continue
            out[name] = max(out.get(name, 0.0), round(rss_kb / 1024, 1))


def _reader(api: Timed, targets: list[str], stop: threading.Event) -> None:
    """An API user polling what a viewer polls while runs go on: inspections, runs, artifact lists."""
    i = 0
    while not stop.is_set():
        path = targets[i % len(targets)]
        i += 1
        kind = "get_run" if "/runs/" in path else ("list_artifacts" if path.endswith("/artifacts") else
                                                    "get_inspection")
        with contextlib.suppress(httpx.TransportError):
            api.call(kind, "GET", f"/v1/{path}")
        time.sleep(0.2)


def inspections_under_load(stack: FaultStack, n: int, tenants: int, timeout_s: float) -> dict[str, Any]:
    base = f"http://127.0.0.1:{stack.gateway.http_port}"
    apis, runs, inspections = [], [], []
    for _ in range(tenants):
        tenant, client = stack.tenant()
        apis.append((tenant, Timed(base, client.headers["x-api-key"]), client))
    for i in range(n):
        tenant, api, client = apis[i % tenants]
        inspection = stack.twin_inspection(client, tenant, f"load-{i}")
        inspections.append((api, client, inspection))
    stop = threading.Event()
    queues: dict[str, int] = {}
    memory: dict[str, float] = {}
    samplers = [threading.Thread(target=_queue_sampler, args=(stack, stop, queues), daemon=True),
                threading.Thread(target=_memory_sampler, args=(stack, stop, memory), daemon=True)]
    for th in samplers:
        th.start()
    t0 = time.monotonic()

    def start(item: tuple[Timed, httpx.Client, str]) -> str:
        api, _, inspection = item
        resp = api.call("create_run", "POST", f"/v1/{inspection}/runs", json={"spec": SHORT_SPEC},
                        params={"request_id": str(uuid.uuid4())})
        assert resp.status_code == 202, resp.text
        return str(resp.json()["run"]["name"])

    with ThreadPoolExecutor(n) as pool:
        runs = list(pool.map(start, inspections))
    # One reader per tenant, on that tenant's own runs, inspections and artifact lists (a cross-tenant GET is a
    # fast 404 and would flatter the latency figures).
    readers = []
    for k, (_, api, _) in enumerate(apis):
        own = [(r, i) for (a, _, i), r in zip(inspections, runs, strict=True) if a is api]
        targets = [r for r, _ in own] + [i for _, i in own] + [f"{i}/artifacts" for _, i in own]
        readers.append(threading.Thread(target=_reader, args=(api, targets, stop), daemon=True, name=f"reader-{k}"))
    for th in readers:
        th.start()
    final: dict[str, dict] = {}
    deadline = time.monotonic() + timeout_s
    peak_pending = 0  # runs accepted but waiting for a gateway run worker (BRIDGEINSPECT_OPERATION_WORKERS)
    while len(final) < len(runs) and time.monotonic() < deadline:
        pending = 0
        for (api, _, _), run in zip(inspections, runs, strict=True):
            if run in final:
                continue
            body = api.call("get_run", "GET", f"/v1/{run}").json()
            if body.get("state") in TERMINAL:
                final[run] = body
            pending += body.get("state") == "OPERATION_STATE_PENDING"
        peak_pending = max(peak_pending, pending)
        time.sleep(2.0)
    wall = time.monotonic() - t0
    stop.set()
    for th in readers + samplers:
        th.join(15)
    states = Counter(b.get("state", "?") for b in final.values())
    checked = sum(check_complete(stack.store, listed_artifacts(c, i, final[r]))
                  for (_, c, i), r in zip(inspections, runs, strict=True) if r in final)
    lat: dict[str, list[float]] = {}
    errors: Counter[str] = Counter()
    for _, api, _ in apis:
        for kind, values in api.lat.items():
            lat.setdefault(kind, []).extend(values)
        errors.update(api.errors)
    gets = [v for k, vs in lat.items() if k.startswith(("get_", "list_")) for v in vs]
    return {"inspections": n, "tenants": tenants, "wall_s": round(wall, 1),
            "runs": dict(states), "runs_unfinished": len(runs) - len(final),
            "timeouts": sum(v for k, v in errors.items() if "Timeout" in k or k.endswith(":504")),
            "artifacts_checked": checked, "api": {k: _stats(v) for k, v in sorted(lat.items())},
            "get_p95_ms": _stats(gets)["p95_ms"], "get": _stats(gets), "get_p95_target_ms": GET_TARGET_P95_MS,
            "errors": dict(errors), "peak_runs_pending": peak_pending, "peak_operations": queues,
            "peak_rss_mib": memory}


def concurrent_uploads(stack: FaultStack, n: int) -> dict[str, Any]:
    base = f"http://127.0.0.1:{stack.gateway.http_port}"
    tenant, client = stack.tenant()
    inspection = stack.twin_inspection(client, tenant, "uploads")
    api = Timed(base, client.headers["x-api-key"])
    images = [jpeg_bytes(96, 64, seed=i) for i in range(n)]
    barrier = threading.Barrier(n)

    def one(i: int) -> bool:
        try:
            return upload(i)
        except httpx.TransportError:
            return False  # counted in api.errors by kind

    def upload(i: int) -> bool:
        data = images[i]
        barrier.wait(60)  # all n begin together
        up = api.call("create_upload", "POST", f"/v1/{inspection}/uploads", json={
            "file_name": f"IMG_{i:04d}.JPG", "size_bytes": str(len(data)), "sha256": hashlib.sha256(data).hexdigest(),
            "media_type": "image/jpeg"}, params={"request_id": str(uuid.uuid4())})
        if up.status_code != 201:
            return False
        body = up.json()
        if api.call("put_chunk", "PUT", f"/v1/{body['name']}/chunks/0", content=data).status_code != 200:
            return False
        return api.call("commit_upload", "POST", f"/v1/{body['name']}:commit").status_code == 200

    t0 = time.monotonic()
    with ThreadPoolExecutor(n) as pool:
        ok = list(pool.map(one, range(n)))
    wall = time.monotonic() - t0
    listed = client.get(f"/v1/{inspection}/artifacts", params={"page_size": 1000}).json().get("artifacts", [])
    checked = check_complete(stack.store, [a.get("ref", a) for a in listed])
    return {"uploads": n, "committed": sum(ok), "wall_s": round(wall, 1), "artifacts_checked": checked,
            "api": {k: _stats(v) for k, v in sorted(api.lat.items())}, "errors": dict(api.errors)}


def run_load(root: Path) -> dict[str, Any]:
    n = int(os.environ.get("LOAD_INSPECTIONS", "20"))
    tenants = int(os.environ.get("LOAD_TENANTS", "3"))
    uploads = int(os.environ.get("LOAD_UPLOADS", "200"))
    timeout_s = float(os.environ.get("LOAD_RUN_TIMEOUT_S", "3600"))
    stack = FaultStack(root)
    try:
        stack.up()
        out: dict[str, Any] = {"uploads": concurrent_uploads(stack, uploads)}
        out["inspections"] = inspections_under_load(stack, n, tenants, timeout_s)
        return out
    finally:
        stack.down()
