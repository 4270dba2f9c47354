"""Finding photos on a synthetic camera: projection with distortion, the best views by resolution and angle,
and the crop with the finding's box."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from bridgeinspect.reporter.photos import (
    CameraModel,
    View,
    choose_photos,
    colmap_camera,
    crop_photo,
    quaternion_matrix,
    rank_views,
)

CAM = CameraModel(800, 600, 700.0, 700.0, 400.0, 300.0, k1=-0.05, k2=0.01)


def looking_at(eye: np.ndarray, target: np.ndarray, image_id: str) -> View:
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0]) if abs(z[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    r = np.stack([x, np.cross(z, x), z])
    return View(image_id, CAM, r, -r @ eye)


def test_projection_matches_opencv_distortion() -> None:
    import cv2

    pts = np.array([[0.3, -0.2, 2.0], [-0.5, 0.4, 3.0], [0.0, 0.0, 1.0]])
    k = np.array([[CAM.fx, 0, CAM.cx], [0, CAM.fy, CAM.cy], [0, 0, 1]])
    ref, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), k, np.array([CAM.k1, CAM.k2, 0, 0, 0]))
    assert np.allclose(CAM.project(pts), ref.reshape(-1, 2), atol=1e-6)
    c = colmap_camera("OPENCV", [700, 700, 400, 300, -0.05, 0.01, 0, 0], 800, 600)
    assert c == CAM
    assert np.allclose(quaternion_matrix(0.0, 0.0, 0.0, 1.0), np.diag([-1.0, -1.0, 1.0]))


def test_views_ranked_by_resolution_and_angle() -> None:
    target = np.array([0.0, 0.0, 0.0])
    normal = np.array([0.0, -1.0, 0.0])  # a web facing -y
    outline = target + np.array([[-0.05, 0, -0.05], [0.05, 0, -0.05], [0.05, 0, 0.05], [-0.05, 0, 0.05]])
    views = [looking_at(np.array([0.0, -2.0, 0.0]), target, "near-square"),
             looking_at(np.array([0.0, -5.0, 0.0]), target, "far-square"),
             looking_at(np.array([1.8, -0.9, 0.0]), target, "near-oblique"),  # 63 deg off the normal
             looking_at(np.array([0.0, 3.0, 0.0]), target, "behind"),
             looking_at(np.array([5.0, -2.0, 0.0]), np.array([8.0, 0.0, 0.0]), "elsewhere")]
    ranked = rank_views(outline, normal, views)
    assert [p.image_id for p in ranked] == ["near-square", "near-oblique", "far-square"]
    assert ranked[0].gsd_mm_per_px == np.float64(1e3 * 2.0 / 700.0)
    assert 60 < ranked[1].angle_deg < 66
    by = {v.image_id: v for v in views}
    assert [p.image_id for p in choose_photos(ranked, 2, by)] == ["near-square", "near-oblique"]


def test_crop_shows_the_box() -> None:
    img = Image.new("RGB", (800, 600), (90, 90, 90))
    img.paste((250, 250, 0), (380, 280, 420, 320))  # the "defect"
    jpeg = crop_photo(img, (380, 280, 420, 320), margin=0.5, label="F-001 img")
    out = Image.open(io.BytesIO(jpeg))
    assert 320 <= max(out.size) <= 640
    a = np.asarray(out).astype(int)
    red = (a[..., 0] > 200) & (a[..., 1] < 90) & (a[..., 2] < 90)
    ys, xs = np.nonzero(red)
    assert red.sum() > 100 and xs.min() < out.width / 2 < xs.max() and ys.min() < out.height / 2 < ys.max()
    yellow = (a[..., 0] > 200) & (a[..., 1] > 200) & (a[..., 2] < 80)
    yy, yx = np.nonzero(yellow)
    assert abs(yx.mean() - out.width / 2) < 10 and abs(yy.mean() - out.height / 2) < 10


def test_a_view_blocked_by_another_member_is_not_chosen() -> None:
    from bridgeinspect.reporter.occlusion import LineOfSight

    # the web the finding is on (y = 0), and a plate at y = -1 in front of it covering x in [-0.5, 0.5]
    web = np.array([[-5, 0, -5], [5, 0, -5], [5, 0, 5], [-5, 0, 5]], float)
    plate = np.array([[-0.5, -1, -0.5], [0.5, -1, -0.5], [0.5, -1, 0.5], [-0.5, -1, 0.5]], float)
    sight = LineOfSight(np.vstack([web, plate]), np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]]))
    target = np.zeros(3)
    outline = target + np.array([[-0.05, 0, -0.05], [0.05, 0, -0.05], [0.05, 0, 0.05], [-0.05, 0, 0.05]])
    views = [looking_at(np.array([0.0, -2.0, 0.0]), target, "behind-the-plate"),
             looking_at(np.array([2.5, -2.5, 0.0]), target, "clear")]
    without = rank_views(outline, np.array([0.0, -1.0, 0.0]), views)
    assert [p.image_id for p in without] == ["behind-the-plate", "clear"]
    fractions = sight.visible_fraction(np.array([v.centre for v in views]), outline)
    assert fractions[0] == 0.0 and fractions[1] == 1.0
    ranked = rank_views(outline, np.array([0.0, -1.0, 0.0]), views, sight.visible_fraction)
    assert [p.image_id for p in ranked] == ["clear"]
