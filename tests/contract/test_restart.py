"""A service killed mid-operation and started again reports that operation as failed and retryable."""

from __future__ import annotations

import time
from pathlib import Path

from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.rpc import code_pb2, error_details_pb2

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as pb
from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.gateway.v1 import gateway_pb2  # noqa: F401  (registers types for unpacking)
from tests.contract import harness
from tests.contract.bolt_tda_helpers import start_find, upload_copies


def test_killed_service_reports_interrupted_operation_after_restart(start_service, channel_to, store,
                                                                    tmp_path: Path) -> None:
    ref, regions = upload_copies(store, tmp_path, 40, "bridge")  # enough work that the kill lands mid-operation

    # A short takeover interval: the killed instance's heartbeat stays fresh for three intervals, and only
    # then (its Zenoh token already gone) does the new instance fail its operation (core.takeover).
    first = start_service("bolt-tda", "bolt_tda", BRIDGEINSPECT_OPERATION_WORKERS="1",
                          BRIDGEINSPECT_TAKEOVER_INTERVAL_S="0.5")
    op = start_find(channel_to(first), ref, regions)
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
