"""Contract of the sfm service: health, reflection, validation, operations, metrics, SIGTERM; and Reconstruct
end to end through the real service process on real MinIO and Zenoh."""

from __future__ import annotations

import json
import sys
import uuid
from pathlib import Path

import grpc
import numpy as np
from google.longrunning import operations_proto_pb2 as lro

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.sfm.v1 import sfm_pb2 as pb
from tests.contract import harness

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "services" / "sfm" / "tests"))
from synthetic_captures import capture  # noqa: E402

SERVICE_NAME = "bridgeinspect.sfm.v1.SfmService"
PENDING: dict[str, str] = {}  # Reconstruct is built (issue 5)
INSPECTION = harness.GOOD_INSPECTION
ORIGIN = common_pb2.GeoPoint(latitude_deg=-33.8166, longitude_deg=150.8710, altitude_m=30.0)


def test_sfm_contract(start_service, channel_to) -> None:
    proc = start_service("sfm", "sfm")
    harness.run_contract(proc, channel_to(proc), pb, SERVICE_NAME, PENDING)


def _follow(channel: grpc.Channel, op: lro.Operation, timeout_s: float = 240) -> lro.Operation:
    return harness.follow(channel, op, timeout_s)


def test_reconstruct_validation(start_service, channel_to) -> None:
    proc = start_service("sfm", "sfm")
    channel = channel_to(proc)
    one = pb.ReconstructRequest(inspection=INSPECTION, images=[common_pb2.ImageView(
        image_id="a", image=common_pb2.ArtifactRef(key="x.jpg"))],
        options=pb.ReconstructOptions(poisson_trim_quantile=0.7, sequential_window=-1))
    info, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, harness.call, channel, SERVICE_NAME,
                                           "Reconstruct", one)
    assert {"images", "options.poisson_trim_quantile", "options.sequential_window"} <= set(fields), fields
    gcps = pb.ReconstructRequest(inspection=INSPECTION, images=[common_pb2.ImageView(
        image_id=n, image=common_pb2.ArtifactRef(key=f"{n}.jpg")) for n in ("a", "b")], ground_control_points=[
        pb.GroundControlPoint(gcp_id="g", local_enu_m=common_pb2.Vector3(), observations=[
            pb.GcpObservation(image_id="c", x_px=1, y_px=-2)]),
        pb.GroundControlPoint(gcp_id="g", horizontal_sigma_m=-1)])
    info, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, harness.call, channel, SERVICE_NAME,
                                           "Reconstruct", gcps)
    assert {"ground_control_points[0].local_enu_m", "ground_control_points[0].observations[0].image_id",
            "ground_control_points[0].observations[0].y_px", "ground_control_points[1].gcp_id",
            "ground_control_points[1].position", "ground_control_points[1].horizontal_sigma_m"} <= set(fields), fields
    sweep = pb.ReconstructRequest(inspection=INSPECTION, images=[common_pb2.ImageView(
        image_id=n, image=common_pb2.ArtifactRef(key=f"{n}.jpg")) for n in ("a", "b")],
        options=pb.ReconstructOptions(dense=pb.DENSE_MODE_CPU_PLANE_SWEEP))
    info, _, message = harness.expect_error(grpc.StatusCode.UNIMPLEMENTED, harness.call, channel, SERVICE_NAME,
                                            "Reconstruct", sweep)
    assert "DENSE_MODE_CPU_PLANE_SWEEP" in message, message


def test_reconstruct_splice_plate_end_to_end(start_service, channel_to, store, tmp_path: Path) -> None:
    cap = capture("splice-plate", count=33)
    views = []
    for name in cap.names[::2]:  # 17 images keep the contract test short
        ref = store.put_file(cap.images / name, f"inputs/{name}", media_type="image/jpeg", role="image")
        views.append(common_pb2.ImageView(image_id=name, image=ref))
    (tmp_path / "broken.jpg").write_bytes(b"\xff\xd8\xff\xe0 not really a jpeg")
    views.append(common_pb2.ImageView(image_id="broken.jpg", image=store.put_file(
        tmp_path / "broken.jpg", "inputs/broken.jpg", media_type="image/jpeg", role="image")))
    request = pb.ReconstructRequest(
        inspection=INSPECTION, request_id=str(uuid.uuid4()), images=views,
        georeference=common_pb2.GeoReference(origin=ORIGIN, heading_deg=90.0),
        options=pb.ReconstructOptions(dense=pb.DENSE_MODE_OFF, threads=2),
    )
    proc = start_service("sfm", "sfm")
    channel = channel_to(proc)
    op = _follow(channel, harness.call(channel, SERVICE_NAME, "Reconstruct", request))
    assert op.HasField("response"), op.error
    resp = pb.ReconstructResponse()
    op.response.Unpack(resp)
    meta = pb.ReconstructMetadata()
    op.metadata.Unpack(meta)
    assert meta.info.state == common_pb2.OPERATION_STATE_SUCCEEDED
    assert meta.images_total == 18 and meta.images_extracted == 17 and meta.pairs_total == 17 * 16 // 2
    q = resp.quality
    assert q.total_image_count == 18 and q.registered_image_count >= 16 and q.model_count == 1
    assert 0 < q.mean_reprojection_error_px < 1.0 and q.mean_track_length > 2 and 0 < q.gps_rmse_m < 3.5
    assert {t.step for t in q.timings} >= {"intake", "feature_extraction", "matching", "mapping"}
    assert any(s.image_id == "broken.jpg" and s.reason in ("CORRUPT", "NOT_AN_IMAGE") for s in resp.skipped_images)
    # Poses in ENU against the twin's ground truth (GPS noise 1 m / 2 m): within metres absolutely, and the
    # shape within centimetres after a similarity.
    est = np.array([[v.pose.centre_enu.x, v.pose.centre_enu.y, v.pose.centre_enu.z] for v in resp.registered_images])
    gt = cap.centres[[cap.names.index(v.image_id) for v in resp.registered_images]]
    assert np.sqrt(((est - gt) ** 2).sum(1).mean()) < 2.0
    from bridgeinspect.sfm.georegistration import alignment_rmse

    assert alignment_rmse(est, gt)[0] < 0.05
    assert all(abs(v.pose.centre_wgs84.latitude_deg - ORIGIN.latitude_deg) < 1e-3 for v in resp.registered_images)
    assert resp.cameras[0].intrinsics.model == common_pb2.CAMERA_MODEL_RADIAL
    # Intrinsics by provenance: the twin's EXIF focal length and focal-plane resolution are a soft prior, refined
    # after mapping and reported against it; the twin's focal length is exact, so it stays within 1 %.
    assert q.georeferenced
    (cal,) = q.camera_calibrations
    assert cal.prior_source == "exif_sensor" and cal.treatment == "soft_prior" and cal.prior_sigma_px > 0
    assert abs(cal.refined_focal_px / cap.camera["fx"] - 1) < 0.01 and abs(cal.focal_change_percent) < 1.0
    assert cal.camera_id == resp.cameras[0].camera_id and len(cal.refined_params) == 5
    m = resp.models[0]
    assert m.georegistration.inlier_count >= 10 and m.georegistration.rmse_m == q.gps_rmse_m
    for ref in (m.sparse_model, m.cameras_json, m.sparse_ply, resp.quality_report_json, resp.quality_report_png):
        stat = store.stat(ref.key)
        assert stat is not None and stat.sha256 == ref.sha256 and ref.key.startswith(f"{INSPECTION}/sfm/"), ref.key
    doc = json.loads(store.get_bytes(m.cameras_json.key))
    assert len(doc["images"]) == m.registered_image_count and "centre_wgs84" in doc["images"][0]
    assert store.get_bytes(m.sparse_ply.key).startswith(b"ply")
    assert store.get_bytes(resp.quality_report_png.key)[:4] == b"\x89PNG"
    report = json.loads(store.get_bytes(resp.quality_report_json.key))
    assert report["registered_image_count"] == q.registered_image_count and report["matching_strategy"] == "exhaustive"


def test_split_capture_comes_back_joined_with_its_join_report(start_service, channel_to, store) -> None:
    """Two neighbouring flight lines under the default twin's soffit (2.7 m apart: the mapper returns one piece
    per line, issue #15) with RTK-grade positions (sigma 3 cm stated in the request): one model, each piece's
    join reported, centimetre-level cameras in ENU."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "services" / "sfm" / "bench"))
    from e2e_capture import gateway_request, simulated_capture

    local, sim = simulated_capture(640, 480, 7)  # rendered once and cached, as the gateway bench does
    request = gateway_request(local, sim, 7, gps_sigma=(0.03, 0.03))
    keep = [v for k, v in enumerate(request.images) if k < 20 or 39 <= k < 59]  # the first 20 shots of lines 1, 2
    del request.images[:]
    for v in keep:
        v.image.CopyFrom(store.put_bytes(local.get_bytes(v.image.key), f"inputs/{v.image_id}.jpg",
                                         media_type="image/jpeg", role="image"))
        v.ClearField("pose")  # the truth stays with the test
    request.images.extend(keep)
    request.inspection, request.request_id = INSPECTION, str(uuid.uuid4())
    request.options.threads = 2
    truth = {im.view.image_id: im.view.pose.centre_enu for im in sim.images}
    proc = start_service("sfm", "sfm")
    channel = channel_to(proc)
    op = _follow(channel, harness.call(channel, SERVICE_NAME, "Reconstruct", request), timeout_s=600)
    assert op.HasField("response"), op.error
    resp = pb.ReconstructResponse()
    op.response.Unpack(resp)
    q = resp.quality
    assert q.model_count == 1 and q.registered_image_count >= 38, list(q.warnings)
    (m,) = resp.models
    pieces = list(m.pieces)
    assert pieces[0].method == pb.JOIN_METHOD_BASE and pieces[0].expected_join_error_m == 0
    assert sum(p.image_count for p in pieces) >= m.registered_image_count
    joined = pieces[1:]
    assert joined, "the two lines came back as one piece: the capture no longer reproduces the split"
    assert {p.method for p in joined} <= {pb.JOIN_METHOD_CROSS_PIECE_MATCHES, pb.JOIN_METHOD_GPS_ONLY,
                                         pb.JOIN_METHOD_SHARED_POINTS, pb.JOIN_METHOD_SHARED_IMAGE_POSE}
    assert all(0 < p.expected_join_error_m <= 0.05 and p.support >= 3 for p in joined)
    est = np.array([[v.pose.centre_enu.x, v.pose.centre_enu.y, v.pose.centre_enu.z] for v in resp.registered_images])
    gt = np.array([[truth[v.image_id].x, truth[v.image_id].y, truth[v.image_id].z] for v in resp.registered_images])
    assert np.sqrt(((est - gt) ** 2).sum(1).mean()) < 0.05
    report = json.loads(store.get_bytes(resp.quality_report_json.key))
    assert [p["method"] for p in report["models"][0]["pieces"]][0] == "base"


def _gcps(cap, names: list[str], points: np.ndarray) -> list[pb.GroundControlPoint]:
    """Ground control points at `points` (ENU metres), observed where the twin's true cameras project them."""
    import cv2

    c = cap.camera
    k = np.array([[c["fx"], 0, c["cx"]], [0, c["fy"], c["cy"]], [0, 0, 1.0]])
    dist = np.array([c["k1"], c["k2"], c["p1"], c["p2"], c["k3"]])
    frame = None
    from bridgeinspect.core.geodesy import LocalFrame

    frame = LocalFrame(ORIGIN.latitude_deg, ORIGIN.longitude_deg, ORIGIN.altitude_m)
    out = []
    for g, x in enumerate(points):
        lat, lon, h = frame.enu_to_geodetic(x[None])[0]
        gcp = pb.GroundControlPoint(gcp_id=f"GCP-{g}", wgs84=common_pb2.GeoPoint(latitude_deg=lat, longitude_deg=lon,
                                                                                 altitude_m=h), check_point=g == 4)
        for name in names:
            i = cap.names.index(name)
            r, t = cap.rotations[i], cap.translations[i]
            if (r @ x + t)[2] <= 0:
                continue
            uv = cv2.projectPoints(x[None], cv2.Rodrigues(r)[0], t, k, dist)[0].reshape(2)
            if 0 <= uv[0] < c["width"] and 0 <= uv[1] < c["height"]:
                gcp.observations.add(image_id=name, x_px=float(uv[0]), y_px=float(uv[1]))
        out.append(gcp)
    return out


def test_reconstruct_without_gps_georeferenced_by_ground_control_points(start_service, channel_to, store,
                                                                         tmp_path: Path) -> None:
    import piexif

    cap = capture("splice-plate", count=33)
    names = cap.names[::2]
    views = []
    for name in names:  # the twin's photos with their EXIF GPS removed (pixels untouched)
        path = tmp_path / name
        path.write_bytes((cap.images / name).read_bytes())
        exif = piexif.load(str(path))
        exif["GPS"] = {}
        piexif.insert(piexif.dump(exif), str(path))
        views.append(common_pb2.ImageView(image_id=name, image=store.put_file(path, f"inputs/nogps/{name}",
                                                                              media_type="image/jpeg", role="image")))
    # Four control points and a check point around where the cameras look (least-squares meeting point of their
    # optical axes), spread over half a metre in every direction.
    axes = cap.rotations[:, 2, :]
    a = sum(np.eye(3) - np.outer(d, d) for d in axes)
    b = sum((np.eye(3) - np.outer(d, d)) @ c for d, c in zip(axes, cap.centres, strict=True))
    centre = np.linalg.solve(a, b)
    offsets = np.array([[0.3, 0.2, 0.0], [-0.3, 0.2, 0.1], [0.2, -0.3, -0.1], [-0.2, -0.2, 0.2], [0.05, 0.05, 0.05]])
    request = pb.ReconstructRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()), images=views,
                                    ground_control_points=_gcps(cap, names, centre + offsets),
                                    options=pb.ReconstructOptions(dense=pb.DENSE_MODE_OFF, threads=2))
    assert all(len(g.observations) >= 4 for g in request.ground_control_points)
    proc = start_service("sfm", "sfm")
    channel = channel_to(proc)
    op = _follow(channel, harness.call(channel, SERVICE_NAME, "Reconstruct", request))
    assert op.HasField("response"), op.error
    resp = pb.ReconstructResponse()
    op.response.Unpack(resp)
    q = resp.quality
    assert q.georeferenced and q.registered_image_count >= 15
    g = resp.models[0].georegistration
    assert g.source == "gcp" and g.control_point_count == 4 and g.inlier_count == 0 and g.control_point_rmse_m < 0.02
    assert [p.gcp_id for p in q.ground_control_points] == [f"GCP-{k}" for k in range(5)]
    check = q.ground_control_points[4]
    assert check.check_point and check.error_m == q.check_point_rmse_m and check.error_m < 0.02
    # The origin is the control points' mean position, on the lowest of them: the ENU frame is the twin's shifted.
    o = g.georeference.origin
    from bridgeinspect.core.geodesy import LocalFrame

    shift = LocalFrame(ORIGIN.latitude_deg, ORIGIN.longitude_deg, ORIGIN.altitude_m).geodetic_to_enu(
        np.array([[o.latitude_deg, o.longitude_deg, o.altitude_m]]))[0]
    est = np.array([[v.pose.centre_enu.x, v.pose.centre_enu.y, v.pose.centre_enu.z] for v in resp.registered_images])
    gt = cap.centres[[cap.names.index(v.image_id) for v in resp.registered_images]] - shift
    err = np.linalg.norm(est - gt, axis=1)
    print(f"GCP georegistration: camera centre error RMSE {np.sqrt((err**2).mean()):.4f} m, max {err.max():.4f} m; "
          f"control RMSE {g.control_point_rmse_m:.4f} m, check point {check.error_m:.4f} m")
    assert np.sqrt((err**2).mean()) < 0.05  # GPS alone: within 2 m (the test above)
