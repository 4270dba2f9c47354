"""Real infrastructure as local processes: a MinIO server, a Zenoh router and service processes.

Used by deploy/local (the local stack) and by the test session; nothing here is a mock. Every process
listens on loopback ports that are free at start.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import grpc
from grpc_health.v1 import health_pb2, health_pb2_grpc

MINIO_BIN_ENV = "BRIDGEINSPECT_MINIO_BIN"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free now."""
    with contextlib.closing(socket.socket(socket.AF_INET, socket.SOCK_STREAM)) as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def find_minio() -> Path:
    """The MinIO server binary: $BRIDGEINSPECT_MINIO_BIN, ./.tools/bin/minio, or minio on PATH."""
    candidates = [os.environ.get(MINIO_BIN_ENV, ""), str(Path.cwd() / ".tools" / "bin" / "minio")]
    here = Path(__file__).resolve()
    candidates += [str(p / ".tools" / "bin" / "minio") for p in here.parents]
    candidates.append(shutil.which("minio") or "")
    for cand in candidates:
        if cand and Path(cand).is_file() and os.access(cand, os.X_OK):
            return Path(cand)
    raise FileNotFoundError("MinIO binary not found: run `make setup` (or set BRIDGEINSPECT_MINIO_BIN)")


@dataclass
class ManagedProcess:
    """A child process with its log file; stopped with SIGTERM, then SIGKILL after a grace."""

    name: str
    args: list[str]
    log_path: Path
    env: Mapping[str, str] = field(default_factory=dict)
    proc: subprocess.Popen[bytes] | None = None

    def start(self) -> ManagedProcess:
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        log = self.log_path.open("ab")
        self.proc = subprocess.Popen(  # noqa: S603 - our own binaries
            self.args, stdout=log, stderr=subprocess.STDOUT, env={**os.environ, **self.env},
            start_new_session=True,
        )
        log.close()
        return self

    @property
    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def stop(self, grace_s: float = 10.0) -> int | None:
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(grace_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
        return self.proc.returncode

    def kill(self) -> None:
        """SIGKILL: a crash, for restart tests."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)

    def tail(self, lines: int = 40) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except FileNotFoundError:
            return ""


def wait_until(predicate: object, timeout_s: float, what: str, proc: ManagedProcess | None = None) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc is not None and not proc.alive:
            raise RuntimeError(f"{what}: process exited early\n{proc.tail()}")
        try:
            if predicate():  # type: ignore[operator]
                return
        except Exception:
            pass
        time.sleep(0.2)
    raise TimeoutError(f"{what} not ready after {timeout_s:.0f}s" + (f"\n{proc.tail()}" if proc else ""))


@dataclass
class MinioServer:
    data_dir: Path
    port: int = 0
    console_port: int = 0
    access_key: str = "minioadmin"
    secret_key: str = "minioadmin"
    process: ManagedProcess | None = None

    @property
    def endpoint(self) -> str:
        return f"127.0.0.1:{self.port}"

    def start(self, timeout_s: float = 60.0) -> MinioServer:
        self.port = self.port or free_port()
        self.console_port = self.console_port or free_port()
        self.data_dir.mkdir(parents=True, exist_ok=True)
        self.process = ManagedProcess(
            "minio",
            [str(find_minio()), "server", str(self.data_dir), "--address", self.endpoint,
             "--console-address", f"127.0.0.1:{self.console_port}", "--quiet"],
            self.data_dir.parent / "logs" / "minio.log",
            env={"MINIO_ROOT_USER": self.access_key, "MINIO_ROOT_PASSWORD": self.secret_key,
                 "MINIO_BROWSER": "off", "MINIO_UPDATE": "off"},
        ).start()

        def ready() -> bool:
            with urllib.request.urlopen(f"http://{self.endpoint}/minio/health/ready", timeout=1) as resp:
                return bool(resp.status == 200)

        wait_until(ready, timeout_s, "MinIO", self.process)
        return self

    def stop(self) -> None:
        if self.process is not None:
            self.process.stop()


@dataclass
class ZenohRouter:
    log_dir: Path
    port: int = 0
    process: ManagedProcess | None = None

    @property
    def endpoint(self) -> str:
        return f"tcp/127.0.0.1:{self.port}"

    def start(self, timeout_s: float = 30.0) -> ZenohRouter:
        self.port = self.port or free_port()
        self.process = ManagedProcess(
            "zenoh-router",
            [sys.executable, "-m", "bridgeinspect.core.router", "--listen", self.endpoint],
            self.log_dir / "zenoh-router.log",
        ).start()

        def ready() -> bool:
            with socket.create_connection(("127.0.0.1", self.port), timeout=0.5):
                return True

        wait_until(ready, timeout_s, "Zenoh router", self.process)
        return self

    def stop(self) -> None:
        if self.process is not None:
            self.process.stop()


def grpc_serving(address: str, service: str = "", timeout_s: float = 1.0,
                 credentials: grpc.ChannelCredentials | None = None) -> bool:
    """True when the gRPC health check at `address` answers SERVING (over TLS when credentials are given)."""
    channel = grpc.secure_channel(address, credentials) if credentials else grpc.insecure_channel(address)
    with channel:
        stub = health_pb2_grpc.HealthStub(channel)
        resp = stub.Check(health_pb2.HealthCheckRequest(service=service), timeout=timeout_s)
        return bool(resp.status == health_pb2.HealthCheckResponse.SERVING)


def infra_env(minio: MinioServer, router: ZenohRouter, bucket: str = "bridgeinspect") -> dict[str, str]:
    """Environment variables that point a service at this MinIO and router."""
    return {
        "BRIDGEINSPECT_S3_ENDPOINT": minio.endpoint,
        "BRIDGEINSPECT_S3_ACCESS_KEY": minio.access_key,
        "BRIDGEINSPECT_S3_SECRET_KEY": minio.secret_key,
        "BRIDGEINSPECT_S3_BUCKET": bucket,
        "BRIDGEINSPECT_ZENOH_CONNECT": router.endpoint,
    }


@dataclass
class ServiceProcess:
    """A bridgeinspect service started as `python -m bridgeinspect.<module>` on free ports."""

    name: str
    module: str
    log_dir: Path
    env: Mapping[str, str]
    grpc_port: int = 0
    metrics_port: int = 0
    http_port: int = 0
    process: ManagedProcess | None = None
    # Credentials the readiness check uses when the service serves TLS (the stack's secure mode).
    credentials: grpc.ChannelCredentials | None = None

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.grpc_port}"

    def start(self, timeout_s: float = 60.0) -> ServiceProcess:
        self.grpc_port = self.grpc_port or free_port()
        self.metrics_port = self.metrics_port or free_port()
        env = {
            **self.env,
            "BRIDGEINSPECT_GRPC_PORT": str(self.grpc_port),
            "BRIDGEINSPECT_METRICS_PORT": str(self.metrics_port),
            "BRIDGEINSPECT_SHUTDOWN_GRACE_S": self.env.get("BRIDGEINSPECT_SHUTDOWN_GRACE_S", "5"),
        }
        if self.http_port:
            env["BRIDGEINSPECT_HTTP_PORT"] = str(self.http_port)
        self.process = ManagedProcess(
            self.name, [sys.executable, "-m", f"bridgeinspect.{self.module}"], self.log_dir / f"{self.name}.log", env
        ).start()
        wait_until(lambda: grpc_serving(self.address, credentials=self.credentials), timeout_s, self.name,
                   self.process)
        return self

    def stop(self) -> None:
        if self.process is not None:
            self.process.stop()

    def kill(self) -> None:
        if self.process is not None:
            self.process.kill()


class LocalPki:
    """The certificates of the local stack's secure mode, made with openssl (EC P-256, valid 30 days).

    Two authorities keep the roles apart: "services-ca" signs each service's server certificate (SANs
    127.0.0.1, localhost and the service name), "callers-ca" signs only the client certificates of the
    processes allowed to call services (the gateway, and the planner for quality-sim). A service trusts
    callers-ca alone for client certificates, so a service's own certificate, or any other, is refused.
    """

    def __init__(self, directory: Path) -> None:
        self.dir = directory

    def _openssl(self, *args: str) -> None:
        subprocess.run(["openssl", *args], check=True, capture_output=True)  # noqa: S603, S607

    def _authority(self, name: str) -> None:
        if not (self.dir / f"{name}.pem").exists():
            self._openssl("req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes",
                          "-days", "30", "-subj", f"/CN=bridgeinspect {name}", "-keyout", str(self.dir / f"{name}.key"),
                          "-out", str(self.dir / f"{name}.pem"))

    def _issue(self, name: str, authority: str, extensions: str) -> None:
        if (self.dir / f"{name}.pem").exists():
            return
        key, csr, ext = (self.dir / f"{name}.{s}" for s in ("key", "csr", "ext"))
        self._openssl("req", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:P-256", "-nodes", "-subj",
                      f"/CN={name}", "-keyout", str(key), "-out", str(csr))
        ext.write_text(extensions + "\n")
        self._openssl("x509", "-req", "-in", str(csr), "-CA", str(self.dir / f"{authority}.pem"), "-CAkey",
                      str(self.dir / f"{authority}.key"), "-CAcreateserial", "-days", "30",
                      "-out", str(self.dir / f"{name}.pem"), "-extfile", str(ext))

    def make(self, *, servers: list[str], callers: list[str]) -> LocalPki:
        """Create (or reuse) both authorities, a server certificate per server and a client one per caller."""
        if shutil.which("openssl") is None:
            raise FileNotFoundError("openssl is needed for the secure mode: run `make setup`")
        self.dir.mkdir(parents=True, exist_ok=True)
        self._authority("services-ca")
        self._authority("callers-ca")
        for name in servers:
            self._issue(f"server-{name}", "services-ca",
                        f"subjectAltName=IP:127.0.0.1,DNS:localhost,DNS:{name}\nextendedKeyUsage=serverAuth")
        for name in callers:
            self._issue(f"caller-{name}", "callers-ca", "extendedKeyUsage=clientAuth")
        return self

    def server_env(self, name: str, *, require_callers: bool = True) -> dict[str, str]:
        """Settings that make `name` serve TLS (and, with require_callers, demand a callers-ca certificate)."""
        env = {"BRIDGEINSPECT_TLS_CERT_FILE": str(self.dir / f"server-{name}.pem"),
               "BRIDGEINSPECT_TLS_KEY_FILE": str(self.dir / f"server-{name}.key")}
        if require_callers:
            env["BRIDGEINSPECT_TLS_CLIENT_CA_FILE"] = str(self.dir / "callers-ca.pem")
        return env

    def caller_env(self, name: str) -> dict[str, str]:
        """Settings that make `name` call services over mutual TLS with its caller certificate."""
        return {"BRIDGEINSPECT_OUTBOUND_TLS_CA_FILE": str(self.dir / "services-ca.pem"),
                "BRIDGEINSPECT_OUTBOUND_TLS_CERT_FILE": str(self.dir / f"caller-{name}.pem"),
                "BRIDGEINSPECT_OUTBOUND_TLS_KEY_FILE": str(self.dir / f"caller-{name}.key")}

    def credentials(self, caller: str | None = None) -> grpc.ChannelCredentials:
        """Channel credentials trusting services-ca, presenting `caller`'s certificate when given."""
        roots = (self.dir / "services-ca.pem").read_bytes()
        if caller is None:
            return grpc.ssl_channel_credentials(root_certificates=roots)
        return grpc.ssl_channel_credentials(root_certificates=roots,
                                            private_key=(self.dir / f"caller-{caller}.key").read_bytes(),
                                            certificate_chain=(self.dir / f"caller-{caller}.pem").read_bytes())
