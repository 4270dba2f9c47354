"""The stack's secure mode: services serve mutual TLS and accept only the callers' certificates; the gateway
reaches them with its own (issue #11). The certificates are the ones deploy/local/stack.py --secure makes."""

from __future__ import annotations

import time
from pathlib import Path

import grpc
import httpx
import pytest
from grpc_health.v1 import health_pb2, health_pb2_grpc

from bridgeinspect.core.localstack import LocalPki, free_port
from tests.contract.gateway_helpers import ADMIN, http_of, make_inspection, new_tenant


def _check(address: str, creds: grpc.ChannelCredentials | None) -> int:
    channel = grpc.secure_channel(address, creds) if creds else grpc.insecure_channel(address)
    with channel:
        return health_pb2_grpc.HealthStub(channel).Check(health_pb2.HealthCheckRequest(), timeout=5).status


def test_services_accept_only_the_callers_certificates(start_service, tmp_path: Path) -> None:
    pki = LocalPki(tmp_path / "pki").make(servers=["reporter", "gateway"], callers=["gateway", "probe"])
    reporter = start_service("reporter", "reporter", credentials=pki.credentials("probe"),
                             **pki.server_env("reporter"))
    gateway = start_service("gateway", "gateway", http_port=free_port(), credentials=pki.credentials(),
                            BRIDGEINSPECT_ADMIN_KEY=ADMIN, BRIDGEINSPECT_REPORTER_TARGET=reporter.address,
                            **pki.server_env("gateway", require_callers=False), **pki.caller_env("gateway"))

    assert _check(reporter.address, pki.credentials("gateway")) == health_pb2.HealthCheckResponse.SERVING
    roots = (pki.dir / "services-ca.pem").read_bytes()
    own = grpc.ssl_channel_credentials(root_certificates=roots,
                                       private_key=(pki.dir / "server-gateway.key").read_bytes(),
                                       certificate_chain=(pki.dir / "server-gateway.pem").read_bytes())
    foreign = LocalPki(tmp_path / "foreign").make(servers=[], callers=["gateway"])
    forged = grpc.ssl_channel_credentials(root_certificates=roots,
                                          private_key=(foreign.dir / "caller-gateway.key").read_bytes(),
                                          certificate_chain=(foreign.dir / "caller-gateway.pem").read_bytes())
    for label, creds in (("plaintext", None), ("no client certificate", pki.credentials()),
                         ("a service's own certificate", own), ("a caller certificate of another CA", forged)):
        with pytest.raises(grpc.RpcError) as err:
            _check(reporter.address, creds)
        assert err.value.code() == grpc.StatusCode.UNAVAILABLE, (label, err.value)

    # The gateway's pipeline reaches the reporter over mTLS: its stage builds the (empty) inspection's report.
    tenant, key = new_tenant(gateway)
    client = http_of(gateway, key)
    inspection = make_inspection(client, tenant)
    started = client.post(f"/v1/{inspection}/runs", json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}})
    run = started.json()["run"]["name"]
    deadline = time.monotonic() + 180
    body: dict = {}
    while time.monotonic() < deadline:
        body = client.get(f"/v1/{run}").json()
        if body["state"] not in ("OPERATION_STATE_PENDING", "OPERATION_STATE_RUNNING"):
            break
        time.sleep(0.3)
    assert body["state"] == "OPERATION_STATE_SUCCEEDED", body
    assert body["stages"][0]["state"] == "OPERATION_STATE_SUCCEEDED" and body["report"]["role"] == "report_pdf"
    # The gateway's own front is TLS for agencies: plaintext is refused, the services CA is trusted.
    with pytest.raises(grpc.RpcError):
        _check(gateway.address, None)
    assert _check(gateway.address, pki.credentials()) == health_pb2.HealthCheckResponse.SERVING
    assert httpx.get(f"http://127.0.0.1:{gateway.http_port}/healthz").status_code == 200
