"""Hostile files and names through the upload flow of an in-process gateway: PLY headers that lie about their
counts, absurd EXIF, a JPEG that is also a ZIP, a ZIP bomb named .jpg, a JPEG claiming 4 gigapixels, path
traversal in every name and id, and messages over the size limits. Each is refused with a 4xx naming the
field or the reason, or (EXIF, polyglot) accepted with the absurd parts left out; never a 5xx."""

from __future__ import annotations

import hashlib
import io
import struct
import zipfile

import grpc
import pytest
from PIL import Image

from bridgeinspect.gateway import plyio
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from tests.contract import harness
from tests.contract.gateway_helpers import jpeg_bytes
from tests.security.conftest import Gateway
from tests.security.world import record

HEAD = b"ply\nformat ascii 1.0\n"
LYING_PLY = {
    "ascii count 10^11": HEAD + b"element vertex 100000000000\nproperty float x\nproperty float y\n"
                                b"property float z\nend_header\n1 2 3\n",
    "ascii count 10^8 (1.2 GB from 60 bytes)": HEAD + b"element vertex 100000000\nproperty float x\n"
                                                      b"property float y\nproperty float z\nend_header\n1 2 3\n",
    "negative count": b"ply\nformat binary_little_endian 1.0\nelement vertex -1\nproperty float x\n"
                      b"property float y\nproperty float z\nend_header\n" + b"\0" * 24,
    "unknown type": HEAD + b"element vertex 1\nproperty quad x\nend_header\n1\n",
    "missing tokens": HEAD + b"element vertex\nproperty float\nend_header\n1\n",
    "fewer records than declared": HEAD + b"element vertex 3\nproperty float x\nproperty float y\n"
                                          b"property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                          b"end_header\n1 2 3\n",
    "list length 2^32-1": b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
                          b"element face 1\nproperty list uint int vertex_indices\nend_header\n\xff\xff\xff\xff" + b"\0" * 8,
}


@pytest.mark.parametrize("case", sorted(LYING_PLY))
def test_ply_headers_that_lie_are_value_errors(case: str) -> None:
    # Before the fix: MemoryError (10^11), 100 million vertices made from one row (10^8), KeyError, IndexError,
    # a negative count read as "the rest of the file", and missing records read as zeros.
    with pytest.raises(ValueError):
        plyio.read_ply(LYING_PLY[case])


def _upload(g: Gateway, key: str, inspection: str, name: str, data: bytes, **spec: object) -> tuple[int, dict]:
    c = g.http(key)
    created = c.post(f"/v1/{inspection}/uploads", json={"file_name": name, "size_bytes": str(len(data)),
                                                        "sha256": hashlib.sha256(data).hexdigest(), **spec})
    if created.status_code != 201:
        return created.status_code, created.json()
    put = c.put(f"/v1/{created.json()['name']}/chunks/0", content=data)
    if put.status_code != 200:
        return put.status_code, put.json()
    done = c.post(f"/v1/{created.json()['name']}:commit")
    return done.status_code, done.json()


@pytest.fixture
def owner(start_gateway) -> tuple[Gateway, str, str]:
    g = start_gateway()
    key = g.new_tenant("acme")
    c = g.http(key)
    assert c.post("/v1/tenants/acme/bridges", params={"bridge_id": "br"}, json={"display_name": "B"}).status_code == 201
    inspection = c.post("/v1/tenants/acme/bridges/br/inspections", params={"inspection_id": "in"},
                        json={"display_name": "I"}).json()["name"]
    return g, key, inspection


def test_lying_ply_meshes_get_a_4xx_from_the_viewer_not_a_500(owner) -> None:
    g, key, inspection = owner
    keys = {}
    for i, case in enumerate(sorted(LYING_PLY)):  # the viewer reads an inspection's inventory once a while
        status, body = _upload(g, key, inspection, f"mesh-{i}.ply", LYING_PLY[case], purpose="UPLOAD_PURPOSE_MESH",
                               media_type="application/vnd.ply")
        assert status == 200, (case, body)
        keys[case] = body["artifact"]["key"]
    listed = {a["ref"]["key"]: a["name"].rsplit("/", 1)[1]
              for a in g.http(key).get(f"/v1/{inspection}/artifacts").json()["artifacts"]}
    statuses = []
    for case, stored in keys.items():
        resp = g.http(key).get(f"/v1/{inspection}/viewer/meshes/{listed[stored]}")
        statuses.append(resp.status_code)
        assert resp.status_code == 400 and resp.json()["reason"] == "MESH_UNREADABLE", (case, resp.status_code,
                                                                                         resp.text[:200])
    record("hostile", hostile_files=len(statuses), hostile_5xx=sum(s >= 500 for s in statuses))


def _exif_jpeg() -> bytes:
    img = Image.fromarray(__import__("numpy").zeros((24, 32, 3), "uint8"))
    exif = Image.Exif()
    exif[0x010F] = "M" * 5000  # Make
    exif[0x0132] = "9999:99:99 99:99:99"  # DateTime
    exif[0x0112] = 99  # Orientation
    exif[0x8825] = {1: "N", 2: (1000.0, 0.0, 0.0), 3: "E", 4: (1e30, 0.0, 0.0), 6: 1e300}
    exif[0x8769] = {0x920A: 1e30}  # FocalLength
    buf = io.BytesIO()
    img.save(buf, "JPEG", exif=exif)
    return buf.getvalue()


def test_absurd_exif_is_left_out_and_the_image_kept(owner) -> None:
    g, key, inspection = owner
    status, body = _upload(g, key, inspection, "absurd.jpg", _exif_jpeg(), media_type="image/jpeg")
    assert status == 200, body
    info = body["image_info"]
    assert (info["width_px"], info["height_px"]) == (32, 24)
    assert "gps_position" not in info and "capture_time" not in info and "focal_length_mm" not in info, info
    assert len(info.get("make", "")) <= 100


def _zip(name: str, data: bytes) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr(name, data)
    return buf.getvalue()


def test_polyglot_and_zip_bomb_and_gigapixel_claims(owner) -> None:
    g, key, inspection = owner
    # A JPEG with a ZIP appended is a valid JPEG: stored as one, and served back as image/jpeg with nosniff.
    polyglot = jpeg_bytes(32, 24, seed=1) + _zip("payload.html", b"<script>alert(1)</script>")
    status, body = _upload(g, key, inspection, "poly.jpg", polyglot, media_type="image/jpeg")
    assert status == 200 and body["image_info"]["width_px"] == 32, body
    aid = g.http(key).get(f"/v1/{inspection}/artifacts").json()["artifacts"][0]["name"].rsplit("/", 1)[1]
    served = g.http(key).get(f"/v1/{inspection}/viewer/files/{aid}")
    assert served.status_code == 200 and served.headers["content-type"] == "image/jpeg"
    assert served.headers.get("x-content-type-options") == "nosniff"
    # A ZIP bomb (100 MiB of zeros in ~100 KiB) named .jpg: refused at its first bytes, never inflated.
    bomb = _zip("zeros.bin", b"\0" * (100 * 1024 * 1024))
    assert len(bomb) < 200_000
    status, body = _upload(g, key, inspection, "bomb.jpg", bomb, media_type="image/jpeg")
    assert status == 400 and body["reason"] == "NOT_AN_IMAGE", body
    # A JPEG whose frame header claims 65,000 x 65,000 pixels: refused before any pixel is decoded.
    small = bytearray(jpeg_bytes(16, 16))
    sof = small.index(b"\xff\xc0")
    small[sof + 5:sof + 9] = struct.pack(">HH", 65000, 65000)
    status, body = _upload(g, key, inspection, "giga.jpg", bytes(small), media_type="image/jpeg")
    assert status == 400 and body["reason"] == "NOT_AN_IMAGE" and "pixels" in body["detail"], body
    assert [k for k in g.gctx.store.list(f"{inspection}/images/")] == [f"{inspection}/images/poly.jpg"]


TRAVERSAL = ["../x.jpg", "..\\x.jpg", "/etc/x.jpg", "a/../../x.jpg", ".x.jpg", "x.jpg\x00.png", "..", "%2e%2e.jpg",
             "x\n.jpg", "\u202ex.jpg"]


def test_path_traversal_in_every_name_and_id(owner) -> None:
    g, key, inspection = owner
    c = g.http(key)
    refused = 0
    for name in TRAVERSAL:
        resp = c.post(f"/v1/{inspection}/uploads", json={"file_name": name, "size_bytes": "10", "sha256": "0" * 64,
                                                         "media_type": "image/jpeg"})
        fields = [v["field"] for v in resp.json().get("field_violations", [])]
        # "%2e%2e.jpg" is a harmless literal name (no separator, nothing decodes it): the one accepted.
        if name == "%2e%2e.jpg":
            assert resp.status_code == 201, resp.text
            continue
        assert resp.status_code == 400 and fields == ["upload.file_name"], (name, resp.text[:300])
        refused += 1
    named = {"display_name": "x"}
    ids = {"bridge_id": ("/v1/tenants/acme/bridges", named),
           "inspection_id": ("/v1/tenants/acme/bridges/br/inspections", named),
           "upload_id": (f"/v1/{inspection}/uploads", {"file_name": "ok.jpg", "size_bytes": "10", "sha256": "0" * 64}),
           "run_id": (f"/v1/{inspection}/runs", {}), "pin_id": (f"/v1/{inspection}/pins", {"position_enu": {"x": 1}})}
    for field, (route, payload) in ids.items():
        for bad in ("..", "../x", "a/b", "A", "x" * 64, "-x", "x\n"):
            resp = c.post(route, params={field: bad}, json=payload)
            body = resp.json()
            assert resp.status_code == 400, (field, bad, resp.text[:200])
            assert field in [v["field"] for v in body.get("field_violations", [])], (field, bad, body)
            refused += 1
    assert not [k for k in g.gctx.store.list("") if "/../" in k or k.startswith(("/", ".."))]
    record("traversal", traversal_attempts=refused + 1, traversal_refused=refused)


def test_oversized_grpc_messages_are_refused_cleanly(owner) -> None:
    g, key, inspection = owner
    call = g.channel.unary_unary("/bridgeinspect.gateway.v1.PinService/CreatePin",
                                 request_serializer=gw.CreatePinRequest.SerializeToString,
                                 response_deserializer=gw.CreatePinResponse.FromString)
    huge = gw.CreatePinRequest(parent=inspection, pin=gw.Pin(note="n" * (g.gctx.settings.max_message_bytes + 10)))
    with pytest.raises(grpc.RpcError) as err:
        call(huge, metadata=[("x-api-key", key)], timeout=30)
    assert err.value.code() == grpc.StatusCode.RESOURCE_EXHAUSTED, err.value
    long_note = gw.CreatePinRequest(parent=inspection, pin=gw.Pin(note="n" * 100_000,
                                                                 position_enu={"x": 0, "y": 0, "z": 0}))
    with pytest.raises(grpc.RpcError) as err:
        call(long_note, metadata=[("x-api-key", key)], timeout=30)
    assert err.value.code() == grpc.StatusCode.INVALID_ARGUMENT and harness.decode_error(err.value)[1], err.value
