"""Tests of the digital twin and capture simulation (small images, fast)."""

from __future__ import annotations

import hashlib
import json
from datetime import datetime

import numpy as np
import pytest

from bridgeinspect.quality_sim.datasets import generate, splice_plate_poses
from bridgeinspect.quality_sim.render.cameras import camera_from_preset, look_at
from bridgeinspect.quality_sim.render.exif import exif_bytes, jpeg_bytes, read_exif
from bridgeinspect.quality_sim.render.labels import frame_labels, rle_decode, rle_encode
from bridgeinspect.quality_sim.render.raycaster import Renderer, RenderSettings
from bridgeinspect.quality_sim.twin.bridges import Bridge, build_bridge, preset
from bridgeinspect.quality_sim.twin.groundtruth import ground_truth_document
from bridgeinspect.quality_sim.twin.meshing import read_ply_face_ids, write_ply


@pytest.fixture(scope="module")
def bench_bridge() -> Bridge:
    return build_bridge(preset("benchmark-35"), seed=3)


@pytest.fixture(scope="module")
def renderer(bench_bridge: Bridge) -> Renderer:
    return Renderer(bench_bridge)


def test_benchmark_connection_has_35_bolts_one_missing(bench_bridge) -> None:
    conn = next(c for c in bench_bridge.connections if c.kind == "web_splice")
    bolts = [bench_bridge.bolts[i] for i in conn.bolt_ids]
    assert len(bolts) == 35
    assert sum(not b.present for b in bolts) == 1


def test_same_seed_same_ground_truth_and_images(tmp_path) -> None:
    a = generate("splice-plate", tmp_path / "a", seed=5, small=True)
    b = generate("splice-plate", tmp_path / "b", seed=5, small=True)
    assert (a / "ground_truth.json").read_text() == (b / "ground_truth.json").read_text()
    ha = [hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((a / "images").glob("*.jpg"))]
    hb = [hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted((b / "images").glob("*.jpg"))]
    assert len(ha) == 8 and ha == hb
    other = ground_truth_document(build_bridge(preset("benchmark-35"), seed=6))
    assert json.dumps(other["defects"]) != json.dumps(json.loads((a / "ground_truth.json").read_text())["defects"])


def test_visible_bolt_centres_project_into_their_boxes(bench_bridge, renderer) -> None:
    cam = camera_from_preset("generic", width=320, height=240)
    poses = splice_plate_poses(bench_bridge, count=12)
    checked = 0
    for pose in poses[::3]:
        frame = renderer.render(cam, pose, RenderSettings(antialias=False, noise=0.0))
        for inst in frame_labels(bench_bridge, cam, pose, frame):
            if inst.kind != "bolt" or inst.visible_fraction < 0.9:
                continue
            uv = cam.project(pose.to_camera(bench_bridge.bolts[inst.object_id].centre[None]))[0]
            x0, y0, x1, y1 = inst.bbox
            assert x0 - 1 <= uv[0] <= x1 + 1 and y0 - 1 <= uv[1] <= y1 + 1
            checked += 1
    assert checked >= 20


def test_depth_map_agrees_with_mesh(bench_bridge, renderer) -> None:
    cam = camera_from_preset("phantom4pro", width=160, height=120)
    pose = splice_plate_poses(bench_bridge, count=8)[3]
    frame = renderer.render(cam, pose, RenderSettings(antialias=False, noise=0.0))
    rng = np.random.default_rng(0)
    v, u = np.nonzero(np.isfinite(frame.depth))
    pick = rng.choice(len(u), 50, replace=False)
    # back-project with the distortion model, cast independently, compare
    dirs = cam.pixel_rays(np.stack([u[pick], v[pick]], 1).astype(float))
    hits = renderer.cast(pose.centre, (dirs @ pose.R).astype(np.float32))
    z = hits.t * dirs[:, 2]
    assert np.allclose(z, frame.depth[v[pick], u[pick]], atol=1e-3)
    # and a depth pixel's 3D point projects back to the same pixel
    p = pose.centre + (dirs @ pose.R) * hits.t[:, None]
    uv = cam.project(pose.to_camera(p))
    assert np.abs(uv - np.stack([u[pick], v[pick]], 1)).max() < 0.05


def test_exif_round_trip() -> None:
    cam = camera_from_preset("phantom4pro", width=64, height=48)
    taken = datetime(2025, 6, 1, 10, 0, 3, 250000)
    data = jpeg_bytes(np.zeros((48, 64, 3), np.uint8), exif_bytes(camera=cam, latitude=-33.81661234, longitude=150.87101234, altitude=41.237, taken=taken))
    rec = read_exif(data)
    assert (rec.make, rec.model) == ("DJI", "FC6310")
    assert rec.focal_length_mm == pytest.approx(8.8)
    assert rec.latitude == pytest.approx(-33.81661234, abs=1e-8)
    assert rec.longitude == pytest.approx(150.87101234, abs=1e-8)
    assert rec.altitude == pytest.approx(41.237, abs=1e-3)
    assert rec.taken == taken


def test_bolt_behind_plate_has_no_label() -> None:
    bridge = build_bridge(preset("default"), seed=2)
    r = Renderer(bridge)
    conns = [c for c in bridge.connections if c.kind == "web_splice"]
    # two splices at the same station on neighbouring girders: look at the first through its web
    a, b = conns[0], conns[1]
    eye = a.centre + a.normal * 2.0
    pose = look_at(eye, b.centre)
    cam = camera_from_preset("generic", width=320, height=240)
    frame = r.render(cam, pose, RenderSettings(antialias=False, noise=0.0))
    hidden = set(b.bolt_ids)
    pc = pose.to_camera(np.array([bridge.bolts[i].centre for i in hidden]))
    uv = cam.project(pc)
    assert ((uv[:, 0] > 0) & (uv[:, 0] < 320) & (uv[:, 1] > 0) & (uv[:, 1] < 240)).sum() > 5  # in the frame...
    labelled = {i.object_id for i in frame_labels(bridge, cam, pose, frame) if i.kind == "bolt"}
    assert labelled & set(a.bolt_ids)  # the near ones are labelled
    assert not labelled & hidden  # ...but the ones behind the web are not


def test_missing_bolt_is_an_open_hole(bench_bridge, renderer) -> None:
    missing = [b for b in bench_bridge.bolts if not b.present]
    present = [b for b in bench_bridge.bolts if b.present][:5]
    for b in missing + present:
        o = b.centre + b.axis * 0.5
        hit = renderer.cast(o[None], (-b.axis)[None].astype(np.float32))
        t = float(hit.t[0])
        through = not np.isfinite(t) or t > 0.5 + b.grip + 0.05
        assert through == (not b.present)


def test_ply_keeps_face_element_ids(tmp_path, bench_bridge) -> None:
    write_ply(bench_bridge.mesh, tmp_path / "m.ply")
    v, f, e = read_ply_face_ids(tmp_path / "m.ply")
    assert f.shape == bench_bridge.mesh.faces.shape and np.array_equal(e, bench_bridge.mesh.element_ids)


def test_rle_round_trip() -> None:
    m = np.zeros((7, 9), bool)
    m[2:5, 3:8] = True
    m[0, 0] = True
    assert np.array_equal(rle_decode(rle_encode(m)), m)


def test_georeference_round_trip(bench_bridge) -> None:
    g = bench_bridge.params.georef
    p = np.array([[10.0, -20.0, 5.0], [0.0, 0.0, 0.0]])
    assert np.allclose(g.geodetic_to_enu(g.enu_to_geodetic(p)), p, atol=1e-6)
    assert np.allclose(g.enu_to_geodetic(np.zeros(3))[0], [g.latitude_deg, g.longitude_deg, g.height_m], atol=1e-9)


def test_point_cloud_sees_only_what_the_cameras_see(tmp_path, bench_bridge, renderer) -> None:
    from bridgeinspect.quality_sim.pointclouds import read_ply, sample_point_cloud, write_ply

    cam = camera_from_preset("generic", width=320, height=240)
    poses = splice_plate_poses(bench_bridge, count=8)
    pc = sample_point_cloud(bench_bridge, cam, poses, density=8000.0, noise_m=0.0005, outlier_fraction=0.02, seed=1, renderer=renderer, max_range_m=2.5)
    assert len(pc) > 3000
    assert abs(pc.outlier.mean() - 0.02) < 0.005
    assert (pc.element_id[pc.outlier] == -1).all() and (pc.element_id[~pc.outlier] >= 0).all()
    conn = next(c for c in bench_bridge.connections if c.kind == "web_splice")
    n = conn.normal / np.linalg.norm(conn.normal)
    inl = ~pc.outlier
    on_conn = inl & (pc.element_id == conn.element_id)
    assert on_conn.sum() > 500
    assert ((pc.normals[on_conn] @ n) < -0.9).sum() == 0  # the far plate's outer face is never seen
    bolts = {int(b) for b in pc.bolt_id[inl] if b >= 0}
    present = {i for i in conn.bolt_ids if bench_bridge.bolts[i].present}
    assert len(bolts & present) >= 30 and not bolts & (set(conn.bolt_ids) - present)
    # every inlier is in front of some camera and near the twin's surface (noise only)
    hit = renderer.cast(pc.points[inl][:200] + pc.normals[inl][:200] * 0.05, -pc.normals[inl][:200].astype(np.float32))
    assert np.median(np.abs(hit.t - 0.05)) < 0.002
    write_ply(pc, tmp_path / "pc.ply")
    back = read_ply(tmp_path / "pc.ply")
    assert np.array_equal(back.points, pc.points) and np.array_equal(back.bolt_id, pc.bolt_id)
    assert np.array_equal(back.colors, pc.colors) and np.array_equal(back.outlier, pc.outlier)
