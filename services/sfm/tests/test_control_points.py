"""Ground control points on plain numbers and COLMAP's synthetic scenes (seeded): OpenDroneMap's gcp_list.txt,
weighted Umeyama, triangulation, and the fit that georeferences a model without GPS."""

from __future__ import annotations

import numpy as np
import pycolmap
import pytest

from bridgeinspect.sfm.control_points import ControlPoint, compose, fit_control, triangulate
from bridgeinspect.sfm.gcp_list import GcpListError, parse_gcp_list
from bridgeinspect.sfm.georegistration import Similarity, umeyama


def test_gcp_list_wgs84_and_utm() -> None:
    text = """WGS84
# lon lat h  x y image name
150.8710 -33.8166 30.0  100 200 a.jpg gcp1
150.8710 -33.8166 30.0  110 210 b.jpg gcp1
150.8712 -33.8167 31.5  50 60 a.jpg
"""
    pts = parse_gcp_list(text)
    assert [p.name for p in pts] == ["gcp1", "150.8712_-33.8167_31.5"]
    assert pts[0].latitude_deg == -33.8166 and pts[0].longitude_deg == 150.871 and pts[0].height_m == 30.0
    assert pts[0].observations == [("a.jpg", 100.5, 200.5), ("b.jpg", 110.5, 210.5)]  # ODM's pixel centres + 0.5
    # EPSG:32633 (UTM 33N): easting 500000 is the central meridian, 15 degrees east.
    utm = parse_gcp_list("EPSG:32633\n500000 5000000 100 1 2 c.jpg p\n")
    assert utm[0].longitude_deg == pytest.approx(15.0, abs=1e-9) and 45.0 < utm[0].latitude_deg < 45.2
    assert utm[0].height_m == pytest.approx(100.0)
    proj = parse_gcp_list("+proj=utm +zone=33 +datum=WGS84 +units=m +no_defs\n500000 5000000 100 1 2 c.jpg p\n")
    assert proj[0].latitude_deg == pytest.approx(utm[0].latitude_deg, abs=1e-9)


@pytest.mark.parametrize(("text", "why"), [
    ("", "empty"), ("NOT_A_CRS_9\n1 2 3 4 5 a.jpg\n", "unknown coordinate"),
    ("WGS84\n1 2 3 4 a.jpg\n", "line 2: expected"), ("WGS84\n1 2 x 4 5 a.jpg\n", "numbers"),
    ("WGS84\n-33.8 150.8 3 4 5 a.jpg\n", "longitude first"),
    ("WGS84\n1 2 3 4 5 a.jpg p\n1 2 4 4 5 b.jpg p\n", "two positions"),
])
def test_gcp_list_refuses_bad_files(text: str, why: str) -> None:
    with pytest.raises(GcpListError, match=why):
        parse_gcp_list(text)


def test_weighted_umeyama_follows_the_heavy_points() -> None:
    rng = np.random.default_rng(0)
    src = rng.normal(size=(10, 3)) * 10
    truth = Similarity(2.0, np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]]), np.array([5.0, -3, 1]))
    dst = truth.apply(src)
    dst[6:] += rng.normal(size=(4, 3)) * 3  # four noisy (GPS-like) points
    w = np.r_[np.full(6, 1e4), np.ones(4)]
    t = umeyama(src, dst, weights=w)
    assert np.abs(t.apply(src[:6]) - dst[:6]).max() < 0.01
    assert np.abs(umeyama(src, dst).apply(src[:6]) - dst[:6]).max() > 0.1  # unweighted: pulled by the noisy ones
    assert np.allclose(compose(truth, t).apply(src), truth.apply(t.apply(src)))


def _scene(seed: int) -> pycolmap.Reconstruction:
    pycolmap.set_random_seed(seed)
    o = pycolmap.SyntheticDatasetOptions()
    o.num_rigs, o.num_cameras_per_rig, o.num_frames_per_rig, o.num_points3D = 1, 1, 10, 200
    return pycolmap.synthesize_dataset(o)


def _observe(rec: pycolmap.Reconstruction, x: np.ndarray, rng: np.random.Generator, noise_px: float
             ) -> tuple[tuple[str, float, float], ...]:
    out = []
    for im in rec.images.values():
        cam = rec.cameras[im.camera_id]
        xc = np.asarray(im.cam_from_world().matrix()) @ np.r_[x, 1.0]
        uv = np.asarray(cam.img_from_cam(xc[None]), float).reshape(2) + rng.normal(size=2) * noise_px
        if xc[2] > 0 and 0 <= uv[0] < cam.width and 0 <= uv[1] < cam.height:
            out.append((im.name, float(uv[0]), float(uv[1])))
    return tuple(out)


@pytest.mark.parametrize("seed", [1, 2])
def test_control_points_georeference_a_model_without_gps(seed: int) -> None:
    rec = _scene(seed)
    rng = np.random.default_rng(seed)
    xyz = np.array([p.xyz for p in rec.points3D.values()])
    # The model's frame is an arbitrary similarity away from ENU.
    a = rng.normal(size=3)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    to_enu = Similarity(3.7, q, np.array([120.0, -40.0, 8.0]) + a)
    pick = rng.choice(len(xyz), 6, replace=False)
    points = [ControlPoint(f"g{k}", to_enu.apply(xyz[i][None])[0], _observe(rec, xyz[i], rng, 0.5), check=k >= 4)
              for k, i in enumerate(pick)]
    got = triangulate(rec, points[0].observations)
    assert got is not None and got[1] >= 2 and np.linalg.norm(got[0] - xyz[pick[0]]) < 0.02 * np.ptp(xyz)
    assert got[2] < 2.0
    fit, warnings = fit_control(rec, points, np.zeros((0, 3)), np.zeros((0, 3)), 3.0)
    assert fit is not None and fit.source == "gcp" and fit.control_count == 4 and not warnings
    assert fit.transform.scale == pytest.approx(3.7, rel=0.01)
    assert np.abs(fit.transform.rotation - q).max() < 0.01
    # Check points, out of the fit: their error is independent; the scene spans ~10 model units = 37 m.
    assert 0 < fit.rmse(True) < 0.1 and fit.rmse(False) < 0.1
    assert {r.gcp_id for r in fit.residuals if r.check} == {"g4", "g5"}
    # Two control points and no GPS cannot fix the frame; a point seen once is not used.
    few = [points[0], points[1], ControlPoint("lone", points[2].enu, points[2].observations[:1])]
    fit, warnings = fit_control(rec, few, np.zeros((0, 3)), np.zeros((0, 3)), 3.0)
    assert fit is None and any("lone" in w for w in warnings) and any("3 are needed" in w for w in warnings)


def test_a_mis_marked_control_point_is_named() -> None:
    rec = _scene(3)
    rng = np.random.default_rng(3)
    xyz = np.array([p.xyz for p in rec.points3D.values()])
    pick = rng.choice(len(xyz), 5, replace=False)
    points = [ControlPoint(f"g{k}", xyz[i] + (np.array([2.0, 0, 0]) if k == 2 else 0), _observe(rec, xyz[i], rng, 0.3))
              for k, i in enumerate(pick)]
    fit, warnings = fit_control(rec, points, np.zeros((0, 3)), np.zeros((0, 3)), 3.0)
    assert fit is not None and any("'g2'" in w and "left out" in w for w in warnings) and len(warnings) == 1
    assert fit.control_count == 4 and fit.rmse(False) < 0.05
    assert next(r for r in fit.residuals if r.gcp_id == "g2").error_m == pytest.approx(2.0, abs=0.1)


def test_a_survey_less_accurate_than_stated_keeps_its_points() -> None:
    """Every point metres off (hand-held GPS) against a stated 2-3 cm: none is dropped as mis-marked, one warning
    says the points agree only to metres; a point 15 m off among them is still left out."""
    rec = _scene(4)
    rng = np.random.default_rng(4)
    xyz = np.array([p.xyz for p in rec.points3D.values()])
    pick = rng.choice(len(xyz), 9, replace=False)
    scale = 10.0  # model units to metres: the scene spans ~100 m
    noise = rng.normal(scale=0.6, size=(len(pick), 3))
    points = [ControlPoint(f"g{k}", scale * xyz[i] + noise[k] + (np.array([15.0, 0, 0]) if k == 8 else 0),
                           _observe(rec, xyz[i], rng, 0.3)) for k, i in enumerate(pick)]
    fit, warnings = fit_control(rec, points[:8], np.zeros((0, 3)), np.zeros((0, 3)), 3.0)
    assert fit is not None and fit.control_count == 8, warnings
    assert not any("left out" in w for w in warnings)
    assert [w for w in warnings if "agree with each other only to" in w]
    assert 0.5 < fit.rmse(False) < 2.0
    fit, warnings = fit_control(rec, points, np.zeros((0, 3)), np.zeros((0, 3)), 3.0)
    assert fit is not None and fit.control_count == 8
    assert [w for w in warnings if "'g8'" in w and "left out" in w]
