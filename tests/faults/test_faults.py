"""One fault per test on a real stack (MinIO, Zenoh router, quality-sim, planner, bolt-tda, gateway on loopback).

After each fault the run ends SUCCEEDED, or FAILED with a retryable reason; every artifact it lists exists and
hashes to the SHA-256 recorded when it was written; no object is left outside an inspection's prefix or under a
failed operation's prefix. Runs are the shortest that reach the faulted stage (FAULTS_FULL=1: the whole short
pipeline, for `make bench-faults`).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path

import grpc
import httpx
import pytest
from google.protobuf import duration_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.localstack import ServiceProcess
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.gateway.v1 import gateway_pb2_grpc as gw_grpc
from tests.faults.stack import (
    SHORT_SPEC,
    FaultStack,
    attempts_of,
    check_complete,
    failed_operation_prefixes,
    get_json,
    listed_artifacts,
    operations_of,
    orphans,
    wait_run,
    wait_stage,
)

pytestmark = pytest.mark.slow
FULL = os.environ.get("FAULTS_FULL") == "1"
OUTAGE_S = float(os.environ.get("FAULTS_MINIO_OUTAGE_S", "30"))
RUNNING = ("OPERATION_STATE_RUNNING",)
SUCCEEDED = "OPERATION_STATE_SUCCEEDED"


def spec(*stages: str, **extra: object) -> dict:
    """The short pipeline's options with only `stages` (all of them under FAULTS_FULL=1)."""
    out = {**SHORT_SPEC, **extra}
    if not FULL:
        out["stages"] = [f"PIPELINE_STAGE_{s}" for s in stages]
    return out


def settle(stack: FaultStack, client: httpx.Client, inspection: str, run: dict) -> dict:
    """The checks every fault ends with; returns figures for the table."""
    if run["state"] != SUCCEEDED:
        assert run["state"] == "OPERATION_STATE_FAILED", run
        details = run.get("error", {}).get("details", [{}])
        assert any(d.get("metadata", {}).get("retryable") == "true" for d in details), run.get("error")
    checked = check_complete(stack.store, listed_artifacts(client, inspection, run))
    failed = failed_operation_prefixes(stack, inspection)
    left = orphans(stack.store, stack.inspections, failed)
    assert left == [], left
    return {"artifacts_checked": checked, "failed_operations": len(failed)}


def stage(run: dict, name: str) -> dict:
    return next(s for s in run["stages"] if s["stage"] == f"PIPELINE_STAGE_{name}")


def record(name: str, figures: dict) -> None:
    """Figures for `make bench-faults` (FAULTS_RECORD names a JSON-lines file)."""
    path = os.environ.get("FAULTS_RECORD")
    if path:
        with open(path, "a") as fh:
            fh.write(json.dumps({"fault": name, **figures}) + "\n")


KILLS = {"quality-sim": ("GENERATE_TWIN", ("GENERATE_TWIN",)),
         "planner": ("PLAN_FLIGHT", ("GENERATE_TWIN", "PLAN_FLIGHT")),
         "bolt-tda": ("FIND_MISSING_BOLTS", ("GENERATE_TWIN", "SIMULATE_CAPTURE", "SAMPLE_POINT_CLOUD",
                                             "FIND_MISSING_BOLTS"))}


@pytest.mark.parametrize("service", [s if FULL or s != "bolt-tda" else pytest.param(
    s, marks=pytest.mark.skipif(True, reason="bolt-tda's stage needs a capture (~2 min): FAULTS_FULL=1 / "
                                             "make bench-faults; tests/contract/test_restart.py kills bolt-tda"))
    for s in KILLS])
def test_sigkill_of_a_service_mid_stage_then_restart(healed: FaultStack, service: str) -> None:
    target, stages = KILLS[service]
    tenant, client = healed.tenant()
    inspection = healed.twin_inspection(client, tenant, f"kill-{service}")
    run = healed.start_run(client, inspection, spec(*stages))
    wait_stage(client, run, f"PIPELINE_STAGE_{target}", RUNNING)
    healed.kill(service)
    healed.start(service)
    body = wait_run(client, run)
    assert body["state"] == SUCCEEDED, body
    # The kill landed mid-operation: the stage ran again (its operation failed as interrupted) or the restarted
    # service resumed the operation itself (resumable handlers: attempt 2 inside the service).
    resumed = max(attempts_of(healed, service, inspection))
    assert stage(body, target)["attempt"] >= 2 or resumed >= 2, (stage(body, target), resumed)
    record(f"sigkill_{service}", settle(healed, client, inspection, body))


def test_minio_stopped_mid_run_then_restarted(healed: FaultStack) -> None:
    tenant, client = healed.tenant()
    inspection = healed.twin_inspection(client, tenant, "minio")
    run = healed.start_run(client, inspection, spec("GENERATE_TWIN", "PLAN_FLIGHT", "EVALUATE_PLAN"))
    wait_stage(client, run, "PIPELINE_STAGE_GENERATE_TWIN", RUNNING)
    healed.stop_minio()
    time.sleep(OUTAGE_S)
    healed.start_minio()
    body = wait_run(client, run)
    figures = settle(healed, client, inspection, body)
    record("minio_outage", {**figures, "outage_s": OUTAGE_S, "state": body["state"]})


def _sse(base: str, key: str, inspection: str, out: list[dict], stop: threading.Event, last: str = "") -> None:
    """Read the inspection's SSE stream into `out` until `stop`, reconnecting with Last-Event-ID if it drops."""
    while not stop.is_set():
        headers = {"x-api-key": key, **({"Last-Event-ID": last} if last else {})}
        try:
            with httpx.stream("GET", f"{base}/v1/{inspection}/events", headers=headers,
                              params={"heartbeat_s": 1}, timeout=httpx.Timeout(10, read=5)) as resp:
                assert resp.status_code == 200, resp.read()
                event: dict = {}
                for line in resp.iter_lines():
                    if stop.is_set():
                        return
                    if line.startswith("id: "):
                        event["id"] = last = line[4:]
                    elif line.startswith("event: "):
                        event["event"] = line[7:]
                    elif line.startswith("data: "):
                        event["data"] = json.loads(line[6:])
                    elif not line and event:
                        out.append(event)
                        event = {}
        except httpx.TransportError:
            time.sleep(0.5)


def _in_background(read: Callable[..., None], where: str, key: str, inspection: str, last: str = ""
                   ) -> tuple[list, Callable[[], None]]:
    """Run a stream reader (`read(where, key, inspection, out, stop, last)`) on a thread: its events so far and
    a close()."""
    events: list = []
    stop = threading.Event()
    reader = threading.Thread(target=read, args=(where, key, inspection, events, stop, last), daemon=True)
    reader.start()

    def close() -> None:
        stop.set()
        reader.join(15)

    return events, close


def _read_sse(healed: FaultStack, key: str, inspection: str, last: str = "") -> tuple[list[dict], Callable[[], None]]:
    return _in_background(_sse, f"http://127.0.0.1:{healed.gateway.http_port}", key, inspection, last)


def _router_restarted_while_away(healed: FaultStack, client: httpx.Client, inspection: str,
                                 open_reader: Callable[[], tuple[list, Callable[[], None]]], *stages: str
                                 ) -> tuple[list, dict]:
    """A run watched by a stream reader that drops off once the twin is made, as the Zenoh router restarts:
    what the reader got before, and the run, finished SUCCEEDED."""
    first, close_first = open_reader()
    time.sleep(1.0)
    run = healed.start_run(client, inspection, spec(*stages))
    wait_stage(client, run, "PIPELINE_STAGE_GENERATE_TWIN", (SUCCEEDED,))
    time.sleep(1.0)
    close_first()  # the client drops off as the router goes down ...
    healed.restart_router()
    body = wait_run(client, run)
    assert body["state"] == SUCCEEDED, body
    return first, body


def test_zenoh_router_restarted_mid_run(healed: FaultStack) -> None:
    tenant, client = healed.tenant()
    inspection = healed.twin_inspection(client, tenant, "zenoh")
    key = client.headers["x-api-key"]
    first, body = _router_restarted_while_away(healed, client, inspection, lambda: _read_sse(healed, key, inspection),
                                               "GENERATE_TWIN", "PLAN_FLIGHT", "EVALUATE_PLAN")
    assert any(e.get("event") == "run_event" for e in first), first
    last = [e["id"] for e in first if "id" in e][-1]
    second, close_second = _read_sse(healed, key, inspection, last)  # ... and comes back with Last-Event-ID
    time.sleep(6.0)
    close_second()
    # Nothing stored was missed or repeated: the ids of both connections are the stored log, in order.
    stored = [k.rsplit("/", 1)[1].removesuffix(".pb") for k in healed.store.list(f"{inspection}/_events/")]
    got = [e["id"] for e in first + second if "id" in e]
    assert got == stored, (got, stored)
    ended = {(e["data"]["run_event"]["stage"], e["data"]["run_event"].get("stage_state")) for e in second
             if e.get("event") == "run_event"}
    assert ("evaluate_plan", SUCCEEDED) in ended, ended
    # Live events resumed on the restarted router: a fresh stream sees the services' operation events again.
    live, close_live = _read_sse(healed, key, inspection)
    again = healed.start_run(client, inspection, {**SHORT_SPEC, "stages": ["PIPELINE_STAGE_GENERATE_TWIN"]})
    assert wait_run(client, again)["state"] == SUCCEEDED
    time.sleep(2.0)
    close_live()
    assert any(e.get("event") == "operation_event" for e in live), live
    record("zenoh_restart", {**settle(healed, client, inspection, body), "events": len(first) + len(second),
                             "stored_events": len(stored)})


def _watch(address: str, key: str, inspection: str, out: list[gw.WatchInspectionEventsResponse],
           stop: threading.Event, last: str = "") -> None:
    """Read the gRPC WatchInspectionEvents stream into `out` until `stop`, resuming after the last event_id if
    it drops."""
    with grpc.insecure_channel(address) as channel:
        stub = gw_grpc.RunServiceStub(channel)
        while not stop.is_set():
            call = stub.WatchInspectionEvents(gw.WatchInspectionEventsRequest(
                inspection=inspection, resume_after_event_id=last, heartbeat_interval=duration_pb2.Duration(
                    seconds=1)), metadata=[("x-api-key", key)])
            threading.Thread(target=lambda c=call: (stop.wait(), c.cancel()), daemon=True).start()
            try:
                for resp in call:
                    last = resp.event_id or last
                    out.append(resp)
            except grpc.RpcError as err:
                if err.code() != grpc.StatusCode.CANCELLED:
                    time.sleep(0.5)


def _read_watch(healed: FaultStack, key: str, inspection: str, last: str = ""
                ) -> tuple[list[gw.WatchInspectionEventsResponse], Callable[[], None]]:
    return _in_background(_watch, healed.gateway.address, key, inspection, last)


def test_zenoh_router_restarted_mid_run_grpc_watch_resumes(healed: FaultStack) -> None:
    """The gRPC twin of the SSE test: a client that reconnects with resume_after_event_id gets every stored run
    event it missed, none twice, and the stream refuses an id it never sent."""
    tenant, client = healed.tenant()
    inspection = healed.twin_inspection(client, tenant, "watch")
    key = client.headers["x-api-key"]
    first, body = _router_restarted_while_away(healed, client, inspection,
                                               lambda: _read_watch(healed, key, inspection), "GENERATE_TWIN",
                                               "PLAN_FLIGHT", "EVALUATE_PLAN")
    ids_first = [e.event_id for e in first if e.event_id]
    assert ids_first and all(e.WhichOneof("event") == "run_event" for e in first if e.event_id), first
    second, close_second = _read_watch(healed, key, inspection, ids_first[-1])  # ... and resumes after its last
    time.sleep(6.0)
    close_second()
    stored = [k.rsplit("/", 1)[1].removesuffix(".pb") for k in healed.store.list(f"{inspection}/_events/")]
    got = ids_first + [e.event_id for e in second if e.event_id]
    assert got == stored, (got, stored)
    # A stage that ended while the client was away comes on the resumed stream (plan_flight, ~1 s, may end before
    # the first stream drops: CI saw it arrive there; evaluate_plan takes longer, as in the SSE test).
    assert ("evaluate_plan", SUCCEEDED) in {(e.run_event.stage, common_pb2.OperationState.Name(
        e.run_event.stage_state)) for e in second if e.event_id}
    with grpc.insecure_channel(healed.gateway.address) as channel, pytest.raises(grpc.RpcError) as err:
        next(iter(gw_grpc.RunServiceStub(channel).WatchInspectionEvents(gw.WatchInspectionEventsRequest(
            inspection=inspection, resume_after_event_id="../x"), metadata=[("x-api-key", key)], timeout=10)))
    assert err.value.code() == grpc.StatusCode.INVALID_ARGUMENT and "resume_after_event_id" in err.value.details()
    record("zenoh_restart_grpc_watch", {**settle(healed, client, inspection, body), "events": len(got),
                                        "stored_events": len(stored)})


def test_second_replica_with_the_same_instance_id_is_refused(healed: FaultStack) -> None:
    tenant, client = healed.tenant()
    inspection = healed.twin_inspection(client, tenant, "twice")
    run = healed.start_run(client, inspection, spec("GENERATE_TWIN", "SIMULATE_CAPTURE"))
    wait_stage(client, run, "PIPELINE_STAGE_GENERATE_TWIN", RUNNING)
    first = healed.procs["quality-sim"]
    twin = ServiceProcess("quality-sim-twin", "quality_sim", healed.root / "logs", {**first.env})
    with pytest.raises(RuntimeError, match="exited early"):
        twin.start(timeout_s=120)
    assert "already in use" in twin.process.tail(), twin.process.tail()  # type: ignore[union-attr]
    assert first.process is not None and first.process.alive
    body = wait_run(client, run)
    assert body["state"] == SUCCEEDED, body
    assert all(s["attempt"] == 1 for s in body["stages"]), body["stages"]  # nothing of the first was disturbed
    record("duplicate_instance_id", settle(healed, client, inspection, body))


@pytest.fixture
def tiny_work_dir(tmp_path: Path) -> Path:
    """A 64 KiB tmpfs: a real ENOSPC (root only; CI's runner is root, a developer's sudo-less shell is not)."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    if os.geteuid() != 0:
        pytest.skip("a size-limited tmpfs needs root")
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], check=True)  # noqa: S603, S607
    yield mount
    subprocess.run(["umount", "-l", str(mount)], check=False)  # noqa: S603, S607


def test_work_dir_full_fails_the_stage_clearly_and_leaves_nothing(healed: FaultStack, tiny_work_dir: Path) -> None:
    healed.procs["quality-sim"].stop()
    healed.start("quality-sim", BRIDGEINSPECT_WORK_DIR=str(tiny_work_dir))
    tenant, client = healed.tenant()
    inspection = healed.twin_inspection(client, tenant, "full")
    body = wait_run(client, healed.start_run(client, inspection, spec("GENERATE_TWIN")))
    assert body["state"] == "OPERATION_STATE_FAILED", body
    err = stage(body, "GENERATE_TWIN")["error"]
    info = err["details"][0]
    assert info["reason"] == "WORK_DIR_FULL" and info["metadata"]["retryable"] == "true", err
    assert get_json(client, f"/v1/{inspection}/artifacts").get("artifacts", []) == []
    assert list(healed.store.list(f"{inspection}/quality-sim/")) == []  # nothing partial under any prefix
    assert [p for p in tiny_work_dir.rglob("*") if p.is_file()] == []  # the scratch space is given back
    record("work_dir_full", settle(healed, client, inspection, body))


@pytest.mark.parametrize("retries", [1, 0])
def test_a_hanging_stage_hits_its_deadline(healed: FaultStack, retries: int) -> None:
    tenant, client = healed.tenant()
    inspection = healed.twin_inspection(client, tenant, f"hang-{retries}")
    # With a retry the deadline must leave the thawed attempt time to finish (GENERATE_TWIN takes up to ~20 s
    # on 2 busy cores); without one it only has to pass.
    run = healed.start_run(client, inspection, spec("GENERATE_TWIN", stage_deadline="45s" if retries else "5s",
                                                    stage_deadline_retries=retries))
    wait_stage(client, run, "PIPELINE_STAGE_GENERATE_TWIN", RUNNING)
    healed.signal("quality-sim", signal.SIGSTOP)  # the service freezes: no answer, no progress, no exit
    try:
        if retries:
            # The deadline fired: the stage is PENDING again (its retry waits on the frozen service); thaw it.
            wait_stage(client, run, "PIPELINE_STAGE_GENERATE_TWIN", ("OPERATION_STATE_PENDING",), 120)
            healed.signal("quality-sim", signal.SIGCONT)
        body = wait_run(client, run, 180)
    finally:
        healed.signal("quality-sim", signal.SIGCONT)
    if retries:
        assert body["state"] == SUCCEEDED, body
        assert stage(body, "GENERATE_TWIN")["attempt"] == 2
    else:
        assert body["state"] == "OPERATION_STATE_FAILED", body
        info = stage(body, "GENERATE_TWIN")["error"]["details"][0]
        assert info["reason"] == "STAGE_DEADLINE_EXCEEDED" and info["metadata"]["retryable"] == "true", info
        assert "generate_twin" in stage(body, "GENERATE_TWIN")["error"]["message"]
    # The late attempt, thawed, is cancelled by the runner (or, done first, its outputs are discarded).
    deadline = time.monotonic() + 60
    while [o for o in operations_of(healed, "quality-sim", inspection) if not o.done]:
        assert time.monotonic() < deadline, "the late attempt was never cancelled"
        time.sleep(1.0)
    time.sleep(1.0)
    kept = stage(body, "GENERATE_TWIN").get("operation", "")
    for op in operations_of(healed, "quality-sim", inspection):
        if op.name != kept or body["state"] != SUCCEEDED:
            assert list(healed.store.list(f"{inspection}/quality-sim/{op.name.split('/', 1)[1]}/")) == [], op.name
    record(f"stage_hang_retries_{retries}", settle(healed, client, inspection, body))
