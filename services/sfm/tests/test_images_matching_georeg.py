"""Image intake, pair planning and georegistration: pure functions, no COLMAP run."""

from __future__ import annotations

import io
import shutil
from pathlib import Path

import numpy as np
import piexif
import pytest
from PIL import Image

from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.sfm.georegistration import alignment_rmse, robust_similarity, umeyama
from bridgeinspect.sfm.images import ImageError, normalise_image, read_image_info
from bridgeinspect.sfm.matching import (
    PairingOptions,
    Strategy,
    exhaustive_pairs,
    gps_clustered_pairs,
    gps_clusters,
    plan_pairs,
    resolve,
    sequential_pairs,
)
from bridgeinspect.sfm.pipeline import ImageSource, intake


def _jpeg(path: Path, *, w: int = 64, h: int = 48, orientation: int = 1, gps: tuple | None = None,
          focal_mm: float = 0.0, sensor_px_per_mm: float = 0.0) -> Path:
    img = np.zeros((h, w, 3), np.uint8)
    img[:, : w // 2] = 255  # left half white: shows where the pixels went after rotation
    exif: dict = {"0th": {piexif.ImageIFD.Orientation: orientation, piexif.ImageIFD.Make: b"Acme",
                          piexif.ImageIFD.Model: b"Cam1"}, "Exif": {}, "GPS": {}}
    if focal_mm:
        exif["Exif"][piexif.ExifIFD.FocalLength] = (int(focal_mm * 100), 100)
    if sensor_px_per_mm:
        exif["Exif"][piexif.ExifIFD.FocalPlaneXResolution] = (int(sensor_px_per_mm * 1000), 1000)
        exif["Exif"][piexif.ExifIFD.FocalPlaneResolutionUnit] = 4
    if gps:
        lat, lon, alt = gps

        def dms(x: float) -> tuple:
            x = abs(x)
            d, m = int(x), int((abs(x) - int(x)) * 60)
            return ((d, 1), (m, 1), (int(round((x - d - m / 60) * 3600 * 1e5)), 100000))

        exif["GPS"] = {piexif.GPSIFD.GPSLatitudeRef: b"S" if lat < 0 else b"N", piexif.GPSIFD.GPSLatitude: dms(lat),
                       piexif.GPSIFD.GPSLongitudeRef: b"E", piexif.GPSIFD.GPSLongitude: dms(lon),
                       piexif.GPSIFD.GPSAltitudeRef: 0, piexif.GPSIFD.GPSAltitude: (int(alt * 1000), 1000)}
    Image.fromarray(img).save(path, format="JPEG", exif=piexif.dump(exif))
    return path


def test_exif_gps_focal_and_orientation(tmp_path: Path) -> None:
    p = _jpeg(tmp_path / "a.jpg", orientation=6, gps=(-33.8166, 150.871, 42.5), focal_mm=8.8, sensor_px_per_mm=64 / 13.2)
    info = read_image_info(p)
    assert (info.width, info.height, info.orientation) == (48, 64, 6)  # rotated 90 degrees: sides swap
    assert info.latitude_deg == pytest.approx(-33.8166, abs=1e-7)
    assert info.longitude_deg == pytest.approx(150.871, abs=1e-7)
    assert info.altitude_m == pytest.approx(42.5, abs=1e-3)
    f, source = info.focal_length_px()
    assert source == "exif_sensor" and f == pytest.approx(8.8 / 13.2 * 64, rel=1e-3)
    out = normalise_image(p, tmp_path / "up", info, stem="a")
    with Image.open(out) as up:
        arr = np.asarray(up.convert("L"))
    assert arr.shape == (64, 48)
    # Orientation 6 (rotate 90 cw to display): the stored left half (white) becomes the top half.
    assert arr[:20].mean() > 200 and arr[-20:].mean() < 50


def test_corrupt_and_non_images_are_named_and_skipped(tmp_path: Path) -> None:
    good = _jpeg(tmp_path / "good.jpg", w=256, h=192)
    (tmp_path / "notes.txt").write_text("not an image")
    data = good.read_bytes()
    (tmp_path / "truncated.jpg").write_bytes(data[: len(data) * 4 // 5])
    with pytest.raises(ImageError) as exc:
        read_image_info(tmp_path / "notes.txt")
    assert exc.value.reason == "NOT_AN_IMAGE" and exc.value.name == "notes.txt"
    with pytest.raises(ImageError) as exc:
        read_image_info(tmp_path / "truncated.jpg")
    assert exc.value.reason == "CORRUPT"
    srcs = [ImageSource(n, (lambda dst, n=n: shutil.copyfile(tmp_path / n, dst)), Path(n).suffix)
            for n in ("good.jpg", "notes.txt", "truncated.jpg")]
    got = intake(srcs, tmp_path / "work" / "images")
    assert [im.image_id for im in got.images] == ["good.jpg"]
    assert {(s.image_id, s.reason) for s in got.skipped} == {("notes.txt", "NOT_AN_IMAGE"), ("truncated.jpg", "CORRUPT")}
    f, source = got.images[0].info.focal_length_px()
    assert source == "default" and f == pytest.approx(1.2 * 256)


def test_png_and_different_sizes_get_separate_cameras(tmp_path: Path) -> None:
    _jpeg(tmp_path / "a.jpg", w=64, h=48)
    Image.fromarray(np.full((30, 40, 3), 128, np.uint8)).save(tmp_path / "b.png")
    buf = io.BytesIO()
    Image.fromarray(np.full((30, 40, 3), 99, np.uint8)).save(buf, format="TIFF")
    (tmp_path / "c.tif").write_bytes(buf.getvalue())
    srcs = [ImageSource(n, (lambda dst, n=n: shutil.copyfile(tmp_path / n, dst))) for n in ("a.jpg", "b.png", "c.tif")]
    got = intake(srcs, tmp_path / "w" / "images")
    assert len(got.images) == 3 and not got.skipped
    sizes = {got.priors[im.camera_id].width for im in got.images}
    assert sizes == {64, 40}
    assert got.images[1].camera_id == got.images[2].camera_id  # same (unknown) camera and size: shared


def test_auto_strategy_rule() -> None:
    assert resolve(Strategy.AUTO, 30, 1.0) is Strategy.EXHAUSTIVE
    assert resolve(Strategy.AUTO, 200, 0.9) is Strategy.GPS_CLUSTERED
    assert resolve(Strategy.AUTO, 200, 0.5) is Strategy.SEQUENTIAL
    assert len(exhaustive_pairs(10)) == 45
    assert sequential_pairs(5, 2) == [(0, 1), (0, 2), (1, 2), (1, 3), (2, 3), (2, 4), (3, 4)]


def _three_spans(seed: int = 0) -> np.ndarray:
    """Three spans of 20 images each along x, 30 m apart; a serpentine capture order within each span."""
    rng = np.random.default_rng(seed)
    pts = []
    for s in range(3):
        xs = s * 60.0 + np.linspace(0, 25, 10)
        for y in (0.0, 6.0):
            pts += [[x, y, 10.0] for x in (xs if y == 0 else xs[::-1])]
    return np.array(pts) + rng.normal(0, 0.5, (60, 3))


def test_gps_clusters_follow_span_gaps_and_pairs_link_only_neighbours() -> None:
    pos = _three_spans()
    labels = gps_clusters(pos)
    assert list(labels) == [0] * 20 + [1] * 20 + [2] * 20
    assert list(gps_clusters(pos, 3)) == list(labels)
    pairs = gps_clustered_pairs(pos, labels, window=5)
    assert all(abs(labels[i] - labels[j]) <= 1 for i, j in pairs)
    assert not any({labels[i], labels[j]} == {0, 2} for i, j in pairs)  # never across a cluster
    within = sum(labels[i] == labels[j] for i, j in pairs)
    assert within == 3 * 190  # every pair inside each cluster
    assert any(labels[i] != labels[j] for i, j in pairs)  # neighbouring clusters are linked
    # Without GPS an image joins the previous image's cluster.
    pos[25] = np.nan
    assert gps_clusters(pos)[25] == 1
    spatial, _ = plan_pairs(Strategy.SPATIAL, _three_spans(), PairingOptions(spatial_neighbors=4, spatial_max_distance_m=20))
    assert all(abs(_three_spans()[i, 0] - _three_spans()[j, 0]) < 30 for i, j in spatial if abs(i - j) > 2)


def test_enu_round_trip_and_robust_similarity() -> None:
    frame = LocalFrame(-33.8166, 150.871, 30.0)
    enu = np.array([[0.0, 0.0, 0.0], [100.0, -50.0, 12.0]])
    llh = frame.enu_to_geodetic(enu)
    assert llh[0] == pytest.approx([-33.8166, 150.871, 30.0], abs=1e-9)
    assert np.abs(frame.geodetic_to_enu(llh) - enu).max() < 1e-6
    rng = np.random.default_rng(3)
    src = rng.uniform(-1, 1, (40, 3))
    angle = 0.7
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    dst = 12.0 * src @ rot.T + [5, -3, 20] + rng.normal(0, 0.05, (40, 3))
    dst[:6] += 30.0  # gross GPS outliers
    fit = robust_similarity(src, dst, max_error_m=0.5)
    assert fit is not None and fit.inlier_count == 34 and not fit.inliers[:6].any()
    assert fit.transform.scale == pytest.approx(12.0, rel=0.01)
    assert np.abs(fit.transform.rotation - rot).max() < 0.01
    assert 0.05 < fit.rmse_m < 0.12 and fit.horizontal_rmse_m < fit.rmse_m
    assert umeyama(src, 12.0 * src @ rot.T).scale == pytest.approx(12.0)
    rmse, _ = alignment_rmse(src, 3 * src + 1)
    assert rmse < 1e-9
