"""One service scaled to two replicas behind one balanced target (issue #21 item 5): operations spread over both,
and the work of a replica killed mid-operation is finished on the other when the client retries it."""

from __future__ import annotations

import time
from collections import Counter
from pathlib import Path

import grpc
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.rpc import code_pb2, error_details_pb2

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as pb
from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.channels import channel_options
from tests.contract.bolt_tda_helpers import start_find, upload_copies

FAST_TAKEOVER = {"BRIDGEINSPECT_TAKEOVER_INTERVAL_S": "0.5", "BRIDGEINSPECT_OPERATION_WORKERS": "1"}


def _info(op: lro.Operation) -> common_pb2.OperationInfo:
    meta = pb.FindMissingBoltsMetadata()
    op.metadata.Unpack(meta)
    return meta.info


def _wait(ops: operations_grpc_pb2.OperationsStub, name: str, timeout_s: float) -> lro.Operation:
    deadline = time.monotonic() + timeout_s
    op = ops.GetOperation(lro.GetOperationRequest(name=name), timeout=5)
    while not op.done and time.monotonic() < deadline:
        time.sleep(0.2)
        op = ops.GetOperation(lro.GetOperationRequest(name=name), timeout=5)
    return op


def test_two_replicas_share_the_operations_and_the_survivor_finishes_a_killed_ones_work(
        start_service, store, tmp_path: Path) -> None:
    a = start_service("bolt-tda", "bolt_tda", BRIDGEINSPECT_INSTANCE_ID="bolt-tda-a", **FAST_TAKEOVER)
    b = start_service("bolt-tda", "bolt_tda", BRIDGEINSPECT_INSTANCE_ID="bolt-tda-b", **FAST_TAKEOVER)
    ids = {"bolt-tda-a": a, "bolt-tda-b": b}
    target = f"ipv4:{a.address},{b.address}"  # what a Kubernetes Service's dns:/// target resolves to
    channel = grpc.insecure_channel(target, options=channel_options(target))
    grpc.channel_ready_future(channel).result(timeout=30)
    ops = operations_grpc_pb2.OperationsStub(channel)

    small, one = upload_copies(store, tmp_path, 1, "one-connection")
    started = [start_find(channel, small, one) for _ in range(20)]
    done = [_wait(ops, op.name, 120) for op in started]
    assert all(op.done and not op.HasField("error") for op in done), [op.error for op in done]
    spread = Counter(_info(op).instance_id for op in done)
    assert len(spread) == 2 and min(spread.values()) >= 7, spread  # round robin: 10 / 10

    big, many = upload_copies(store, tmp_path, 12, "twelve-connections")  # enough work that the kill lands mid-run
    op = start_find(channel, big, many)
    deadline = time.monotonic() + 60
    running = op
    while time.monotonic() < deadline:
        running = ops.GetOperation(lro.GetOperationRequest(name=op.name), timeout=5)
        if _info(running).state == common_pb2.OPERATION_STATE_RUNNING and _info(running).progress.percent > 0:
            break
        time.sleep(0.2)
    assert not running.done
    owner = _info(running).instance_id
    victim = ids[owner]
    survivor = next(name for name in ids if name != owner)
    victim.kill()

    # The survivor sees the dead replica's heartbeat go stale and fails its operation as retryable ...
    failed = _wait(ops, op.name, 30)
    assert failed.done and failed.error.code == code_pb2.UNAVAILABLE, failed
    reason = error_details_pb2.ErrorInfo()
    failed.error.details[0].Unpack(reason)
    assert reason.reason == "OPERATION_INTERRUPTED" and reason.metadata["retryable"] == "true"
    assert reason.metadata["previous_instance"] == owner
    # ... and the client's retry on the same balanced target lands on the survivor, which finishes it.
    retried = _wait(ops, start_find(channel, big, many).name, 300)
    assert retried.done and not retried.HasField("error"), retried.error
    assert _info(retried).instance_id == survivor
    result = pb.FindMissingBoltsResponse()
    retried.response.Unpack(result)
    assert len(result.connections) == 12
    channel.close()
