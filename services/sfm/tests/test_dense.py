"""CPU dense stereo on synthetic textured planes (no renders, seconds) and the twin's dense-truth measures."""

from __future__ import annotations

import numpy as np
import pytest

from bridgeinspect.sfm import dense

W, H, F = 640, 480, 480.0


def _look_at(centre: np.ndarray, target: np.ndarray) -> tuple:
    up = np.array([0.0, 1.0, 0.0])
    z = target - centre
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])  # world -> camera (OpenCV: x right, y down, z forward)
    return R, -R @ centre


def _view(i: int, centre: tuple, dist: tuple = (0.0, 0.0, 0.0, 0.0)) -> dense._View:
    R, t = _look_at(np.array(centre, float), np.zeros(3))
    K = np.array([[F, 0, W / 2 - 0.5], [0, F, H / 2 - 0.5], [0, 0, 1.0]])
    return dense._View(i, f"{i}.png", K, np.array(dist, float), R, t, (W, H), 1.0)


@pytest.fixture(scope="module")
def texture() -> np.ndarray:
    import cv2

    rng = np.random.default_rng(3)
    t = cv2.GaussianBlur(rng.random((2000, 2000)).astype(np.float32), (0, 0), 3.0)
    return np.clip((t - t.mean()) / t.std() * 40 + 128, 0, 255).astype(np.uint8)


def _render(v: dense._View, texture: np.ndarray) -> np.ndarray:
    """The plane z = 0 (1 mm texels over [-1, 1] m) seen by a pinhole view, as a BGR image."""
    import cv2

    s = 0.001
    A = np.array([[s, 0, -1000 * s], [0, s, -1000 * s], [0, 0, 1.0]])
    Hm = v.K @ np.column_stack([v.R[:, 0], v.R[:, 1], v.t]) @ A
    g = cv2.warpPerspective(texture, Hm, (W, H), flags=cv2.INTER_LINEAR)
    return cv2.cvtColor(g, cv2.COLOR_GRAY2BGR)


def _true_depth(v: dense._View) -> np.ndarray:
    rays = v.rays @ v.R  # world directions with unit camera z
    lam = -v.centre[2] / rays[..., 2]
    return np.where(lam > 0, lam, np.nan)


def _scene(n: int = 400) -> np.ndarray:
    rng = np.random.default_rng(0)
    return np.column_stack([rng.uniform(-0.6, 0.6, n), rng.uniform(-0.45, 0.45, n), np.zeros(n)])


@pytest.mark.parametrize("offset", [(0.4, 0.0), (-0.4, 0.0), (0.0, 0.35), (0.3, -0.3)])
def test_rectified_rows_and_depth(offset: tuple) -> None:
    """Any baseline direction (source right, left, above, diagonal) becomes rows; disparity gives depth."""
    ref = _view(0, (0.05, -0.1, 1.5))
    src = _view(1, (0.05 + offset[0], -0.1 + offset[1], 1.5))
    rect = dense.rectify(ref, src, _scene())
    assert rect is not None
    X = _scene(50)
    a = (X @ ref.R.T + ref.t) @ rect.R1.T
    b = (X @ src.R.T + src.t) @ rect.R2.T
    ya = rect.f * a[:, 1] / a[:, 2] + rect.c1[1]
    yb = rect.f * b[:, 1] / b[:, 2] + rect.c2[1]
    assert np.abs(ya - yb).max() < 1e-6  # the same row in both canvases
    xa = rect.f * a[:, 0] / a[:, 2] + rect.c1[0]
    xb = rect.f * b[:, 0] / b[:, 2] + rect.c2[0]
    assert np.allclose(rect.depth(xa - xb), a[:, 2], rtol=1e-9)  # the reference is the left image
    assert abs(rect.f - F) < 1e-9 and rect.size[0] <= dense.MAX_CANVAS * W + 2


@pytest.mark.parametrize("offset", [(0.45, 0.0), (0.0, -0.4)])
def test_pair_depth_on_a_textured_plane(texture: np.ndarray, offset: tuple) -> None:
    """A 17-degree pair over a textured plane 1.5 m away: most pixels, about a millimetre median error (0.15 px)."""
    ref = _view(0, (0.0, -0.2, 1.5))
    src = _view(1, (offset[0], -0.2 + offset[1], 1.5))
    opts = dense.DenseOptions()
    got = dense.pair_depth(ref, src, _render(ref, texture), _render(src, texture), _scene(), opts)
    assert got is not None
    z, baseline = got
    assert abs(baseline - np.hypot(*offset)) < 1e-9
    truth = _true_depth(ref)
    ok = np.isfinite(z)
    assert ok.mean() > 0.5
    rel = np.abs(z[ok] - truth[ok]) / truth[ok]
    assert np.median(rel) < 0.001 and np.percentile(rel, 95) < 0.003, (np.median(rel), np.percentile(rel, 95))


@pytest.mark.parametrize("offset", [(0.45, 0.0), (0.0, -0.4)])
def test_one_pair_gives_both_views_depth(texture: np.ndarray, offset: tuple) -> None:
    """The source's map from the same SGBM pair covers and measures its pixels as well as matching the pair with the
    source as reference does (measured: 52.4 / 48.7 % of its pixels against 52.7 / 49.0 %), and the reference's map
    is unchanged."""
    ref = _view(0, (0.0, -0.2, 1.5))
    src = _view(1, (offset[0], -0.2 + offset[1], 1.5))
    imgs = _render(ref, texture), _render(src, texture)
    got = dense.pair_depths(ref, src, *imgs, _scene(), dense.DenseOptions())
    assert got is not None and got[1] is not None
    alone = dense.pair_depth(ref, src, *imgs, _scene(), dense.DenseOptions())
    assert alone is not None and np.array_equal(got[0], alone[0], equal_nan=True)
    z, truth = got[1], _true_depth(src)
    ok = np.isfinite(z)
    swapped = dense.pair_depth(src, ref, *imgs[::-1], _scene(), dense.DenseOptions())
    assert swapped is not None and ok.mean() > 0.97 * np.isfinite(swapped[0]).mean() and ok.mean() > 0.45
    rel = np.abs(z[ok] - truth[ok]) / truth[ok]
    assert np.median(rel) < 0.001 and np.percentile(rel, 95) < 0.003, (np.median(rel), np.percentile(rel, 95))


def test_pair_plan_matches_a_shared_pair_once_and_slots_keep_source_order() -> None:
    from bridgeinspect.sfm.dense_schedule import DepthSlots, pair_plan

    plan = pair_plan([1, 2, 3], {1: [2, 3], 2: [1, 4], 3: [4, 1], 4: [1]})
    assert plan == {(1, 2): (1, 2), (1, 3): (1, 3), (2, 4): (2,), (3, 4): (3,)}
    alone = pair_plan([1, 2, 3], {1: [2, 3], 2: [1, 4], 3: [4, 1], 4: [1]}, share=False)
    assert alone == {(1, 2): (1,), (1, 3): (1,), (2, 1): (2,), (2, 4): (2,), (3, 4): (3,), (3, 1): (3,)}
    slots = DepthSlots({3: [4, 1]})
    assert not slots.put(3, 1, np.ones((2, 2), np.float32), 1.0)
    assert slots.put(3, 4, np.zeros((2, 2), np.float32), 2.0)
    maps, weights = slots.take(3)
    assert weights == [2.0, 1.0] and maps[0].sum() == 0  # source order (4, 1), not arrival order
    slots = DepthSlots({5: [6]})
    assert slots.put(5, 6, None, 0.0) and slots.take(5) == ([], [])


def test_reference_depth_fuses_agreeing_sources(texture: np.ndarray) -> None:
    ref = _view(0, (0.0, -0.2, 1.5), dist=(-0.02, 0.01, 0.0, 0.0))
    srcs = [_view(i + 1, c) for i, c in enumerate([(0.4, -0.2, 1.5), (-0.4, -0.2, 1.5), (0.0, 0.2, 1.5)])]
    import cv2

    # The reference image with the camera's radial distortion (the depth map is on its distorted grid).
    und = _render(_view(0, (0.0, -0.2, 1.5)), texture)
    ys, xs = np.mgrid[0:H, 0:W].astype(np.float32)
    pts = cv2.undistortPoints(np.stack([xs.ravel(), ys.ravel()], 1).reshape(-1, 1, 2), ref.K, ref.dist, P=ref.K)
    mx, my = pts.reshape(H, W, 2).transpose(2, 0, 1)
    imgs = {0: cv2.remap(und, mx, my, cv2.INTER_LINEAR)}
    imgs.update({s.image_id: _render(s, texture) for s in srcs})
    z = dense.reference_depth(ref, srcs, imgs.__getitem__, _scene(), dense.DenseOptions())
    assert z is not None
    truth = _true_depth(ref)
    ok = np.isfinite(z)
    assert ok.mean() > 0.5
    rel = np.abs(z[ok] - truth[ok]) / truth[ok]
    assert np.median(rel) < 0.0004 and np.percentile(rel, 99) < 0.003
    cloud = dense._backproject(ref, z, imgs[0])
    assert np.abs(cloud.points[:, 2]).max() < 0.01  # on the plane z = 0, in the world frame
    assert np.median(np.abs(cloud.normals[:, 2])) > 0.99
    assert ((cloud.normals * (ref.centre - cloud.points)).sum(1) > 0).all()  # facing the camera


def test_hole_check_sees_a_gap_and_a_solid_plate() -> None:
    """Plate-face samples (2 mm) with and without the missing bolt's hole cut out."""
    from dense_truth import HOLE_R, _plate_local, hole_check, splice_truth

    truth = splice_truth()
    u = np.arange(-truth.half[0], truth.half[0], 0.002)
    v = np.arange(-truth.half[1], truth.half[1], 0.002)
    uu, vv = np.meshgrid(u, v)
    local = np.column_stack([uu.ravel(), vv.ravel(), np.zeros(uu.size)])
    pts = truth.centre + local @ truth.axes.T
    hole = _plate_local(np.asarray(truth.missing[0].centre)[None], truth)[0]
    cut = np.hypot(local[:, 0] - hole[0], local[:, 1] - hole[1]) < HOLE_R
    solid = hole_check(pts, truth)[0]
    assert not solid["gap"] and 0.8 < solid["hole_over_control"] < 1.25
    gap = hole_check(pts[~cut], truth)[0]
    assert gap["gap"] and gap["points_in_hole"] == 0 and min(gap["control_discs"]) > 50


def test_nan_median_is_numpys() -> None:
    import warnings

    from bridgeinspect.sfm.disparity import nan_median as _nan_median

    rng = np.random.default_rng(0)
    for k in (1, 2, 3, 4, 6):
        x = rng.normal(size=(k, 50, 40)).astype(np.float32)
        x[rng.random(x.shape) < 0.4] = np.nan
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            want = np.nanmedian(x, axis=0)
        got = _nan_median(x)
        assert got.dtype == np.float32 and np.array_equal(np.isnan(got), np.isnan(want))
        assert np.allclose(got[~np.isnan(got)], want[~np.isnan(want)], rtol=0, atol=1e-6)


def test_search_window_holds_most_sparse_disparities() -> None:
    from bridgeinspect.sfm.disparity import MAX_DISPARITIES
    from bridgeinspect.sfm.disparity import search_window as _search

    sparse = np.r_[np.linspace(-700, -300, 900), np.linspace(-300, -70, 100)]  # most points near, a far tail
    dmin, ndisp = _search(4000, -900, 100, sparse)
    assert ndisp == MAX_DISPARITIES and dmin <= -700 and dmin + ndisp >= -300
    assert _search(4000, -100, 50, sparse) == (-100, 160)
    assert _search(100, 200, 300, sparse) is None  # the canvas is narrower than the disparities
