"""A service killed mid-operation and started again reports that operation as failed and retryable."""

from __future__ import annotations

import time
import uuid
from pathlib import Path

import numpy as np
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.rpc import code_pb2, error_details_pb2

from bridgeinspect.bolt_tda.pointcloud_io import write_ply
from bridgeinspect.bolt_tda.synthetic import benchmark_connection
from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as pb
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.gateway.v1 import gateway_pb2  # noqa: F401  (registers types for unpacking)
from tests.contract import harness
from tests.contract.bolt_tda_helpers import plate_box

SERVICE = "bridgeinspect.bolt_tda.v1.BoltTdaService"


def test_killed_service_reports_interrupted_operation_after_restart(start_service, channel_to, store,
                                                                    tmp_path: Path) -> None:
    conn = benchmark_connection()
    copies = 40  # enough work that the kill lands mid-operation
    clouds, regions = [], []
    for i in range(copies):
        offset = np.array([2.0 * i, 0.0, 0.0])
        clouds.append(conn.points + offset)
        box = plate_box(conn, offset)
        regions.append(domain_pb2.ConnectionRegion(connection_id=f"c-{i:02d}", region=box))
    path = tmp_path / "bridge.ply"
    write_ply(path, np.concatenate(clouds))
    ref = store.put_file(path, "inputs/bridge.ply", media_type="application/vnd.ply", role="point_cloud")

    # A short takeover interval: the killed instance's heartbeat stays fresh for three intervals, and only
    # then (its Zenoh token already gone) does the new instance fail its operation (core.takeover).
    first = start_service("bolt-tda", "bolt_tda", BRIDGEINSPECT_OPERATION_WORKERS="1",
                          BRIDGEINSPECT_TAKEOVER_INTERVAL_S="0.5")
    op = harness.call(channel_to(first), SERVICE, "FindMissingBolts", pb.FindMissingBoltsRequest(
        inspection=harness.GOOD_INSPECTION, request_id=str(uuid.uuid4()), point_cloud=ref, connections=regions,
        options=pb.FindMissingBoltsOptions(workers=1)))
    ops = operations_grpc_pb2.OperationsStub(channel_to(first))
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        running = ops.GetOperation(lro.GetOperationRequest(name=op.name), timeout=5)
        meta = pb.FindMissingBoltsMetadata()
        running.metadata.Unpack(meta)
        if meta.info.state == common_pb2.OPERATION_STATE_RUNNING and meta.info.progress.percent > 0:
            break
        time.sleep(0.2)
    assert not running.done
    first.kill()

    second = start_service("bolt-tda", "bolt_tda", BRIDGEINSPECT_TAKEOVER_INTERVAL_S="0.5")
    ops_after = operations_grpc_pb2.OperationsStub(channel_to(second))
    deadline = time.monotonic() + 30
    after = ops_after.GetOperation(lro.GetOperationRequest(name=op.name), timeout=5)
    while not after.done and time.monotonic() < deadline:
        time.sleep(0.2)
        after = ops_after.GetOperation(lro.GetOperationRequest(name=op.name), timeout=5)
    assert after.done and after.error.code == code_pb2.UNAVAILABLE
    info = error_details_pb2.ErrorInfo()
    after.error.details[0].Unpack(info)
    assert info.reason == "OPERATION_INTERRUPTED" and info.metadata["retryable"] == "true"
    meta = pb.FindMissingBoltsMetadata()
    after.metadata.Unpack(meta)
    assert meta.info.state == common_pb2.OPERATION_STATE_FAILED
    op_id = op.name.split("/", 1)[1]
    assert list(store.list(f"{harness.GOOD_INSPECTION}/bolt-tda/{op_id}/")) == []
