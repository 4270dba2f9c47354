"""The gateway under attack: every gRPC method without a key and with another tenant's key, crafted names,
page sizes, artifact ids, decompression bombs, oversized presigned PUTs and upload floods (issue #11).

Each request is the one an attacker sent against a local stack; each must now be refused with a 4xx (or
UNAUTHENTICATED / NOT_FOUND / INVALID_ARGUMENT over gRPC) that names the field or the reason, and no refused
upload may leave an object in the bucket.
"""

from __future__ import annotations

import base64
import hashlib
import http.client
import io
import json
import socket
import struct
import zlib
from collections.abc import Callable, Iterator

import grpc
import httpx
import pytest
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import descriptor_pool, duration_pb2
from google.protobuf import message as pb_message
from google.protobuf.message_factory import GetMessageClass
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc
from PIL import Image

from bridgeinspect.common.v1 import operations_pb2
from bridgeinspect.core.localstack import ServiceProcess
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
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

PUBLIC = ("grpc.health.v1.Health", "grpc.reflection.v1alpha.ServerReflection")


@pytest.fixture
def blackhole() -> Iterator[str]:
    """A port that accepts TCP connections and never answers: a stage sent there keeps its run RUNNING."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen(64)
    yield f"127.0.0.1:{sock.getsockname()[1]}"
    sock.close()


def raw_request(proc: ServiceProcess, method: str, path: str, key: str, body: bytes | None = None
                ) -> tuple[int, dict]:
    """Send `path` exactly as written (no client-side normalisation of "..", "%2e%2e" or long segments)."""
    conn = http.client.HTTPConnection("127.0.0.1", proc.http_port, timeout=30)
    headers = {"x-api-key": key}
    if body is not None:
        headers["Content-Type"] = "application/json"
    conn.request(method, path, body=body, headers=headers)
    resp = conn.getresponse()
    data = resp.read()
    conn.close()
    try:
        return resp.status, json.loads(data)
    except ValueError:
        return resp.status, {"raw": data[:200].decode(errors="replace")}


def png_bomb(width: int = 30_000, height: int = 30_000) -> bytes:
    """A tiny PNG whose header claims width x height pixels (its IDAT holds almost nothing)."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"\x00")) + chunk(b"IEND", b"")


def png_bytes() -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (32, 24), (90, 120, 150)).save(buf, "PNG")
    return buf.getvalue()


@pytest.fixture
def store_of(service_env: dict[str, str]) -> Callable[[], ArtifactStore]:
    from bridgeinspect.core.storage import StoreConfig

    def make() -> ArtifactStore:
        return ArtifactStore(StoreConfig(service_env["BRIDGEINSPECT_S3_ENDPOINT"],
                                         service_env["BRIDGEINSPECT_S3_ACCESS_KEY"],
                                         service_env["BRIDGEINSPECT_S3_SECRET_KEY"],
                                         service_env["BRIDGEINSPECT_S3_BUCKET"]))

    return make


def _served_methods(channel: grpc.Channel) -> dict[str, tuple[str, bool]]:
    """Every method the gateway's port serves, by full name: (request type, server-streaming)."""
    refl = reflection_pb2_grpc.ServerReflectionStub(channel)
    listed = refl.ServerReflectionInfo(iter([reflection_pb2.ServerReflectionRequest(list_services="")]), timeout=5)
    services = [s.name for r in listed for s in r.list_services_response.service]
    pool = descriptor_pool.Default()
    out = {}
    for name in services:
        if name in PUBLIC:
            continue
        for m in pool.FindServiceByName(name).methods:
            out[f"/{name}/{m.name}"] = (m.input_type.full_name, m.server_streaming)
    return out


def _invoke(channel: grpc.Channel, method: str, request: pb_message.Message, metadata: list[tuple[str, str]], *,
            streaming: bool, response_type: type[pb_message.Message]) -> pb_message.Message:
    """Call one method by name; a streaming call answers with its first message."""
    if streaming:
        stream = channel.unary_stream(method, request_serializer=type(request).SerializeToString,
                                      response_deserializer=response_type.FromString)
        return next(iter(stream(request, metadata=metadata, timeout=10)))
    unary = channel.unary_unary(method, request_serializer=type(request).SerializeToString,
                                response_deserializer=response_type.FromString)
    return unary(request, metadata=metadata, timeout=10)


def test_every_grpc_method_refuses_no_key_and_another_tenants_key(gateway, channel_to, blackhole, store_of) -> None:
    proc = gateway(BRIDGEINSPECT_REPORTER_TARGET=blackhole)
    tenant_a, key_a = new_tenant(proc)
    _, key_b = new_tenant(proc)
    a = http_of(proc, key_a)
    inspection = make_inspection(a, tenant_a)
    bridge = inspection.rsplit("/inspections/", 1)[0]
    data = jpeg_bytes(64, 48, seed=7)
    upload = create_upload(a, inspection, "a.jpg", data)
    assert put_chunk(a, upload, 0, data).status_code == 200
    assert a.post(f"/v1/{upload['name']}:commit").status_code == 200
    pending = create_upload(a, inspection, "b.jpg", data)
    (artifact,) = a.get(f"/v1/{inspection}/artifacts").json()["artifacts"]
    started = a.post(f"/v1/{inspection}/runs", json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}}).json()
    run, op_name = started["run"]["name"], started["operation"]
    pin = a.post(f"/v1/{inspection}/pins", json={"position_enu": {"x": 1, "y": 2, "z": 3}, "note": "A's pin"}).json()

    requests: dict[str, pb_message.Message] = {
        "/bridgeinspect.gateway.v1.BridgeService/CreateBridge": gw.CreateBridgeRequest(
            parent=f"tenants/{tenant_a}", bridge=gw.Bridge(display_name="pwned")),
        "/bridgeinspect.gateway.v1.BridgeService/GetBridge": gw.GetBridgeRequest(name=bridge),
        "/bridgeinspect.gateway.v1.BridgeService/ListBridges": gw.ListBridgesRequest(parent=f"tenants/{tenant_a}"),
        "/bridgeinspect.gateway.v1.BridgeService/UpdateBridge": gw.UpdateBridgeRequest(
            bridge=gw.Bridge(name=bridge, display_name="pwned")),
        "/bridgeinspect.gateway.v1.BridgeService/DeleteBridge": gw.DeleteBridgeRequest(
            name=bridge, force=True, allow_missing=True),
        "/bridgeinspect.gateway.v1.InspectionService/CreateInspection": gw.CreateInspectionRequest(
            parent=bridge, inspection=gw.Inspection(display_name="pwned")),
        "/bridgeinspect.gateway.v1.InspectionService/GetInspection": gw.GetInspectionRequest(name=inspection),
        "/bridgeinspect.gateway.v1.InspectionService/ListInspections": gw.ListInspectionsRequest(parent=bridge),
        "/bridgeinspect.gateway.v1.InspectionService/UpdateInspection": gw.UpdateInspectionRequest(
            inspection=gw.Inspection(name=inspection, display_name="pwned")),
        "/bridgeinspect.gateway.v1.InspectionService/DeleteInspection": gw.DeleteInspectionRequest(
            name=inspection, force=True, allow_missing=True),
        "/bridgeinspect.gateway.v1.UploadService/CreateUpload": gw.CreateUploadRequest(parent=inspection, upload=gw.Upload(
            file_name="x.jpg", size_bytes=10, sha256="0" * 64, media_type="image/jpeg")),
        "/bridgeinspect.gateway.v1.UploadService/GetUpload": gw.GetUploadRequest(name=pending["name"]),
        "/bridgeinspect.gateway.v1.UploadService/CommitUpload": gw.CommitUploadRequest(name=pending["name"]),
        "/bridgeinspect.gateway.v1.UploadService/ListUploads": gw.ListUploadsRequest(parent=inspection),
        "/bridgeinspect.gateway.v1.RunService/CreateRun": gw.CreateRunRequest(parent=inspection),
        "/bridgeinspect.gateway.v1.RunService/GetRun": gw.GetRunRequest(name=run),
        "/bridgeinspect.gateway.v1.RunService/ListRuns": gw.ListRunsRequest(parent=inspection),
        "/bridgeinspect.gateway.v1.RunService/CancelRun": gw.CancelRunRequest(name=run),
        "/bridgeinspect.gateway.v1.RunService/WatchInspectionEvents": gw.WatchInspectionEventsRequest(
            inspection=inspection),
        "/bridgeinspect.gateway.v1.ArtifactService/ListArtifacts": gw.ListArtifactsRequest(parent=inspection),
        "/bridgeinspect.gateway.v1.ArtifactService/GetArtifact": gw.GetArtifactRequest(name=artifact["name"]),
        "/bridgeinspect.gateway.v1.PinService/CreatePin": gw.CreatePinRequest(
            parent=inspection, pin=gw.Pin(note="pwned", position_enu={"x": 0, "y": 0, "z": 0})),
        "/bridgeinspect.gateway.v1.PinService/GetPin": gw.GetPinRequest(name=pin["name"]),
        "/bridgeinspect.gateway.v1.PinService/ListPins": gw.ListPinsRequest(parent=inspection),
        "/bridgeinspect.gateway.v1.PinService/UpdatePin": gw.UpdatePinRequest(
            pin=gw.Pin(name=pin["name"], note="pwned")),
        "/bridgeinspect.gateway.v1.PinService/DeletePin": gw.DeletePinRequest(name=pin["name"], allow_missing=True),
        "/google.longrunning.Operations/ListOperations": lro.ListOperationsRequest(name="operations"),
        "/google.longrunning.Operations/GetOperation": lro.GetOperationRequest(name=op_name),
        "/google.longrunning.Operations/DeleteOperation": lro.DeleteOperationRequest(name=op_name),
        "/google.longrunning.Operations/CancelOperation": lro.CancelOperationRequest(name=op_name),
        "/google.longrunning.Operations/WaitOperation": lro.WaitOperationRequest(
            name=op_name, timeout=duration_pb2.Duration(seconds=1)),
        "/bridgeinspect.common.v1.OperationWatchService/WatchOperation": operations_pb2.WatchOperationRequest(
            name=op_name),
    }
    channel = channel_to(proc)
    served = _served_methods(channel)
    assert set(served) == set(requests), f"methods without an attack request: {set(served) ^ set(requests)}"

    attempts = refused = 0
    for method, request in requests.items():
        _, streaming = served[method]
        response_type = GetMessageClass(descriptor_pool.Default().FindMethodByName(
            method.strip("/").replace("/", ".")).output_type)
        for who, metadata in (("no key", []), ("tenant B", [("x-api-key", key_b)]),
                              ("bad key", [("x-api-key", "bik_forged")])):
            attempts += 1
            try:
                result = _invoke(channel, method, request, metadata, streaming=streaming,
                                 response_type=response_type)
            except grpc.RpcError as err:
                expected = {grpc.StatusCode.UNAUTHENTICATED} if who != "tenant B" else {grpc.StatusCode.NOT_FOUND}
                assert err.code() in expected, f"{method} with {who}: {err.code()} {err.details()}"
                refused += 1
                continue
            # Only a tenant-wide list may answer OK to B, and then it must hold none of A's operations.
            assert method.endswith("/ListOperations") and who == "tenant B", f"{method} succeeded with {who}"
            assert not [o.name for o in result.operations], result
            refused += 1
    assert refused == attempts == 3 * len(requests)

    # Nothing of A's changed: the bridge, inspection, upload, artifact and the still-running run are there.
    assert a.get(f"/v1/{bridge}").json()["display_name"] == "Test bridge"
    assert a.get(f"/v1/{inspection}").json()["display_name"] == "Test inspection"
    assert a.get(f"/v1/{pending['name']}").json()["state"] == "UPLOAD_STATE_RECEIVING"
    assert a.get(f"/v1/{artifact['name']}").status_code == 200
    assert a.get(f"/v1/{pin['name']}").json()["note"] == "A's pin"
    assert a.get(f"/v1/{run}").json()["state"] in ("OPERATION_STATE_PENDING", "OPERATION_STATE_RUNNING")
    assert not [k for k in store_of().list(f"tenants/{tenant_a}/") if "pwned" in k]
    # ...and A itself may watch, list and cancel its own operation.
    ops = harness.operations_grpc_pb2.OperationsStub(channel)
    mine = ops.ListOperations(lro.ListOperationsRequest(), metadata=[("x-api-key", key_a)], timeout=10)
    assert op_name in [o.name for o in mine.operations]
    ops.CancelOperation(lro.CancelOperationRequest(name=op_name), metadata=[("x-api-key", key_a)], timeout=10)
    done = ops.WaitOperation(lro.WaitOperationRequest(name=op_name, timeout=duration_pb2.Duration(seconds=30)),
                             metadata=[("x-api-key", key_a)], timeout=40)
    assert done.done and done.error.code == grpc.StatusCode.CANCELLED.value[0]


def test_crafted_names_pages_and_ids_get_4xx_naming_the_field(gateway) -> None:
    proc = gateway()
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)
    base = f"/v1/tenants/{tenant}"
    for path in (f"{base}/bridges/..", f"{base}/bridges/%2e%2e", f"{base}/bridges/.", f"{base}/bridges/{'b' * 300}",
                 f"{base}/bridges/br-1/inspections/..%2f..", "/v1/tenants/%2e%2e/bridges"):
        status, body = raw_request(proc, "GET", path, key)
        assert status in (400, 404), (path, status, body)
        assert "reason" in body and body.get("request_id"), (path, body)
        if status == 400:
            assert body["field_violations"][0]["field"] in ("name", "parent"), (path, body)
    for size in (2**31, 2**63, 10**30):
        resp = client.get(f"{base}/bridges", params={"page_size": size})
        assert resp.status_code == 200, (size, resp.text)  # AIP-158: coerced to the maximum
    resp = client.get(f"{base}/bridges", params={"page_size": -1})
    assert resp.status_code == 400 and resp.json()["field_violations"][0]["field"] == "page_size", resp.text
    resp = client.get(f"{base}/bridges", params={"page_size": "lots"})
    assert resp.status_code == 400 and resp.json()["field_violations"][0]["field"] == "page_size", resp.text
    for key_text in ("images\\a.jpg", "/images/a.jpg", "./images/a.jpg", "images/../../x", "i" * 2000):
        aid = "a" + base64.b32encode(key_text.encode()).decode().lower().rstrip("=")
        resp = client.get(f"/v1/{inspection}/artifacts/{aid}")
        assert resp.status_code in (400, 404), (key_text[:20], resp.status_code, resp.text[:200])
        assert resp.json()["reason"], resp.text
    resp = client.get(f"/v1/{inspection}/artifacts/aNOTBASE32!")
    assert resp.status_code == 400 and resp.json()["field_violations"][0]["field"] == "name"
    resp = client.get("/v1/no/such/route")
    assert resp.status_code == 404 and resp.json()["reason"] == "ROUTE_NOT_FOUND"


def test_free_text_limits_and_cross_tenant_references(gateway) -> None:
    proc = gateway()
    tenant_a, key_a = new_tenant(proc)
    tenant_b, key_b = new_tenant(proc)
    a, b = http_of(proc, key_a), http_of(proc, key_b)
    insp_a = make_inspection(a, tenant_a)
    insp_b = make_inspection(b, tenant_b)
    status, body = raw_request(proc, "POST", f"/v1/tenants/{tenant_a}/bridges", key_a,
                               json.dumps({"display_name": "x", "description": "d" * (20 * MiB)}).encode())
    assert status == 413 and body["reason"] == "BODY_TOO_LARGE", body
    resp = a.post(f"/v1/tenants/{tenant_a}/bridges", json={"display_name": "x", "description": "d" * 10_001})
    assert resp.status_code == 400 and resp.json()["field_violations"][0]["field"] == "bridge.description"
    resp = a.post(f"/v1/tenants/{tenant_a}/bridges", json={"display_name": "x", "road_name": "r" * 201,
                                                           "labels": {"Bad Key": "v"}})
    fields = {v["field"] for v in resp.json()["field_violations"]}
    assert resp.status_code == 400 and {"bridge.road_name", "bridge.labels.Bad Key"} <= fields, resp.text
    # B points its inspection at A's inspection: refused as if A's did not exist; nothing stored.
    resp = b.patch(f"/v1/{insp_b}", json={"previous_inspection": insp_a}, params={"update_mask": "previous_inspection"})
    assert resp.status_code == 404, resp.text
    assert "previous_inspection" not in b.get(f"/v1/{insp_b}").json()
    resp = b.post(f"/v1/{insp_b.rsplit('/inspections/', 1)[0]}/inspections",
                  json={"display_name": "second", "previous_inspection": insp_a})
    assert resp.status_code == 404, resp.text
    # B deletes A's bridge "if it exists": NOT_FOUND, and A's bridge stays.
    bridge_a = insp_a.rsplit("/inspections/", 1)[0]
    resp = b.delete(f"/v1/{bridge_a}", params={"allow_missing": "true", "force": "true"})
    assert resp.status_code == 404, resp.text
    assert a.get(f"/v1/{bridge_a}").status_code == 200
    # A's own previous inspection of the same bridge is accepted.
    second = a.post(f"/v1/{bridge_a}/inspections", json={"display_name": "second", "previous_inspection": insp_a})
    assert second.status_code == 201 and second.json()["previous_inspection"] == insp_a


def test_refused_uploads_leave_nothing_in_the_bucket(gateway, store_of) -> None:
    proc = gateway()
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)

    bomb = png_bomb()
    assert len(bomb) < 100
    upload = create_upload(client, inspection, "bomb.png", bomb, media_type="image/png")
    assert put_chunk(client, upload, 0, bomb).status_code == 200
    for _ in range(2):  # a retried commit answers the same and still leaves nothing behind
        resp = client.post(f"/v1/{upload['name']}:commit")
        assert resp.status_code == 400, resp.text
        assert resp.json()["reason"] in ("NOT_AN_IMAGE", "UPLOAD_NOT_RECEIVING"), resp.text
    state = client.get(f"/v1/{upload['name']}").json()
    assert state["state"] == "UPLOAD_STATE_FAILED" and "pixels" in state["error"]["message"], state

    png = png_bytes()
    upload = create_upload(client, inspection, "photo.jpg", png, media_type="image/jpeg")
    assert put_chunk(client, upload, 0, png).status_code == 200
    resp = client.post(f"/v1/{upload['name']}:commit")
    assert resp.status_code == 400 and resp.json()["reason"] == "MEDIA_TYPE_MISMATCH", resp.text
    assert "upload.media_type" in resp.json()["detail"]

    # A 20 MiB body to the presigned URL of a 95-byte chunk: the store refuses it (Content-Length is signed).
    small = jpeg_bytes(8, 8)[:95]
    created = client.post(f"/v1/{inspection}/uploads", json={
        "file_name": "small.jpg", "size_bytes": str(len(small)), "sha256": hashlib.sha256(small).hexdigest(),
        "media_type": "image/jpeg"}).json()
    chunk = created["chunks"][0]
    assert chunk["put_headers"]["Content-Length"] == "95" and "x-amz-checksum-sha256" in chunk["put_headers"]
    big = httpx.put(chunk["put_url"], content=b"\0" * (20 * MiB), headers=chunk["put_headers"] | {
        "Content-Length": str(20 * MiB)})
    assert big.status_code in (400, 403), big.text
    other = httpx.put(chunk["put_url"], content=b"\1" * 95, headers=chunk["put_headers"])
    assert other.status_code in (400, 403), other.text  # right length, wrong bytes: the checksum is signed
    resp = client.post(f"/v1/{created['name']}:commit")
    assert resp.status_code == 400 and resp.json()["reason"] == "CHUNKS_MISSING"

    leftovers = [k for k in store_of().list(f"{inspection}/") if "/chunks/" in k or "/staging/" in k]
    leftovers += [k for k in store_of().list(f"{inspection}/images/")]
    assert leftovers == [], leftovers


def test_declared_upload_bytes_in_flight_are_capped_per_tenant(gateway) -> None:
    proc = gateway(BRIDGEINSPECT_MAX_TENANT_UPLOAD_BYTES_IN_FLIGHT=str(50 * 1024**3))
    tenant, key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)
    codes = []
    for i in range(20):
        resp = client.post(f"/v1/{inspection}/uploads", json={
            "file_name": f"big-{i}.jpg", "size_bytes": str(5 * 1024**3), "sha256": "0" * 64,
            "media_type": "image/jpeg", "chunk_size_bytes": str(64 * MiB)})
        codes.append(resp.status_code)
        if resp.status_code != 201:
            body = resp.json()
            assert resp.status_code == 429 and body["reason"] == "UPLOAD_BYTES_IN_FLIGHT", body
            assert "upload.size_bytes" in body["detail"]
    assert codes[:10] == [201] * 10 and codes[10:] == [429] * 10, codes
    # Another tenant is not affected by this one's flood.
    other, other_key = new_tenant(proc)
    other_insp = make_inspection(http_of(proc, other_key), other)
    resp = http_of(proc, other_key).post(f"/v1/{other_insp}/uploads", json={
        "file_name": "x.jpg", "size_bytes": str(5 * 1024**3), "sha256": "0" * 64, "media_type": "image/jpeg",
        "chunk_size_bytes": str(64 * MiB)})
    assert resp.status_code == 201, resp.text


def test_grpc_internal_errors_carry_an_id_and_no_key_is_unauthenticated(gateway, channel_to) -> None:
    proc = gateway()
    channel = channel_to(proc)
    stub = channel.unary_unary("/bridgeinspect.gateway.v1.BridgeService/ListBridges",
                               request_serializer=gw.ListBridgesRequest.SerializeToString,
                               response_deserializer=gw.ListBridgesResponse.FromString)
    with pytest.raises(grpc.RpcError) as err:
        stub(gw.ListBridgesRequest(parent="tenants/x"), timeout=10)
    assert err.value.code() == grpc.StatusCode.UNAUTHENTICATED
    tenant, key = new_tenant(proc)
    with pytest.raises(grpc.RpcError) as err:
        stub(gw.ListBridgesRequest(parent=f"tenants/{tenant}/../x"), metadata=[("x-api-key", key)], timeout=10)
    assert err.value.code() == grpc.StatusCode.INVALID_ARGUMENT
    assert harness.decode_error(err.value)[1] == ["parent"]


def test_every_http_route_refuses_no_key_and_another_tenants_key(gateway, blackhole) -> None:
    """Every tenant route in the OpenAPI schema (resources, pins, the viewer's scene, layers, tiles, picks, photos,
    files, timeline) on A's real resources: 401 without a key, 404 with B's key, and A's resources unchanged."""
    proc = gateway(BRIDGEINSPECT_REPORTER_TARGET=blackhole)
    tenant_a, key_a = new_tenant(proc)
    _, key_b = new_tenant(proc)
    a = http_of(proc, key_a)
    inspection = make_inspection(a, tenant_a)
    data = jpeg_bytes(64, 48, seed=7)
    done = create_upload(a, inspection, "a.jpg", data)
    assert put_chunk(a, done, 0, data).status_code == 200 and a.post(f"/v1/{done['name']}:commit").status_code == 200
    pending = create_upload(a, inspection, "b.jpg", data)
    (artifact,) = a.get(f"/v1/{inspection}/artifacts").json()["artifacts"]
    run = a.post(f"/v1/{inspection}/runs", json={"spec": {"stages": ["PIPELINE_STAGE_BUILD_REPORT"]}}).json()["run"]
    pin = a.post(f"/v1/{inspection}/pins", json={"position_enu": {"x": 1}, "note": "A's pin"}).json()
    parts = inspection.split("/")
    values = {"tenant": tenant_a, "bridge": parts[3], "inspection": parts[5], "upload": pending["name"].split("/")[-1],
              "index": "0", "run": run["name"].split("/")[-1], "artifact": artifact["name"].split("/")[-1],
              "pin": pin["name"].split("/")[-1], "layer": "cameras", "node": "r", "image_id": "a",
              "key_id": a.get(f"/v1/tenants/{tenant_a}/apiKeys").json()["api_keys"][0]["key_id"]}
    schema = httpx.get(f"http://127.0.0.1:{proc.http_port}/openapi.json", timeout=10).json()
    probed = []
    for template, ops in schema["paths"].items():
        if not template.startswith("/v1/tenants/{tenant}/"):
            continue
        path = template
        for name, value in values.items():
            path = path.replace("{" + name + "}", value)
        assert "{" not in path, f"no value for a parameter of {template}"
        for method in ops:
            probed.append(f"{method.upper()} {template}")
            for key, expected in ((None, 401), (key_b, 404), ("bik_forged", 401)):
                headers = {"x-api-key": key} if key else {}
                body = {"u": 1, "v": 1} if template.endswith(":ray") else {}  # valid, so only tenancy can refuse
                kwargs = {"content": b"x"} if method == "put" else {"json": body} if method in ("post", "patch") else {}
                resp = httpx.request(method, f"http://127.0.0.1:{proc.http_port}{path}", params={"at": "1,2,3"},
                                     headers=headers, timeout=15, **kwargs)
                assert resp.status_code == expected, (method, template, key and key[:6], resp.status_code, resp.text)
    viewer = {"GET {i}/viewer/scene", "GET {i}/viewer/layers/{layer}", "GET {i}/viewer/report-pins",
              "GET {i}/viewer/meshes/{artifact}", "GET {i}/viewer/files/{artifact}", "POST {i}/viewer/clouds/{artifact}:tiles",
              "GET {i}/viewer/clouds/{artifact}/nodes/{node}", "POST {i}/viewer/clouds/{artifact}:pick",
              "GET {i}/viewer/photos", "POST {i}/viewer/photos/{image_id}:ray", "POST {i}/pins", "GET {i}/pins",
              "GET {i}/pins/{pin}", "PATCH {i}/pins/{pin}", "DELETE {i}/pins/{pin}"}
    i = "/v1/tenants/{tenant}/bridges/{bridge}/inspections/{inspection}"
    assert {v.replace("{i}", i) for v in viewer} | {"GET /v1/tenants/{tenant}/bridges/{bridge}/viewer/timeline"} \
        <= set(probed), sorted(probed)
    assert a.get(f"/v1/{pin['name']}").json()["note"] == "A's pin"
    assert a.get(f"/v1/{inspection}").json()["display_name"] == "Test inspection"
    assert a.get(f"/v1/{pending['name']}").json()["state"] == "UPLOAD_STATE_RECEIVING"
