"""The gateway as its own process on real MinIO and Zenoh: HTTP API, gRPC front, tenancy, uploads, runs."""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import threading
import time
import uuid
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import grpc
import httpx
import pytest

from bridgeinspect.core.errors import unimplemented
from bridgeinspect.core.localstack import free_port
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.gateway.v1 import gateway_pb2_grpc as gw_grpc
from tests.contract import harness
from tests.contract.gateway_helpers import (
    MiB,
    create_upload,
    http_of,
    jpeg_bytes,
    make_inspection,
    new_tenant,
    put_chunk,
)


def test_gateway_serves_health_reflection_operations_and_metrics(gateway, channel_to) -> None:
    proc = gateway()
    channel = channel_to(proc)
    harness.check_health_and_reflection(channel, "bridgeinspect.gateway.v1.InspectionService")
    _, key = new_tenant(proc)
    harness.check_operations_service(channel, (("x-api-key", key),))
    client = http_of(proc)
    assert client.get("/openapi.json").json()["info"]["title"] == "bridgeinspect gateway"
    assert client.get("/healthz").json()["store"] is True
    harness.check_metrics(proc, "ListOperations")


def test_tenant_isolation_and_authentication(gateway, channel_to) -> None:
    proc = gateway()
    tenant_a, key_a = new_tenant(proc)
    tenant_b, key_b = new_tenant(proc)
    a = http_of(proc, key_a)
    inspection = make_inspection(a, tenant_a)
    assert a.get(f"/v1/{inspection}").status_code == 200

    b = http_of(proc, key_b)
    assert b.get(f"/v1/{inspection}").status_code == 404
    assert b.get(f"/v1/tenants/{tenant_a}/bridges").status_code == 404
    assert b.get(f"/v1/{inspection}/artifacts").status_code == 404
    assert b.delete(f"/v1/{inspection.rsplit('/inspections/', 1)[0]}").status_code == 404
    assert a.get(f"/v1/{inspection}").status_code == 200  # B's attempts changed nothing
    assert http_of(proc).get(f"/v1/{inspection}").status_code == 401
    wrong = http_of(proc, "bik_not-a-real-key").get(f"/v1/{inspection}")
    assert wrong.status_code == 401 and wrong.json()["reason"] == "API_KEY_INVALID"
    assert http_of(proc, key_a).post("/v1/tenants", json={"tenant_id": "sneaky"}).status_code == 401

    stub = gw_grpc.InspectionServiceStub(channel_to(proc))
    ok = stub.GetInspection(gw.GetInspectionRequest(name=inspection), metadata=[("x-api-key", key_a)], timeout=10)
    assert ok.inspection.name == inspection
    for metadata, code in (([("x-api-key", key_b)], grpc.StatusCode.NOT_FOUND),
                           ([], grpc.StatusCode.UNAUTHENTICATED),
                           ([("x-api-key", "bik_wrong")], grpc.StatusCode.UNAUTHENTICATED)):
        with pytest.raises(grpc.RpcError) as err:
            stub.GetInspection(gw.GetInspectionRequest(name=inspection), metadata=metadata, timeout=10)
        assert err.value.code() == code


def test_bad_input_names_the_field_and_stores_nothing(gateway) -> None:
    proc = gateway()
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)
    data = jpeg_bytes(64, 48)
    for bad in ("../../etc/passwd", "..\\evil.jpg", ".hidden.jpg", "a/b.jpg"):
        resp = client.post(f"/v1/{inspection}/uploads", json={
            "file_name": bad, "size_bytes": str(len(data)), "sha256": hashlib.sha256(data).hexdigest(),
            "media_type": "image/jpeg"})
        assert resp.status_code == 400, (bad, resp.text)
        body = resp.json()
        assert body["field_violations"][0]["field"] == "upload.file_name"
    assert client.get(f"/v1/{inspection}/uploads").json().get("uploads", []) == []

    text = b"this is not an image at all" * 10
    upload = create_upload(client, inspection, "fake.jpg", text)
    resp = put_chunk(client, upload, 0, text)
    assert resp.status_code == 400 and resp.json()["reason"] == "NOT_AN_IMAGE"
    state = client.get(f"/v1/{upload['name']}").json()
    assert int(state.get("chunks_stored", 0)) == 0
    assert client.get(f"/v1/{inspection}/artifacts").json().get("artifacts", []) == []

    resp = client.post(f"/v1/tenants/{tenant}/bridges", json={"display_name": "x" * 300})
    assert resp.status_code == 400
    assert resp.json()["field_violations"][0]["field"] == "bridge.display_name"
    resp = client.post(f"/v1/tenants/{tenant}/bridges", params={"bridge_id": "Bad_Id"}, json={"display_name": "ok"})
    assert resp.status_code == 400 and resp.json()["field_violations"][0]["field"] == "bridge_id"
    resp = client.post(f"/v1/tenants/{tenant}/bridges", json={})
    assert resp.status_code == 400 and resp.json()["field_violations"][0]["field"] == "bridge.display_name"
    # A run whose capture path contradicts the deprecated flag is refused before it is stored.
    resp = client.post(f"/v1/{inspection}/runs", json={"spec": {
        "capture_path": "CAPTURE_PATH_BUILT_IN", "capture_along_flight_plan": True}})
    assert resp.status_code == 400 and resp.json()["field_violations"][0]["field"] == "run.spec.capture_path"
    assert client.get(f"/v1/{inspection}/runs").json().get("runs", []) == []


def test_chunked_upload_resumes_after_gateway_is_killed(gateway) -> None:
    proc = gateway()
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)
    data = jpeg_bytes(4000, 3000, seed=1)
    assert len(data) > 10 * MiB  # three chunks of 5 MiB
    upload = create_upload(client, inspection, "DJI_0001.JPG", data)
    assert int(upload["chunk_count"]) == 3
    assert put_chunk(client, upload, 0, data).status_code == 200
    assert put_chunk(client, upload, 1, data).status_code == 200
    proc.kill()  # SIGKILL: a crash, not a graceful stop

    second = gateway(http_port=proc.http_port)
    client = http_of(second, key)
    state = client.get(f"/v1/{upload['name']}").json()
    stored = [bool(c.get("stored")) for c in state["chunks"]]
    assert stored == [True, True, False]
    assert state["chunks"][2]["put_url"]  # a fresh URL for the missing chunk
    assert put_chunk(client, upload, 2, data).status_code == 200
    committed = client.post(f"/v1/{upload['name']}:commit")
    assert committed.status_code == 200, committed.text
    body = committed.json()
    assert body["state"] == "UPLOAD_STATE_COMMITTED"
    assert body["artifact"]["sha256"] == hashlib.sha256(data).hexdigest()
    assert int(body["image_info"]["width_px"]) == 4000
    arts = client.get(f"/v1/{inspection}/artifacts").json()["artifacts"]
    assert [a["display_name"] for a in arts] == ["DJI_0001.JPG"]
    url = client.get(f"/v1/{arts[0]['name']}").json()["download_url"]
    assert hashlib.sha256(httpx.get(url).content).hexdigest() == hashlib.sha256(data).hexdigest()
    assert client.get(f"/v1/{inspection}").json()["image_count"] == 1


def test_grpc_upload_through_presigned_chunk_urls(gateway, channel_to) -> None:
    proc = gateway()
    tenant, key = new_tenant(proc)
    inspection = make_inspection(http_of(proc, key), tenant)
    data = jpeg_bytes(320, 240, seed=2)
    md = [("x-api-key", key)]
    stub = gw_grpc.UploadServiceStub(channel_to(proc))
    created = stub.CreateUpload(gw.CreateUploadRequest(parent=inspection, upload=gw.Upload(
        file_name="img.jpg", size_bytes=len(data), sha256=hashlib.sha256(data).hexdigest(),
        media_type="image/jpeg"), request_id=str(uuid.uuid4())), metadata=md, timeout=10).upload
    assert created.chunk_count == 1 and created.chunks[0].put_url
    put = httpx.put(created.chunks[0].put_url, content=data, headers=dict(created.chunks[0].put_headers))
    assert put.status_code == 200, put.text
    done = stub.CommitUpload(gw.CommitUploadRequest(name=created.name), metadata=md, timeout=30)
    assert done.upload.state == gw.UPLOAD_STATE_COMMITTED and done.artifact.size_bytes == len(data)

    fake = b"GIF89a not what we accept" * 4
    created = stub.CreateUpload(gw.CreateUploadRequest(parent=inspection, upload=gw.Upload(
        file_name="fake.png", size_bytes=len(fake), sha256=hashlib.sha256(fake).hexdigest(),
        media_type="image/png")), metadata=md, timeout=10).upload
    httpx.put(created.chunks[0].put_url, content=fake, headers=dict(created.chunks[0].put_headers))
    with pytest.raises(grpc.RpcError) as err:
        stub.CommitUpload(gw.CommitUploadRequest(name=created.name), metadata=md, timeout=30)
    assert err.value.code() == grpc.StatusCode.INVALID_ARGUMENT
    info, _ = harness.decode_error(err.value)
    assert info.reason == "NOT_AN_IMAGE"
    listed = gw_grpc.ArtifactServiceStub(channel_to(proc)).ListArtifacts(
        gw.ListArtifactsRequest(parent=inspection), metadata=md, timeout=10)
    assert [a.display_name for a in listed.artifacts] == ["img.jpg"]


def test_list_pagination(gateway) -> None:
    proc = gateway()
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    for i in range(5):
        assert client.post(f"/v1/tenants/{tenant}/bridges", params={"bridge_id": f"b-{i}"},
                           json={"display_name": f"Bridge {i}"}).status_code == 201
    seen, token = [], ""
    while True:
        page = client.get(f"/v1/tenants/{tenant}/bridges", params={"page_size": 2, "page_token": token}).json()
        seen += [b["name"] for b in page.get("bridges", [])]
        token = page.get("next_page_token", "")
        if not token:
            break
    assert seen == [f"tenants/{tenant}/bridges/b-{i}" for i in range(5)]
    rid = str(uuid.uuid4())
    first = client.post(f"/v1/tenants/{tenant}/bridges", params={"request_id": rid}, json={"display_name": "x"})
    again = client.post(f"/v1/tenants/{tenant}/bridges", params={"request_id": rid}, json={"display_name": "x"})
    assert first.json()["name"] == again.json()["name"]


def _wait_run(client: httpx.Client, run: str, timeout_s: float = 60) -> dict:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        body = client.get(f"/v1/{run}").json()
        if body.get("state") in ("OPERATION_STATE_SUCCEEDED", "OPERATION_STATE_FAILED", "OPERATION_STATE_CANCELLED"):
            return body
        time.sleep(0.3)
    raise TimeoutError(f"{run} did not finish")


@pytest.fixture
def unimplemented_reporter() -> Iterator[str]:
    """A fake peer (allowed for a peer service in a contract test): a reporter whose BuildReport answers
    UNIMPLEMENTED the way a pending RPC of the shared runtime does."""
    def build_report(request: bytes, context: grpc.ServicerContext) -> bytes:
        err = unimplemented("building reports", None, service="reporter")
        context.abort_with_status(err.to_grpc_status())
        return b""

    server = grpc.server(ThreadPoolExecutor(max_workers=2))
    server.add_generic_rpc_handlers((grpc.method_handlers_generic_handler(
        "bridgeinspect.reporter.v1.ReporterService",
        {"BuildReport": grpc.unary_unary_rpc_method_handler(build_report)}),))
    port = server.add_insecure_port("127.0.0.1:0")
    server.start()
    yield f"127.0.0.1:{port}"
    server.stop(0)


def test_run_records_unimplemented_stage_as_skipped_and_streams_events(gateway, unimplemented_reporter) -> None:
    proc = gateway(BRIDGEINSPECT_REPORTER_TARGET=unimplemented_reporter)
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)
    events: list[str] = []

    def listen() -> None:
        with httpx.stream("GET", f"http://127.0.0.1:{proc.http_port}/v1/{inspection}/events",
                          headers={"x-api-key": key}, params={"max_events": 3}, timeout=30) as resp:
            events.extend(line for line in resp.iter_lines() if line.startswith("event: "))

    listener = threading.Thread(target=listen)
    listener.start()
    time.sleep(1.0)
    started = client.post(f"/v1/{inspection}/runs", json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}})
    assert started.status_code == 202, started.text
    run = _wait_run(client, started.json()["run"]["name"])
    listener.join(30)
    assert run["state"] == "OPERATION_STATE_SUCCEEDED"
    (stage,) = run["stages"]
    assert stage["state"] == "OPERATION_STATE_SKIPPED" and "not implemented yet" in stage["skip_reason"]
    assert "event: run_event" in events and "event: operation_event" in events
    assert client.get(f"/v1/{inspection}").json()["state"] == "INSPECTION_STATE_COMPLETED"


def test_run_cancel_and_resume_after_gateway_restart(gateway, start_service) -> None:
    port = free_port()  # the reporter is down at first: the stage waits and retries
    proc = gateway(BRIDGEINSPECT_REPORTER_TARGET=f"127.0.0.1:{port}")
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)
    spec = {"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}}

    first = client.post(f"/v1/{inspection}/runs", json=spec).json()["run"]["name"]
    time.sleep(1.0)
    assert client.post(f"/v1/{first}:cancel").status_code == 200
    assert _wait_run(client, first, 30)["state"] == "OPERATION_STATE_CANCELLED"

    second = client.post(f"/v1/{inspection}/runs", json=spec).json()["run"]["name"]
    time.sleep(1.0)
    proc.kill()
    start_service("reporter", "reporter", grpc_port=port)
    restarted = gateway(http_port=proc.http_port, BRIDGEINSPECT_REPORTER_TARGET=f"127.0.0.1:{port}")
    run = _wait_run(http_of(restarted, key), second, timeout_s=180)
    assert run["state"] == "OPERATION_STATE_SUCCEEDED", run
    assert run.get("resume_count") == 1
    assert run["stages"][0]["state"] == "OPERATION_STATE_SUCCEEDED" and run["report"]["role"] == "report_pdf"


def _chromium(*args: str) -> subprocess.CompletedProcess[str]:
    browser = shutil.which("chromium")
    assert browser, "chromium is installed by deploy/local/setup.sh"
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--virtual-time-budget=8000"]
    return subprocess.run([browser, *flags, *args], capture_output=True, text=True, timeout=120)


def test_web_viewer_shows_runs_photos_and_artifacts(gateway, start_service, tmp_path) -> None:
    reporter = start_service("reporter", "reporter")
    proc = gateway(BRIDGEINSPECT_REPORTER_TARGET=reporter.address)
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)
    data = jpeg_bytes(160, 120, seed=4)
    upload = create_upload(client, inspection, "P0001.JPG", data)
    assert put_chunk(client, upload, 0, data).status_code == 200
    assert client.post(f"/v1/{upload['name']}:commit").status_code == 200
    started = client.post(f"/v1/{inspection}/runs", json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}})
    assert _wait_run(client, started.json()["run"]["name"], 180)["state"] == "OPERATION_STATE_SUCCEEDED"
    url = f"http://127.0.0.1:{proc.http_port}/#tenant={tenant}&key={key}&bridge=br-1&inspection=in-1"
    dom = _chromium("--dump-dom", url)
    assert dom.returncode == 0, dom.stderr[-2000:]
    html = dom.stdout
    assert "Test bridge" in html and "Test inspection" in html
    assert "build_report" in html and "SUCCEEDED" in html and "report.pdf" in html
    assert "P0001.JPG" in html  # in the artifact table and as a photo thumbnail
    shot = tmp_path / "viewer.png"
    _chromium(f"--screenshot={shot}", "--window-size=1400,900", url)
    assert shot.exists() and shot.stat().st_size > 10_000
    (ROOT_OUT := Path(__file__).resolve().parents[3] / "out").mkdir(exist_ok=True)
    shutil.copy(shot, ROOT_OUT / "viewer.png")
