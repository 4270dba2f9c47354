"""Intrinsics by provenance on plain numbers and on COLMAP's synthetic scenes (seeded): the soft prior's
posterior, the camera database, and refinement that follows the data where it can tell the focal length."""

from __future__ import annotations

import numpy as np
import pycolmap
import pytest

from bridgeinspect.sfm.cameradb import lookup
from bridgeinspect.sfm.images import ImageInfo
from bridgeinspect.sfm.intrinsics import posterior_focal, profile_curvature, refine_with_priors


def test_posterior_is_the_prior_where_the_data_is_flat_and_the_data_where_it_is_sharp() -> None:
    assert posterior_focal(1100.0, 0.0, 1000.0, 30.0) == 1000.0
    assert posterior_focal(1100.0, -1.0, 1000.0, 30.0) == 1000.0
    assert posterior_focal(1100.0, 1e6, 1000.0, 30.0) == pytest.approx(1100.0, abs=1e-3)
    # Equal precision (data sigma 30 px: k = 1 / 30^2) halves the difference.
    assert posterior_focal(1100.0, 1 / 30.0**2, 1000.0, 30.0) == pytest.approx(1050.0)


def test_profile_curvature_of_a_parabola() -> None:
    f_d, step, var = 1000.0, 0.02, 0.25
    k_true = 0.004  # chi^2 per px^2
    cost = lambda f: 0.5 * var * k_true * (f - f_d) ** 2 + 7.0  # noqa: E731  Ceres cost: half chi^2 times variance
    k = profile_curvature((cost(f_d * (1 - step)), cost(f_d), cost(f_d * (1 + step))), f_d, step, var)
    assert k == pytest.approx(k_true)


def test_camera_database_gives_the_sensor_width() -> None:
    s = lookup("EASTMAN KODAK COMPANY", "KODAK Z612 ZOOM DIGITAL CAMERA")
    assert s is not None and s.width_mm == 5.75
    assert lookup("dji", "fc6310").width_mm == 13.2  # case-insensitive
    assert lookup("Nobody", "Nothing") is None
    info = ImageInfo("a.jpg", "JPEG", 2832, 2128, make="EASTMAN KODAK COMPANY",
                     model="KODAK Z612 ZOOM DIGITAL CAMERA", focal_length_mm=5.85, focal_length_35mm=35)
    f, source = info.focal_length_px()
    assert source == "camera_db" and f == pytest.approx(5.85 / 5.75 * 2832)
    # Without a database entry the 35 mm equivalent is the fallback, as before.
    f, source = ImageInfo("b.jpg", "JPEG", 2832, 2128, make="x", model="y", focal_length_mm=5.85,
                          focal_length_35mm=35).focal_length_px()
    assert source == "exif_35mm" and f == pytest.approx(35 / 36 * 2832)


def _scene(seed: int) -> pycolmap.Reconstruction:
    pycolmap.set_random_seed(seed)
    o = pycolmap.SyntheticDatasetOptions()
    o.num_rigs, o.num_cameras_per_rig, o.num_frames_per_rig, o.num_points3D = 1, 1, 12, 400
    rec = pycolmap.synthesize_dataset(o)
    n = pycolmap.SyntheticNoiseOptions()
    n.point2D_stddev = 0.5  # pixels, like SIFT on real photos
    pycolmap.synthesize_noise(n, rec)
    return rec


@pytest.mark.parametrize("seed", [1, 2])
def test_a_wrong_prior_moves_to_the_truth_where_the_views_tell_the_focal_length(seed: int) -> None:
    rec = _scene(seed)
    cid = next(iter(rec.cameras))
    f_true = rec.cameras[cid].focal_length
    cam = rec.cameras[cid]
    prior = 1.05 * f_true  # an EXIF guess 5 % off
    cam.focal_length = prior
    rec.cameras[cid] = cam
    got = refine_with_priors(rec, {cid: ("cam", prior, 0.03 * prior)}, held=set())
    f_data, data_sigma, f_star = got[cid]
    assert data_sigma < 0.01 * f_true  # twelve views around the scene: the data know the focal length
    assert abs(f_star / f_true - 1) < 0.01
    assert rec.cameras[cid].focal_length == pytest.approx(f_star)
    assert rec.compute_mean_reprojection_error() < 1.0


def test_a_held_camera_is_not_touched() -> None:
    rec = _scene(3)
    cid = next(iter(rec.cameras))
    before = np.asarray(rec.cameras[cid].params).copy()
    assert refine_with_priors(rec, {}, held={cid}) == {}
    assert np.array_equal(np.asarray(rec.cameras[cid].params), before)
