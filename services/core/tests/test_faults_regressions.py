"""Regressions of the fault suite (issue #22) that need no whole stack: a store outage, a full work dir, the
takeover scan, the SHA-256 every write records. Real MinIO (the session's, or a private one that is stopped)."""

from __future__ import annotations

import errno
import threading
import time
import uuid
from pathlib import Path

from google.rpc import error_details_pb2

from bridgeinspect.core.localstack import MinioServer
from bridgeinspect.core.operations import OperationContext, OperationManager, OperationSpec
from bridgeinspect.core.storage import ArtifactStore, StoreConfig, outage_retry
from bridgeinspect.planner.v1 import planner_pb2

INSPECTION = "tenants/acme/bridges/b-1/inspections/i-1"


def _manager(store: ArtifactStore, handler, work_dir: Path) -> OperationManager:
    m = OperationManager(service="planner", store=store, bus=None, instance_id="a", workers=1, work_dir=work_dir)
    m.register(OperationSpec(planner_pb2.PlanFlightRequest, planner_pb2.PlanFlightResponse,
                             planner_pb2.PlanFlightMetadata, handler))
    return m


def test_outage_retry_waits_about_the_configured_window() -> None:
    retry = outage_retry(60.0)
    waits = [min(5.0, 0.5 * 2 ** i) for i in range(retry.connect)]
    assert 60.0 <= sum(waits) < 66.0  # 0.5, 1, 2, 4, then 5 s steps
    assert retry.read == 2 and outage_retry(0).connect == 0


def test_a_full_work_dir_fails_clearly_and_its_scratch_folder_goes(store: ArtifactStore, tmp_path: Path) -> None:
    # Before: OSError ENOSPC became INTERNAL_ERROR (not retryable) and the scratch folder stayed, so the disk
    # stayed full for every later operation of the service.
    def handler(ctx: OperationContext, request: planner_pb2.PlanFlightRequest) -> planner_pb2.PlanFlightResponse:
        (ctx.work_dir() / "half.bin").write_bytes(b"x" * 1000)
        ctx.put_json({"partial": True}, "plan.json", role="flight_plan_json")
        raise OSError(errno.ENOSPC, "No space left on device")

    m = _manager(store, handler, tmp_path)
    op = m.wait(m.start(planner_pb2.PlanFlightRequest(inspection=INSPECTION), inspection=INSPECTION).name, 10)
    assert op.done and op.error.code == 8  # RESOURCE_EXHAUSTED
    info = error_details_pb2.ErrorInfo()
    op.error.details[0].Unpack(info)
    assert info.reason == "WORK_DIR_FULL" and info.metadata["retryable"] == "true"
    assert [p for p in (tmp_path / "planner").rglob("*") if p.is_file()] == []
    assert list(store.list(f"{INSPECTION}/planner/{op.name.split('/', 1)[1]}/")) == []


def test_a_finished_operation_rides_out_a_store_outage(tmp_path: Path) -> None:
    # Before: a 3-try, 1.4 s retry; the handler's write failed (INTERNAL), the FAILED state could not be stored,
    # and the service's own takeover scan then re-ran its own operation (done in memory, RUNNING in the store).
    minio = MinioServer(tmp_path / "minio").start()
    managers: list[OperationManager] = []
    try:
        store = ArtifactStore(StoreConfig(minio.endpoint, minio.access_key, minio.secret_key,
                                          f"outage-{uuid.uuid4().hex[:8]}", outage_s=30.0))
        store.ensure_bucket()
        release = threading.Event()

        def handler(ctx: OperationContext, request: planner_pb2.PlanFlightRequest) -> planner_pb2.PlanFlightResponse:
            release.wait(30)
            return planner_pb2.PlanFlightResponse(plan_json=ctx.put_json({"ok": True}, "plan.json",
                                                                         role="flight_plan_json"))

        m = _manager(store, handler, tmp_path / "work")
        managers.append(m)
        name = m.start(planner_pb2.PlanFlightRequest(inspection=INSPECTION), inspection=INSPECTION).name
        time.sleep(0.5)
        assert minio.process is not None
        minio.process.kill()
        release.set()
        time.sleep(5.0)  # the handler's write waits for the store
        t0 = time.monotonic()
        assert store.healthy() is False and time.monotonic() - t0 < 3  # the probe answers at once meanwhile
        minio = MinioServer(tmp_path / "minio", port=minio.port, console_port=minio.console_port).start()
        op = m.wait(name, 40)
        assert op.done and not op.HasField("error"), op.error
        assert store.get_json(f"{INSPECTION}/planner/{name.split('/', 1)[1]}/plan.json") == {"ok": True}
        assert m.take_over(set()) == {}  # its own operation is never adopted
        assert m._load(name).operation.done  # the end state reached the store
    finally:
        for manager in managers:
            manager.shutdown()
        minio.stop()


def test_every_write_records_its_sha256(store: ArtifactStore, tmp_path: Path) -> None:
    import io

    path = tmp_path / "f.bin"
    path.write_bytes(b"file" * 1000)
    refs = [store.put_bytes(b"bytes", "k/bytes"), store.put_json({"a": 1}, "k/json"), store.put_file(path, "k/file"),
            store.put_stream(io.BytesIO(b"stream" * 100), "k/stream")]
    for ref in refs:
        assert store.stat(ref.key).sha256 == ref.sha256 != ""
