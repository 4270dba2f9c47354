"""LocateObjects' library on synthetic cameras and bolt grids: intersection accuracy, association under grid
ambiguity, outliers, occlusion, connections and their grids."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic_scenes import BOLT, boxes_of, camera_line, grid_plate

from bridgeinspect.mapper.boxes import Detections
from bridgeinspect.mapper.cameras import Intrinsics, Views
from bridgeinspect.mapper.connections import build_connections, fit_grid
from bridgeinspect.mapper.intersection import adjust_point, fit_box, midpoint
from bridgeinspect.mapper.locate import LocateOptions, locate_objects

LENS = Intrinsics(1024, 768, 700.0, 700.0, 512.0, 384.0, (-0.02, 0.01, 0.0005, -0.0003, 0.0, 0.0, 0.0, 0.0))
OPTS = LocateOptions(classes=(BOLT,), association_distance_m={BOLT: 0.02})


def _side_line(n: int = 12) -> Views:
    # Cameras 4 m in front of a plate (y = 0), 0.8 m apart along x, all looking straight at it.
    return camera_line(n, start=np.array([-4.0, -4.0, 1.0]), step=np.array([0.8, 0.0, 0.0]),
                       target_offset=np.array([0.0, 4.0, 0.0]), lens=LENS)


def test_projection_round_trip_with_distortion() -> None:
    views = _side_line(3)
    pts = np.array([[0.3, 0.0, 1.4], [-3.0, 0.0, 0.2], [-2.0, 0.0, 2.6]])
    v = np.array([1, 1, 2])
    uv, z = views.project(v, pts)
    o, d = views.rays(v, uv)
    back = o + d * (np.linalg.norm(pts - o, axis=1))[:, None]
    assert np.abs(back - pts).max() < 1e-6


def test_adjustment_recovers_a_point_and_its_uncertainty() -> None:
    rng = np.random.default_rng(0)
    views = _side_line(6)
    x = np.array([-1.5, 0.0, 1.1])
    v = np.arange(6)
    uv, _ = views.project(v, np.repeat(x[None], 6, 0))
    uv += rng.normal(0, 0.5, uv.shape)
    o, d = views.rays(v, uv)
    fit = adjust_point(views, v, uv, midpoint(o, d))
    err = np.linalg.norm(fit.point - x)
    sigma = np.sqrt(np.trace(fit.covariance))
    assert err < 0.01 and 0.5 * err < 3 * sigma  # a few mm at 4 m with 0.5 px noise; sigma of the right size
    assert fit.max_angle_deg > 30 and np.sqrt(np.mean(fit.residual_px**2)) < 1.0


def test_box_fit_recovers_extent() -> None:
    views = _side_line(6)
    x = np.array([-1.5, 0.0, 1.1])
    half = np.array([0.03, 0.02, 0.01])
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    # axes: u = x, v = z, n = -y (the box_frame of a normal towards the cameras)
    axes = np.column_stack([[1, 0, 0], [0, 0, 1], [0, -1, 0]]).astype(float)
    pts = x + corners @ axes.T
    boxes = []
    for k in range(6):
        uv, _ = views.project(np.full(8, k), pts)
        boxes.append([*uv.min(0), *uv.max(0)])
    got_axes, got_half, rms = fit_box(views, np.arange(6), np.array(boxes), x, np.array([0.0, -1.0, 0.0]))
    assert rms < 0.5
    assert np.allclose(np.abs(got_axes[:, 2]), [0, 1, 0], atol=1e-9)
    assert abs(got_half[0] - 0.03) < 0.003 and abs(got_half[1] - 0.02) < 0.003


@pytest.mark.parametrize("sigma_px", [0.3, 1.0])
def test_grid_of_bolts_located_one_to_one(sigma_px: float) -> None:
    rng = np.random.default_rng(1)
    views = _side_line(12)
    truth = grid_plate(9, 4, pitch=0.09, gauge=0.08, origin=np.array([0.0, 0.0, 0.6]))
    det = boxes_of(views, truth, 0.036, rng=rng, centre_sigma_px=sigma_px)
    res = locate_objects(views, det, OPTS)
    assert len(res.objects) == len(truth)
    err, hit = [], set()
    for o in res.objects:
        owners = det.truth[o.detections]
        assert len(set(owners.tolist())) == 1, "an object took boxes of two bolts"
        assert len(set(det.view[o.detections].tolist())) == len(o.detections), "two boxes of one image"
        hit.add(int(owners[0]))
        err.append(np.linalg.norm(o.centre - truth[owners[0]]))
    assert len(hit) == len(truth)
    assert np.median(err) < 0.004 * max(sigma_px, 0.5) / 0.5
    assert res.unassociated <= len(det) // 100 and res.rms_px < 2.5 * sigma_px


def test_false_boxes_are_left_unassociated_and_outliers_dropped() -> None:
    rng = np.random.default_rng(2)
    views = _side_line(12)
    truth = grid_plate(3, 5, pitch=0.09, gauge=0.08, origin=np.array([0.0, 0.0, 0.8]))
    det = boxes_of(views, truth, 0.036, rng=rng, centre_sigma_px=0.3)
    det.box[5] += 9.0  # one box 9 px off: an outlier of its object
    n_false = 60
    fv = rng.integers(0, len(views), n_false)
    fc = rng.uniform([50, 50], [974, 718], (n_false, 2))
    false = Detections(fv, np.full(n_false, BOLT), np.column_stack([fc - 5, fc + 5]), np.full(n_false, 0.5),
                       [f"false-{k}" for k in range(n_false)])
    res = locate_objects(views, Detections.concat([det, false]), OPTS)
    assert len(res.objects) == len(truth)
    owned = np.concatenate([o.detections for o in res.objects])
    assert (owned < len(det)).all(), "a false box joined an object"
    assert 5 not in owned.tolist(), "the 9 px outlier stayed an inlier"
    assert res.unassociated >= n_false + 1


def test_connections_and_grid_shape() -> None:
    rng = np.random.default_rng(3)
    web = grid_plate(9, 2, pitch=0.09, gauge=0.08, origin=np.array([0.0, 0.0, 0.6]))
    web = np.vstack([web, web + [0.18, 0.0, 0.0]])  # two groups either side of a joint: 9 x 4 lines
    web = np.delete(web, 7, axis=0)  # a missing bolt
    other = grid_plate(2, 2, pitch=0.075, gauge=0.075, origin=np.array([2.0, 0.0, 1.0]))
    pts = np.vstack([web, other]) + rng.normal(0, 0.002, (len(web) + len(other), 3))
    facing = np.tile([0.0, -1.0, 0.0], (len(pts), 1))
    conns = build_connections(pts, facing, link_m=0.2, margin_m=0.08)
    assert len(conns) == 2
    big = max(conns, key=lambda c: len(c.members))
    assert (big.grid.rows, big.grid.columns) == (9, 4)
    assert abs(big.grid.gauge_m - 0.09) < 0.005 and big.grid.rms_m < 0.006
    assert big.grid.empty_sites() and np.allclose(np.abs(big.normal), [0, 1, 0], atol=0.05)
    assert big.normal[1] < 0  # towards the cameras
    small = min(conns, key=lambda c: len(c.members))
    assert (small.grid.rows, small.grid.columns) == (2, 2)


def test_grid_on_a_rotated_horizontal_plate() -> None:
    # A flange splice seen from below: 4 rows across (gap over the web) x 6 columns along, turned 30 degrees.
    xs = np.array([0.045, 0.125, 0.205, 0.305, 0.385, 0.465])
    ys = np.array([-0.151, -0.071, 0.071, 0.151])
    pts = np.array([[x, y, 4.6] for y in ys for x in xs])
    a = np.radians(30)
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    grid = fit_grid(pts @ rot.T, np.array([0.0, 0.0, -1.0]))
    assert (grid.rows, grid.columns) == (4, 6) and grid.rms_m < 1e-6
    assert abs(abs(grid.column_axis @ (rot @ [1, 0, 0])) - 1) < 1e-6
