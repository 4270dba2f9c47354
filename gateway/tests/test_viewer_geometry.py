"""The viewer's pure code on plain arrays: octree, tiles, picking, camera models, measurements, PLY, timeline."""

from __future__ import annotations

import numpy as np
import pytest

from bridgeinspect.gateway import cameras, measurements, octree, picking, plyio, scene, timeline


def _plates(n: int, seed: int = 3) -> np.ndarray:
    """Points on two parallel 30 x 8 m plates 5 m apart, 2 mm noise."""
    rng = np.random.default_rng(seed)
    u = rng.random((n, 2))
    z = np.where(rng.random(n) < 0.5, 0.0, 5.0) + rng.normal(0, 0.002, n)
    return np.column_stack([u[:, 0] * 30, u[:, 1] * 8, z])


def test_octree_partitions_points_with_one_point_per_cell_above_the_leaves() -> None:
    pts = _plates(400_000)
    tree = octree.build_octree(pts, max_node_points=20_000)
    every = np.concatenate([n.indices for n in tree.nodes])
    assert len(every) == len(pts) and len(np.unique(every)) == len(pts)  # each point in exactly one node
    names = {n.name for n in tree.nodes}
    assert tree.nodes[0].name == "r" and all(n.name[:-1] in names for n in tree.nodes[1:])  # parents exist
    for node in tree.nodes:
        p = pts[node.indices]
        assert (p >= node.box_min - 1e-9).all() and (p <= node.box_min + node.size + 1e-9).all()
        has_children = any(m.name[:-1] == node.name for m in tree.nodes)
        if has_children:  # an inner node holds one point per grid cell
            cell = np.floor((p - node.box_min) / node.spacing).astype(np.int64)
            assert len(np.unique(cell, axis=0)) == len(p), node.name
        else:
            assert len(p) <= 20_000 and node.spacing <= node.size / 2**tree.grid_bits
    again = octree.build_octree(pts, max_node_points=20_000)
    assert all(np.array_equal(a.indices, b.indices) for a, b in zip(tree.nodes, again.nodes, strict=True))


def test_tile_round_trip_quantises_to_the_node_grid() -> None:
    pts = _plates(5000)
    lo, size = pts.min(axis=0), float(np.ptp(pts, axis=0).max())
    rgb = np.random.default_rng(0).integers(0, 255, (len(pts), 3)).astype(np.uint8)
    el = np.arange(len(pts)) % 70000 - 5  # negative and too-large ids become "none"
    data = octree.encode_tile(pts, lo, size, colors=rgb, elements=el)
    assert len(data) == len(pts) * octree.TILE_BYTES_PER_POINT
    back, el2, rgb2 = octree.decode_tile(data, len(pts), lo, size)
    assert np.abs(back - pts).max() <= size / octree.QMAX / 2 + 1e-12
    assert np.array_equal(rgb2, rgb)
    ok = (el >= 0) & (el < octree.NO_ELEMENT)
    assert np.array_equal(el2[ok], el[ok]) and (el2[~ok] == octree.NO_ELEMENT).all()


def test_cylinder_pick_lands_on_the_clicked_ray_not_on_the_nearest_sample() -> None:
    # A 20 mm grid on the plane z = 1 (coarse: the paper's first-hit pick would be off by up to 14 mm).
    g = np.arange(-0.5, 0.5, 0.02)
    xx, yy = np.meshgrid(g, g)
    plane = np.column_stack([xx.ravel(), yy.ravel(), np.ones(xx.size)])
    behind = plane - [0, 0, 0.5]  # a second surface behind must not win
    pts = np.vstack([behind, plane])
    ray = picking.Ray.of([0.013, -0.007, 3.0], [0.0, 0.0, -1.0])
    hit = picking.pick_points(pts, ray, r0=0.03, slope=0.0)
    assert hit is not None and hit.method == "plane"
    assert np.allclose(hit.position, [0.013, -0.007, 1.0], atol=1e-9)
    assert np.allclose(hit.normal, [0, 0, 1])
    first = picking.pick_points(pts, ray, r0=0.03, slope=0.0, refine=False)  # the paper's pick
    assert first is not None and first.method == "first_hit"
    assert np.linalg.norm(first.position[:2] - [0.013, -0.007]) > 0.001
    # A tilted plane: the intersection is still on the ray, at the plane's depth.
    tilted = plane.copy()
    tilted[:, 2] = 1.0 + 0.5 * tilted[:, 0]
    hit = picking.pick_points(tilted, picking.Ray.of([0.1, 0.05, 3.0], [0, 0, -1]), r0=0.0, slope=0.02)
    assert hit is not None and abs(hit.position[2] - 1.05) < 1e-9
    assert picking.pick_points(pts, picking.Ray.of([5, 5, 3], [0, 0, -1]), r0=0.01, slope=0) is None
    # One point in the volume: no plane, so the depth of that point on the clicked ray.
    lone = picking.pick_points(plane[:1] + [0.004, 0, 0], picking.Ray.of(plane[0] + [0, 0, 2], [0, 0, -1]),
                               r0=0.01, slope=0.0)
    assert lone is not None and lone.method == "ray_depth" and np.allclose(lone.position, plane[0])


def test_ray_triangles_finds_the_nearest_face() -> None:
    v0 = np.array([[0, 0, 1.0], [0, 0, 2.0]])
    v1 = np.array([[1, 0, 1.0], [1, 0, 2.0]])
    v2 = np.array([[0, 1, 1.0], [0, 1, 2.0]])
    hit = picking.ray_triangles(picking.Ray.of([0.2, 0.2, 5], [0, 0, -1]), v0, v1, v2)
    assert hit is not None and hit[1] == 1 and abs(hit[0] - 3.0) < 1e-12
    assert picking.ray_triangles(picking.Ray.of([0.9, 0.9, 5], [0, 0, -1]), v0, v1, v2) is None


def _camera(centre: list[float], look: list[float], *, dist: tuple[float, ...] = (0.0,) * 8) -> cameras.CameraView:
    z = np.subtract(look, centre)
    z = z / np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0]) if abs(z[2]) < 0.99 else np.array([1.0, 0, 0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    r = np.vstack([x, y, z])
    return cameras.CameraView(image_id=f"c{centre}", image_key="", width=800, height=600, fx=700, fy=700, cx=400,
                              cy=300, rotation=r, translation=-r @ np.asarray(centre, float), dist=dist)


def test_camera_ray_undoes_distortion_and_photo_ranking_prefers_close_square_views() -> None:
    cam = _camera([0, -4, 0], [0, 0, 0], dist=(-0.12, 0.05, 0.001, -0.0005, 0.01, 0, 0, 0))
    p = np.array([[0.7, 0.3, -0.4]])
    (uv,), _ = cam.project(p)
    ray = cam.ray(float(uv[0]), float(uv[1]))
    closest = ray.origin + ((p[0] - ray.origin) @ ray.direction) * ray.direction
    assert np.linalg.norm(closest - p[0]) < 1e-7
    near = _camera([0, -3, 0], [0, 0, 0])
    far = _camera([0, -9, 0], [0, 0, 0])
    oblique = _camera([3, -3, 0], [0, 0, 0])
    behind = _camera([0, 3, 0], [0, 0, 0])  # sees the surface from its back
    hits = cameras.photos_seeing(np.zeros(3), [far, oblique, behind, near], normal=np.array([0, -1.0, 0]))
    assert [h.camera for h in hits] == [near, oblique, far]
    assert hits[0].gsd_m == pytest.approx(3 / 700) and hits[0].angle_deg == pytest.approx(0, abs=1e-6)
    assert hits[1].angle_deg == pytest.approx(45.0) and hits[0].classes() == ("satisfactory", "satisfactory")
    assert cameras.photos_seeing(np.zeros(3), [near], visible=lambda c, q: False) == []
    unoriented = cameras.photos_seeing(np.zeros(3), [behind, near], normal=np.array([0, 1.0, 0]), oriented=False)
    assert {h.camera.image_id for h in unoriented} == {behind.image_id, near.image_id}


def test_colmap_models_and_ground_truth_documents() -> None:
    doc = {"cameras": [{"camera_id": "c", "model": "OPENCV", "width": 640, "height": 480,
                        "params": [500, 510, 320, 240, -0.1, 0.01, 0.001, 0.002]}],
           "images": [{"image_id": "a", "file": "a.jpg", "camera_id": "c", "rotation_matrix": np.eye(3).tolist(),
                       "translation": [0, 0, 2]}]}
    (view,) = cameras.from_sfm(doc, lambda f: f"k/{f}")
    assert (view.fx, view.fy, view.dist[:4], view.image_key) == (500, 510, (-0.1, 0.01, 0.001, 0.002), "k/a.jpg")
    assert np.allclose(view.centre, [0, 0, -2])
    with pytest.raises(ValueError):
        cameras.from_sfm({**doc, "cameras": [{**doc["cameras"][0], "model": "FISHEYE"}]}, str)


def test_measurements_are_exact_on_known_shapes() -> None:
    square = [[0, 0, 5], [2, 0, 5], [2, 3, 5], [0, 3, 5]]
    assert measurements.measure("area", square) == pytest.approx(6.0)
    tilted = np.array(square, float) @ np.array([[1, 0, 0], [0, 0.6, 0.8], [0, -0.8, 0.6]]) + 1000.0
    assert measurements.measure("area", tilted) == pytest.approx(6.0)
    assert measurements.measure("polyline", square) == pytest.approx(7.0)
    assert measurements.measure("distance", square[:2]) == pytest.approx(2.0)
    with pytest.raises(ValueError):
        measurements.measure("distance", square[:3])


def test_ply_reader_and_mesh_payload() -> None:
    ascii_ply = (b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 b"property uchar red\nproperty uchar green\nproperty uchar blue\n"
                 b"element face 1\nproperty list uchar int vertex_indices\nproperty int element_id\nend_header\n"
                 b"10 0 0 255 0 0\n11 0 0 0 255 0\n10 1 0 0 0 255\n3 0 1 2 7\n")
    parsed = plyio.read_ply(ascii_ply)
    assert parsed["face"]["vertex_indices"].tolist() == [[0, 1, 2]] and parsed["face"]["element_id"][0] == 7
    vert = np.zeros(3, [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    vert["x"] = [10, 11, 10]
    vert["y"] = [0, 0, 1]
    face = np.zeros(1, [("n", "u1"), ("v", "<i4", (3,)), ("e", "<i4")])
    face["n"], face["v"], face["e"] = 3, [[0, 1, 2]], 7
    binary = (b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
              b"property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\n"
              b"property list uchar int vertex_indices\nproperty int element_id\nend_header\n"
              + vert.tobytes() + face.tobytes())
    for data in (ascii_ply, binary):
        out = scene.mesh_binary(data)
        assert out[:8] == scene.MESH_MAGIC
        n = int.from_bytes(out[8:12], "little")
        import json

        head = json.loads(out[12:12 + n])
        assert head["faces"] == 1 and head["offset"] == [10, 0, 0] and head["has_elements"]
        tri = np.frombuffer(out, "<f4", 9, 12 + n).reshape(3, 3)
        assert np.allclose(tri, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    with pytest.raises(ValueError):
        plyio.read_ply(b"not a ply")


def test_timeline_marks_new_unchanged_and_grown() -> None:
    old = [timeline.Finding("h1", "missing_bolt", "OBJECT_CLASS_MISSING_BOLT", (1, 0, 0), 0.022),
           timeline.Finding("d1", "defect", "OBJECT_CLASS_SPALL", (5, 0, 0), 0.10)]
    new = [timeline.Finding("h1b", "missing_bolt", "OBJECT_CLASS_MISSING_BOLT", (1.004, 0, 0), 0.022),
           timeline.Finding("d1b", "defect", "OBJECT_CLASS_SPALL", (5.05, 0, 0), 0.16),
           timeline.Finding("d2", "defect", "OBJECT_CLASS_CRACK", (5.0, 0, 0), 0.3),
           timeline.Finding("h2", "missing_bolt", "OBJECT_CLASS_MISSING_BOLT", (1.2, 0, 0), 0.022)]
    marks = {m["finding_id"]: m["change"] for m in timeline.compare(new, old)}
    assert marks == {"h1b": "unchanged", "d1b": "grown", "d2": "new", "h2": "new"}


def test_scene_layers_from_contract_documents() -> None:
    from bridgeinspect.common.v1 import common_pb2
    from bridgeinspect.gateway.inventory import Inventory

    plan = {"missions": [{"mission_id": "m-1", "surface": "CAPTURE_SURFACE_BOTTOM", "first_waypoint_index": 0,
                          "waypoint_count": 3, "battery_fraction": 0.4}],
            "waypoints": [{"index": i, "mission_id": "m-1", "take_photo": i != 1,
                           "position_enu": {"x": float(i), "y": 2.0, "z": 3.0}} for i in range(3)]}
    (m,) = scene.flight_plan_layer(plan)["missions"]
    assert m["path"] == [[0.0, 2.0, 3.0], [1.0, 2.0, 3.0], [2.0, 2.0, 3.0]] and len(m["photos"]) == 2
    holes = scene.missing_bolts_layer({"missing_bolts": [{"missing_bolt_id": "c/hole-1", "position_enu": {"x": 1},
                                                          "cycle": {"vertices": [{"x": 1, "y": 0.01}]}}],
                                       "anomalies": [{"missing_bolt_id": "c/hole-2"}]})
    assert [h["kind"] for h in holes["items"]] == ["missing_bolt", "anomaly"]
    assert holes["items"][0]["position"] == [1.0, 0.0, 0.0] and holes["items"][0]["cycle"] == [[1.0, 0.01, 0.0]]
    inv = Inventory("tenants/t/bridges/b/inspections/i")
    inv.add(common_pb2.ArtifactRef(key="tenants/t/bridges/b/inspections/i/quality-sim/op/sampled_cloud.ply",
                                   role="sampled_cloud", size_bytes=10))
    layers = {entry["id"]: entry for entry in scene.manifest(inv)["layers"]}
    assert layers["cloud"]["available"] and layers["cloud"]["artifacts"][0]["display_name"] == "sampled_cloud.ply"
    assert not layers["defects"]["available"] and "map_detections" in layers["defects"]["reason"]
