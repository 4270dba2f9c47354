"""Merging split models, levelling a flight line's roll, the noise-adaptive GPS fit and the intrinsics policy,
on pycolmap's synthetic datasets and synthetic camera layouts (fast: no rendering, no feature extraction)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap
import pytest

from bridgeinspect.sfm import merge
from bridgeinspect.sfm.georegistration import Similarity, alignment_rmse, level_roll, robust_similarity
from bridgeinspect.sfm.sparse import CameraPrior, refinement, to_sim3d


def _synthetic(tmp_path: Path, frames: int = 12) -> tuple[pycolmap.Reconstruction, Path]:
    o = pycolmap.SyntheticDatasetOptions()
    o.num_rigs, o.num_cameras_per_rig, o.num_frames_per_rig, o.num_points3D = 1, 1, frames, 300
    path = tmp_path / "database.db"
    db = pycolmap.Database.open(path)
    # COLMAP's generator draws from the calling thread's PRNG, which every earlier pycolmap call in the test
    # session has advanced: without a seed each test's dataset depends on which tests ran before it.
    pycolmap.set_random_seed(0)
    rec = pycolmap.synthesize_dataset(o, db)
    db.close()
    return rec, path


def _piece(rec: pycolmap.Reconstruction, keep: set[int], moved: Similarity | None = None) -> pycolmap.Reconstruction:
    """The images `keep` of `rec` and the points they see, as the mapper returns a piece (registered images only)."""
    out = pycolmap.Reconstruction()
    for cam in rec.cameras.values():
        out.add_camera_with_trivial_rig(cam)
    for iid in sorted(keep):
        im = rec.image(iid)
        new = pycolmap.Image(name=im.name, keypoints=np.array([p.xy for p in im.points2D]).reshape(-1, 2),
                             camera_id=im.camera_id, image_id=iid)
        out.add_image_with_trivial_frame(new, im.cam_from_world())
    for p in rec.points3D.values():
        elems = [pycolmap.TrackElement(e.image_id, e.point2D_idx) for e in p.track.elements if e.image_id in keep]
        if len(elems) >= 2:
            out.add_point3D(p.xyz, pycolmap.Track(elems), p.color)
    if moved is not None:
        out.transform(to_sim3d(moved))
    return out


def _random_similarity(seed: int) -> Similarity:
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    return Similarity(float(rng.uniform(0.3, 3.0)), q, rng.normal(0, 5, 3))


def _centres(rec: pycolmap.Reconstruction) -> dict[int, np.ndarray]:
    return {i: np.asarray(im.projection_center()) for i, im in rec.images.items() if im.has_pose}


@pytest.mark.parametrize("shared", [3, 1])
def test_pieces_sharing_images_merge_into_one_model(tmp_path: Path, shared: int) -> None:
    rec, db = _synthetic(tmp_path)
    ids = sorted(rec.images)
    a = set(ids[: 6 + shared])
    b = set(ids[6:])
    models, warnings = merge.merge_models([_piece(rec, a), _piece(rec, b, _random_similarity(1))], db)
    assert len(models) == 1 and models[0].merged_from == [0, 1]
    assert "images split into 2 models; 1 returned after merging" in warnings[0]
    got, truth = _centres(models[0].reconstruction), _centres(rec)
    assert set(got) == set(truth)
    rmse, _ = alignment_rmse(np.array([got[i] for i in ids]), np.array([truth[i] for i in ids]))
    assert rmse < 1e-6 * np.ptp(np.array(list(truth.values())))


def test_shared_image_pose_and_depth_scale(tmp_path: Path) -> None:
    """One shared image: its two poses give rotation and translation, its point depths the scale."""
    rec, _ = _synthetic(tmp_path)
    ids = sorted(rec.images)
    moved = _random_similarity(2)
    found = merge._align_shared_image(_piece(rec, set(ids[6:]), moved), _piece(rec, set(ids[:7])))
    assert found is not None and found.method == "shared_image"
    inverse = Similarity(1 / moved.scale, moved.rotation.T, -moved.rotation.T @ moved.translation / moved.scale)
    x = np.random.default_rng(0).normal(size=(10, 3))
    assert np.allclose(found.transform.apply(x), inverse.apply(x), atol=1e-6)


def test_pieces_without_shared_images_need_many_agreeing_points(tmp_path: Path) -> None:
    rec, db = _synthetic(tmp_path)
    ids = sorted(rec.images)
    a, b = _piece(rec, set(ids[:6])), _piece(rec, set(ids[6:]), _random_similarity(3))
    models, _ = merge.merge_models([a, b], db)  # 300 true points in common through the verified matches
    assert len(models) == 1
    # The same piece with its points scrambled: the matches no longer agree with one similarity.
    scrambled = pycolmap.Reconstruction(b)
    xyz = np.array([p.xyz for p in scrambled.points3D.values()])
    for p, x in zip(scrambled.points3D.values(), np.random.default_rng(4).permutation(xyz), strict=True):
        p.xyz = x
    models, warnings = merge.merge_models([a, scrambled], db)
    assert len(models) == 2 and not any(m.merged_from for m in models)
    assert "images split into 2 models; 2 returned after merging" in warnings[0]


def test_failed_seeds_and_contained_models_are_dropped(tmp_path: Path) -> None:
    rec, _ = _synthetic(tmp_path)
    ids = sorted(rec.images)
    full, seed, stray = _piece(rec, set(ids[:10])), _piece(rec, set(ids[3:5])), _piece(rec, set(ids[10:12]))
    # COLMAP's first model, a 2-image seed whose images the full model registered again; a 2-image stray piece.
    kept = merge.drop_failed_seeds([seed, full, stray], min_size=3)
    assert [r.num_reg_images() for r in kept] == [10]
    assert [r.num_reg_images() for r in merge.drop_failed_seeds([seed], min_size=3)] == [2]  # the only model stays
    assert len(merge.drop_failed_seeds([full, _piece(rec, set(ids[8:12]))], min_size=3)) == 2  # adds 2 images


def test_pieces_that_cannot_merge_register_each_image_once(tmp_path: Path) -> None:
    from bridgeinspect.sfm.sparse import SparseModel

    rec, _ = _synthetic(tmp_path)
    ids = sorted(rec.images)
    models = [SparseModel(_piece(rec, set(ids[:8]))), SparseModel(_piece(rec, set(ids[5:]))),
              SparseModel(_piece(rec, set(ids[:7])))]
    warnings = merge.register_once(models, min_size=3)
    regs = [m.registered_names for m in models]
    assert len(models) == 2 and regs[0] == {rec.image(i).name for i in ids[:8]}  # the third had nothing of its own
    assert regs[1] == {rec.image(i).name for i in ids[8:]} and not regs[0] & regs[1]
    assert all(p.track.length() >= 2 for p in models[1].reconstruction.points3D.values())
    assert any("3 images also registered in a larger model" in w for w in warnings), warnings


def _line_cameras(n: int = 30) -> tuple[np.ndarray, np.ndarray]:
    """Cameras along x at 0.7 m spacing looking up and forward, image x axis level (a gimbal's), y down."""
    centres = np.c_[np.arange(n) * 0.7, np.zeros(n), np.full(n, 3.0)]
    fwd = np.array([0.26, 0.2, 0.94])
    fwd /= np.linalg.norm(fwd)
    x = np.cross(fwd, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(fwd, x)
    r = np.stack([x, y, fwd])  # world -> camera rows
    if r[1, 2] > 0:
        r[:2] *= -1
    return centres, np.repeat(r[None], n, axis=0)


def test_level_roll_fixes_the_turn_about_a_flight_line() -> None:
    centres, rot = _line_cameras()
    rng = np.random.default_rng(5)
    model = _random_similarity(6)  # ENU -> the SfM frame
    src = model.apply(centres) + rng.normal(0, 0.01, centres.shape)
    rot_src = rot @ model.rotation.T  # world -> camera in the SfM frame
    gps = centres + rng.normal(0, 1, centres.shape) * [1, 1, 2]
    fit = robust_similarity(src, gps, max_error_m=3.0, adaptive=True)
    assert fit is not None
    leveled = level_roll(fit.transform, src, rot_src[:, 0], rot_src[:, 1], 2.0)
    est = rot_src @ leveled.rotation.T  # world -> camera in ENU
    ang = [np.degrees(np.arccos(np.clip((np.trace(e @ t.T) - 1) / 2, -1, 1))) for e, t in zip(est, rot, strict=True)]
    assert max(ang) < 10.0  # GPS noise still sets the line's tilt (3.6 degrees, 1 sigma, here); the gimbal the roll
    assert np.abs(est[:, 0, 2]).max() < 1e-6 and (est[:, 1, 2] < 0).all()
    # A layout spread across its axis (three lines 10 m apart) is left to the GPS fit.
    grid = np.concatenate([centres + [0, dy, 0] for dy in (0, 10, 20)])
    t = Similarity(1.0, np.eye(3), np.zeros(3))
    assert level_roll(t, grid, np.tile(rot[:, 0], (3, 1)), np.tile(rot[:, 1], (3, 1)), 2.0) is t


def test_adaptive_gps_fit_keeps_the_noise_and_drops_gross_fixes() -> None:
    rng = np.random.default_rng(7)
    pts = rng.uniform(-30, 30, (80, 3)) * [1, 1, 0.2]
    gps = pts + rng.normal(0, 1, pts.shape) * [1, 1, 2]
    gps[:4] += [40.0, 0, 0]  # four gross fixes
    fixed = robust_similarity(pts, gps, max_error_m=3.0)
    adaptive = robust_similarity(pts, gps, max_error_m=3.0, adaptive=True)
    assert fixed is not None and adaptive is not None
    assert not adaptive.inliers[:4].any()
    assert adaptive.inlier_count > fixed.inlier_count and adaptive.inliers[4:].mean() > 0.95


def test_intrinsics_policy() -> None:
    def prior(cid: str, source: str, fixed: bool = False) -> CameraPrior:
        return CameraPrior(cid, "RADIAL", 640, 480, (500.0, 320.0, 240.0, 0.0, 0.0), source, fixed)

    ids = {"a": 1, "b": 2, "c": 3}
    r = refinement({"a": prior("a", "exif_sensor"), "b": prior("b", "hint", fixed=True)}, ids, "auto")
    assert not r.focal and r.extra and r.constant == {2}
    r = refinement({"a": prior("a", "exif_sensor"), "c": prior("c", "default")}, ids, "auto")
    assert r.focal and not r.constant
    assert refinement({"a": prior("a", "hint")}, ids, "all").focal
    assert refinement({"a": prior("a", "default")}, {"a": 1}, "none").constant == {1}
