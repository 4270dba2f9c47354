"""Joining the pieces that merging through shared images left apart (issue #15).

Two steps, after ``merge.py`` has merged what shares images. First, cross-piece matching: image pairs between
pieces that are spatial neighbours (camera centres from each piece's own geometry placed by its GPS fit, so
images without GPS count too, and views that look the same way) are matched and verified with a looser inlier
threshold than within a piece, and the pieces are merged again on shared 3D points with a looser minimum
than merge.py's (30 agreeing points instead of 100) -- but only where the similarity agrees with GPS, which is
what rules out the repeated structure (the next bay of identical girders) merge.py's high minimum guards
against. Second, the GPS tie: pieces that still share nothing are each placed in ENU by their own similarity to
GPS (``sparse.georegister``), joined into one model and bundle adjusted together with pose priors weighted by
the stated GPS accuracy; each piece is reported as GPS-tied with the expected error of its join.

Expected errors: a similarity (7 parameters) fitted to n 3D positions with errors of RMS length s places those
positions with an RMS error of s sqrt(7 / (3 n)) (merge.fit_error); a GPS tie's s is the larger of the stated
accuracy (sqrt(2 sh^2 + sv^2)) and what the fit's own residual implies, and the join of two pieces adds both
pieces' errors in quadrature.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pycolmap

from .georegistration import Similarity, robust_similarity, umeyama
from .merge import Alignment, PieceJoin, fit_error, merge_models, register_once, weld
from .reregister import rejected_names, take_out

if TYPE_CHECKING:
    from .sparse import Progress, SparseModel, SparseOptions

# matches and verifies named image pairs into the database, with this minimum of inliers
MatchPairs = Callable[[list[tuple[str, str]], int], None]

log = logging.getLogger(__name__)

CROSS_NEIGHBOURS = 4  # images of each other piece paired with an image, nearest first
CROSS_MAX_DISTANCE_M = 30.0  # camera centres further apart are not paired
CROSS_MAX_ANGLE_DEG = 75.0  # viewing directions further apart are not paired
CROSS_MAX_PAIRS = 4000
CROSS_MIN_INLIERS = 12  # two-view verification between pieces (COLMAP's default, used within: 15)
CROSS_MIN_POINTS = 30  # agreeing 3D points between pieces sharing no image (merge.py: 100), GPS-checked
GPS_CHECK_K = 3.0  # a cross-piece similarity may put the piece's cameras at most this many GPS sigmas off


def gps_sigma_3d(sigma_h_m: float, sigma_v_m: float) -> float:
    """RMS 3D length of a GPS error with horizontal sigma sh per axis and vertical sigma sv, metres."""
    return float(np.sqrt(2 * sigma_h_m**2 + sigma_v_m**2))


def _gps_fit(rec: pycolmap.Reconstruction, gps_by_name: dict[str, np.ndarray]) -> tuple[Similarity, float, int] | None:
    """Least-squares similarity from a model's frame to ENU over its images with GPS, its residual RMS (m), n."""
    ims = [im for im in rec.images.values() if im.has_pose and im.name in gps_by_name]
    if len(ims) < 3:
        return None
    src = np.array([im.projection_center() for im in ims], float)
    dst = np.array([gps_by_name[im.name] for im in ims], float)
    fit = robust_similarity(src, dst, max_error_m=max(3.0, 3 * float(np.std(dst - dst.mean(0)) * 0.05)), seed=0)
    t = fit.transform if fit is not None else umeyama(src, dst)
    rmse = float(np.sqrt(np.mean(np.sum((t.apply(src) - dst) ** 2, axis=1))))
    return t, rmse, len(ims)


def piece_layout(rec: pycolmap.Reconstruction, gps_by_name: dict[str, np.ndarray]
                 ) -> tuple[list[str], np.ndarray, np.ndarray] | None:
    """Names, camera centres (n, 3) and unit viewing directions (n, 3) in ENU of a piece's registered images,
    from its own geometry placed by its GPS fit; None when fewer than 3 of its images carry GPS."""
    got = _gps_fit(rec, gps_by_name)
    if got is None:
        return None
    t = got[0]
    ims = sorted((im for im in rec.images.values() if im.has_pose), key=lambda im: im.name)
    centres = t.apply(np.array([im.projection_center() for im in ims], float))
    dirs = np.array([im.cam_from_world().rotation.matrix()[2] for im in ims], float) @ t.rotation.T
    return [im.name for im in ims], centres, dirs / np.linalg.norm(dirs, axis=1, keepdims=True)


def cross_piece_pairs(layouts: list[tuple[list[str], np.ndarray, np.ndarray] | None], *,
                      neighbours: int = CROSS_NEIGHBOURS, max_distance_m: float = CROSS_MAX_DISTANCE_M,
                      max_angle_deg: float = CROSS_MAX_ANGLE_DEG, max_pairs: int = CROSS_MAX_PAIRS) -> list[tuple[str, str]]:
    """Image pairs between pieces: each image against its `neighbours` nearest images of every other piece
    within `max_distance_m` whose viewing direction is within `max_angle_deg`; nearest pairs first, at most
    `max_pairs`, each pair once (deterministic: ties broken by name)."""
    from scipy.spatial import cKDTree

    cos_max = np.cos(np.radians(max_angle_deg))
    found: dict[tuple[str, str], float] = {}
    for a, la in enumerate(layouts):
        for b, lb in enumerate(layouts):
            if a == b or la is None or lb is None:
                continue
            tree = cKDTree(lb[1])
            k = min(neighbours * 3, len(lb[0]))  # candidates before the angle filter
            dist, idx = tree.query(la[1], k=k, distance_upper_bound=max_distance_m)
            dist, idx = np.atleast_2d(dist.reshape(len(la[0]), -1)), np.atleast_2d(idx.reshape(len(la[0]), -1))
            for i in range(len(la[0])):
                kept = 0
                for d, j in zip(dist[i], idx[i], strict=True):
                    if not np.isfinite(d) or kept >= neighbours:
                        break
                    if float(la[2][i] @ lb[2][j]) < cos_max:
                        continue
                    kept += 1
                    key = tuple(sorted((la[0][i], lb[0][j])))
                    found[key] = min(found.get(key, np.inf), float(d))
    ordered = sorted(found.items(), key=lambda kv: (kv[1], kv[0]))
    return [p for p, _ in ordered[:max_pairs]]


def gps_consistent(piece: pycolmap.Reconstruction, base: pycolmap.Reconstruction, found: Alignment,
                   gps_by_name: dict[str, np.ndarray], sigma_3d_m: float) -> bool:
    """Whether `found` (piece -> base) puts the piece's cameras where their GPS says, within GPS_CHECK_K stated
    sigmas plus the base's own GPS residual; True where either side has too little GPS to tell."""
    fb = _gps_fit(base, gps_by_name)
    ims = [im for im in piece.images.values() if im.has_pose and im.name in gps_by_name]
    if fb is None or len(ims) < 3:
        return True
    t, base_rmse, _ = fb
    src = np.array([im.projection_center() for im in ims], float)
    dst = np.array([gps_by_name[im.name] for im in ims], float)
    err = float(np.sqrt(np.mean(np.sum((t.apply(found.transform.apply(src)) - dst) ** 2, axis=1))))
    ok = err <= GPS_CHECK_K * sigma_3d_m + base_rmse
    log.info("cross-piece similarity: piece cameras %.3f m from GPS (limit %.3f m): %s", err,
             GPS_CHECK_K * sigma_3d_m + base_rmse, "kept" if ok else "refused")
    return ok


def merge_step(recs: list[pycolmap.Reconstruction], submodels: bool, database: Path, image_dir: Path, work: Path,
               gps_by_name: dict[str, np.ndarray], options: SparseOptions,
               mapper_options: pycolmap.IncrementalPipelineOptions, progress: Progress, match_pairs: MatchPairs
               ) -> tuple[list, list[str]]:
    """The mapper's models merged through shared images (merge.py) and, where pieces stay apart, matched across
    and merged again (join_by_matches); each image left to one model. Without `options.merge` every model is
    returned as it is, unless they are this pipeline's own sub-models (`submodels`), always merged back."""
    from .sparse import SparseModel

    warnings: list[str] = []
    if not (options.merge or submodels):
        models = [SparseModel(r, joins=[PieceJoin(k, r.num_reg_images(), "base", 0, 0.0)]) for k, r in enumerate(recs)]
        warnings.extend(register_once(models, options.min_model_size))
        if len(recs) > 1:
            warnings.append(f"images split into {len(recs)} models; all returned (no merging requested)")
        return models, warnings
    progress("merge", 0, len(recs), f"merging {len(recs)} models")
    models, found = merge_models(recs, database)
    warnings.extend(found)
    for k, m in enumerate(models):
        if m.merged_from:
            m.reconstruction = weld(m.reconstruction, database, image_dir, work / "weld" / str(k), mapper_options)
    warnings.extend(register_once(models, options.min_model_size))
    if len(models) > 1 and options.join_pieces and gps_by_name:
        progress("merge", 0, len(models), f"matching across {len(models)} pieces")
        models, found = join_by_matches(models, database, image_dir, work, gps_by_name, options, match_pairs,
                                        mapper_options)
        warnings.extend(found)
        warnings.extend(register_once(models, options.min_model_size))
    return models, warnings


def join_by_matches(models: list, database: Path, image_dir: Path, work: Path, gps_by_name: dict[str, np.ndarray],
                    options: SparseOptions, match_pairs: MatchPairs,
                    mapper_options: pycolmap.IncrementalPipelineOptions) -> tuple[list, list[str]]:
    """Cross-piece matching and a second, GPS-checked merge; `match_pairs(pairs, min_inliers)` matches and
    verifies named image pairs into the database. Returns the models (largest first) and findings."""
    layouts = [piece_layout(m.reconstruction, gps_by_name) for m in models]
    pairs = cross_piece_pairs(layouts)
    if not pairs:
        return models, ["cross-piece matching: no neighbouring images between the pieces (GPS on fewer than 3 "
                        "images of a piece, or none within reach)"]
    match_pairs(pairs, CROSS_MIN_INLIERS)
    sigma = gps_sigma_3d(options.gps_sigma_h_m, options.gps_sigma_v_m)
    before = len(models)
    merged, found = merge_models([m.reconstruction for m in models], database, joins=[m.joins for m in models],
                                 min_unshared=CROSS_MIN_POINTS, min_matches=CROSS_MIN_INLIERS,
                                 accept=lambda p, b, f: gps_consistent(p, b, f, gps_by_name, sigma))
    earlier = {frozenset(j.piece for j in m.joins) for m in models}
    for k, m in enumerate(merged):
        if frozenset(j.piece for j in m.joins) not in earlier:  # joined in this round: tracks across the seam
            m.reconstruction = weld(m.reconstruction, database, image_dir, work / "weld_cross" / str(k), mapper_options)
    warnings = [f"cross-piece matching: {len(pairs)} pairs between {before} pieces; {len(merged)} models after "
                "merging on shared points (GPS-checked)"] + found[1:]
    return merged, warnings


def seam_points(rec: pycolmap.Reconstruction, piece_of: dict[int, int]) -> int:
    """3D points of `rec` whose track has images of two or more pieces (`piece_of`: image id -> piece)."""
    return sum(len({piece_of.get(e.image_id, -1) for e in p.track.elements}) > 1 for p in rec.points3D.values())


def tie_by_gps(models: list, gps_by_name: dict[str, np.ndarray], options: SparseOptions,
               georegister: Callable[[SparseModel, dict[str, np.ndarray], SparseOptions], str | None],
               retriangulate: Callable[[pycolmap.Reconstruction], pycolmap.Reconstruction] | None = None
               ) -> tuple[list, list[str]]:
    """Place every piece in ENU by its own GPS fit (`georegister(model, gps_by_name, options)` -> warning or
    None), join them into the largest one and bundle adjust it under pose priors of the stated accuracy.

    `retriangulate` (the joined model -> re-triangulated from the database's verified matches, down to the
    cross-piece minimum) runs before the adjustment, so that pairs across a seam too weak for the mapper or a
    merge hold 3D points seen from both pieces. An experiment (bench/join_study.py --seam-points), not the
    pipeline's default: on the repaired plan's side-to-soffit seam it made 91 such points and changed nothing
    measurable (camera RMSE 0.0186 against 0.0187 m, worst camera 0.079 against 0.065 m) for 135 s more.

    Pieces that cannot be georegistered stay separate. The joined model's georegistration is cleared so that
    the caller fits it again (about the identity now) and reports its residuals."""
    sigma = gps_sigma_3d(options.gps_sigma_h_m, options.gps_sigma_v_m)
    tied, rest, warnings = [], [], []
    for m in models:
        w = georegister(m, gps_by_name, options)
        if w:
            rest.append(m)
            warnings.append(f"GPS tie: a {m.reconstruction.num_reg_images()}-image piece left separate: {w}")
            continue
        fit = m.georegistration
        m.joins = [replace(j, expected_error=j.expected_error * fit.transform.scale) for j in m.joins]
        # An image its own piece's GPS fit rejects is not carried into the joint adjustment, where its pose
        # would pull on its points under a prior it contradicts: out now, re-placed against the joined model
        # afterwards (sparse.settle_rejected).
        out = rejected_names(fit)
        take_out(m.reconstruction, out)
        m.gps_rejected.extend(out)
        if out:
            warnings.append(f"GPS tie: {len(out)} image(s) of a {m.reconstruction.num_reg_images() + len(out)}-image "
                            f"piece rejected by its GPS fit ({', '.join(out)}), taken out before the join")
        tied.append(m)
    if len(tied) < 2:
        return tied + rest, warnings
    piece_of = {iid: k for k, m in enumerate(tied) for iid in m.reconstruction.reg_image_ids()}

    def tie_error(m: SparseModel) -> float:
        fit = m.georegistration
        assert fit is not None  # every tied piece was georegistered above
        n = int(fit.inliers.sum())
        return max(fit_error(sigma, n), fit_error(fit.rmse_m, n, observed=True))

    base = tied[0]
    e_base = tie_error(base)
    for m in tied[1:]:
        e = float(np.hypot(tie_error(m), e_base))
        n_gps = int(m.georegistration.inliers.sum())
        base.joins.extend(replace(j, method="gps_only", support=n_gps, expected_error=e) if j.method == "base" else
                          replace(j, expected_error=float(np.hypot(j.expected_error, e))) for j in m.joins)
        base.gps_rejected.extend(m.gps_rejected)
        from .merge import merge_into

        merge_into(base.reconstruction, m.reconstruction, Similarity(1.0, np.eye(3), np.zeros(3)))
        warnings.append(f"GPS tie: piece {'+'.join(str(j.piece) for j in m.joins)} ({m.reconstruction.num_reg_images()} "
                        f"images, {n_gps} GPS inliers) placed by GPS, expected join error {e:.3f} m")
    base.merged_from = sorted(j.piece for j in base.joins)
    if retriangulate is not None:
        base.reconstruction = retriangulate(base.reconstruction)
        warnings.append(f"GPS tie: the joined model re-triangulated across the seams: {seam_points(base.reconstruction, piece_of)} "
                        "3D points seen from two pieces enter the joint adjustment")
    base.reconstruction, w = pose_prior_adjust(base.reconstruction, gps_by_name, options.gps_sigma_h_m,
                                               options.gps_sigma_v_m)
    if w:
        warnings.append(w)
    base.georegistration = None
    return [base] + rest, warnings


def pose_prior_adjust(rec: pycolmap.Reconstruction, gps_by_name: dict[str, np.ndarray], sigma_h_m: float,
                      sigma_v_m: float) -> tuple[pycolmap.Reconstruction, str | None]:
    """`rec` (in ENU metres) after one bundle adjustment with a position prior per image of covariance
    diag(sh^2, sh^2, sv^2), intrinsics held; `rec` itself and a warning when that fails."""
    out = pycolmap.Reconstruction(rec)
    cov = np.diag([sigma_h_m**2, sigma_h_m**2, sigma_v_m**2])
    config = pycolmap.BundleAdjustmentConfig()
    priors = []
    for iid in sorted(out.reg_image_ids()):
        im = out.image(iid)
        config.add_image(iid)
        if im.name not in gps_by_name:
            continue
        p = pycolmap.PosePrior()
        p.corr_data_id = pycolmap.data_t(pycolmap.sensor_t(pycolmap.SensorType.CAMERA, im.camera_id), iid)
        p.position = np.asarray(gps_by_name[im.name], float)
        p.position_covariance = cov
        p.coordinate_system = pycolmap.PosePriorCoordinateSystem.CARTESIAN
        priors.append(p)
    for cam_id in out.cameras:
        config.set_constant_cam_intrinsics(cam_id)
    ba = pycolmap.BundleAdjustmentOptions()
    ba.refine_focal_length = ba.refine_extra_params = ba.refine_principal_point = False
    # Rotations held: pieces that share no point are each free to roll about their own flight line (position
    # priors on collinear cameras do not fix it), and a free adjustment of the 159-photo capture with RTK priors
    # drifted there (orientation errors median 5.0 deg, max 18.9 deg against 0.64 / 2.9 deg for the pieces as mapped).
    ba.constant_rig_from_world_rotation = True
    ba.ceres.solver_options.num_threads = 1  # reproducible sums (see sparse.MAPPER_THREADS)
    try:
        adjuster = pycolmap.create_pose_prior_bundle_adjuster(ba, pycolmap.PosePriorBundleAdjustmentOptions(), config,
                                                              priors, out)
        adjuster.solve()
    except Exception as exc:  # noqa: BLE001 - COLMAP raises plain RuntimeErrors
        log.warning("pose-prior bundle adjustment failed: %s", exc)
        return rec, f"GPS tie: the joint bundle adjustment under pose priors failed ({exc}); pieces placed by GPS fits only"
    if not all(np.isfinite(out.image(i).projection_center()).all() for i in out.reg_image_ids()):
        return rec, "GPS tie: the joint bundle adjustment diverged; pieces placed by GPS fits only"
    return out, None
