"""RenderOrthoview end to end through the real mapper process on real MinIO and Zenoh: a wall with a rust square
photographed by a line of cameras, its elevation at a requested GSD with the square drawn where the photos show
it, every artifact written; bad inputs (zero extent, a missing surface, cameras that see nothing) fail naming the
field and write nothing."""

from __future__ import annotations

import io
import json
import uuid

import cv2
import grpc
import numpy as np
from google.rpc import code_pb2
from PIL import Image

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.storage import ArtifactStore
from bridgeinspect.mapper.cameras import Views
from bridgeinspect.mapper.synthetic import mesh_ply, render_wall, wall_mesh
from bridgeinspect.mapper.v1 import mapper_pb2 as pb
from tests.contract import harness
from tests.contract.mapper.test_mapper_contract import (
    INSPECTION,
    _camera_set,
    _op_fields,
    _start,
    _wall_scene,
    _written,
)

ELEVATION = pb.OrthoviewSpec(view_id="wall", kind=pb.ORTHOVIEW_KIND_CUSTOM, direction=common_pb2.Vector3(y=1.0),
                             centre=common_pb2.Vector3(x=0.0, y=0.0, z=1.4), width_m=1.2, height_m=0.8,
                             gsd_mm_per_px=5.0)


def _inputs(store: ArtifactStore
            ) -> tuple[Views, tuple[float, float, float], pb.CameraSet, common_pb2.ArtifactRef]:
    views, surface, square = _wall_scene()
    rng = np.random.default_rng(2)
    images = {}
    for k, image_id in enumerate(views.image_ids):
        ok, png = cv2.imencode(".png", cv2.cvtColor(render_wall(views, k, surface, square, rng=rng), cv2.COLOR_RGB2BGR))
        images[image_id] = store.put_bytes(png.tobytes(), f"inputs/{image_id}.png", media_type="image/png", role="image")
    v, f = wall_mesh()
    mesh = store.put_bytes(mesh_ply(v, f, 7), "inputs/wall.ply", media_type="application/vnd.ply", role="mesh")
    return views, square, _camera_set(views, images), mesh


def test_render_orthoview_end_to_end(start_service, channel_to, store) -> None:
    views, square, cams, mesh = _inputs(store)
    cx, cz, r = square
    outline = [common_pb2.Vector3(x=cx + a, y=0.0, z=cz + b) for a, b in ((-r, -r), (r, -r), (r, r), (-r, r))]
    defect = domain_pb2.Defect3D(defect_id="corrosion-0001", object_class=common_pb2.OBJECT_CLASS_CORROSION,
                                 outline=common_pb2.Polyline3D(vertices=outline, closed=True))
    req = pb.RenderOrthoviewRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()), surface=mesh, cameras=cams,
                                    views=[ELEVATION], defects=[defect])
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)
    op = harness.follow(channel, _start(channel, "RenderOrthoview", req), 180)
    assert op.HasField("response"), op.error
    resp = pb.RenderOrthoviewResponse()
    op.response.Unpack(resp)
    (view,) = resp.views
    assert (view.width_px, view.height_px) == (240, 160) and abs(view.gsd_mm_per_px - 5.0) < 1e-9
    assert view.coverage == 1.0 and len(view.source_image_ids) >= 2 and view.crs == "view-metric"
    o = np.array([view.origin_enu.x, view.origin_enu.y, view.origin_enu.z])
    assert np.allclose(o, [-0.6, 0.0, 1.8]) and abs(view.pixel_x_enu.x - 0.005) < 1e-12
    # The rust square in the orthophoto where the wall has it, and the drawn outline on it.
    rgba = np.array(Image.open(io.BytesIO(store.get_bytes(view.orthophoto.key))))
    assert rgba.shape == (160, 240, 4) and (rgba[:, :, 3] == 255).all()
    rust = rgba[:, :, 0].astype(int) - rgba[:, :, 2] > 55
    rows, cols = np.nonzero(rust)
    assert abs(cols.mean() + 0.5 - (cx + 0.6) / 0.005) < 1 and abs(rows.mean() + 0.5 - (1.8 - cz) / 0.005) < 1
    (a,) = view.annotations
    assert a.annotation_id == "corrosion-0001" and not a.occluded and len(a.outline_px) == 8
    assert abs(a.box.x_min_px - (cx - r + 0.6) / 0.005) < 1e-6
    for ref, magic in ((view.annotated, b"\x89PNG"), (view.depth, b"II*\x00")):
        assert store.get_bytes(ref.key)[:4] == magic
    depth = np.array(Image.open(io.BytesIO(store.get_bytes(view.depth.key))))
    assert depth.dtype == np.float32 and np.nanmax(np.abs(depth - depth[0, 0])) < 1e-4
    geo = json.loads(store.get_bytes(view.annotations_geojson.key))
    assert geo["features"][0]["geometry"]["type"] == "Polygon"
    assert len(store.get_bytes(view.world_file.key).split()) == 6
    meta = json.loads(store.get_bytes(view.metadata_json.key))
    assert meta["gsd_mm_per_px"] == 5.0 and meta["annotations"][0]["annotation_id"] == "corrosion-0001"
    assert not resp.image_errors


def test_render_orthoview_bad_inputs_write_nothing(start_service, channel_to, store) -> None:
    views, _, cams, mesh = _inputs(store)
    proc = start_service("mapper", "mapper")
    channel = channel_to(proc)
    base = pb.RenderOrthoviewRequest(inspection=INSPECTION, surface=mesh, cameras=cams, views=[ELEVATION])
    # Request rules: no views, no cameras for image texture, a negative width, two views of one id.
    for mutate, want in ((lambda r: r.ClearField("views"), "views"), (lambda r: r.ClearField("cameras"), "cameras"),
                         (lambda r: setattr(r.views[0], "width_m", -1.0), "views[0].width_m"),
                         (lambda r: r.views.append(ELEVATION), "views[1].view_id")):
        bad = pb.RenderOrthoviewRequest()
        bad.CopyFrom(base)
        mutate(bad)
        _, fields, _ = harness.expect_error(grpc.StatusCode.INVALID_ARGUMENT, _start, channel, "RenderOrthoview", bad)
        assert fields == [want], fields
    # A view of zero extent (a structure flat in the view), a missing surface, cameras that see nothing.
    flat = pb.RenderOrthoviewRequest()
    flat.CopyFrom(base)
    flat.views[0].CopyFrom(pb.OrthoviewSpec(view_id="side", kind=pb.ORTHOVIEW_KIND_CUSTOM,
                                            direction=common_pb2.Vector3(x=1.0), height_m=1.0))
    missing = pb.RenderOrthoviewRequest()
    missing.CopyFrom(base)
    missing.surface.key = "inputs/nowhere.ply"
    behind = pb.RenderOrthoviewRequest()
    behind.CopyFrom(base)
    behind.views[0].direction.y = -1.0  # the back of the wall: every camera is in front of it
    for req, code, field in ((flat, code_pb2.INVALID_ARGUMENT, "views[0].width_m"),
                             (missing, code_pb2.INVALID_ARGUMENT, "surface"),
                             (behind, code_pb2.FAILED_PRECONDITION, "cameras")):
        op = harness.follow(channel, _start(channel, "RenderOrthoview", req), 120)
        assert op.error.code == code and _op_fields(op) == [field], (field, op.error)
        assert _written(store, op) == []
