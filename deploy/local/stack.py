"""The local stack without Docker: MinIO, a Zenoh router, seven services and the gateway as processes.

    python deploy/local/stack.py up      # run until Ctrl-C / SIGTERM; prints where everything listens
    python deploy/local/stack.py down    # stop a stack started with `up` (from another terminal)
    python deploy/local/stack.py demo    # up, run the main job on the built-in synthetic bridge, down

Configuration: --data-dir (default .data/), --ports fixed|free (default fixed for `up`, free for `demo`),
--secure (mutual TLS between the gateway and the services; their ports then refuse every other caller).
Fixed ports: MinIO 9000, Zenoh 7447, gateway HTTP 8080 / gRPC 50060, services 50061-50067, metrics 9160-9167.
"""

from __future__ import annotations

import argparse
import json
import os
import secrets
import signal
import sys
import threading
import time
from pathlib import Path

from bridgeinspect.core.localstack import (
    LocalPki,
    MinioServer,
    ServiceProcess,
    ZenohRouter,
    free_port,
    infra_env,
)
from bridgeinspect.core.registry import GATEWAY, SERVICES

ROOT = Path(__file__).resolve().parents[2]


class Stack:
    """Starts and stops the whole system; state file lets `down` find it."""

    def __init__(self, data_dir: Path, *, fixed_ports: bool, admin_key: str, secure: bool = False) -> None:
        self.data_dir = data_dir
        self.fixed = fixed_ports
        self.admin_key = admin_key
        # Secure mode: every service serves mutual TLS and accepts only the callers' certificates (the gateway,
        # the planner, the health probe); the gateway's own gRPC front serves TLS with API keys.
        self.pki = LocalPki(data_dir / "pki") if secure else None
        self.logs = data_dir / "logs"
        self.minio = MinioServer(data_dir / "minio", port=9000 if fixed_ports else 0)
        self.router = ZenohRouter(self.logs, port=7447 if fixed_ports else 0)
        self.services: list[ServiceProcess] = []
        self.gateway: ServiceProcess | None = None

    @property
    def state_file(self) -> Path:
        return self.data_dir / "stack.json"

    def api_key_secret_env(self) -> dict[str, str]:
        """The gateway's HMAC secret for API keys, kept beside the bucket (not in it) in a 0600 file made on the
        stack's first start. A data folder whose bucket predates the file keeps the secret its gateway already
        stored in the bucket (keys HMAC'd under it would stop working under a new one)."""
        if os.environ.get("BRIDGEINSPECT_API_KEY_SECRET"):
            return {}  # inherited by the gateway through the environment
        path = self.data_dir / "api_key_secret"
        if not path.exists():
            if (self.data_dir / "minio").exists() and any((self.data_dir / "minio").iterdir()):
                return {}
            path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "w") as f:
                f.write(secrets.token_hex(32))
        return {"BRIDGEINSPECT_API_KEY_SECRET": path.read_text().strip()}

    def _port(self, fixed: int) -> int:
        return fixed if self.fixed else free_port()

    def up(self) -> None:
        started = time.monotonic()
        secret_env = self.api_key_secret_env()  # before MinIO starts: its folder tells a first start
        self.minio.start()
        self.router.start()
        env = {
            **infra_env(self.minio, self.router),
            "BRIDGEINSPECT_WORK_DIR": str(self.data_dir / "work"),
            "PYTHONUNBUFFERED": "1",
        }
        addresses: dict[str, str] = {}
        tls: dict[str, dict[str, str]] = {s.name: {} for s in (*SERVICES, GATEWAY)}
        probe = None
        if self.pki is not None:
            self.pki.make(servers=[s.name for s in (*SERVICES, GATEWAY)], callers=["gateway", "planner", "probe"])
            for s in SERVICES:
                tls[s.name] = self.pki.server_env(s.name)
            tls["planner"] |= self.pki.caller_env("planner")
            tls["gateway"] = self.pki.server_env("gateway", require_callers=False) | self.pki.caller_env("gateway")
            probe = self.pki.credentials("probe")
        # Services start in parallel: each takes a few seconds to import its libraries.
        procs = [
            ServiceProcess(s.name, s.module, self.logs, {**env, **tls[s.name]}, self._port(s.grpc_port),
                           self._port(s.metrics_port), credentials=probe)
            for s in SERVICES
        ]
        errors: list[BaseException] = []

        def start(p: ServiceProcess) -> None:
            try:
                p.start(timeout_s=120)
            except BaseException as exc:  # reported below
                errors.append(exc)

        threads = [threading.Thread(target=start, args=(p,)) for p in procs]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.services = procs
        if errors:
            self.down()
            raise RuntimeError(f"a service failed to start: {errors[0]}")
        for entry, p in zip(SERVICES, procs, strict=True):
            addresses[entry.target_env] = p.address
        gw_env = {**env, **addresses, **tls["gateway"], "BRIDGEINSPECT_ADMIN_KEY": self.admin_key,
                  **secret_env}
        self.gateway = ServiceProcess(
            GATEWAY.name, GATEWAY.module, self.logs, gw_env, self._port(GATEWAY.grpc_port),
            self._port(GATEWAY.metrics_port), self._port(GATEWAY.http_port),
            credentials=self.pki.credentials() if self.pki is not None else None,
        ).start(timeout_s=120)
        self.write_state()
        self.print_table(time.monotonic() - started)

    def endpoints(self) -> dict[str, dict[str, str]]:
        table: dict[str, dict[str, str]] = {
            "minio": {"s3": f"http://{self.minio.endpoint}", "data": str(self.minio.data_dir)},
            "zenoh-router": {"listen": self.router.endpoint},
        }
        for p in [*self.services, *([self.gateway] if self.gateway else [])]:
            entry = {"grpc": p.address, "metrics": f"http://127.0.0.1:{p.metrics_port}/metrics",
                     "log": str(self.logs / f"{p.name}.log")}
            if p.http_port:
                entry["http"] = f"http://127.0.0.1:{p.http_port}"
                entry["openapi"] = f"http://127.0.0.1:{p.http_port}/docs"
            table[p.name] = entry
        return table

    def write_state(self) -> None:
        pids = {p.name: p.process.proc.pid for p in [*self.services, self.gateway] if p and p.process and p.process.proc}
        for infra in (self.minio, self.router):
            if infra.process and infra.process.proc:
                pids[infra.process.name] = infra.process.proc.pid
        self.state_file.write_text(json.dumps({"pids": pids, "endpoints": self.endpoints()}, indent=2))

    def print_table(self, elapsed: float) -> None:
        print(f"bridgeinspect stack up in {elapsed:.1f}s", file=sys.stderr)
        for name, entry in self.endpoints().items():
            print(f"  {name:<13} " + "  ".join(f"{k}={v}" for k, v in entry.items() if k != "log"), file=sys.stderr)
        print(f"  logs in {self.logs}", file=sys.stderr)

    def down(self) -> None:
        for p in [*( [self.gateway] if self.gateway else []), *reversed(self.services)]:
            p.stop()
        self.router.stop()
        self.minio.stop()
        self.state_file.unlink(missing_ok=True)


def down_from_state(data_dir: Path) -> int:
    state = data_dir / "stack.json"
    if not state.exists():
        print(f"no stack running from {data_dir}", file=sys.stderr)
        return 0
    pids = json.loads(state.read_text())["pids"]
    order = [n for n in pids if n not in ("minio", "zenoh-router")] + ["zenoh-router", "minio"]
    for name in order:
        pid = pids.get(name)
        if pid is None:
            continue
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            continue
        for _ in range(100):
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        print(f"stopped {name} ({pid})", file=sys.stderr)
    state.unlink(missing_ok=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("command", choices=["up", "down", "demo"])
    parser.add_argument("--data-dir", type=Path, default=ROOT / ".data")
    parser.add_argument("--ports", choices=["fixed", "free"], default=None)
    parser.add_argument("--admin-key", default=os.environ.get("BRIDGEINSPECT_ADMIN_KEY", "local-admin-key"))
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "demo", help="demo: where results go")
    parser.add_argument("--secure", action="store_true",
                        help="mutual TLS between the gateway and the services (certificates in <data-dir>/pki)")
    parser.add_argument("--built-in-path", action="store_true",
                        help="demo: photograph along the twin's built-in one-span path (159 photos) instead of the "
                             "planner's plan over span 1's right side and soffit (248 photos)")
    ns = parser.parse_args(argv)
    data_dir = ns.data_dir.resolve()
    if ns.command == "down":
        return down_from_state(data_dir)
    fixed = (ns.ports or ("fixed" if ns.command == "up" else "free")) == "fixed"
    stack = Stack(data_dir, fixed_ports=fixed, admin_key=ns.admin_key, secure=ns.secure)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    stack.up()
    try:
        if ns.command == "up":
            print("press Ctrl-C to stop", file=sys.stderr)
            stop.wait()
            return 0
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from demo import run_demo

        assert stack.gateway is not None
        return run_demo(
            http=f"http://127.0.0.1:{stack.gateway.http_port}", admin_key=ns.admin_key, out=ns.out,
            zenoh=stack.router.endpoint, fly_plan=not ns.built_in_path,
        )
    finally:
        stack.down()
        print("stack stopped", file=sys.stderr)


if __name__ == "__main__":
    raise SystemExit(main())
