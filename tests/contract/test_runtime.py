"""The shared runtime as a real process: configuration errors, TLS and mTLS, JSON logs, grpc-health-probe."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import grpc
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc

from bridgeinspect.core.localstack import ServiceProcess, free_port

ROOT = Path(__file__).resolve().parents[2]


def test_bad_configuration_stops_start_up_naming_the_variable(service_env: dict[str, str]) -> None:
    env = {**os.environ, **service_env, "BRIDGEINSPECT_GRPC_PORT": "not-a-port",
           "BRIDGEINSPECT_ZENOH_CONNECT": "carrier-pigeon"}
    done = subprocess.run([sys.executable, "-m", "bridgeinspect.planner"], env=env, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2
    assert "BRIDGEINSPECT_GRPC_PORT" in done.stderr and "BRIDGEINSPECT_ZENOH_CONNECT" in done.stderr


def _openssl(*args: str) -> None:
    subprocess.run(["openssl", *args], check=True, capture_output=True)


@pytest.fixture
def pki(tmp_path: Path) -> Path:
    """A CA, a server certificate for 127.0.0.1 and a client certificate, made with openssl."""
    assert shutil.which("openssl"), "openssl is installed by deploy/local/setup.sh"
    d = tmp_path / "pki"
    d.mkdir()
    _openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-subj", "/CN=test-ca",
             "-keyout", str(d / "ca.key"), "-out", str(d / "ca.pem"))
    for name, extra in (("server", "subjectAltName=IP:127.0.0.1,DNS:localhost"), ("client", "extendedKeyUsage=clientAuth")):
        _openssl("req", "-newkey", "rsa:2048", "-nodes", "-subj", f"/CN={name}", "-keyout", str(d / f"{name}.key"),
                 "-out", str(d / f"{name}.csr"))
        (d / f"{name}.ext").write_text(extra + "\n")
        _openssl("x509", "-req", "-in", str(d / f"{name}.csr"), "-CA", str(d / "ca.pem"), "-CAkey", str(d / "ca.key"),
                 "-CAcreateserial", "-days", "1", "-out", str(d / f"{name}.pem"), "-extfile", str(d / f"{name}.ext"))
    return d


def _health(address: str, creds: grpc.ChannelCredentials | None) -> int:
    channel = grpc.secure_channel(address, creds) if creds else grpc.insecure_channel(address)
    with channel:
        return health_pb2_grpc.HealthStub(channel).Check(health_pb2.HealthCheckRequest(), timeout=5).status


def _start_tls(service_env: dict[str, str], tmp_path: Path, **env: str) -> tuple[ServiceProcess, subprocess.Popen]:
    port, metrics = free_port(), free_port()
    full = {**os.environ, **service_env, "BRIDGEINSPECT_GRPC_PORT": str(port),
            "BRIDGEINSPECT_METRICS_PORT": str(metrics), **env}
    log = (tmp_path / "tls.log").open("wb")
    proc = subprocess.Popen([sys.executable, "-m", "bridgeinspect.planner"], env=full, stdout=log, stderr=log)
    sp = ServiceProcess("planner", "planner", tmp_path, {}, grpc_port=port)
    return sp, proc


def _wait_serving(address: str, creds: grpc.ChannelCredentials) -> None:
    import time

    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            if _health(address, creds) == health_pb2.HealthCheckResponse.SERVING:
                return
        except grpc.RpcError:
            time.sleep(0.3)
    raise TimeoutError("TLS service not serving")


def test_tls_and_mutual_tls(service_env: dict[str, str], pki: Path, tmp_path: Path) -> None:
    ca = (pki / "ca.pem").read_bytes()
    server_tls = {"BRIDGEINSPECT_TLS_CERT_FILE": str(pki / "server.pem"),
                  "BRIDGEINSPECT_TLS_KEY_FILE": str(pki / "server.key")}
    sp, proc = _start_tls(service_env, tmp_path, **server_tls)
    try:
        _wait_serving(sp.address, grpc.ssl_channel_credentials(root_certificates=ca))
        with pytest.raises(grpc.RpcError):
            _health(sp.address, None)  # plaintext is refused
    finally:
        proc.terminate()
        proc.wait(20)

    sp, proc = _start_tls(service_env, tmp_path, **server_tls, BRIDGEINSPECT_TLS_CLIENT_CA_FILE=str(pki / "ca.pem"))
    try:
        with_cert = grpc.ssl_channel_credentials(root_certificates=ca, private_key=(pki / "client.key").read_bytes(),
                                                 certificate_chain=(pki / "client.pem").read_bytes())
        _wait_serving(sp.address, with_cert)
        with pytest.raises(grpc.RpcError):
            _health(sp.address, grpc.ssl_channel_credentials(root_certificates=ca))  # no client certificate
    finally:
        proc.terminate()
        assert proc.wait(20) == 0


def test_logs_are_json_lines_and_grpc_health_probe_agrees(start_service) -> None:
    proc = start_service("sfm", "sfm")
    probe = ROOT / ".tools" / "bin" / "grpc-health-probe"
    assert probe.exists(), "grpc-health-probe is installed by make setup"
    out = subprocess.run([str(probe), f"-addr={proc.address}", "-service=bridgeinspect.sfm.v1.SfmService"],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 0 and "SERVING" in out.stdout + out.stderr
    proc.stop()
    lines = [json.loads(line) for line in proc.process.log_path.read_text().splitlines() if line.startswith("{")]
    assert any(entry["message"] == "serving" and entry["service"] == "sfm" for entry in lines)
    assert all({"time", "level", "service", "instance", "message"} <= set(entry) for entry in lines)
