"""Contract of the bolt-tda service: health, reflection, validation, operations, metrics, SIGTERM; and
FindMissingBolts end to end through the real service process on real MinIO and Zenoh."""

from __future__ import annotations

import json
import subprocess
import sys
import uuid
from pathlib import Path

import grpc
import numpy as np
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import json_format
from google.rpc import code_pb2, error_details_pb2
from scipy.spatial.transform import Rotation

from bridgeinspect.bolt_tda.pointcloud_io import write_ply
from bridgeinspect.bolt_tda.synthetic import benchmark_connection
from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as pb
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from tests.contract import harness

SERVICE_NAME = "bridgeinspect.bolt_tda.v1.BoltTdaService"
PENDING: dict[str, str] = {}  # FindMissingBolts is built (issue 6)
INSPECTION = harness.GOOD_INSPECTION
ORIGIN = common_pb2.GeoPoint(latitude_deg=-33.8166, longitude_deg=150.8710, altitude_m=30.0)


def test_bolt_tda_contract(start_service, channel_to) -> None:
    proc = start_service("bolt-tda", "bolt_tda")
    harness.run_contract(proc, channel_to(proc), pb, SERVICE_NAME, PENDING)


def _start(channel: grpc.Channel, request: pb.FindMissingBoltsRequest) -> lro.Operation:
    return harness.call(channel, SERVICE_NAME, "FindMissingBolts", request)


def _follow(channel, op, timeout_s: float = 90) -> lro.Operation:
    return harness.follow(channel, op, timeout_s)


def _box(conn, depth_m: float = 0.04) -> common_pb2.BoundingBox3D:
    """The plate's oriented box in ENU from the synthetic connection's pose."""
    w, h, _ = conn.plate_size_m
    x, y, z, qw = Rotation.from_matrix(conn.plate_rotation).as_quat()
    c = conn.plate_origin
    return common_pb2.BoundingBox3D(
        centre=common_pb2.Vector3(x=c[0], y=c[1], z=c[2]),
        half_extents_m=common_pb2.Vector3(x=w / 2, y=h / 2, z=depth_m),
        rotation=common_pb2.Quaternion(w=qw, x=x, y=y, z=z),
    )


def _request(ref: common_pb2.ArtifactRef, connections: list[domain_pb2.ConnectionRegion]) -> pb.FindMissingBoltsRequest:
    return pb.FindMissingBoltsRequest(
        inspection=INSPECTION, request_id=str(uuid.uuid4()), point_cloud=ref,
        georeference=common_pb2.GeoReference(origin=ORIGIN, heading_deg=90.0), connections=connections,
        options=pb.FindMissingBoltsOptions(workers=2),
    )


def test_find_missing_bolts_benchmark_and_too_few_points(start_service, channel_to, store, tmp_path: Path) -> None:
    conn = benchmark_connection()  # 35 bolts, one missing, 23,006 points
    far = conn.plate_origin + np.array([3.0, 0.0, 0.0])
    rng = np.random.default_rng(1)
    sparse = far + rng.uniform(-0.05, 0.05, size=(40, 3))  # a second "connection" with 40 points
    path = tmp_path / "cloud.ply"
    write_ply(path, np.vstack([conn.points, sparse]))
    ref = store.put_file(path, "inputs/benchmark.ply", media_type="application/vnd.ply", role="dense_cloud")
    sparse_box = common_pb2.BoundingBox3D(centre=common_pb2.Vector3(x=far[0], y=far[1], z=far[2]),
                                          half_extents_m=common_pb2.Vector3(x=0.1, y=0.1, z=0.1))
    request = _request(ref, [
        domain_pb2.ConnectionRegion(connection_id="splice-bench", region=_box(conn), element_id="girder-1"),
        domain_pb2.ConnectionRegion(connection_id="splice-sparse", region=sparse_box),
    ])

    proc = start_service("bolt-tda", "bolt_tda")
    channel = channel_to(proc)
    op = _follow(channel, _start(channel, request))
    assert op.HasField("response"), op.error
    resp = pb.FindMissingBoltsResponse()
    op.response.Unpack(resp)
    meta = pb.FindMissingBoltsMetadata()
    op.metadata.Unpack(meta)
    assert (meta.connections_total, meta.connections_done, meta.connections_failed) == (2, 2, 1)
    assert meta.info.state == common_pb2.OPERATION_STATE_SUCCEEDED
    assert not (tmp_path / "work" / "bolt-tda" / op.name.split("/", 1)[1]).exists(), "work dir left behind"

    # Exactly the missing bolt, within 5 mm, with ENU and WGS84 positions.
    assert len(resp.missing_bolts) == 1, [m.position_enu for m in resp.missing_bolts]
    mb = resp.missing_bolts[0]
    pos = np.array([mb.position_enu.x, mb.position_enu.y, mb.position_enu.z])
    assert np.linalg.norm(pos - conn.missing_centres[0]) < 0.005
    assert mb.connection_id == "splice-bench" and mb.element_id == "girder-1"
    assert mb.missing_bolt_id.startswith("splice-bench/")
    assert 18 < mb.hole_diameter_mm < 30 and mb.lifetime_mm > 0 and 0 < mb.confidence <= 1
    assert mb.grid_site and len(mb.cycle.vertices) >= 3 and mb.cycle.closed
    assert abs(mb.position_wgs84.latitude_deg - ORIGIN.latitude_deg) < 1e-3
    assert abs(mb.position_wgs84.longitude_deg - ORIGIN.longitude_deg) < 1e-3

    # Per-connection results in request order: the benchmark analysed, the sparse one an error naming it.
    ok, bad = resp.connections
    assert ok.connection_id == "splice-bench" and ok.status == pb.CONNECTION_STATUS_OK
    assert ok.missing_bolt_count == 1 and ok.present_bolt_count == 34
    assert (ok.grid.rows, ok.grid.columns) == (5, 7) and abs(ok.grid.pitch_mm - 80) < 3
    assert ok.calibration.calibrated and ok.calibration.min_lifetime_mm > ok.calibration.noise_floor_mm
    assert mb.entropy_contribution > ok.calibration.entropy_threshold
    assert ok.complexes[0].complex == pb.COMPLEX_MODE_ALPHA_2D and ok.complexes[0].h1_feature_count > 0
    assert bad.connection_id == "splice-sparse" and bad.status == pb.CONNECTION_STATUS_TOO_FEW_POINTS
    assert "splice-sparse" in bad.error.message and bad.error.code == code_pb2.INVALID_ARGUMENT
    info = error_details_pb2.ErrorInfo()
    assert bad.error.details[0].Unpack(info) and info.metadata["connection_id"] == "splice-sparse"
    assert (resp.connections_ok, resp.connections_failed, resp.auto_split) == (1, 1, False)

    # Artifacts exist in the store and are what the response says.
    refs = [resp.result_json, resp.cycles_ply, resp.cycles_geojson, ok.diagram_png, ok.barcode_png, ok.diagram_json]
    for r in refs:
        stat = store.stat(r.key)
        assert stat is not None and stat.sha256 == r.sha256, r.key
        assert r.key.startswith(f"{INSPECTION}/bolt-tda/"), r.key
    assert store.get_bytes(ok.diagram_png.key)[:8] == b"\x89PNG\r\n\x1a\n"
    assert store.get_bytes(resp.cycles_ply.key).startswith(b"ply")
    geo = json.loads(store.get_bytes(resp.cycles_geojson.key))
    assert {f["geometry"]["type"] for f in geo["features"]} == {"Polygon", "Point"}
    doc = json.loads(store.get_bytes(resp.result_json.key))
    assert len(doc["missing_bolts"]) == 1 and doc["connections"][1]["status"] == "CONNECTION_STATUS_TOO_FEW_POINTS"
    assert not bad.HasField("diagram_png")

    # The command-line twin gives the same answer.
    cli_request = pb.FindMissingBoltsRequest()
    cli_request.CopyFrom(request)
    cli_request.request_id = str(uuid.uuid4())
    del cli_request.connections[1:]
    req_file = tmp_path / "req.json"
    req_file.write_text(json_format.MessageToJson(cli_request))
    out = subprocess.run(
        [sys.executable, "-m", "bridgeinspect.bolt_tda", "--quiet", "--target", proc.address, "--timeout", "90",
         "call", "FindMissingBolts", f"@{req_file}"],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert out.returncode == 0, out.stdout + out.stderr
    cli = json_format.Parse(out.stdout, pb.FindMissingBoltsResponse())
    assert len(cli.missing_bolts) == 1 and cli.connections[0].status == pb.CONNECTION_STATUS_OK


def test_find_missing_bolts_rejects_what_is_not_a_point_cloud(start_service, channel_to, store) -> None:
    proc = start_service("bolt-tda", "bolt_tda")
    channel = channel_to(proc)
    ref = store.put_bytes(b"%PDF-1.7 this is a report, not a point cloud\n", "inputs/report.pdf",
                          media_type="application/pdf", role="report_pdf")
    op = _follow(channel, _start(channel, _request(ref, [])))
    assert op.HasField("error") and op.error.code == code_pb2.INVALID_ARGUMENT
    assert "inputs/report.pdf" in op.error.message and "not a point cloud" in op.error.message
    bad = error_details_pb2.BadRequest()
    assert any(d.Unpack(bad) for d in op.error.details if d.Is(error_details_pb2.BadRequest.DESCRIPTOR))
    assert [v.field for v in bad.field_violations] == ["point_cloud"]


def test_find_missing_bolts_request_rules(start_service, channel_to) -> None:
    proc = start_service("bolt-tda", "bolt_tda")
    channel = channel_to(proc)
    ref = common_pb2.ArtifactRef(key="inputs/x.ply")

    def fields_of(req: pb.FindMissingBoltsRequest) -> list[str]:
        _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, _start, channel, req)
        return fields

    assert fields_of(pb.FindMissingBoltsRequest(inspection=INSPECTION)) == ["point_cloud"]
    req = pb.FindMissingBoltsRequest(inspection=INSPECTION, point_cloud=ref)
    req.connections.add(connection_id="c1", region=common_pb2.BoundingBox3D(
        centre=common_pb2.Vector3(x=float("nan")), half_extents_m=common_pb2.Vector3(x=1, y=1, z=1)))
    req.connections.add(connection_id="c2")  # no box and no located bolts
    req.options.identification.max_alpha_mm = -1
    req.options.identification.expected_hole_diameter_min_mm = 30
    req.options.identification.expected_hole_diameter_max_mm = 20
    got = fields_of(req)
    assert {"connections[0].region.centre.x", "connections[1].region", "options.identification.max_alpha_mm",
            "options.identification.expected_hole_diameter_min_mm"} <= set(got), got


def test_find_missing_bolts_auto_split_both_complexes_and_robustness(start_service, channel_to, store,
                                                                     tmp_path: Path) -> None:
    conn = benchmark_connection(n_points=5_967)  # the paper's sparse benchmark density
    path = tmp_path / "sparse.ply"
    write_ply(path, conn.points)
    ref = store.put_file(path, "inputs/sparse.ply", media_type="application/vnd.ply", role="dense_cloud")
    request = pb.FindMissingBoltsRequest(inspection=INSPECTION, point_cloud=ref)  # no connections: split
    request.options.identification.complex = pb.COMPLEX_MODE_BOTH
    request.options.robustness.subsample_fractions.append(0.8)
    request.options.robustness.repeats = 1
    request.options.skip_plots = True
    proc = start_service("bolt-tda", "bolt_tda")
    channel = channel_to(proc)
    op = _follow(channel, _start(channel, request))
    assert op.HasField("response"), op.error
    resp = pb.FindMissingBoltsResponse()
    op.response.Unpack(resp)
    assert resp.auto_split and [c.connection_id for c in resp.connections] == ["auto-000"]
    assert len(resp.missing_bolts) == 1
    pos = resp.missing_bolts[0].position_enu
    assert np.linalg.norm(np.array([pos.x, pos.y, pos.z]) - conn.missing_centres[0]) < 0.005
    assert not resp.missing_bolts[0].HasField("position_wgs84") and not resp.HasField("cycles_geojson")
    c = resp.connections[0]
    assert [x.complex for x in c.complexes] == [pb.COMPLEX_MODE_ALPHA_2D, pb.COMPLEX_MODE_ALPHA_3D]
    assert all(x.duration.ToNanoseconds() > 0 and x.simplex_count > 0 for x in c.complexes)
    assert not c.HasField("diagram_png") and c.HasField("diagram_json")
    (level,) = resp.robustness
    assert level.subsample_fraction == 0.8 and level.runs == 1 and level.true_positives + level.false_negatives == 1
