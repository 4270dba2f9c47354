"""Dense-cloud metrics against the splice-plate twin: accuracy (unsigned and signed distance to the true
surface), completeness over the plate face the cameras see, and whether the missing bolt's hole is a gap.

Used by the tests and by bench/bench_sfm.py. All geometry in the twin's local ENU metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np


@dataclass
class Truth:
    scene: object  # open3d RaycastingScene of the twin
    bridge: object
    centre: np.ndarray  # plate box centre (on the head-side face)
    axes: np.ndarray  # columns u, v, n (n towards the bolt heads and the cameras)
    half: np.ndarray  # half extents of the box along u, v
    missing: list  # the connection's missing bolts


@lru_cache(maxsize=1)
def splice_truth() -> Truth:
    import open3d as o3d

    from bridgeinspect.quality_sim.twin.bridges import build_bridge, preset
    from bridgeinspect.quality_sim.twin.connections import connection_box

    bridge = build_bridge(preset("benchmark-35"), 0)
    m = bridge.mesh
    mesh = o3d.t.geometry.TriangleMesh()
    mesh.vertex.positions = o3d.core.Tensor(np.asarray(m.vertices, np.float32))
    mesh.triangle.indices = o3d.core.Tensor(np.asarray(m.faces, np.int32))
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(mesh)
    conn = next(c for c in bridge.connections if c.kind == "web_splice")
    box = connection_box(conn, bridge.bolts, margin_m=0.06)
    missing = [bridge.bolts[i] for i in conn.bolt_ids if not bridge.bolts[i].present]
    return Truth(scene, bridge, box.centre, box.axes, box.half_extents[:2], missing)


def signed_distances(points: np.ndarray, truth: Truth) -> np.ndarray:
    """Distance to the true surface, positive in front of it (on the side its triangle normal faces)."""
    import open3d as o3d

    q = o3d.core.Tensor(points.astype(np.float32))
    ans = truth.scene.compute_closest_points(q)
    closest = ans["points"].numpy()
    normals = ans["primitive_normals"].numpy()
    d = points - closest
    dist = np.linalg.norm(d, axis=1)
    return dist * np.sign((d * normals).sum(1) + 1e-12)


def _plate_local(points: np.ndarray, truth: Truth) -> np.ndarray:
    return (points - truth.centre) @ truth.axes


def visible_face_samples(truth: Truth, centres: np.ndarray, *, step_m: float = 0.002, min_views: int = 2) -> np.ndarray:
    """Points of the true surface over the plate box (first hit along the plate normal from the camera side:
    plate face, bolt heads, washers), kept where at least `min_views` camera centres see them unoccluded."""
    import open3d as o3d

    u = np.arange(-truth.half[0], truth.half[0], step_m)
    v = np.arange(-truth.half[1], truth.half[1], step_m)
    uu, vv = np.meshgrid(u, v)
    local = np.column_stack([uu.ravel(), vv.ravel(), np.full(uu.size, 0.2)])
    origins = truth.centre + local @ truth.axes.T
    dirs = np.tile(-truth.axes[:, 2], (len(origins), 1))
    hit = truth.scene.cast_rays(o3d.core.Tensor(np.hstack([origins, dirs]).astype(np.float32)))["t_hit"].numpy()
    ok = hit < 0.35  # the face or what stands on it (bolt heads protrude up to ~40 mm), not the web behind a hole
    pts = origins[ok] + dirs[ok] * hit[ok, None]
    seen = np.zeros(len(pts), int)
    for c in centres:
        d = pts - c
        rng = np.linalg.norm(d, axis=1)
        rays = np.hstack([np.tile(c, (len(pts), 1)), d / rng[:, None]]).astype(np.float32)
        t = truth.scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy()
        seen += np.abs(t - rng) < 0.002
    return pts[seen >= min_views]


HOLE_R = 0.012  # M22: 24 mm hole


def _disc_count(points: np.ndarray, centre: np.ndarray, axis: np.ndarray, radius: float, front: float,
                back: float) -> int:
    d = points - centre
    along = d @ axis
    radial = np.linalg.norm(d - np.outer(along, axis), axis=1)
    return int(((radial < radius) & (along < front) & (along > -back)).sum())


def control_sites(truth: Truth, bolt: object) -> np.ndarray:
    """Plain plate face next to a bolt: the centres of the four bolt-grid cells around it (half the pitch
    from it along both plate axes), clear of every bolt head and washer, on the plate face."""
    conn = next(c for c in truth.bridge.connections if c.kind == "web_splice")
    local = _plate_local(np.array([truth.bridge.bolts[i].centre for i in conn.bolt_ids]), truth)
    us, vs = np.unique(np.round(local[:, 0], 4)), np.unique(np.round(local[:, 1], 4))
    pitch_u, pitch_v = float(np.median(np.diff(us))), float(np.median(np.diff(vs)))
    c = _plate_local(np.asarray(bolt.centre)[None], truth)[0]
    sites = [c + [su * pitch_u / 2, sv * pitch_v / 2, 0.0] for su in (-1, 1) for sv in (-1, 1)]
    return truth.centre + np.array(sites) @ truth.axes.T


def hole_check(points: np.ndarray, truth: Truth) -> list[dict]:
    """Per missing bolt: dense points inside its hole (radius 0.8 x hole radius, from 5 mm in front of the plate
    face to the far side of the splice) against (a) the points expected there from the cloud's density on the
    plate face around it (an annulus 30-60 mm from the bolt axis) and (b) the same disc count at control sites
    on the plain plate face beside it (the four bolt-grid cell centres around the hole). The hole is a gap
    when it holds at most a tenth of either."""
    out = []
    for b in truth.missing:
        axis = b.axis / np.linalg.norm(b.axis)
        d = points - b.centre
        along = d @ axis
        radial = np.linalg.norm(d - np.outer(along, axis), axis=1)
        r = 0.8 * HOLE_R
        inside = int(((radial < r) & (along < 0.005) & (along > -b.grip - 0.005)).sum())
        ring = (radial > 0.030) & (radial < 0.060) & (np.abs(along) < 0.004)
        density = ring.sum() / (np.pi * (0.060**2 - 0.030**2))
        expected = density * np.pi * r**2
        controls = [_disc_count(points, s, axis, r, 0.005, b.grip + 0.005) for s in control_sites(truth, b)]
        control = float(np.median(controls))
        out.append({"bolt_id": int(b.id), "points_in_hole": inside, "expected_if_solid": float(expected),
                    "control_discs": controls, "hole_over_control": inside / control if control else None,
                    "gap": bool(expected >= 10 and control >= 10 and inside <= 0.1 * expected
                                and inside <= 0.1 * control)})
    return out


def refit_to_truth(points: np.ndarray, *, iterations: int = 6, max_distance_m: float = 0.01,
                   sample: int = 400_000) -> tuple[np.ndarray, dict]:
    """A diagnostic, not the acceptance: the cloud after a similarity ICP onto the true surface (closest points
    within max_distance_m), and that similarity's size. What remains is stereo error; what it removes is the
    error of aligning the reconstruction to the twin by its camera centres."""
    from bridgeinspect.sfm.georegistration import umeyama

    truth = splice_truth()
    import open3d as o3d

    rng = np.random.default_rng(0)
    sub = points[rng.choice(len(points), min(sample, len(points)), replace=False)]
    total = None
    for _ in range(iterations):
        closest = truth.scene.compute_closest_points(o3d.core.Tensor(sub.astype(np.float32)))["points"].numpy().astype(float)
        ok = np.linalg.norm(sub - closest, axis=1) < max_distance_m
        t = umeyama(sub[ok], closest[ok])
        sub = t.apply(sub)
        total = t if total is None else type(t)(t.scale * total.scale, t.rotation @ total.rotation,
                                                 t.scale * t.rotation @ total.translation + t.translation)
    moved = total.apply(points)
    centre = points.mean(0)
    info = {"scale_ppm": (total.scale - 1) * 1e6,
            "rotation_deg": float(np.degrees(np.arccos(np.clip((np.trace(total.rotation) - 1) / 2, -1, 1)))),
            "shift_at_centroid_mm": float(np.linalg.norm(total.apply(centre[None])[0] - centre) * 1000)}
    return moved, info


def accuracy_curve(points: np.ndarray) -> dict:
    dist = np.abs(signed_distances(points, splice_truth()))
    return {f"{mm}mm": float((dist < mm / 1000).mean()) for mm in (1, 2, 3, 5, 10, 20)}


def dense_metrics(points: np.ndarray, centres: np.ndarray) -> dict:
    """Accuracy curve, signed offset, completeness over the plate face the cameras see, hole check."""
    from scipy.spatial import cKDTree

    truth = splice_truth()
    sd = signed_distances(points, truth)
    dist = np.abs(sd)
    curve = {f"{mm}mm": float((dist < mm / 1000).mean()) for mm in (1, 2, 3, 5, 10, 20)}
    local = _plate_local(points, truth)
    on_plate = (np.abs(local[:, 0]) < truth.half[0]) & (np.abs(local[:, 1]) < truth.half[1])
    face = visible_face_samples(truth, centres)
    near, _ = cKDTree(points).query(face, k=1) if len(points) else (np.full(len(face), np.inf), None)
    comp = {f"{mm}mm": float((near < mm / 1000).mean()) for mm in (1, 2, 5, 10)}
    return {"dense_points": int(len(points)), "accuracy_within_5mm": curve["5mm"], "accuracy_curve": curve,
            "median_error_mm": float(np.median(dist) * 1000), "median_signed_error_mm": float(np.median(sd) * 1000),
            "plate_points": int(on_plate.sum()),
            "plate_accuracy_within_5mm": float((dist[on_plate] < 0.005).mean()) if on_plate.any() else 0.0,
            "plate_median_signed_error_mm": float(np.median(sd[on_plate]) * 1000) if on_plate.any() else 0.0,
            "completeness_5mm": comp["5mm"], "completeness_curve": comp, "face_samples": int(len(face)),
            "missing_bolt_holes": hole_check(points, truth)}
