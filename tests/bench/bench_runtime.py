"""Benchmark of one service on the shared runtime, against a bare grpcio server measured in the same run.

    python tests/bench/bench_runtime.py planner        # or quality-sim, sfm, ..., gateway

Starts a real MinIO server and Zenoh router (bridgeinspect.core.localstack) in a temporary directory, then
the service as its own process (`python -m bridgeinspect.<module>`), and measures with bounded loops
(at most --calls calls or --seconds seconds per loop):

* start-up time from process launch to the gRPC health check answering SERVING;
* grpc.health.v1 Check latency p50/p95/p99 (ms) and calls/s, with 1 and with 8 client threads;
* google.longrunning.Operations ListOperations latency p50/p95 (reads the object store; fresh bucket);
* a validation-error round trip: a malformed request to the service's first RPC, expecting
  INVALID_ARGUMENT, latency p50/p95 (the gateway's calls carry the API key of a tenant created through its
  admin HTTP API first, since it authenticates before it validates);
* the service process's RSS (VmRSS in /proc/<pid>/status) after warm-up and after the loops, and its peak.

Peers, measured with the same client code on the same machine:

* ``baseline``: a bare grpcio server in this process, health servicer only, no interceptors;
* ``baseline_process``: the same bare server in a child process, like the service (no client/server GIL
  sharing; its RSS and start-up time compare with the service's).

``ratios`` are ours / baseline (in-process), ``ratios_vs_process_baseline`` ours / baseline_process: they
show what the shared runtime (interceptor, metrics, logging, ...) costs. A human-readable table goes to
stderr; the last stdout line is one JSON object. Exit status: 0, or 1 when the benchmark itself failed
(a service with an entry point that does not start counts as failed; one without an entry point yet,
such as an unfinished gateway, is reported as {"runtime": {"error": ...}} with status 0).
Times are never checked against limits: this reports, it does not gate.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import json
import os
import platform
import signal
import sys
import tempfile
import threading
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING, Any

import grpc
from grpc_health.v1 import health, health_pb2, health_pb2_grpc

from bridgeinspect.core import registry

if __package__ in (None, ""):  # run as a script (.ci/bench.sh): make the `tests.bench` package importable
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
from tests.bench.rpc_load import (  # noqa: E402
    THREADS,
    WARMUP_CALLS,
    HealthBench,
    ServiceRpcBench,
)

if TYPE_CHECKING:
    from bridgeinspect.core.localstack import ManagedProcess, MinioServer, ZenohRouter

SERVICES = tuple(s.name for s in (*registry.SERVICES, registry.GATEWAY))
GRPC_WORKERS = 16  # the runtime's default (ServiceSettings.grpc_workers); the baseline uses the same


# ------------------------------------------------------------------------------------------- processes

def rss_mib(pid: int) -> dict[str, float]:
    """VmRSS and VmHWM (peak) of a process, MiB."""
    out: dict[str, float] = {}
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            out[key] = round(int(value.split()[0]) / 1024, 1)
    return out


def wait_serving(address: str, proc: ManagedProcess, timeout_s: float) -> float:
    """Poll the health check every 20 ms until SERVING; the monotonic time it first answered."""
    from bridgeinspect.core.localstack import grpc_serving

    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if not proc.alive:
            raise RuntimeError(f"exited with status {proc.proc.returncode} before SERVING\n{proc.tail(25)}")
        try:
            if grpc_serving(address, timeout_s=0.5):
                return time.monotonic()
        except grpc.RpcError:
            pass
        time.sleep(0.02)
    raise TimeoutError(f"not SERVING after {timeout_s:.0f}s\n{proc.tail(25)}")


def start_process(name: str, args: list[str], log_dir: Path, env: dict[str, str], address: str,
                  timeout_s: float) -> tuple[ManagedProcess, float]:
    """Launch a process (localstack.ManagedProcess); seconds from launch to SERVING."""
    from bridgeinspect.core.localstack import ManagedProcess

    t0 = time.monotonic()
    proc = ManagedProcess(name, args, log_dir / f"{name}.log", env).start()
    try:
        ready = wait_serving(address, proc, timeout_s)
    except BaseException:
        proc.stop(grace_s=5)
        raise
    return proc, ready - t0


def stop_process(proc: ManagedProcess) -> dict[str, Any]:
    t = time.monotonic()
    code = proc.stop(grace_s=15)
    return {"stop_s": round(time.monotonic() - t, 3), "exit_code": code}


# -------------------------------------------------------------------------------------------- baselines

def bare_server(port: int) -> grpc.Server:
    """The naive peer: grpcio, the stock health servicer, nothing else (no interceptors)."""
    server = grpc.server(ThreadPoolExecutor(max_workers=GRPC_WORKERS))
    servicer = health.HealthServicer()
    servicer.set("", health_pb2.HealthCheckResponse.SERVING)
    health_pb2_grpc.add_HealthServicer_to_server(servicer, server)
    if server.add_insecure_port(f"127.0.0.1:{port}") == 0:
        raise RuntimeError(f"could not bind 127.0.0.1:{port}")
    return server


def serve_bare(port: int) -> int:
    """--baseline-server mode: serve the bare server until SIGTERM."""
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    server = bare_server(port)
    server.start()
    stop.wait()
    server.stop(1).wait(2)
    return 0


# ---------------------------------------------------------------------------------------------- service

GATEWAY_ADMIN_KEY = "bench-admin-key"
GATEWAY_TENANT = "bench"


def gateway_api_key(http_port: int, timeout_s: float = 15.0) -> tuple[str, str]:
    """Create a tenant through the gateway's admin HTTP API: (API key, "") or ("", why it failed)."""
    import urllib.error
    import urllib.request

    body = json.dumps({"tenant_id": GATEWAY_TENANT}).encode()
    deadline = time.monotonic() + timeout_s
    why = ""
    while time.monotonic() < deadline:
        req = urllib.request.Request(f"http://127.0.0.1:{http_port}/v1/tenants", data=body, method="POST",
                                     headers={"content-type": "application/json", "x-api-key": GATEWAY_ADMIN_KEY})
        try:
            with urllib.request.urlopen(req, timeout=5) as resp:  # noqa: S310 - loopback
                key = json.loads(resp.read()).get("api_key", "")
                return (key, "") if key else ("", "no api_key in the answer")
        except urllib.error.HTTPError as err:
            return "", f"POST /v1/tenants: HTTP {err.code} {err.read()[:200]!r}"
        except OSError as err:  # HTTP not listening yet
            why = f"POST /v1/tenants: {err}"
            time.sleep(0.1)
    return "", why


def service_env(module: str, work: Path, minio: MinioServer, router: ZenohRouter, grpc_port: int,
                http_port: int = 0) -> dict[str, str]:
    from bridgeinspect.core.localstack import free_port, infra_env

    env = {
        **infra_env(minio, router),
        "BRIDGEINSPECT_WORK_DIR": str(work / "work"),
        "BRIDGEINSPECT_GRPC_PORT": str(grpc_port),
        "BRIDGEINSPECT_METRICS_PORT": str(free_port()),
        "BRIDGEINSPECT_SHUTDOWN_GRACE_S": "5",
        "PYTHONUNBUFFERED": "1",
    }
    if module == "gateway":
        env["BRIDGEINSPECT_HTTP_PORT"] = str(http_port or free_port())
        env["BRIDGEINSPECT_ADMIN_KEY"] = GATEWAY_ADMIN_KEY
        # Targets nobody listens on: the gateway dials lazily and the benchmark calls none of them.
        env.update({s.target_env: f"127.0.0.1:{free_port()}" for s in registry.SERVICES})
    return env


def entry_point_missing(module: str) -> str:
    try:
        found = importlib.util.find_spec(f"bridgeinspect.{module}") is not None and \
            importlib.util.find_spec(f"bridgeinspect.{module}.__main__") is not None
    except ImportError as exc:
        return f"bridgeinspect.{module} does not import: {exc}"
    return "" if found else f"no entry point bridgeinspect.{module}.__main__ yet: service not built"


def run_all(service: str, work: Path, max_calls: int, max_s: float, rounds: int) -> dict[str, Any]:
    """Service, in-process baseline and process baseline, health rounds interleaved; everything stopped after."""
    from bridgeinspect.core.localstack import MinioServer, ZenohRouter, free_port

    module = service.replace("-", "_")
    logs = work / "logs"
    runtime: dict[str, Any] = {}
    base_in: dict[str, Any] = {"kind": "bare grpcio server in the benchmark process: health servicer only, "
                                       "no interceptors, same thread-pool size"}
    base_proc: dict[str, Any] = {"kind": "the same bare grpcio server in a child process"}
    benches: dict[str, HealthBench] = {}
    with contextlib.ExitStack() as stack:
        # Peers first: they are measured even when the service cannot start.
        port = free_port()
        server = bare_server(port)
        server.start()
        stack.callback(lambda: server.stop(1).wait(2))
        benches["baseline"] = HealthBench(f"127.0.0.1:{port}")
        stack.callback(benches["baseline"].close)

        port = free_port()
        proc, startup = start_process(
            "baseline", [sys.executable, str(Path(__file__).resolve()), "--baseline-server", str(port)],
            logs, {"PYTHONUNBUFFERED": "1"}, f"127.0.0.1:{port}", 30)
        stack.callback(proc.stop, 5)
        base_proc["startup_s"] = round(startup, 3)
        benches["baseline_process"] = HealthBench(f"127.0.0.1:{port}")
        stack.callback(benches["baseline_process"].close)

        svc = None
        missing = entry_point_missing(module)
        if missing:
            runtime = {"error": missing, "not_built": True}
        else:
            minio, router = MinioServer(work / "minio"), ZenohRouter(logs)
            t = time.monotonic()
            minio.start()
            stack.callback(minio.stop)
            infra = {"minio_s": round(time.monotonic() - t, 3)}
            t = time.monotonic()
            router.start()
            stack.callback(router.stop)
            infra["zenoh_router_s"] = round(time.monotonic() - t, 3)
            grpc_port, http_port = free_port(), free_port()
            try:
                svc, startup = start_process(service, [sys.executable, "-m", f"bridgeinspect.{module}"], logs,
                                             service_env(module, work, minio, router, grpc_port, http_port),
                                             f"127.0.0.1:{grpc_port}", 120)
            except Exception as exc:
                runtime = {"error": f"{service} did not start: {exc}", "infra_startup": infra}
            else:
                stack.callback(svc.stop, 5)
                runtime = {"startup_s": round(startup, 3), "infra_startup": infra}
                benches["runtime"] = HealthBench(f"127.0.0.1:{grpc_port}")
                stack.callback(benches["runtime"].close)

        # Warm-up, then RSS "after warm-up".
        rpcs = None
        if "runtime" in benches:
            api_key = ""
            if module == "gateway":  # its RPCs need a tenant's API key (validation comes after authentication)
                api_key, why = gateway_api_key(http_port)
                runtime["auth"] = {"tenant": GATEWAY_TENANT, "api_key": bool(api_key), **({"error": why} if why else {})}
            rpcs = ServiceRpcBench(benches["runtime"].channel, module, api_key, GATEWAY_TENANT if api_key else "")
        for bench in benches.values():
            bench.warm_up()
        if rpcs is not None:
            rpcs.warm_up()
        if svc is not None:
            runtime["rss_mib_after_warmup"] = rss_mib(svc.proc.pid).get("VmRSS")
        base_proc["rss_mib"] = rss_mib(proc.proc.pid).get("VmRSS")

        # Health Check: `rounds` interleaved rounds per target, each max_calls/rounds calls or max_s/rounds s.
        order = [k for k in ("runtime", "baseline", "baseline_process") if k in benches]
        for r in range(rounds):
            for key in (order if r % 2 == 0 else order[::-1]):
                benches[key].round(max(1, max_calls // rounds), max_s / rounds)
        if "runtime" in benches:
            runtime["health"] = benches["runtime"].figures()
        base_in["health"] = benches["baseline"].figures()
        base_proc["health"] = benches["baseline_process"].figures()

        if rpcs is not None and svc is not None:
            runtime.update(rpcs.measure(max_calls, max_s))
            end = rss_mib(svc.proc.pid)
            runtime["rss_mib_after_bench"] = end.get("VmRSS")
            runtime["rss_peak_mib"] = max(v for v in (end.get("VmHWM"), end.get("VmRSS"),
                                                      runtime["rss_mib_after_warmup"]) if v is not None)
            runtime.update(stop_process(svc))
        end = rss_mib(proc.proc.pid)
        base_proc["rss_peak_mib"] = max(end.get("VmHWM", 0.0), end.get("VmRSS", 0.0), base_proc["rss_mib"] or 0.0)
        base_proc.update(stop_process(proc))
    return {"runtime": runtime, "baseline": base_in, "baseline_process": base_proc}


# ---------------------------------------------------------------------------------------------- report

def ratio(a: float | str | None, b: float | str | None) -> float | None:
    try:
        return round(float(a) / float(b), 3) if b else None
    except (TypeError, ValueError):
        return None


def ratios(ours: dict[str, Any], base: dict[str, Any], with_memory: bool = False) -> dict[str, Any]:
    if "health" not in ours or "health" not in base:
        return {}
    out: dict[str, Any] = {}
    for key in ("threads_1", f"threads_{THREADS}"):
        o, b = ours["health"][key], base["health"][key]
        out[f"health_p50_{key}"] = ratio(o["p50_ms"], b["p50_ms"])
        out[f"calls_per_s_{key}"] = ratio(o["calls_per_s"], b["calls_per_s"])
    if with_memory:
        out["rss"] = ratio(ours.get("rss_mib_after_warmup"), base.get("rss_mib"))
        out["startup"] = ratio(ours.get("startup_s"), base.get("startup_s"))
    return out


def machine() -> dict[str, Any]:
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"cores": cores, "cpu": model, "python": platform.python_version(), "grpcio": grpc.__version__,
            "platform": platform.platform()}


def table(result: dict[str, Any]) -> str:
    run, base, proc = result.get("runtime", {}), result.get("baseline", {}), result.get("baseline_process", {})
    rows: list[tuple[str, Any, Any, Any]] = []

    def h(side: dict[str, Any], key: str, field: str) -> float | None:
        return side.get("health", {}).get(key, {}).get(field)

    for key in ("threads_1", f"threads_{THREADS}"):
        for field in ("p50_ms", "p95_ms", "p99_ms", "calls_per_s"):
            rows.append((f"health {key.replace('_', '=')} {field}", h(run, key, field), h(base, key, field),
                         h(proc, key, field)))
    for rpc in ("list_operations", "validation_error"):
        for field in ("p50_ms", "p95_ms", "calls_per_s"):
            rows.append((f"{rpc} {field}", run.get(rpc, {}).get(field), None, None))
    rows += [
        ("RSS after warm-up MiB", run.get("rss_mib_after_warmup"), None, proc.get("rss_mib")),
        ("RSS peak MiB", run.get("rss_peak_mib"), None, proc.get("rss_peak_mib")),
        ("start-up to SERVING s", run.get("startup_s"), None, proc.get("startup_s")),
        ("stop (SIGTERM) s", run.get("stop_s"), None, proc.get("stop_s")),
    ]

    def fmt(v: object) -> str:
        return "-" if v is None else (f"{v:.3f}" if isinstance(v, float) and v < 10 else str(v))

    lines = [f"bench {result['service']} on {result['machine']['cores']} cores "
             f"({result['machine']['cpu'] or 'cpu ?'}), python {result['machine']['python']}, "
             f"grpcio {result['machine']['grpcio']}"]
    if "error" in run:
        lines.append(f"  runtime: ERROR {run['error'].splitlines()[0]}")
    lines.append(f"  {'metric':<32} {'ours':>10} {'baseline':>10} {'bl-proc':>10}")
    for name, a, b, c in rows:
        lines.append(f"  {name:<32} {fmt(a):>10} {fmt(b):>10} {fmt(c):>10}")
    for key in ("ratios", "ratios_vs_process_baseline"):
        if result.get(key):
            lines.append(f"  {key}: " + ", ".join(f"{k}={fmt(v)}" for k, v in result[key].items()))
    codes = run.get("validation_error", {}).get("codes")
    if codes is not None:
        lines.append(f"  validation error codes: {codes} ({run['validation_error']['rpc']})")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("service", nargs="?", choices=SERVICES)
    parser.add_argument("--calls", type=int, default=2000, help="most calls per measured loop")
    parser.add_argument("--seconds", type=float, default=10.0, help="most seconds per measured loop")
    parser.add_argument("--rounds", type=int, default=4, help="interleaved rounds the health loops are split in")
    parser.add_argument("--baseline-server", type=int, metavar="PORT", help=argparse.SUPPRESS)
    ns = parser.parse_args(argv)
    if ns.baseline_server is not None:
        return serve_bare(ns.baseline_server)
    if ns.service is None:
        parser.error("a service name is required")
    # SIGTERM (e.g. a CI timeout) unwinds through the clean-up, so no child outlives the benchmark.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))

    started = time.monotonic()
    result: dict[str, Any] = {"service": ns.service, "machine": machine(),
                              "limits": {"calls": ns.calls, "seconds": ns.seconds, "rounds": ns.rounds,
                                         "threads": THREADS, "warmup_calls": WARMUP_CALLS,
                                         "grpc_workers": GRPC_WORKERS}}
    failed = False
    with tempfile.TemporaryDirectory(prefix=f"bench-{ns.service}-") as tmp:
        try:
            result.update(run_all(ns.service, Path(tmp), ns.calls, ns.seconds, max(1, ns.rounds)))
        except Exception as exc:
            traceback.print_exc(file=sys.stderr)
            result["runtime"] = {"error": f"{type(exc).__name__}: {exc}"}
            failed = True
    runtime = result["runtime"]
    failed = failed or ("error" in runtime and not runtime.get("not_built"))
    result["ratios"] = ratios(runtime, result.get("baseline", {}))
    result["ratios_vs_process_baseline"] = ratios(runtime, result.get("baseline_process", {}), with_memory=True)
    result["wall_s"] = round(time.monotonic() - started, 1)
    print(table(result), file=sys.stderr)
    sys.stdout.flush()
    print(json.dumps(result, separators=(",", ":")))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
