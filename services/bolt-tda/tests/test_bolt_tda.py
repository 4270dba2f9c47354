"""Tests of the bolt-tda algorithms on synthetic connections (no network). Lengths in metres."""

from __future__ import annotations

import json

import numpy as np
import pytest
from synthetic_connections import (
    BENCHMARK_POINTS_DENSE,
    BENCHMARK_POINTS_SPARSE,
    benchmark_connection,
    random_connection,
    sample_connection,
)

from bridgeinspect.bolt_tda.bolt_grid import classify_holes, fit_grid
from bridgeinspect.bolt_tda.connections import (
    AnalysisOptions,
    analyse_connection,
    split_into_plates,
)
from bridgeinspect.bolt_tda.cycles import shortest_cycle
from bridgeinspect.bolt_tda.entropy import (
    calibrated_threshold,
    entropy_contributions,
    persistent_entropy,
    significant,
)
from bridgeinspect.bolt_tda.exports import cycles_to_geojson, cycles_to_ply, result_to_dict
from bridgeinspect.bolt_tda.homology import alpha_h1
from bridgeinspect.bolt_tda.parallel import analyse_many
from bridgeinspect.bolt_tda.plots import barcode_png, persistence_diagram_png
from bridgeinspect.bolt_tda.pointcloud_io import read_point_cloud, write_ply
from bridgeinspect.bolt_tda.preprocessing import PointCloudError, fit_plane_ransac
from bridgeinspect.bolt_tda.robustness import robustness_study


@pytest.mark.parametrize("n_points", [BENCHMARK_POINTS_DENSE, BENCHMARK_POINTS_SPARSE])
@pytest.mark.parametrize("complex_name", ["alpha2d", "alpha3d"])
def test_benchmark_finds_exactly_the_missing_bolt(n_points: int, complex_name: str) -> None:
    c = benchmark_connection(n_points=n_points)
    r = analyse_connection(c.points, connection_id="bench", options=AnalysisOptions(complex=complex_name))
    assert len(r.missing_bolts) == 1
    hole = r.missing_bolts[0]
    assert np.linalg.norm(hole.position_enu - c.missing_centres[0]) < 0.005
    assert 0.018 < hole.hole_diameter_m < 0.030
    assert hole.entropy_contribution > r.threshold.entropy
    assert r.grid_shape == (5, 7) and len(r.present_bolts_enu) == 34
    assert hole.grid_site is not None and hole.kind == "missing_bolt"


@pytest.mark.parametrize("n_points", [BENCHMARK_POINTS_DENSE, BENCHMARK_POINTS_SPARSE])
def test_intact_benchmark_reports_none(n_points: int) -> None:
    c = benchmark_connection(n_points=n_points, intact=True)
    r = analyse_connection(c.points)
    assert r.missing_bolts == []
    assert len(r.present_bolts_enu) == 35


def test_random_connections_recall_and_precision() -> None:
    tp = fp = fn = 0
    for seed in range(12):
        c = random_connection(seed)
        found = np.array([h.position_enu for h in analyse_connection(c.points).missing_bolts]).reshape(-1, 3)
        hit = [np.linalg.norm(found - m, axis=1).min() < 0.01 if len(found) else False for m in c.missing_centres]
        tp += sum(hit)
        fn += len(hit) - sum(hit)
        fp += len(found) - sum(hit)
    assert tp / (tp + fn) >= 0.95 and tp / (tp + fp) >= 0.95


def test_persistent_entropy_equations() -> None:
    lt = np.array([1.0, 1.0, 2.0])
    p = lt / 4
    assert persistent_entropy(lt) == pytest.approx(-(p * np.log(p)).sum())
    assert persistent_entropy(np.ones(8)) == pytest.approx(np.log(8))
    assert entropy_contributions(lt)[2] == pytest.approx(-0.5 * np.log(0.5))


def test_calibrated_threshold_rule() -> None:
    rng = np.random.default_rng(1)
    noise = rng.exponential(0.0005, 2000)
    lt = np.concatenate([noise, [0.009]])
    th = calibrated_threshold(lt, min_hole_radius_m=0.0105, spacing_m=0.003)
    assert th.expected_hole_lifetime_m == pytest.approx(0.009)
    assert th.lifetime_m == pytest.approx(0.5 * (np.quantile(lt, 0.99) + 0.009))
    assert th.entropy == pytest.approx(-th.probability * np.log(th.probability))
    sig = significant(lt, th)
    assert sig.sum() == 1 and sig[-1]
    # An entropy override inverts to the same lifetime threshold.
    th2 = calibrated_threshold(lt, min_hole_radius_m=0.0105, spacing_m=0.003, entropy_override=th.entropy)
    assert th2.lifetime_m == pytest.approx(th.lifetime_m, rel=1e-6)


def test_shortest_cycle_of_a_round_hole() -> None:
    rng = np.random.default_rng(3)
    g = np.stack(np.meshgrid(np.arange(-0.06, 0.06, 0.003), np.arange(-0.06, 0.06, 0.003)), -1).reshape(-1, 2)
    g = g + rng.uniform(-0.0008, 0.0008, g.shape)
    centre = np.array([0.005, -0.004])
    pts = g[np.linalg.norm(g - centre, axis=1) > 0.012]
    dg = alpha_h1(pts, max_scale_m=0.02)
    f = int(np.argmax(dg.lifetimes_m))
    assert dg.deaths_m[f] == pytest.approx(0.012, abs=0.0015)
    cyc = shortest_cycle(dg, f, plane_uv=dg.points)
    assert cyc is not None
    assert np.linalg.norm(cyc.centre_uv - centre) < 0.0015
    assert cyc.diameter_m == pytest.approx(0.024, abs=0.003)
    assert np.all(np.linalg.norm(cyc.polygon_uv - centre, axis=1) > 0.0115)


def test_grid_with_a_whole_missing_middle_column() -> None:
    xs, ys = np.meshgrid([0.0, 0.08, 0.16, 0.24], [0.0, 0.08, 0.16])
    sites = np.column_stack([xs.ravel(), ys.ravel()])
    missing = sites[:, 0] == 0.08
    noise_void = np.array([[0.12, 0.04]])  # between bolts, not a site
    holes = np.vstack([sites[missing] + 0.002, noise_void])
    grid = fit_grid(sites[~missing], holes)
    assert grid.shape == (3, 4)
    kinds = [c.kind for c in classify_holes(grid, sites[~missing], holes)]
    assert kinds == ["missing_bolt"] * 3 + ["anomaly"]


def test_plane_fit_orients_normal_towards_bolt_heads() -> None:
    c = benchmark_connection(n_points=8000, intact=True)
    plane, _ = fit_plane_ransac(c.points)
    assert plane.normal @ c.plate_rotation[:, 2] > 0.999


def test_bad_input_names_the_connection_and_others_still_run() -> None:
    good = benchmark_connection(n_points=6000)
    with pytest.raises(PointCloudError, match="'empty-1'.*empty"):
        analyse_connection(np.zeros((0, 3)), connection_id="empty-1")
    nan = good.points.copy()
    nan[5, 1] = np.nan
    with pytest.raises(PointCloudError, match="'nan-1'.*not finite"):
        analyse_connection(nan, connection_id="nan-1")
    with pytest.raises(PointCloudError, match="'few-1'.*too few"):
        analyse_connection(good.points[:50], connection_id="few-1")
    regions = [("ok-a", good.points), ("nan-1", nan), ("few-1", good.points[:50]), ("ok-b", good.points)]
    res = {r.connection_id: r for r in analyse_many(regions, workers=2)}
    assert res["nan-1"].error and "nan-1" in res["nan-1"].error
    assert res["few-1"].error and "few-1" in res["few-1"].error
    assert len(res["ok-a"].missing_bolts) == 1 and len(res["ok-b"].missing_bolts) == 1


def test_split_whole_cloud_into_plates() -> None:
    plates = [
        sample_connection(rows=2, cols=3, missing=[k], n_points=4000, origin_m=np.array([5.0 * k, 0, 0]), seed=k)
        for k in range(3)
    ]
    cloud = np.concatenate([p.points for p in plates])
    regions = split_into_plates(cloud)
    assert len(regions) == 3
    found = []
    for idx in regions:
        found += [h.position_enu for h in analyse_connection(cloud[idx]).missing_bolts]
    truth = np.concatenate([p.missing_centres for p in plates])
    assert len(found) == 3
    assert all(np.linalg.norm(truth - f, axis=1).min() < 0.005 for f in found)


def test_point_cloud_io_round_trips(tmp_path) -> None:
    import laspy

    pts = benchmark_connection(n_points=3000).points
    write_ply(tmp_path / "a.ply", pts)
    assert np.allclose(read_point_cloud(tmp_path / "a.ply"), pts)
    np.savetxt(tmp_path / "a.xyz", pts)
    assert np.allclose(read_point_cloud(tmp_path / "a.xyz"), pts)
    (tmp_path / "a.pcd").write_text(
        "VERSION .7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3000\nHEIGHT 1\nPOINTS 3000\nDATA ascii\n"
        + "\n".join(" ".join(f"{v:.9f}" for v in p) for p in pts)
    )
    assert np.allclose(read_point_cloud(tmp_path / "a.pcd"), pts, atol=1e-8)
    hdr = laspy.LasHeader(point_format=3, version="1.2")
    hdr.scales, hdr.offsets = [1e-4] * 3, pts.min(axis=0)
    las = laspy.LasData(hdr)
    las.x, las.y, las.z = pts.T
    las.write(tmp_path / "a.laz")
    assert np.allclose(read_point_cloud(tmp_path / "a.laz"), pts, atol=1e-4)
    (tmp_path / "b.ply").write_text("this is not a point cloud")
    with pytest.raises(PointCloudError, match="b.ply"):
        read_point_cloud(tmp_path / "b.ply")


def test_exports_and_plots() -> None:
    c = benchmark_connection(n_points=6000)
    r = analyse_connection(c.points, connection_id="c1")
    holes = r.missing_bolts + r.anomalies
    ply = cycles_to_ply(holes).decode()
    nv = sum(len(h.polygon_enu) for h in holes)
    assert f"element vertex {nv}" in ply and f"element edge {nv}" in ply
    to_wgs = lambda enu: np.column_stack([150.0 + enu[:, 0] / 1e5, -33.0 + enu[:, 1] / 1e5, enu[:, 2]])  # noqa: E731
    gj = cycles_to_geojson(r.missing_bolts, to_wgs)
    ring = gj["features"][0]["geometry"]["coordinates"][0]
    assert ring[0] == ring[-1] and len(ring) == len(r.missing_bolts[0].polygon_enu) + 1
    json.dumps(result_to_dict(r))
    for png in (persistence_diagram_png(r), barcode_png(r)):
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000


def test_robustness_study_detects_per_level() -> None:
    c = benchmark_connection(n_points=BENCHMARK_POINTS_DENSE)
    levels = robustness_study(c.points, fractions=(1.0, 0.5), noise_levels_m=(0.0, 0.0005), reference_enu=c.missing_centres)
    assert len(levels) == 4
    assert all(lv.matches_reference for lv in levels)
