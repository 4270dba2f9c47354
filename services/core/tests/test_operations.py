"""Operation manager against a real MinIO and Zenoh: lifecycle, events, cancel, idempotency, recovery."""

from __future__ import annotations

import threading
import time
import uuid
from typing import Never

from google.longrunning import operations_proto_pb2 as lro
from google.rpc import code_pb2, error_details_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.bus import Event, EventBus
from bridgeinspect.core.operation_context import unpack_any as _unpack
from bridgeinspect.core.operations import OperationContext, OperationManager, OperationSpec
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.planner.v1 import planner_pb2

INSPECTION = "tenants/acme/bridges/b-1/inspections/i-1"
State = common_pb2.OperationState


def _manager(store: ArtifactStore, bus: EventBus | None, handler, *, resumable: bool = False,
             instance: str = "a") -> OperationManager:
    m = OperationManager(service="planner", store=store, bus=bus, instance_id=instance, workers=2)
    m.register(OperationSpec(planner_pb2.PlanFlightRequest, planner_pb2.PlanFlightResponse,
                             planner_pb2.PlanFlightMetadata, handler, resumable=resumable))
    return m


def _wait_done(m: OperationManager, name: str, timeout: float = 10.0) -> lro.Operation:
    op = m.wait(name, timeout)
    assert op.done, f"{name} not done after {timeout}s"
    return op


def test_operation_succeeds_with_progress_events_and_artifact(store: ArtifactStore, bus: EventBus) -> None:
    events: list[Event] = []
    bus.subscribe("bridgeinspect/v1/tenants/acme/**", events.append)
    time.sleep(0.3)

    def handler(ctx: OperationContext, request: planner_pb2.PlanFlightRequest) -> planner_pb2.PlanFlightResponse:
        for i in range(3):
            ctx.progress("waypoints", 20 + 20 * i, f"step {i}", done=i + 1, total=3)
        ref = ctx.put_json({"ok": True}, "plan.json", role="flight_plan_json")
        return planner_pb2.PlanFlightResponse(plan_json=ref)

    m = _manager(store, bus, handler)
    op = m.start(planner_pb2.PlanFlightRequest(inspection=INSPECTION), inspection=INSPECTION)
    assert op.name.startswith("operations/")
    done = _wait_done(m, op.name)
    resp = _unpack(done.response)
    assert resp.plan_json.key.startswith(f"{INSPECTION}/planner/")
    assert store.get_json(resp.plan_json.key) == {"ok": True}
    meta = _unpack(done.metadata)
    assert meta.info.state == State.OPERATION_STATE_SUCCEEDED
    assert meta.info.progress.percent == 100.0
    time.sleep(0.5)
    keys = {e.key for e in events}
    assert f"bridgeinspect/v1/{INSPECTION}/planner/operation" in keys
    assert f"bridgeinspect/v1/{INSPECTION}/planner/artifact" in keys
    states = [e.message.info.state for e in events if e.type_name.endswith("OperationEvent")]
    assert states[0] == State.OPERATION_STATE_PENDING and states[-1] == State.OPERATION_STATE_SUCCEEDED
    # Another instance (a replica, or this one after restart) reads the same operation from the store.
    other = _manager(store, None, handler, instance="b")
    assert other.get(op.name).done


def test_cancel_takes_effect_between_steps_and_removes_partial_outputs(store: ArtifactStore) -> None:
    started = threading.Event()

    def handler(ctx: OperationContext, request) -> Never:
        ctx.put_bytes(b"partial", "half.bin", role="partial", media_type="application/octet-stream")
        started.set()
        for i in range(200):
            ctx.progress("slow", i / 2, "working")
            time.sleep(0.05)
        raise AssertionError("should have been cancelled")

    m = _manager(store, None, handler)
    op = m.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION)
    assert started.wait(5)
    m.cancel(op.name)
    done = _wait_done(m, op.name)
    assert done.error.code == code_pb2.CANCELLED
    assert _unpack(done.metadata).info.state == State.OPERATION_STATE_CANCELLED
    prefix = m.artifact_prefix(INSPECTION, op.name.split("/")[1])
    assert list(store.list(prefix)) == []


def test_request_id_makes_create_idempotent(store: ArtifactStore) -> None:
    m = _manager(store, None, lambda ctx, r: planner_pb2.PlanFlightResponse())
    rid = str(uuid.uuid4())
    a = m.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION, request_id=rid)
    b = m.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION, request_id=rid)
    c = m.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION, request_id=str(uuid.uuid4()))
    assert a.name == b.name != c.name


def test_restart_fails_interrupted_operation_as_retryable(store: ArtifactStore) -> None:
    release = threading.Event()

    def blocking(ctx, request) -> Never:
        ctx.progress("stuck", 10, "waiting")
        release.wait(10)
        raise RuntimeError("the crashed instance never gets here in the test")

    crashed = _manager(store, None, blocking, instance="crashed")
    op = crashed.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION)
    time.sleep(0.5)
    restarted = _manager(store, None, blocking, instance="restarted")
    actions = restarted.recover(alive_instances=set())
    assert actions == {op.name: "failed"}
    after = restarted.get(op.name)
    assert after.done and after.error.code == code_pb2.UNAVAILABLE
    info = error_details_pb2.ErrorInfo()
    after.error.details[0].Unpack(info)
    assert info.reason == "OPERATION_INTERRUPTED" and info.metadata["retryable"] == "true"
    release.set()


def test_restart_resumes_resumable_operation(store: ArtifactStore) -> None:
    release = threading.Event()

    def resumable(ctx: OperationContext, request: planner_pb2.PlanFlightRequest) -> planner_pb2.PlanFlightResponse:
        if ctx.attempt == 1:
            release.wait(10)
            raise RuntimeError("first attempt dies with its instance")
        ctx.progress("resumed", 50, "second attempt")
        return planner_pb2.PlanFlightResponse(warnings=[f"attempt {ctx.attempt}"])

    crashed = _manager(store, None, resumable, resumable=True, instance="crashed")
    op = crashed.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION)
    time.sleep(0.5)
    restarted = _manager(store, None, resumable, resumable=True, instance="restarted")
    # The crashed instance is still listed as alive: its operation is left alone.
    assert restarted.recover(alive_instances={"crashed"}) == {}
    assert restarted.recover(alive_instances=set()) == {op.name: "resumed"}
    done = _wait_done(restarted, op.name)
    assert list(_unpack(done.response).warnings) == ["attempt 2"]
    release.set()


def test_list_filters_and_paginates(store: ArtifactStore) -> None:
    m = _manager(store, None, lambda ctx, r: planner_pb2.PlanFlightResponse())
    names = [m.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION).name for _ in range(5)]
    for n in names:
        _wait_done(m, n)
    other = "tenants/other/bridges/b/inspections/x"
    m.start(planner_pb2.PlanFlightRequest(), inspection=other)
    page1, token = m.list(filter_=f'inspection="{INSPECTION}"', page_size=3)
    page2, token2 = m.list(filter_=f'inspection="{INSPECTION}"', page_size=3, page_token=token)
    got = [o.name for o in page1 + page2]
    assert sorted(got) == sorted(names) and len(set(got)) == 5
    assert token and not token2
    done_only, _ = m.list(filter_="done=true", page_size=100)
    assert all(o.done for o in done_only)


def test_wait_returns_at_its_timeout_on_an_operation_without_progress(store: ArtifactStore) -> None:
    """WaitOperation's timeout holds even when the operation never changes (no yield from the watch)."""
    release = threading.Event()

    def silent(ctx: OperationContext, request: planner_pb2.PlanFlightRequest) -> planner_pb2.PlanFlightResponse:
        release.wait(20)
        return planner_pb2.PlanFlightResponse()

    m = _manager(store, None, silent)
    op = m.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION)
    time.sleep(0.3)
    t0 = time.monotonic()
    got = m.wait(op.name, 1.0)
    took = time.monotonic() - t0
    release.set()
    assert not got.done and got.name == op.name
    assert took < 3.0, f"wait(1 s) took {took:.1f} s"
    _wait_done(m, op.name)


def test_a_cancel_through_another_replica_survives_the_running_replicas_progress_saves(store: ArtifactStore) -> None:
    """The replica that answers CancelOperation is not the one running it (round robin): the cancel must reach
    the runner even though the runner keeps saving its progress over the stored operation."""
    started = threading.Event()

    def handler(ctx: OperationContext, request) -> Never:
        started.set()
        for i in range(300):
            ctx.progress("slow", i / 3, "working")
            time.sleep(0.05)
        raise AssertionError("should have been cancelled")

    runner = _manager(store, None, handler, instance="runner")
    op = runner.start(planner_pb2.PlanFlightRequest(), inspection=INSPECTION)
    assert started.wait(5)
    time.sleep(1.5)  # the runner has saved its progress a few times
    _manager(store, None, handler, instance="answering").cancel(op.name)
    done = _wait_done(runner, op.name, timeout=10.0)
    assert done.error.code == code_pb2.CANCELLED
    assert not store.exists(runner.cancel_key(op.name))  # the marker goes with the operation's end
