"""Two gateway replicas share the runs: one killed mid-run, the other takes the run over within 30 s and
finishes it without repeating a finished stage (issue #21; core.takeover)."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator

import grpc
import pytest
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.core.localstack import ServiceProcess
from tests.contract.gateway_helpers import http_of, new_tenant


@pytest.fixture
def blackhole() -> Iterator[str]:
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(64)
    yield f"127.0.0.1:{sock.getsockname()[1]}"
    sock.close()


def _operations(proc: ServiceProcess) -> list[lro.Operation]:
    with grpc.insecure_channel(proc.address) as channel:
        listed = operations_grpc_pb2.OperationsStub(channel).ListOperations(lro.ListOperationsRequest(), timeout=10)
    return list(listed.operations)


def test_a_killed_gateway_replicas_run_is_finished_by_the_other(gateway, start_service, blackhole) -> None:
    quality_sim = start_service("quality-sim", "quality_sim")
    reporter = start_service("reporter", "reporter")
    fast = {"BRIDGEINSPECT_TAKEOVER_INTERVAL_S": "1", "BRIDGEINSPECT_QUALITY_SIM_TARGET": quality_sim.address}
    # Replica A cannot reach the reporter: its run waits in the last stage until A is killed.
    a = gateway(BRIDGEINSPECT_REPORTER_TARGET=blackhole, **fast)
    b = gateway(BRIDGEINSPECT_REPORTER_TARGET=reporter.address, **fast)
    tenant, key = new_tenant(a)
    client_a, client_b = http_of(a, key), http_of(b, key)
    bridge = client_a.post(f"/v1/tenants/{tenant}/bridges", params={"bridge_id": "twin"}, json={
        "display_name": "Twin", "synthetic_twin": {"preset": "TWIN_PRESET_STEEL_PLATE_GIRDER", "seed": "7"}}).json()
    inspection = client_a.post(f"/v1/{bridge['name']}/inspections", params={"inspection_id": "i"},
                               json={"display_name": "I"}).json()["name"]
    started = client_a.post(f"/v1/{inspection}/runs", json={"spec": {"stages": [
        "PIPELINE_STAGE_GENERATE_TWIN", "PIPELINE_STAGE_BUILD_REPORT"]}})
    assert started.status_code == 202, started.text
    run = started.json()["run"]["name"]

    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        body = client_b.get(f"/v1/{run}").json()
        if body["stages"][0]["state"] == "OPERATION_STATE_SUCCEEDED":
            break
        time.sleep(0.5)
    else:
        raise AssertionError(f"generate_twin did not finish: {body}")
    time.sleep(1.0)  # A is now calling the unreachable reporter
    a.kill()
    killed = time.monotonic()

    resumed_after = None
    while time.monotonic() < killed + 240:
        body = client_b.get(f"/v1/{run}").json()
        if resumed_after is None and body.get("resume_count"):
            resumed_after = time.monotonic() - killed
        if body["state"] in ("OPERATION_STATE_SUCCEEDED", "OPERATION_STATE_FAILED", "OPERATION_STATE_CANCELLED"):
            break
        time.sleep(0.5)
    assert body["state"] == "OPERATION_STATE_SUCCEEDED", body
    print(f"run resumed by the other replica {resumed_after:.1f} s after the kill")
    assert resumed_after is not None and resumed_after <= 30, resumed_after
    assert body["resume_count"] == 1
    # No stage ran twice: one GenerateTwin in quality-sim, one BuildReport in the reporter.
    twins = [o for o in _operations(quality_sim) if o.metadata.TypeName().endswith("GenerateTwinMetadata")]
    reports = [o for o in _operations(reporter) if o.metadata.TypeName().endswith("BuildReportMetadata")]
    assert len(twins) == 1 and len(reports) == 1, (len(twins), len(reports))
