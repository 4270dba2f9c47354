"""Merging the models COLMAP's mapper returns when the images split into pieces.

Two models are brought into one frame by a robust similarity between 3D points that are the same scene point
in both: points observed by the same keypoint of an image registered in both, and points observed by the two
keypoints of a verified match (from the database) between an image of one and an image of the other. Where the
pieces share an image but hardly any 3D points (each was grown from the opposite side of a weakly textured
view), the shared image's pose gives the rotation and translation and the ratio of point depths at nearby
pixels of that image gives the scale. The piece's images and 3D points then join the base (image ids are the
database's, common to every model) and the merged model is re-triangulated from the database and bundle
adjusted, so that tracks cross the seam. Models that cannot be merged stay separate models.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pycolmap

from .georegistration import Similarity, robust_similarity, umeyama

log = logging.getLogger(__name__)

MIN_POINTS = 12  # 3D-3D correspondences agreeing with the similarity, pieces sharing an image
MIN_INLIER_SHARE = 0.3
MIN_POINTS_UNSHARED = 100  # the same, pieces sharing no image
MIN_DEPTH_PAIRS = 8
DEPTH_PAIR_RADIUS_PX = 60.0
MIN_MATCHES = 15  # verified inliers of a pair used to find correspondences


@dataclass(frozen=True)
class Alignment:
    transform: Similarity  # piece frame -> base frame
    method: str  # "points" or "shared_image"
    support: int  # agreeing 3D-3D correspondences, or depth pairs
    rmse: float = 0.0  # residual of the agreeing correspondences, model units (0 where not a point fit)


@dataclass(frozen=True)
class PieceJoin:
    """How one of the mapper's pieces came into the model that holds it."""

    piece: int  # index among the mapper's models (largest first, failed seeds dropped)
    image_count: int  # images the piece registered
    method: str  # "base", "shared_points", "shared_image_pose", "shared_camera_centres", "cross_piece_matches", "gps_only"
    support: int  # agreeing 3D-3D correspondences, depth pairs, camera centres, or GPS positions
    expected_error: float  # expected RMS camera-position error of the join against the base piece, model units
    # (metres once the model is georegistered; join.py converts)


def fit_error(sigma: float, n: int, *, observed: bool = False) -> float:
    """Expected RMS position error of a 7-parameter similarity fitted to n 3D correspondences whose errors have
    RMS 3D length `sigma`: the mean leverage of a point is 7 / (3 n), so the fitted positions carry
    sigma sqrt(7 / (3 n)). `observed`: sigma is the fit's own residual RMS, which is smaller than the errors'
    by sqrt((3 n - 7) / 3 n)."""
    if 3 * n <= 7:
        return float("inf")
    return float(sigma * np.sqrt(7.0 / (3 * n - 7 if observed else 3 * n)))


Accept = Callable[[pycolmap.Reconstruction, pycolmap.Reconstruction, "Alignment"], bool]


def read_matches(database: Path, min_matches: int = MIN_MATCHES) -> dict[tuple[int, int], np.ndarray]:
    """Verified inlier matches by image pair (a < b), (n, 2) keypoint indices into a's and b's keypoints."""
    db = pycolmap.Database.open(database)
    try:
        pair_ids, geometries = db.read_two_view_geometries()
    finally:
        db.close()
    out = {}
    for pid, g in zip(pair_ids, geometries, strict=True):
        m = np.asarray(g.inlier_matches)
        if len(m) >= min_matches:
            a, b = pycolmap.pair_id_to_image_pair(pid)
            out[(a, b) if a < b else (b, a)] = m if a < b else m[:, ::-1]
    return out


Partners = dict[int, list[tuple[int, np.ndarray]]]


def by_image(matches: dict[tuple[int, int], np.ndarray]) -> Partners:
    """The verified matches of each image: (other image, (n, 2) this image's and the other's keypoint indices)."""
    out: Partners = {}
    for (i, j), m in matches.items():
        out.setdefault(i, []).append((j, m))
        out.setdefault(j, []).append((i, m[:, ::-1]))
    return out


def _registered(rec: pycolmap.Reconstruction) -> set[int]:
    return {i for i, im in rec.images.items() if im.has_pose}


def point_correspondences(piece: pycolmap.Reconstruction, base: pycolmap.Reconstruction,
                          partners: Partners) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) piece points and (n, 3) base points that are the same scene point."""
    rp, rb = _registered(piece), _registered(base)
    ids: set[tuple[int, int]] = set()
    for iid in rp & rb:
        for a, b in zip(piece.image(iid).points2D, base.image(iid).points2D, strict=True):
            if a.has_point3D() and b.has_point3D():
                ids.add((a.point3D_id, b.point3D_id))
    for u in rp:
        for v, mm in partners.get(u, ()):
            if v == u or v not in rb:
                continue
            pu, pv = piece.image(u).points2D, base.image(v).points2D
            for ku, kv in mm:
                if pu[int(ku)].has_point3D() and pv[int(kv)].has_point3D():
                    ids.add((pu[int(ku)].point3D_id, pv[int(kv)].point3D_id))
    ids_sorted = sorted(ids)
    src = np.array([piece.point3D(a).xyz for a, _ in ids_sorted], float).reshape(-1, 3)
    dst = np.array([base.point3D(b).xyz for _, b in ids_sorted], float).reshape(-1, 3)
    return src, dst


def _align_points(src: np.ndarray, dst: np.ndarray, min_points: int, min_share: float) -> Alignment | None:
    if len(src) < min_points:
        return None
    spread = float(np.median(np.linalg.norm(dst - np.median(dst, axis=0), axis=1))) or 1.0
    fit = robust_similarity(src, dst, max_error_m=0.03 * spread, min_inliers=min_points, iterations=1000)
    if fit is None or fit.inlier_count < max(min_points, min_share * len(src)):
        return None
    return Alignment(fit.transform, "points", fit.inlier_count, fit.rmse_m)


def _camera_points(rec: pycolmap.Reconstruction, iid: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel positions (n, 2) and depths (n,) of the 3D points an image observes."""
    im = rec.image(iid)
    pose = im.cam_from_world()
    xy, depth = [], []
    for p in im.points2D:
        if p.has_point3D():
            z = (pose * rec.point3D(p.point3D_id).xyz)[2]
            if z > 0:
                xy.append(p.xy)
                depth.append(z)
    return np.asarray(xy, float).reshape(-1, 2), np.asarray(depth, float)


def _align_shared_image(piece: pycolmap.Reconstruction, base: pycolmap.Reconstruction) -> Alignment | None:
    """Rotation and translation from a shared image's two poses, scale from the depths of points seen at
    nearby pixels of that image; checked against every other shared image's centre."""
    from scipy.spatial import cKDTree

    shared = sorted(_registered(piece) & _registered(base))
    best: Alignment | None = None
    for iid in shared:
        xy_p, d_p = _camera_points(piece, iid)
        xy_b, d_b = _camera_points(base, iid)
        if len(d_p) < 3 or len(d_b) < 3:
            continue
        dist, k = cKDTree(xy_p).query(xy_b, distance_upper_bound=DEPTH_PAIR_RADIUS_PX)
        ok = np.isfinite(dist)
        if ok.sum() < MIN_DEPTH_PAIRS or (best is not None and ok.sum() <= best.support):
            continue
        scale = float(np.median(d_b[ok] / d_p[k[ok]]))
        tp, tb = piece.image(iid).cam_from_world(), base.image(iid).cam_from_world()
        rp, rb = tp.rotation.matrix(), tb.rotation.matrix()
        rot = rb.T @ rp
        trans = rb.T @ (scale * np.asarray(tp.translation) - np.asarray(tb.translation))
        best = Alignment(Similarity(scale, rot, trans), "shared_image", int(ok.sum()))
    if best is None:
        return None
    if len(shared) >= 2:  # the other shared images must agree (5 % of their spread)
        cp = np.array([piece.image(i).projection_center() for i in shared])
        cb = np.array([base.image(i).projection_center() for i in shared])
        err = np.linalg.norm(best.transform.apply(cp) - cb, axis=1)
        extent = float(np.linalg.norm(cb - cb.mean(0), axis=1).max()) or 1.0
        if err.max() > 0.05 * extent:
            return None
    return best


def align(piece: pycolmap.Reconstruction, base: pycolmap.Reconstruction, partners: Partners,
          min_unshared: int = MIN_POINTS_UNSHARED) -> Alignment | None:
    """The similarity taking `piece` into `base`'s frame, or None when they cannot be tied together.

    Pieces that share no registered image need MIN_POINTS_UNSHARED agreeing points: the mapper has already
    declined to join them over the same matches, and a repeated structure (the next bay of identical girders)
    gives a few dozen false matches that agree with one false similarity (join.py loosens this between pieces
    only with a GPS check on the result)."""
    shared = sorted(_registered(piece) & _registered(base))
    src, dst = point_correspondences(piece, base, partners)
    if not shared:
        return _align_points(src, dst, min_unshared, 0.5)
    found = _align_points(src, dst, MIN_POINTS, MIN_INLIER_SHARE)
    if found is None:
        found = _align_shared_image(piece, base)
    if found is None and len(shared) >= 3:  # camera centres, as a last resort
        cp = np.array([piece.image(i).projection_center() for i in shared])
        cb = np.array([base.image(i).projection_center() for i in shared])
        spread = float(np.linalg.norm(cb - cb.mean(0), axis=1).mean()) or 1.0
        fit = robust_similarity(cp, cb, max_error_m=0.1 * spread, min_inliers=3)
        if fit is not None and fit.inlier_count >= 3:
            found = Alignment(umeyama(cp[fit.inliers], cb[fit.inliers]), "camera_centres", fit.inlier_count)
    return found


def merge_into(base: pycolmap.Reconstruction, piece: pycolmap.Reconstruction, transform: Similarity) -> int:
    """Add `piece` (moved by `transform`) to `base` in place; returns the number of images added."""
    from .sparse import to_sim3d

    piece = pycolmap.Reconstruction(piece)
    piece.transform(to_sim3d(transform))
    for cam_id, cam in piece.cameras.items():
        if not base.exists_camera(cam_id):
            base.add_camera_with_trivial_rig(cam)
    added = 0
    for img_id, im in piece.images.items():
        if not im.has_pose or base.exists_image(img_id):
            continue
        new = pycolmap.Image(name=im.name, keypoints=np.array([p.xy for p in im.points2D]).reshape(-1, 2),
                             camera_id=im.camera_id, image_id=img_id)
        base.add_image_with_trivial_frame(new, im.cam_from_world())
        added += 1
    for p in piece.points3D.values():
        elems = []
        for e in p.track.elements:
            if not base.exists_image(e.image_id):
                continue
            im = base.image(e.image_id)
            if e.point2D_idx < im.num_points2D() and not im.point2D(e.point2D_idx).has_point3D():
                elems.append(pycolmap.TrackElement(e.image_id, e.point2D_idx))
        if len(elems) >= 2:
            base.add_point3D(p.xyz, pycolmap.Track(elems), p.color)
    return added


def weld(rec: pycolmap.Reconstruction, database: Path, image_dir: Path, work: Path,
         options: pycolmap.IncrementalPipelineOptions) -> pycolmap.Reconstruction:
    """Re-triangulate a merged model from the database's matches (tracks now cross the seams) and bundle
    adjust it; the model as it was when that fails."""
    work.mkdir(parents=True, exist_ok=True)
    try:
        out = pycolmap.triangulate_points(rec, database, image_dir, work, clear_points=False, options=options,
                                          refine_intrinsics=False)
    except Exception as exc:  # noqa: BLE001 - COLMAP raises plain RuntimeErrors
        log.warning("re-triangulating a merged model failed: %s", exc)
        return rec
    return out if out.num_reg_images() >= rec.num_reg_images() else rec


def drop_failed_seeds(recs: list[pycolmap.Reconstruction], min_size: int) -> list[pycolmap.Reconstruction]:
    """The mapper's models (largest first) less the ones that add nothing: fewer than `min_size` registered
    images while a larger model exists, or every registered image also registered in a larger model.

    COLMAP drops a model under its min_model_size except the first one it built, which it keeps whatever its
    size. On the splice-plate ring that first model is often a failed seed: the initial pair's two-view bundle
    adjustment refines the shared RADIAL camera's distortion from ~64 points on a plane to k1 = 1.1, k2 = 15,
    COLMAP then ignores every correspondence into a camera with such parameters, and the model stops at its
    two images. The next model starts from two other images and registers all of them, the seed's two
    included, so the seed came back as a second, two-image model whose images were counted twice."""
    kept: list[pycolmap.Reconstruction] = []
    for r in sorted(recs, key=lambda r: -r.num_reg_images()):
        reg = _registered(r)
        if not reg:
            continue
        if kept and (len(reg) < min_size or any(reg <= _registered(k) for k in kept)):
            log.info("dropped a %d-image model (under %d images, or all of them in a larger model)", len(reg),
                     min_size)
            continue
        kept.append(r)
    return kept


def register_once(models: list, min_size: int) -> list[str]:
    """Leave every image to the largest model that registered it (`models` largest first, changed in place).

    COLMAP lets a later model register up to max_model_overlap images of earlier ones, so that pieces can be
    merged through them; pieces that still could not be merged must not report those images twice. A model
    left with fewer than `min_size` images is removed. Returns findings for the result's warnings."""
    warnings: list[str] = []
    claimed: set[int] = set()
    for k, m in enumerate(list(models)):
        rec = m.reconstruction
        shared = sorted(_registered(rec) & claimed)
        for iid in shared:
            rec.deregister_frame(rec.image(iid).frame_id)
        if shared:
            warnings.append(f"model {k}: {len(shared)} images also registered in a larger model are left to it")
        if shared and k > 0 and rec.num_reg_images() < min_size:
            models.remove(m)
            warnings.append(f"model {k} removed: {rec.num_reg_images()} images of its own (under {min_size})")
            continue
        claimed |= _registered(rec)
    return warnings


def _join_method(found: Alignment, n_shared: int) -> str:
    if found.method == "points":
        return "shared_points" if n_shared else "cross_piece_matches"
    return {"shared_image": "shared_image_pose", "camera_centres": "shared_camera_centres"}[found.method]


def _join_error(found: Alignment, base: pycolmap.Reconstruction) -> float:
    """Expected error of one join in the base's units; a pose or centre join is rated at 1 % of the base's spread."""
    if found.method == "points":
        return fit_error(found.rmse, found.support, observed=True)
    cb = np.array([im.projection_center() for im in base.images.values() if im.has_pose]).reshape(-1, 3)
    return 0.01 * float(np.linalg.norm(cb - cb.mean(0), axis=1).mean()) if len(cb) else 0.0


def merge_models(recs: list[pycolmap.Reconstruction], database: Path | None = None, *,
                 joins: list[list[PieceJoin]] | None = None, min_unshared: int = MIN_POINTS_UNSHARED,
                 min_matches: int = MIN_MATCHES, accept: Accept | None = None) -> tuple[list, list[str]]:
    """Models (largest first) after merging pieces that can be tied together, and human-readable findings.

    A piece is merged into the first (largest) model it aligns with; passes repeat until nothing changes, so a
    piece that only ties to another piece joins once that one has joined. `joins` carries the join records of
    models merged before (default: each model is its own base piece); `accept` may refuse an alignment (join.py's
    GPS check when the thresholds are loosened)."""
    from .sparse import SparseModel

    partners = by_image(read_matches(database, min_matches)) if database is not None and len(recs) > 1 else {}
    if joins is None:
        joins = [[PieceJoin(k, r.num_reg_images(), "base", 0, 0.0)] for k, r in enumerate(recs)]
    models = [SparseModel(pycolmap.Reconstruction(r), joins=list(j)) for r, j in zip(recs, joins, strict=True)]
    warnings: list[str] = []
    changed = True
    while changed and len(models) > 1:
        changed = False
        for k in range(1, len(models)):
            piece = models[k].reconstruction
            for b in range(k):
                found = align(piece, models[b].reconstruction, partners, min_unshared)
                if found is None or (accept is not None and not accept(piece, models[b].reconstruction, found)):
                    continue
                n_shared = len(_registered(piece) & _registered(models[b].reconstruction))
                method, err = _join_method(found, n_shared), _join_error(found, models[b].reconstruction)
                err_base = found.transform.scale * err  # the piece's earlier joins are in its own units
                models[b].joins.extend(
                    replace(j, method=method, support=found.support, expected_error=err) if j.method == "base" else
                    replace(j, expected_error=float(np.hypot(found.transform.scale * j.expected_error, err_base)))
                    for j in models[k].joins)
                added = merge_into(models[b].reconstruction, piece, found.transform)
                pieces_k = "+".join(str(j.piece) for j in models[k].joins)
                warnings.append(f"model {pieces_k} ({piece.num_reg_images()} images) merged into "
                                f"model {models[b].joins[0].piece}: {found.support} {found.method.replace('_', ' ')} "
                                f"correspondences, {n_shared} shared images, {added} images added")
                del models[k]
                changed = True
                break
            if changed:
                break
    for m in models:
        m.merged_from = sorted(j.piece for j in m.joins) if len(m.joins) > 1 else []
    models.sort(key=lambda m: -m.reconstruction.num_reg_images())
    if len(recs) > 1:
        warnings.insert(0, f"images split into {len(recs)} models; {len(models)} returned after merging")
    return models, warnings
