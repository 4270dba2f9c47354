"""Contract of the mapper service: health, reflection, validation, operations, metrics, SIGTERM; LocateObjects and
MapDetections end to end through the real service process on real MinIO and Zenoh (synthetic cameras, bolts,
a wall with a rust stain and its photos); bad inputs; cancel; the command-line twin."""

from __future__ import annotations

import json
import subprocess
import sys
import time
import uuid
from pathlib import Path

import cv2
import grpc
import numpy as np
from google.longrunning import operations_grpc_pb2
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import json_format
from google.rpc import code_pb2, error_details_pb2

from bridgeinspect.bolt_tda.requests import located_objects_from_json
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.mapper.boxes import Detections
from bridgeinspect.mapper.cameras import Intrinsics, Views, quaternion_from_rotation
from bridgeinspect.mapper.surface import Surface
from bridgeinspect.mapper.synthetic import (
    BOLT,
    boxes_of,
    camera_line,
    grid_plate,
    mesh_ply,
    render_wall,
    square_boxes,
    wall_mesh,
)
from bridgeinspect.mapper.v1 import mapper_pb2 as pb
from tests.contract import harness

SERVICE_NAME = "bridgeinspect.mapper.v1.MapperService"
PENDING: dict[str, str] = {}
INSPECTION = harness.GOOD_INSPECTION
GEO = common_pb2.GeoReference(origin=common_pb2.GeoPoint(latitude_deg=-33.8166, longitude_deg=150.871, altitude_m=30))
LENS = Intrinsics(1024, 768, 700.0, 700.0, 512.0, 384.0, (-0.02, 0.01, 0.0005, -0.0003, 0.0, 0.0, 0.0, 0.0))
CORROSION = common_pb2.OBJECT_CLASS_CORROSION


def test_mapper_contract(start_service, channel_to) -> None:
    proc = start_service("mapper", "mapper")
    harness.run_contract(proc, channel_to(proc), pb, SERVICE_NAME, PENDING)


# -- the scene as messages ------------------------------------------------------------------------------------
def _camera(lens: Intrinsics) -> common_pb2.Camera:
    k1, k2, p1, p2, k3 = lens.dist[:5]
    return common_pb2.Camera(camera_id="cam", intrinsics=common_pb2.CameraIntrinsics(
        model=common_pb2.CAMERA_MODEL_FULL_OPENCV, width_px=lens.width, height_px=lens.height, fx_px=lens.fx,
        fy_px=lens.fy, cx_px=lens.cx, cy_px=lens.cy, k1=k1, k2=k2, p1=p1, p2=p2, k3=k3))


def _camera_set(views: Views, images: dict[str, common_pb2.ArtifactRef] | None = None) -> pb.CameraSet:
    cs = pb.CameraSet(cameras=[_camera(views.intrinsics[0])], georeference=GEO)
    for i, image_id in enumerate(views.image_ids):
        w, x, y, z = quaternion_from_rotation(views.R[i])
        t = views.t[i]
        im = cs.images.add(image_id=image_id, camera_id="cam", pose=common_pb2.CameraPose(
            rotation=common_pb2.Quaternion(w=w, x=x, y=y, z=z),
            translation=common_pb2.Vector3(x=t[0], y=t[1], z=t[2])))
        if images and image_id in images:
            im.image.CopyFrom(images[image_id])
    return cs


def _detection_set(views: Views, det: Detections, source: int = domain_pb2.DETECTION_SOURCE_PREDICTED
                   ) -> pb.DetectionSet:
    out = pb.DetectionSet()
    for v in range(len(views)):
        rows = np.flatnonzero(det.view == v)
        if not len(rows):
            continue
        im = out.images.add(image_id=views.image_ids[v], width_px=views.intrinsics[0].width,
                            height_px=views.intrinsics[0].height)
        for r in rows:
            b = det.box[r]
            im.detections.add(detection_id=det.ids[r], object_class=int(det.cls[r]), score=float(det.score[r]),
                              source=source, box=common_pb2.BoundingBox2D(x_min_px=b[0], y_min_px=b[1],
                                                                          x_max_px=b[2], y_max_px=b[3]))
    return out


def _bolt_scene() -> tuple[Views, np.ndarray, Detections]:
    views = camera_line(12, start=np.array([-4.0, -4.0, 1.0]), step=np.array([0.8, 0.0, 0.0]),
                        target_offset=np.array([0.0, 4.0, 0.0]), lens=LENS)
    bolts = grid_plate(3, 5, pitch=0.09, gauge=0.08, origin=np.array([0.0, 0.0, 0.8]))
    det = boxes_of(views, bolts, 0.036, rng=np.random.default_rng(4), centre_sigma_px=0.3)
    return views, bolts, det


def _start(channel: grpc.Channel, method: str, request) -> lro.Operation:
    return harness.call(channel, SERVICE_NAME, method, request)


def _op_fields(op: lro.Operation) -> list[str]:
    bad = error_details_pb2.BadRequest()
    for d in op.error.details:
        if d.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            d.Unpack(bad)
    return [v.field for v in bad.field_violations]


def _written(store, op: lro.Operation) -> list[str]:
    return list(store.list(f"{INSPECTION}/mapper/{op.name.split('/', 1)[1]}/"))


# -- LocateObjects --------------------------------------------------------------------------------------------
def test_locate_objects_bolts_connection_artifacts_and_cli(start_service, channel_to, store, tmp_path: Path) -> None:
    views, bolts, det = _bolt_scene()
    request = pb.LocateObjectsRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()), cameras=_camera_set(views),
                                      detections=_detection_set(views, det))
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)
    op = harness.follow(channel, _start(channel, "LocateObjects", request), 120)
    assert op.HasField("response"), op.error
    resp = pb.LocateObjectsResponse()
    op.response.Unpack(resp)
    meta = pb.LocateObjectsMetadata()
    op.metadata.Unpack(meta)
    assert meta.info.state == common_pb2.OPERATION_STATE_SUCCEEDED and meta.objects_located == len(bolts)

    # Every bolt once, within 5 mm, with its uncertainty, WGS84 position and oriented box.
    assert len(resp.objects) == len(bolts) and resp.unassociated_detections == 0
    got = np.array([[o.centre_enu.x, o.centre_enu.y, o.centre_enu.z] for o in resp.objects])
    err = np.linalg.norm(got[:, None] - bolts[None], axis=2).min(axis=1)
    assert err.max() < 0.005, err
    o = resp.objects[0]
    assert o.view_count >= 3 and 0 < o.centre_sigma_m.y < 0.01 and o.max_triangulation_angle_deg > 2
    assert abs(o.centre_wgs84.latitude_deg - GEO.origin.latitude_deg) < 1e-3 and o.box.half_extents_m.x > 0
    assert 0 < resp.rms_reprojection_error_px < 1.0
    assert [(c.object_class, c.instances) for c in resp.counts] == [(BOLT, len(bolts))]

    # One connection with the plate's 3 x 5 grid and a region bolt-tda reads from the located-objects JSON.
    (conn,) = resp.connections
    assert sorted((conn.grid.rows, conn.grid.columns)) == [3, 5] and len(conn.bolt_object_ids) == len(bolts)
    assert abs(conn.grid.gauge_mm - 90) < 5 and abs(conn.grid.pitch_mm - 80) < 5 and conn.plate_normal.y < -0.9
    assert all(x.connection_id == conn.connection_id for x in resp.objects)
    regions, objects = located_objects_from_json(store.get_bytes(resp.objects_json.key))
    assert [r.connection_id for r in regions] == [conn.connection_id] and len(objects) == len(bolts)
    assert store.get_bytes(resp.objects_ply.key).startswith(b"ply")
    geo = json.loads(store.get_bytes(resp.objects_geojson.key))
    assert {f["geometry"]["type"] for f in geo["features"]} == {"Point", "Polygon"}
    for ref in (resp.objects_json, resp.objects_ply, resp.objects_geojson):
        assert ref.key.startswith(f"{INSPECTION}/mapper/") and store.stat(ref.key).sha256 == ref.sha256

    # The command-line twin gives the same answer.
    cli = pb.LocateObjectsRequest()
    cli.CopyFrom(request)
    cli.request_id = str(uuid.uuid4())
    path = tmp_path / "req.json"
    path.write_text(json_format.MessageToJson(cli))
    out = subprocess.run([sys.executable, "-m", "bridgeinspect.mapper", "--quiet", "--target", proc.address,
                          "--timeout", "120", "call", "LocateObjects", f"@{path}"],
                         capture_output=True, text=True, timeout=180, check=False)
    assert out.returncode == 0, out.stdout + out.stderr
    assert len(json_format.Parse(out.stdout, pb.LocateObjectsResponse()).objects) == len(bolts)


def test_locate_objects_bad_inputs_write_nothing(start_service, channel_to, store) -> None:
    views, _, det = _bolt_scene()
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)

    # Inline cameras that hold none of the images the detections name: refused at once, naming the field.
    wrong = _detection_set(views, det)
    for im in wrong.images:
        im.image_id = "other-" + im.image_id
    req = pb.LocateObjectsRequest(inspection=INSPECTION, cameras=_camera_set(views), detections=wrong)
    _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, _start, channel, "LocateObjects", req)
    assert "detections.images[0].image_id" in fields

    # The same through a cameras JSON artifact: the operation fails naming the field, and writes nothing.
    doc = {"cameras": [{"camera_id": "cam", "model": "PINHOLE", "width": 1024, "height": 768,
                        "params": [700.0, 700.0, 512.0, 384.0]}],
           "images": [{"image_id": i, "camera_id": "cam", "rotation_matrix": views.R[k].tolist(),
                       "translation": views.t[k].tolist()} for k, i in enumerate(views.image_ids)]}
    ref = store.put_json(doc, "inputs/cameras.json", role="cameras")
    req = pb.LocateObjectsRequest(inspection=INSPECTION, cameras=pb.CameraSet(cameras_json=ref), detections=wrong)
    op = harness.follow(channel, _start(channel, "LocateObjects", req), 60)
    assert op.error.code == code_pb2.INVALID_ARGUMENT and _op_fields(op) == ["detections.images"], op.error
    assert _written(store, op) == []

    # A box outside its image.
    outside = _detection_set(views, det)
    outside.images[0].detections[0].box.x_max_px = 5000
    req = pb.LocateObjectsRequest(inspection=INSPECTION, cameras=pb.CameraSet(cameras_json=ref), detections=outside)
    op = harness.follow(channel, _start(channel, "LocateObjects", req), 60)
    assert op.error.code == code_pb2.INVALID_ARGUMENT
    assert _op_fields(op) == ["detections.images[0].detections[0].box"] and "outside" in op.error.message
    assert _written(store, op) == []

    # A surface that is not a mesh.
    pdf = store.put_bytes(b"%PDF-1.7 a report\n", "inputs/report.pdf", media_type="application/pdf", role="x")
    req = pb.LocateObjectsRequest(inspection=INSPECTION, cameras=pb.CameraSet(cameras_json=ref),
                                  detections=_detection_set(views, det), options=pb.LocateObjectsOptions(surface=pdf))
    op = harness.follow(channel, _start(channel, "LocateObjects", req), 60)
    assert op.error.code == code_pb2.INVALID_ARGUMENT and _op_fields(op) == ["options.surface"]
    assert "not a mesh" in op.error.message and _written(store, op) == []

    # Request rules.
    req = pb.LocateObjectsRequest(inspection=INSPECTION, cameras=pb.CameraSet(cameras_json=ref),
                                  detections=_detection_set(views, det))
    req.options.min_score = 2
    req.options.classes.append(99)
    _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, _start, channel, "LocateObjects", req)
    assert {"options.min_score", "options.classes[0]"} <= set(fields)


def test_locate_objects_cancel(start_service, channel_to, store) -> None:
    # A large capture (240 views of 8 plates) so that the cancel lands while the operation works.
    views = camera_line(240, start=np.array([-20.0, -4.0, 1.0]), step=np.array([0.17, 0.0, 0.0]),
                        target_offset=np.array([0.0, 4.0, 0.0]), lens=LENS)
    bolts = np.vstack([grid_plate(9, 4, pitch=0.09, gauge=0.08, origin=np.array([x, 0.0, 0.6]))
                       for x in np.arange(-18.0, 20.0, 5.0)])
    det = boxes_of(views, bolts, 0.036, rng=np.random.default_rng(9), centre_sigma_px=0.3)
    req = pb.LocateObjectsRequest(inspection=INSPECTION, cameras=_camera_set(views),
                                  detections=_detection_set(views, det))
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)
    op = _start(channel, "LocateObjects", req)
    time.sleep(1.0)
    operations_grpc_pb2.OperationsStub(channel).CancelOperation(lro.CancelOperationRequest(name=op.name), timeout=5)
    op = harness.follow(channel, op, 120)
    meta = pb.LocateObjectsMetadata()
    op.metadata.Unpack(meta)
    assert op.error.code == code_pb2.CANCELLED and meta.info.state == common_pb2.OPERATION_STATE_CANCELLED
    assert _written(store, op) == []


# -- MapDetections --------------------------------------------------------------------------------------------
def _wall_scene() -> tuple[Views, Surface, tuple[float, float, float]]:
    lens = Intrinsics(640, 480, 480.0, 480.0, 320.0, 240.0)
    views = camera_line(12, start=np.array([-1.65, -3.0, 1.5]), step=np.array([0.3, 0.0, 0.0]),
                        target_offset=np.array([0.0, 3.0, 0.0]), lens=lens)
    v, f = wall_mesh()
    return views, Surface(v, f), (0.1, 1.4, 0.15)


def test_map_detections_end_to_end(start_service, channel_to, store) -> None:
    views, surface, square = _wall_scene()
    rng = np.random.default_rng(2)
    images = {}
    for k, image_id in enumerate(views.image_ids):
        ok, png = cv2.imencode(".png", cv2.cvtColor(render_wall(views, k, surface, square, rng=rng),
                                                    cv2.COLOR_RGB2BGR))
        images[image_id] = store.put_bytes(png.tobytes(), f"inputs/{image_id}.png", media_type="image/png",
                                           role="image")
    v, f = wall_mesh()
    mesh = store.put_bytes(mesh_ply(v, f, 7), "inputs/wall.ply", media_type="application/vnd.ply", role="mesh")
    gt = square_boxes(views, square, CORROSION)
    assert len(gt) >= 8
    det = gt.subset(np.arange(1, len(gt)))  # the detector missed the first view's box
    det.score[:] = 0.8
    false = Detections([len(views) - 1], [CORROSION], [[20.0, 20.0, 60.0, 60.0]], [0.9], ["false"])
    cloud, instances = _components(store, square)
    request = pb.MapDetectionsRequest(
        inspection=INSPECTION, request_id=str(uuid.uuid4()), cameras=_camera_set(views, images), surface=mesh,
        element_mesh=mesh, detections=_detection_set(views, Detections.concat([det, false])),
        ground_truth=_detection_set(views, gt, domain_pb2.DETECTION_SOURCE_GROUND_TRUTH),
        options=pb.MapDetectionsOptions(write_overlays=True), components_cloud=cloud, components=instances)
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)
    op = harness.follow(channel, _start(channel, "MapDetections", request), 180)
    assert op.HasField("response"), op.error
    resp = pb.MapDetectionsResponse()
    op.response.Unpack(resp)

    # Kept, added and removed exactly as Algorithm 1 says.
    (counts,) = [c for c in resp.prediction_counts if c.object_class == CORROSION]
    assert (counts.kept, counts.added, counts.removed) == (len(det), 1, 1)
    added = [d for im in resp.detections for d in im.detections
             if d.source == domain_pb2.DETECTION_SOURCE_ADDED_BY_MAPPING]
    assert len(added) == 1 and resp.detections[0].image_id == views.image_ids[0]
    (ev,) = [e for e in resp.evaluation if e.object_class == CORROSION]
    assert ev.ap_before < ev.ap_after_raw_ground_truth and ev.ap_after_raw_ground_truth > 0.95
    assert ev.raw_instances == len(gt)

    # One defect, its area from the photos within 10 %, on element 7, its outline in ENU and WGS84.
    (d,) = resp.defects
    assert abs(d.area_m2 - (2 * square[2]) ** 2) / (2 * square[2]) ** 2 < 0.10, d.area_m2
    assert d.element_id == "7" and d.outline.closed and len(d.outline.vertices) >= 4
    # On the component whose labelled points hold the stain (SegmentComponents' cloud and instances).
    assert d.component_id == "girder-002" and d.component_type == domain_pb2.COMPONENT_TYPE_GIRDER, d
    assert abs(d.centroid_enu.x - square[0]) < 0.02 and abs(d.centroid_enu.z - square[1]) < 0.02
    assert abs(d.surface_normal.y) > 0.99 and d.centroid_wgs84.latitude_deg != 0
    doc = json.loads(store.get_bytes(resp.defects_json.key))
    assert doc["defects"][0]["measured_from"] == "images" and doc["defects"][0]["component_id"] == "girder-002"
    assert json.loads(store.get_bytes(resp.defects_geojson.key))["features"][0]["geometry"]["type"] == "Polygon"
    assert json.loads(store.get_bytes(resp.evaluation_json.key))["classes"]
    assert len(resp.overlays) == len(views) and store.get_bytes(resp.overlays[0].key)[:4] == b"\x89PNG"
    assert not resp.image_errors


def _components(store, square: tuple) -> tuple[common_pb2.ArtifactRef, common_pb2.ArtifactRef]:
    """A labelled cloud of the wall as SegmentComponents writes it: a deck left of x = square - 1 m, the
    girder holding the stain right of it, unlabelled points beyond x = square + 1.5 m."""
    from bridgeinspect.mapper.segmenting import labelled_ply

    gx, gz = np.meshgrid(np.arange(-10.0, 10.0, 0.05), np.arange(-2.0, 5.0, 0.05))
    pts = np.column_stack([gx.ravel(), np.zeros(gx.size), gz.ravel()])
    inst = np.where(pts[:, 0] < square[0] - 1.0, 0, np.where(pts[:, 0] < square[0] + 1.5, 1, -1))
    cls = np.where(inst == 0, domain_pb2.COMPONENT_TYPE_DECK, domain_pb2.COMPONENT_TYPE_GIRDER)
    normals = np.tile([0.0, -1.0, 0.0], (len(pts), 1))
    ply = labelled_ply(pts, normals, cls, inst, np.zeros(len(pts), np.int64))
    doc = {"instances": [{"instance_id": "deck-001", "type": "deck"}, {"instance_id": "girder-002", "type": "girder"}]}
    return (store.put_bytes(ply, "inputs/components_cloud.ply", media_type="application/vnd.ply", role="components_cloud"),
            store.put_bytes(json.dumps(doc).encode(), "inputs/components.json", media_type="application/json",
                            role="components"))


def test_map_detections_refuses_what_is_not_a_mesh(start_service, channel_to, store) -> None:
    views, _, square = _wall_scene()
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)
    junk = store.put_bytes(b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n",
                           "inputs/junk.ply", media_type="application/vnd.ply", role="mesh")
    gt = square_boxes(views, square, CORROSION)
    req = pb.MapDetectionsRequest(inspection=INSPECTION, cameras=_camera_set(views), surface=junk,
                                  detections=_detection_set(views, gt))
    op = harness.follow(channel, _start(channel, "MapDetections", req), 60)
    assert op.error.code == code_pb2.INVALID_ARGUMENT and _op_fields(op) == ["surface"], op.error
    assert "inputs/junk.ply" in op.error.message and _written(store, op) == []
    _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, _start, channel, "MapDetections",
                                        pb.MapDetectionsRequest(inspection=INSPECTION, cameras=_camera_set(views),
                                                                surface=junk))
    assert fields == ["detections"]
    # A labelled cloud without its instances (or the reverse) is refused before anything runs.
    _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, _start, channel, "MapDetections",
                                        pb.MapDetectionsRequest(inspection=INSPECTION, cameras=_camera_set(views),
                                                                surface=junk, detections=_detection_set(views, gt),
                                                                components_cloud=junk))
    assert fields == ["components"]
    # Instances that are not components.json: the operation fails naming the field, nothing written.
    bad = store.put_bytes(b"{}", "inputs/not_components.json", media_type="application/json", role="components")
    v, f = wall_mesh()
    mesh = store.put_bytes(mesh_ply(v, f, 7), "inputs/wall2.ply", media_type="application/vnd.ply", role="mesh")
    cloud, _ = _components(store, square)
    req = pb.MapDetectionsRequest(inspection=INSPECTION, cameras=_camera_set(views), surface=mesh,
                                  detections=_detection_set(views, gt), components_cloud=cloud, components=bad)
    op = harness.follow(channel, _start(channel, "MapDetections", req), 60)
    assert op.error.code == code_pb2.INVALID_ARGUMENT and _op_fields(op) == ["components"], op.error
    assert _written(store, op) == []
