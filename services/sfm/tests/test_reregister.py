"""Images a GPS fit rejects (issue #15): re-placed against the joined model from their 2D-3D matches under the
GPS prior, or left unregistered and named -- never left where they lay (fast: synthetic pieces, no rendering)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap
from test_sparse_merge_georeg import _piece, _random_similarity, _synthetic

from bridgeinspect.sfm import join, merge, reregister
from bridgeinspect.sfm.sparse import SparseModel, SparseOptions, georegister, settle_rejected

SIGMA = 0.03  # RTK-grade recorded positions, metres (the scene's units taken as metres)


def _corrupted_split(tmp_path: Path, *, corrupt_pose: bool) -> tuple[list[SparseModel], Path, dict[str, np.ndarray],
                                                                       dict[str, np.ndarray], str]:
    """The 16-image synthetic scene as two pieces in their own frames (8 + 8 images, no image shared), with one
    image of the second piece wrong: its pose 7.7 m and 10 deg off (`corrupt_pose`; the soffit photo of the share was 8 m off), or else its GPS 7.7 m off.
    Returns the pieces, the database, GPS, the true centres and the wrong image's name."""
    rec, db = _synthetic(tmp_path, frames=16)
    ids = sorted(rec.images)
    bad = ids[12]
    truth = {rec.image(i).name: np.asarray(rec.image(i).projection_center()) for i in ids}
    rng = np.random.default_rng(11)
    gps = {n: c + rng.normal(0, SIGMA, 3) for n, c in sorted(truth.items())}
    name = rec.image(bad).name
    if corrupt_pose:
        frame = rec.frame(rec.image(bad).frame_id)
        pose = frame.rig_from_world
        turn = pycolmap.Rotation3d(np.array([0.0, np.sin(np.radians(5)), 0.0, np.cos(np.radians(5))]))
        frame.rig_from_world = pycolmap.Rigid3d(turn * pose.rotation, pose.translation + np.array([5.0, -5.0, 3.0]))
    else:
        gps[name] = gps[name] + np.array([5.0, 5.0, -3.0])
    pieces = [_piece(rec, set(ids[:8]), _random_similarity(5)), _piece(rec, set(ids[8:]), _random_similarity(6))]
    models = [SparseModel(r, joins=[merge.PieceJoin(k, r.num_reg_images(), "base", 0, 0.0)])
              for k, r in enumerate(pieces)]
    return models, db, gps, truth, name


def _options() -> SparseOptions:
    return SparseOptions(gps_sigma_h_m=SIGMA, gps_sigma_v_m=SIGMA)


def _tie_and_settle(models: list[SparseModel], db: Path, gps: dict[str, np.ndarray]
                    ) -> tuple[SparseModel, list[str], dict[str, str]]:
    out, warnings = join.tie_by_gps(models, gps, _options(), georegister)
    assert len(out) == 1, warnings
    (m,) = out
    assert georegister(m, gps, _options()) is None
    found, left_out = settle_rejected(m, db, gps, _options())
    return m, warnings + found, left_out


def test_a_misplaced_image_is_re_placed_against_the_joined_model(tmp_path: Path) -> None:
    models, db, gps, truth, bad = _corrupted_split(tmp_path, corrupt_pose=True)
    before = np.asarray(models[1].reconstruction.find_image_with_name(bad).projection_center())
    assert before is not None
    m, warnings, left_out = _tie_and_settle(models, db, gps)
    assert any("rejected by its GPS fit" in w and bad in w for w in warnings), warnings
    assert any(f"image {bad} rejected by the GPS fit: placed against the model" in w for w in warnings), warnings
    assert not left_out and m.gps_rejected == []
    im = m.reconstruction.find_image_with_name(bad)
    assert im is not None and im.has_pose and im.num_points3D >= reregister.MIN_INLIERS
    assert m.reconstruction.num_reg_images() == 16
    err = {n: float(np.linalg.norm(np.asarray(m.reconstruction.find_image_with_name(n).projection_center()) - c))
           for n, c in truth.items()}
    # Where the other cameras are: centimetres with RTK-grade GPS (before: 7.7 m off, 10 deg turned).
    assert err[bad] < 4 * SIGMA * np.sqrt(3), err
    assert max(err.values()) < 4 * SIGMA * np.sqrt(3)
    assert m.georegistration is not None and m.georegistration.inlier_count == 16


def test_an_image_its_gps_contradicts_is_left_out_and_named(tmp_path: Path) -> None:
    """The image's pose is right and its recorded position 7.7 m off: no pose within reach of that position agrees
    with the model, so it is left unregistered with the reason, not kept where GPS disowns it."""
    models, db, gps, truth, bad = _corrupted_split(tmp_path, corrupt_pose=False)
    m, warnings, left_out = _tie_and_settle(models, db, gps)
    assert set(left_out) == {bad} and "from GPS" in left_out[bad], left_out
    assert any(f"image {bad} rejected by the GPS fit and left unregistered" in w for w in warnings), warnings
    im = m.reconstruction.find_image_with_name(bad)
    assert im is None or not im.has_pose
    assert m.reconstruction.num_reg_images() == 15


def test_gate_is_never_tighter_than_the_worst_image_the_fit_kept(tmp_path: Path) -> None:
    models, _, gps, _, _ = _corrupted_split(tmp_path, corrupt_pose=True)
    m = models[1]
    assert georegister(m, gps, _options()) is None
    fit = m.georegistration
    assert reregister.rejected_names(fit) != []
    kept = np.linalg.norm(fit.residuals_m[fit.inliers], axis=1).max()
    assert reregister.gate_m(fit, 0.0) >= kept
    assert reregister.gate_m(fit, 1.0) == reregister.GATE_K * 1.0


def test_an_image_the_mapper_left_out_is_placed_when_its_gps_agrees(tmp_path: Path) -> None:
    """The mapper's unregistered images with GPS get the same try; one that fails stays quietly unregistered
    (not reported as GPS-rejected)."""
    rec, db = _synthetic(tmp_path, frames=16)
    ids = sorted(rec.images)
    truth = {rec.image(i).name: np.asarray(rec.image(i).projection_center()) for i in ids}
    rng = np.random.default_rng(5)
    gps = {n: c + rng.normal(0, SIGMA, 3) for n, c in sorted(truth.items())}
    good, wrong = rec.image(ids[3]).name, rec.image(ids[9]).name
    gps[wrong] = gps[wrong] + np.array([5.0, 5.0, -3.0])
    piece = _piece(rec, set(ids) - {ids[3], ids[9]}, _random_similarity(7))
    m = SparseModel(piece)
    assert georegister(m, gps, _options()) is None
    found, left_out = settle_rejected(m, db, gps, _options(), [good, wrong])
    assert left_out == {} and any(f"image {good} not registered by the mapper: placed" in f for f in found), found
    assert m.reconstruction.find_image_with_name(good).has_pose
    assert np.linalg.norm(np.asarray(m.reconstruction.find_image_with_name(good).projection_center()) - truth[good]) < 0.15
    im = m.reconstruction.find_image_with_name(wrong)
    assert im is None or not im.has_pose
