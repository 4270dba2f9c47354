"""Pins (issue #20): AIP standard methods over HTTP and gRPC, validation, tenancy, and the reporter's Pin."""

from __future__ import annotations

import uuid

import grpc
import pytest

from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.gateway.v1 import gateway_pb2_grpc as gw_grpc
from tests.contract.gateway_helpers import http_of, make_inspection, new_tenant

PIN = {"display_name": "Crack at girder 2", "position_enu": {"x": 12.5, "y": -1.25, "z": 4.0},
       "object_class": "OBJECT_CLASS_CRACK", "condition_state": 3, "note": "0.4 mm wide, 300 mm long",
       "inspector": "J. Doe", "properties": {"member": "G2", "span": "1"}, "element_id": "17",
       "measurement": {"kind": "MEASUREMENT_KIND_POLYLINE",
                       "points_enu": [{"x": 0, "y": 0, "z": 0}, {"x": 0.3, "y": 0, "z": 0}, {"x": 0.3, "y": 0.4, "z": 0}]}}


def test_pin_standard_methods_validation_and_tenancy(gateway, channel_to) -> None:
    proc = gateway()
    tenant, key = new_tenant(proc)
    _, other_key = new_tenant(proc)
    client = http_of(proc, key)
    inspection = make_inspection(client, tenant)

    created = client.post(f"/v1/{inspection}/pins", params={"pin_id": "p-1"}, json=PIN)
    assert created.status_code == 201, created.text
    pin = created.json()
    assert pin["name"] == f"{inspection}/pins/p-1"
    assert pin["measurement"]["value"] == pytest.approx(0.7)  # 0.3 + 0.4 m, computed by the gateway
    assert "position_wgs84" not in pin  # the test bridge has no georeference
    assert client.get(f"/v1/{pin['name']}").json()["note"] == PIN["note"]

    request_id = str(uuid.uuid4())
    first = client.post(f"/v1/{inspection}/pins", params={"request_id": request_id}, json=PIN).json()
    again = client.post(f"/v1/{inspection}/pins", params={"request_id": request_id}, json=PIN).json()
    assert first["name"] == again["name"]  # AIP-155 replay
    listed = client.get(f"/v1/{inspection}/pins").json()
    assert listed["total_size"] == 2 and {p["name"] for p in listed["pins"]} == {pin["name"], first["name"]}

    patched = client.patch(f"/v1/{pin['name']}", params={"update_mask": "condition_state,note"},
                           json={"condition_state": 4, "note": "grown", "inspector": "ignored"})
    assert patched.status_code == 200, patched.text
    assert patched.json()["condition_state"] == 4 and patched.json()["inspector"] == "J. Doe"
    stale = client.patch(f"/v1/{pin['name']}", json={"note": "x", "etag": pin["etag"]})
    assert stale.status_code == 409 and stale.json()["reason"] == "ETAG_MISMATCH"

    for body, field in (({"note": "no position"}, "pin.position_enu"),
                        ({**PIN, "condition_state": 7}, "pin.condition_state"),
                        ({**PIN, "image_x_px": 10.0}, "pin.image_id"),
                        ({**PIN, "properties": {"Bad Key": "v"}}, "pin.properties.Bad Key"),
                        ({**PIN, "measurement": {"kind": "MEASUREMENT_KIND_AREA", "points_enu": [{"x": 1}]}},
                         "pin.measurement.points_enu"),
                        ({**PIN, "note": "n" * 1001}, "pin.note"),
                        ({**PIN, "action": "PIN_ACTION_ADD", "object_class": "OBJECT_CLASS_BOLT"}, "pin.object_class"),
                        ({**PIN, "action": "PIN_ACTION_ADD", "finding_ref": "d-1"}, "pin.finding_ref"),
                        ({**PIN, "action": "PIN_ACTION_REJECT"}, "pin.finding_ref")):
        bad = client.post(f"/v1/{inspection}/pins", json=body)
        assert bad.status_code == 400, (field, bad.text)
        assert field in [v["field"] for v in bad.json()["field_violations"]], (field, bad.json())
    assert client.post(f"/v1/{inspection}/pins", params={"pin_id": "Bad.Id"}, json=PIN).status_code == 400
    assert client.get(f"/v1/{inspection}/pins").json()["total_size"] == 2  # nothing half-written

    # What BuildReportRequest.pins receives: the crack adds a finding (SI sizes, element, title); a bare note and
    # a bolt-class measurement stay out, each with its reason; a rejection of a detected defect goes in.
    assert client.post(f"/v1/{inspection}/pins", params={"pin_id": "note-1"},
                       json={"position_enu": {"x": 1}, "note": "access ladder here"}).status_code == 201
    assert client.post(f"/v1/{inspection}/pins", params={"pin_id": "pitch-1"},
                       json={**PIN, "object_class": "OBJECT_CLASS_BOLT", "display_name": "pitch"}).status_code == 201
    assert client.post(f"/v1/{inspection}/pins", params={"pin_id": "rej-1"}, json={
        "position_enu": {"x": 2}, "finding_ref": "defect-3", "action": "PIN_ACTION_REJECT"}).status_code == 201
    report = client.get(f"/v1/{inspection}/viewer/report-pins")
    assert report.status_code == 200, report.text
    sent = {p["pin_id"]: p for p in report.json()["pins"]}
    assert set(sent) == {"p-1", first["name"].rsplit("/", 1)[-1], "rej-1"}, sent
    assert sent["p-1"]["element_id"] == "17" and sent["p-1"]["object_class"] == "OBJECT_CLASS_CRACK"
    assert sent["p-1"]["measurement"] == {"length_m": pytest.approx(0.7)}
    assert sent["p-1"]["properties"] == {"member": "G2", "span": "1", "title": PIN["display_name"]}
    assert sent["p-1"]["condition_state"] == 4 and sent["p-1"]["position_enu"] == PIN["position_enu"]
    assert sent["rej-1"]["action"] == "PIN_ACTION_REJECT" and sent["rej-1"]["finding_ref"] == "defect-3"
    notes = {n["pin_id"]: n["reason"] for n in report.json()["notes"]}
    assert set(notes) == {"note-1", "pitch-1"} and "OBJECT_CLASS_BOLT" in notes["pitch-1"], notes
    for p in ("note-1", "pitch-1", "rej-1"):
        assert client.delete(f"/v1/{inspection}/pins/{p}").status_code == 204

    # Another tenant's key sees none of it.
    other = http_of(proc, other_key)
    assert other.get(f"/v1/{pin['name']}").status_code == 404
    assert other.get(f"/v1/{inspection}/pins").status_code == 404
    assert other.patch(f"/v1/{pin['name']}", json={"note": "pwned"}).status_code == 404
    assert other.delete(f"/v1/{pin['name']}").status_code == 404
    assert other.post(f"/v1/{inspection}/pins", json=PIN).status_code == 404
    stub = gw_grpc.PinServiceStub(channel_to(proc))
    with pytest.raises(grpc.RpcError) as err:
        stub.GetPin(gw.GetPinRequest(name=pin["name"]), metadata=[("x-api-key", other_key)], timeout=10)
    assert err.value.code() == grpc.StatusCode.NOT_FOUND
    mine = stub.ListPins(gw.ListPinsRequest(parent=inspection), metadata=[("x-api-key", key)], timeout=10)
    assert len(mine.pins) == 2

    assert client.delete(f"/v1/{pin['name']}").status_code == 204
    assert client.get(f"/v1/{pin['name']}").status_code == 404
    assert client.delete(f"/v1/{pin['name']}", params={"allow_missing": True}).status_code == 204
    archived = client.patch(f"/v1/{inspection}", params={"update_mask": "state"},
                            json={"state": "INSPECTION_STATE_ARCHIVED"})
    assert archived.status_code == 200, archived.text
    refused = client.post(f"/v1/{inspection}/pins", json=PIN)
    assert refused.status_code == 400 and refused.json()["reason"] == "INSPECTION_ARCHIVED"
