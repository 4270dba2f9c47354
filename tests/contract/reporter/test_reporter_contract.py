"""Contract of the reporter service: health, reflection, validation, operations, metrics, SIGTERM; BuildReport end
to end on the digital twin through the real service process on real MinIO and Zenoh (every format, photos
cropped from rendered twin images, pins, the FHWA XML against its schema, a second inspection compared with the
first); and bad input answered INVALID_ARGUMENT or NOT_FOUND naming it, with nothing written."""

from __future__ import annotations

import io
import json
import sys
import uuid
import zipfile
from pathlib import Path
from typing import Any

import grpc
import numpy as np
import pytest
from google.longrunning import operations_proto_pb2 as lro
from PIL import Image

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.reporter import fhwa
from bridgeinspect.reporter.v1 import reporter_pb2 as pb
from tests.contract import harness

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "services" / "reporter" / "tests"))
import twin_inputs as ti  # noqa: E402

SERVICE_NAME = "bridgeinspect.reporter.v1.ReporterService"
PENDING: dict[str, str] = {}  # BuildReport is built (issue 18)
FIRST = "tenants/acme/bridges/br-1/inspections/in-1"
SECOND = "tenants/acme/bridges/br-1/inspections/in-2"
ALL_FORMATS = [pb.REPORT_FORMAT_PDF, pb.REPORT_FORMAT_XLSX, pb.REPORT_FORMAT_HTML, pb.REPORT_FORMAT_JSON,
               pb.REPORT_FORMAT_FHWA_ELEMENT_XML]


def test_reporter_contract(start_service, channel_to) -> None:
    proc = start_service("reporter", "reporter")
    harness.run_contract(proc, channel_to(proc), pb, SERVICE_NAME, PENDING)


def _start(channel: grpc.Channel, request: pb.BuildReportRequest) -> lro.Operation:
    return harness.call(channel, SERVICE_NAME, "BuildReport", request)


def _request(inspection: str, doc: dict, seed: int, **fields: Any) -> pb.BuildReportRequest:
    g = doc["georeference"]
    req = pb.BuildReportRequest(
        inspection=inspection, request_id=str(uuid.uuid4()),
        bridge=pb.BridgeInfo(bridge_id="TWIN-0001", name="Twin over Boneyard Creek", road_name="Main St",
                             jurisdiction="Champaign County", state_code="173", span_count=2),
        inspection_info=pb.InspectionInfo(inspectors=["A. Inspector"]),
        elements=ti.elements(doc), defects=ti.reported_defects(doc, seed),
        missing_bolts=ti.reported_missing_bolts(doc, seed),
        cameras={"georeference": common_pb2.GeoReference(origin=common_pb2.GeoPoint(
            latitude_deg=g["latitude_deg"], longitude_deg=g["longitude_deg"], altitude_m=g["height_m"]),
            heading_deg=g["heading_deg"])},
        options=pb.BuildReportOptions(formats=ALL_FORMATS, viewer_base_url="https://viewer.example/v"),
    )  # fmt: skip
    for k, v in fields.items():
        if isinstance(v, list):
            getattr(req, k).extend(v)
        else:
            setattr(req, k, v)
    return req


def _response(op: lro.Operation) -> pb.BuildReportResponse:
    assert op.HasField("response"), op.error
    resp = pb.BuildReportResponse()
    op.response.Unpack(resp)
    return resp


@pytest.fixture(scope="module")
def photo_set() -> tuple[common_pb2.Camera, list[tuple[common_pb2.ImageView, bytes]], list[str]]:
    """Rendered twin images of two defects and a missing bolt, and those findings' ids."""
    doc = ti.ground_truth(0)
    d3 = {d.defect_id: d for d in ti.reported_defects(doc, 1)}
    boxes = [(np.asarray(e["bbox_min"]), np.asarray(e["bbox_max"])) for e in doc["elements"] if e["type"] != "ground"]

    def clear(d: dict) -> bool:  # the cameras (2 and 3.5 m along the normal) stand in no element's box
        c, n = np.mean(d["points"], axis=0), np.asarray(d["surface_normal"], float)
        return not any(((lo <= c + k * n) & (c + k * n <= hi)).all() for lo, hi in boxes for k in (2.0, 3.5))

    picks = [d for d in doc["defects"] if d["class"] in ("spall", "corrosion") and clear(d)][:2]
    bolt = ti.reported_missing_bolts(doc, 1)[0]
    targets = [np.mean(d["points"], axis=0) for d in picks] + [np.array([bolt.position_enu.x, bolt.position_enu.y,
                                                                          bolt.position_enu.z])]
    normals = [np.asarray(d["surface_normal"], float) for d in picks] + [np.array([bolt.normal_enu.x,
                                                                                  bolt.normal_enu.y, bolt.normal_enu.z])]
    camera, images = ti.twin_photos(doc, targets, normals)
    ids = [f"defect3d-{d['id']:04d}" for d in picks] + [bolt.missing_bolt_id]
    assert all(i in d3 for i in ids[:2])
    return camera, images, ids


def test_build_report_on_the_twin_then_compare(start_service, channel_to, store, tmp_path: Path, photo_set) -> None:
    camera, images, photo_ids = photo_set
    doc = ti.ground_truth(0)
    req = _request(FIRST, doc, seed=1)
    req.cameras.cameras.append(camera)
    for view, jpeg in images:
        ref = store.put_bytes(jpeg, f"inputs/{view.image_id}.jpg", media_type="image/jpeg", role="image")
        v = req.cameras.images.add()
        v.CopyFrom(view)
        v.image.CopyFrom(ref)
    spall = next(d for d in req.defects if d.object_class == common_pb2.OBJECT_CLASS_SPALL)
    req.pins.extend([
        pb.Pin(pin_id="pin-1", finding_ref=spall.defect_id, inspector="A. Inspector", note="sounded: hollow",
               condition_state=4),
        pb.Pin(pin_id="pin-2", action=pb.PIN_ACTION_ADD, object_class=common_pb2.OBJECT_CLASS_EFFLORESCENCE,
               position_enu=spall.centroid_enu, measurement=pb.PinMeasurement(area_m2=0.2), inspector="B"),
    ])
    ti.write_twin_mesh(tmp_path / "twin.ply")
    req.surface.CopyFrom(store.put_file(tmp_path / "twin.ply", "inputs/twin.ply", media_type="application/vnd.ply",
                                        role="twin_mesh_ply"))
    sfm = store.put_json({"registered_image_count": 6, "total_image_count": 6, "mean_reprojection_error_px": 0.61},
                         "inputs/quality_report.json", role="sfm_quality_report")
    req.result_files.append(sfm)

    proc = start_service("reporter", "reporter")
    channel = channel_to(proc)
    op = harness.follow(channel, _start(channel, req), timeout_s=300)
    resp = _response(op)
    meta = pb.BuildReportMetadata()
    op.metadata.Unpack(meta)
    assert meta.info.state == common_pb2.OPERATION_STATE_SUCCEEDED and meta.pages_rendered == resp.page_count > 5
    assert not (tmp_path / "work" / "reporter" / op.name.split("/", 1)[1]).exists(), "work dir left behind"

    # Findings: every true defect and missing bolt once, false detections left out, the pins applied.
    n_true = len(doc["defects"]) + sum(not b["present"] for b in doc["bolts"])
    assert len(resp.findings) == n_true + 1
    assert any("below min_confidence" in w for w in resp.warnings)
    by_source = {f.source_id: f for f in resp.findings}
    pinned = by_source[spall.defect_id]
    assert pinned.condition_state == 4 and pinned.reviewed_by == "A. Inspector" and "hollow" in pinned.note
    assert by_source["pin-2"].object_class == common_pb2.OBJECT_CLASS_EFFLORESCENCE
    for f in resp.findings:
        assert f.element_id and f.defect_element_number in (1000, 1010, 1020, 1080, 1090, 1120, 1130)
        assert abs(f.position.latitude_deg - doc["georeference"]["latitude_deg"]) < 1e-3
        assert f.viewer_url.startswith("https://viewer.example/v?") and f"finding={f.finding_id}" in f.viewer_url
    bolts = [f for f in resp.findings if f.object_class == common_pb2.OBJECT_CLASS_MISSING_BOLT]
    assert bolts and all(f.defect_element_number == 1020 and f.condition_state == 3 for f in bolts)
    # Photos: the findings the images were aimed at get two, the best (square-on, nearest) first.
    for sid in photo_ids:
        f = by_source[sid]
        assert len(f.photos) == 2, (sid, f.photo_image_ids)
        assert f.photo_image_ids[0].endswith("_0")
        im = Image.open(io.BytesIO(store.get_bytes(f.photos[0].key)))
        assert f.photos[0].role == "report_photo" and 320 <= max(im.size) <= 640
    assert resp.photo_count >= 6

    # Element conditions: CS1+..+CS4 = total; FHWA XML validates and parses back to the response's totals.
    for e in resp.elements:
        assert abs(sum(e.quantity_per_state) - e.total_quantity) < 1e-6 * max(e.total_quantity, 1)
    xml = store.get_bytes(resp.fhwa_xml.key)
    assert fhwa.validate(xml) == []
    state, strucnum, rows = fhwa.parse_xml(xml)
    assert (state, strucnum) == ("173", "TWIN-0001")
    totals = {t.aashto_element_number: t for t in resp.element_totals}
    for r in rows:
        if r.parent == 0:
            assert r.total == totals[r.number].total_quantity and list(r.cs) == list(totals[r.number].quantity_per_state)
        else:
            d = next(d for d in totals[r.parent].defects if d.defect_element_number == r.number)
            assert list(r.cs) == list(d.quantity_per_state)
    assert totals[12].unit == "ft2" and totals[107].unit == "ft"

    # Every format is there and is what it says.
    pdf = store.get_bytes(resp.pdf.key)
    assert pdf.startswith(b"%PDF") and pdf.count(b"/Type /Page") >= resp.page_count
    with zipfile.ZipFile(io.BytesIO(store.get_bytes(resp.xlsx.key))) as z:
        sheets = z.read("xl/workbook.xml").decode()
        assert all(s in sheets for s in ("Identification", "Element conditions", "FHWA totals", "Findings",
                                         "Damage photographs"))
        assert any(n.startswith("xl/media/") for n in z.namelist())
    html = store.get_bytes(resp.html.key).decode()
    assert "data:image/jpeg;base64," in html and ' src="http' not in html
    record = json.loads(store.get_bytes(resp.record.key))
    assert record["inspection"] == FIRST and len(record["findings"]) == len(resp.findings)
    assert resp.json.key.endswith("report.json") and resp.record.role == "report_record"

    # A second inspection with grown and new defects, compared with the first.
    second_doc, grown, new = ti.second_inspection(0)
    req2 = _request(SECOND, second_doc, seed=2)
    req2.previous_inspection = FIRST
    resp2 = _response(harness.follow(channel, _start(channel, req2), timeout_s=300))
    c = resp2.comparison
    assert c.previous_inspection == FIRST and c.previous_record.key == resp.record.key
    by2 = {f.source_id: f for f in resp2.findings}
    for d in second_doc["defects"]:
        f = by2[f"defect3d-{d['id']:04d}"]
        want = pb.FINDING_CHANGE_NEW if d["id"] in new else (
            pb.FINDING_CHANGE_GROWN if d["id"] in grown else pb.FINDING_CHANGE_UNCHANGED)
        assert f.change == want, (d["id"], d["class"], f.change, f.growth_text)
        if want == pb.FINDING_CHANGE_GROWN:
            assert f.previous_finding_id and "+" in f.growth_text
    assert (c.new_count, c.grown_count) == (len(new), len(grown))
    assert list(c.not_found_previous_ids) == [by_source["pin-2"].finding_id]  # the pin's finding is not in req2
    assert any(e.worsened for e in c.elements)
    harness.check_graceful_stop(proc)


def test_bad_input_named_and_nothing_written(start_service, channel_to, store) -> None:
    doc = ti.ground_truth(0)
    proc = start_service("reporter", "reporter")
    channel = channel_to(proc)

    def expect(code: grpc.StatusCode, req: pb.BuildReportRequest, field: str) -> str:
        before = set(store.list(""))
        info, fields, message = harness.expect_error(code, _start, channel, req)
        assert field in (fields or [info.metadata.get("resource", "")]) or field in message, (fields, message)
        assert set(store.list("")) == before, "a refused request wrote something"
        return message

    req = _request(FIRST, doc, seed=1)
    req.elements[0].aashto_element_number = 999
    assert "unknown element number 999" in expect(grpc.StatusCode.INVALID_ARGUMENT, req, "elements[0].aashto_element_number")
    req = _request(FIRST, doc, seed=1)
    req.defects[3].ClearField("centroid_enu")
    req.defects[3].outline.Clear()
    assert "needs a position" in expect(grpc.StatusCode.INVALID_ARGUMENT, req, "defects[3].centroid_enu")
    req = _request(FIRST, doc, seed=1)
    req.missing_bolts[0].ClearField("position_enu")
    expect(grpc.StatusCode.INVALID_ARGUMENT, req, "missing_bolts[0].position_enu")
    req = _request(FIRST, doc, seed=1)
    req.defects[0].element_id = "no-such-element"
    expect(grpc.StatusCode.INVALID_ARGUMENT, req, "defects[0].element_id")
    req = _request(FIRST, doc, seed=1, previous_inspection="tenants/acme/bridges/br-2/inspections/in-0")
    assert "same bridge" in expect(grpc.StatusCode.INVALID_ARGUMENT, req, "previous_inspection")
    req = _request(FIRST, doc, seed=1, previous_inspection="tenants/other/bridges/br-1/inspections/in-0")
    assert "tenant" in expect(grpc.StatusCode.INVALID_ARGUMENT, req, "previous_inspection")
    req = _request(SECOND, doc, seed=1, previous_inspection="tenants/acme/bridges/br-1/inspections/never")
    expect(grpc.StatusCode.NOT_FOUND, req, "tenants/acme/bridges/br-1/inspections/never")
    req = _request(FIRST, doc, seed=1)
    req.bridge.state_code = ""
    expect(grpc.StatusCode.INVALID_ARGUMENT, req, "bridge.state_code")
    req = _request(FIRST, doc, seed=1, pins=[pb.Pin(pin_id="p", finding_ref="nothing-like-it")])
    expect(grpc.StatusCode.INVALID_ARGUMENT, req, "pins[0].finding_ref")

    # A failure inside the operation (a result file that is not there) leaves no output behind.
    req = _request(FIRST, doc, seed=1)
    req.result_files.append(common_pb2.ArtifactRef(key="inputs/missing.json", role="defects_3d"))
    op = harness.follow(channel, _start(channel, req), timeout_s=120)
    assert op.HasField("error") and op.error.code == grpc.StatusCode.INVALID_ARGUMENT.value[0]
    assert "result_files[0]" in op.error.message
    assert not [k for k in store.list(f"{FIRST}/reporter/")], "a failed report left outputs"

    # Uploaded photos of a bridge without a twin: no inventory, no cameras; the members the findings name.
    req = pb.BuildReportRequest(inspection=FIRST, bridge=pb.BridgeInfo(bridge_id="UPLOADED-1"),
                                defects=ti.reported_defects(doc, 3, false_detections=0)[:5],
                                options=pb.BuildReportOptions(formats=[pb.REPORT_FORMAT_PDF, pb.REPORT_FORMAT_JSON]))
    resp = _response(harness.follow(channel, _start(channel, req), timeout_s=120))
    assert len(resp.findings) == 5 and resp.page_count > 0
    assert any("no element inventory" in w for w in resp.warnings) and any("no cameras" in w for w in resp.warnings)
    assert {e.element_id for e in resp.elements} == {d.element_id for d in req.defects}
