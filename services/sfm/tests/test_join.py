"""Joining pieces (issue #15) on synthetic pieces: cross-piece pairing, the expected error of a similarity fit,
the GPS check on cross-piece similarities, and the GPS tie under pose priors (fast: no rendering)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pycolmap
import pytest
from test_sparse_merge_georeg import _centres, _piece, _random_similarity, _synthetic

from bridgeinspect.sfm import join, merge
from bridgeinspect.sfm.georegistration import Similarity, umeyama
from bridgeinspect.sfm.sparse import SparseModel, SparseOptions, georegister


def _line(prefix: str, n: int, y: float, look: tuple[float, float, float] = (0, 0, 1)
          ) -> tuple[list[str], np.ndarray, np.ndarray]:
    names = [f"{prefix}{k:02d}" for k in range(n)]
    centres = np.array([[0.7 * k, y, 0.0] for k in range(n)])
    return names, centres, np.tile(np.asarray(look, float), (n, 1))


def test_cross_piece_pairs_only_between_neighbouring_pieces() -> None:
    a, b = _line("a", 10, 0.0), _line("b", 10, 2.7)
    far = _line("c", 10, 200.0)
    away = _line("d", 10, 1.0, look=(0, 0, -1))  # close by, but looking the other way
    pairs = join.cross_piece_pairs([a, b, far, away, None], neighbours=2, max_distance_m=10.0)
    assert pairs and all({p[0][0], p[1][0]} == {"a", "b"} for p in pairs)
    assert len(pairs) == len(set(pairs)) and all(p[0] < p[1] for p in pairs)
    assert pairs == join.cross_piece_pairs([a, b, far, away, None], neighbours=2, max_distance_m=10.0)
    assert pairs[0] == ("a00", "b00")  # nearest first, ties by name
    assert len(join.cross_piece_pairs([a, b], neighbours=2, max_distance_m=10.0, max_pairs=5)) == 5


def test_fit_error_predicts_a_similarity_fit_to_noisy_positions() -> None:
    """merge.fit_error against a Monte Carlo of Umeyama fits to n noisy positions (per-axis sigma s)."""
    rng = np.random.default_rng(3)
    n, s = 30, 0.03
    truth = np.column_stack([np.linspace(0, 30, n), rng.normal(0, 3, n), rng.normal(0, 2, n)])
    errs = []
    for _ in range(300):
        t = umeyama(truth, truth + rng.normal(0, s, truth.shape))
        errs.append(np.mean(np.sum((t.apply(truth) - truth) ** 2, axis=1)))
    measured = float(np.sqrt(np.mean(errs)))
    assert measured == pytest.approx(merge.fit_error(np.sqrt(3) * s, n), rel=0.15)


def _split(tmp_path: Path) -> tuple[pycolmap.Reconstruction, Path, pycolmap.Reconstruction, pycolmap.Reconstruction,
                                  dict[str, np.ndarray]]:
    """The synthetic scene cut into two pieces that share no image, each in its own arbitrary frame, with the
    scene's frame taken as metres of ENU."""
    rec, db = _synthetic(tmp_path, frames=16)
    ids = sorted(rec.images)
    a = _piece(rec, set(ids[:8]), _random_similarity(5))
    b = _piece(rec, set(ids[8:]), _random_similarity(6))
    truth = {rec.image(i).name: np.asarray(rec.image(i).projection_center()) for i in ids}
    return rec, db, a, b, truth


@pytest.mark.parametrize("sigma", [0.03, 1.5])
def test_gps_tie_joins_pieces_to_the_stated_accuracy(tmp_path: Path, sigma: float) -> None:
    rec, _, a, b, truth = _split(tmp_path)
    rng = np.random.default_rng(11)
    gps = {n: c + rng.normal(0, sigma, 3) for n, c in sorted(truth.items())}
    models = [SparseModel(r, joins=[merge.PieceJoin(k, r.num_reg_images(), "base", 0, 0.0)])
              for k, r in enumerate((a, b))]
    options = SparseOptions(gps_sigma_h_m=sigma, gps_sigma_v_m=sigma, georegistration_max_error_m=max(3.0, 5 * sigma))
    out, warnings = join.tie_by_gps(models, gps, options, georegister)
    assert len(out) == 1 and out[0].merged_from == [0, 1], warnings
    base, tied = out[0].joins
    assert base.method == "base" and tied.method == "gps_only" and tied.support == 8
    got = _centres(out[0].reconstruction)
    assert len(got) == 16
    names = {i: out[0].reconstruction.image(i).name for i in got}
    err = np.array([got[i] - truth[names[i]] for i in got])
    rmse = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
    # Centimetre joins with RTK-grade GPS, metre joins with consumer GPS; the expected error in the same range.
    assert rmse < 1.5 * sigma * np.sqrt(3)
    assert 0.5 * rmse < tied.expected_error < 3 * rmse
    assert any("expected join error" in w for w in warnings)


def test_gps_tie_leaves_pieces_without_gps_apart(tmp_path: Path) -> None:
    _, _, a, b, truth = _split(tmp_path)
    gps = {n: c for n, c in truth.items() if n in {im.name for im in a.images.values()}}
    models = [SparseModel(r, joins=[merge.PieceJoin(k, 8, "base", 0, 0.0)]) for k, r in enumerate((a, b))]
    out, warnings = join.tie_by_gps(models, gps, SparseOptions(gps_sigma_h_m=0.03, gps_sigma_v_m=0.03), georegister)
    assert len(out) == 2 and [j.method for j in out[0].joins] == ["base"]
    assert any("left separate" in w for w in warnings)


def test_gps_check_refuses_a_cross_piece_similarity_that_gps_contradicts(tmp_path: Path) -> None:
    _, _, a, b, truth = _split(tmp_path)
    gps = dict(truth)
    # The true similarity b -> a: fitted on the camera centres of both in the scene's frame.
    ta = umeyama(np.array([truth[im.name] for im in a.images.values()]),
                 np.array([im.projection_center() for im in a.images.values()]))
    tb = umeyama(np.array([im.projection_center() for im in b.images.values()]),
                 np.array([truth[im.name] for im in b.images.values()]))
    good = Similarity(ta.scale * tb.scale, ta.rotation @ tb.rotation, ta.scale * ta.rotation @ tb.translation + ta.translation)
    assert join.gps_consistent(b, a, merge.Alignment(good, "points", 50), gps, sigma_3d_m=0.05)
    # A bay further along (2 m in the scene's frame): a repeated structure's false similarity.
    shift = Similarity(1.0, np.eye(3), ta.scale * ta.rotation @ np.array([2.0, 0, 0]))
    bad = Similarity(good.scale, good.rotation, good.translation + shift.translation)
    assert not join.gps_consistent(b, a, merge.Alignment(bad, "points", 50), gps, sigma_3d_m=0.05)


def test_merge_reports_each_piece_and_its_join(tmp_path: Path) -> None:
    rec, db = _synthetic(tmp_path)
    ids = sorted(rec.images)
    models, _ = merge.merge_models([_piece(rec, set(ids[:8])), _piece(rec, set(ids[6:]), _random_similarity(1))], db)
    (m,) = models
    assert [(j.piece, j.method) for j in m.joins] == [(0, "base"), (1, "shared_points")]
    assert m.joins[1].support >= merge.MIN_POINTS and 0 <= m.joins[1].expected_error < 1e-3


def test_pose_prior_adjustment_keeps_a_consistent_model(tmp_path: Path) -> None:
    rec, _ = _synthetic(tmp_path)
    gps = {im.name: np.asarray(im.projection_center()) for im in rec.images.values()}
    out, w = join.pose_prior_adjust(pycolmap.Reconstruction(rec), gps, 0.03, 0.03)
    assert w is None
    got = np.array([out.image(i).projection_center() for i in sorted(rec.images)])
    want = np.array([rec.image(i).projection_center() for i in sorted(rec.images)])
    assert np.abs(got - want).max() < 1e-3


def test_gps_tie_re_triangulates_across_the_seam(tmp_path: Path) -> None:
    """With the database's matches the joined model gets points seen from both pieces before its adjustment."""
    rec, db, a, b, truth = _split(tmp_path)
    gps = {n: c + np.random.default_rng(12).normal(0, 0.03, 3) for n, c in sorted(truth.items())}
    models = [SparseModel(r, joins=[merge.PieceJoin(k, 8, "base", 0, 0.0)]) for k, r in enumerate((a, b))]
    piece_of = {i: 0 if i in a.reg_image_ids() else 1 for i in rec.reg_image_ids()}
    options = SparseOptions(gps_sigma_h_m=0.03, gps_sigma_v_m=0.03)
    seam = pycolmap.IncrementalPipelineOptions()
    seam.min_num_matches = join.CROSS_MIN_INLIERS
    out, warnings = join.tie_by_gps(models, gps, options, georegister,
                                    lambda r: merge.weld(r, db, tmp_path, tmp_path / "weld", seam))
    (m,) = out
    assert join.seam_points(m.reconstruction, piece_of) > 50
    assert any("re-triangulated across the seams" in w for w in warnings), warnings
    got = _centres(m.reconstruction)
    err = np.array([got[i] - truth[m.reconstruction.image(i).name] for i in got])
    assert float(np.sqrt(np.mean(np.sum(err**2, axis=1)))) < 1.5 * 0.03 * np.sqrt(3)
