"""Images a GPS fit rejects: re-placed against the model they belong to, or left out and named (issue #15).

A GPS fit (georegistration, or a piece's fit in the GPS tie) that rejects an image says that image's pose and
its recorded position disagree by more than any image the fit kept. Which one is wrong cannot be told from the
fit alone, so the image is taken out of the model and its pose estimated again from scratch against the model:
2D-3D correspondences from the database's verified matches to every registered image that observes a 3D point
(not only the tracks it had, which may be the very ones that misplaced it), an absolute pose by LO-RANSAC
refined under its GPS position as a prior (stated accuracy), and, where that pose is still far from GPS, a
second estimate with the camera centre held at GPS and only the rotation found by RANSAC over the bearings. The
image comes back only where a pose with enough inliers lies within the gate of its GPS position; otherwise it
stays unregistered and is reported with the reason.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pycolmap

from .georegistration import GeoFit, umeyama
from .merge import by_image, read_matches

log = logging.getLogger(__name__)

MIN_INLIERS = 20  # 2D-3D inliers a re-placed pose needs (the mapper's abs_pose_min_inliers is 10)
MAX_ERROR_PX = 4.0  # reprojection inlier threshold of both estimates
GATE_K = 3.0  # a re-placed camera lies within this many stated GPS sigmas (or fit RMSEs) of its GPS position
ROTATION_TRIALS = 300


@dataclass(frozen=True)
class Replaced:
    """What became of one rejected image: placed again (with its distance to GPS) or left out (with why)."""

    name: str
    placed: bool
    gps_error_m: float  # the new camera centre's distance to its GPS position; nan when left out
    moved_m: float  # how far the new centre lies from where the image was; nan when it had no pose
    inliers: int
    reason: str  # how it was placed, or why not


def rejected_names(fit: GeoFit) -> list[str]:
    """Images a GPS fit left out as outliers (GeoFit.names order)."""
    return [n for n, ok in zip(fit.names, fit.inliers, strict=True) if not ok]


def gate_m(fit: GeoFit, sigma_3d_m: float) -> float:
    """How far from its GPS position a re-placed camera may lie, metres: GATE_K stated sigmas or fit RMSEs,
    and never tighter than the worst image the fit kept."""
    kept = np.linalg.norm(fit.residuals_m[fit.inliers], axis=1) if fit.inliers.any() else np.zeros(1)
    return float(max(GATE_K * max(sigma_3d_m, fit.rmse_m), kept.max()))


def take_out(rec: pycolmap.Reconstruction, names: list[str]) -> None:
    """Deregister the named images (and their observations) from `rec`, in place."""
    for n in names:
        im = rec.find_image_with_name(n)
        if im is not None and im.has_pose:
            rec.deregister_frame(im.frame_id)


def correspondences(rec: pycolmap.Reconstruction, iid: int, partners: dict, keypoints: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Image `iid`'s keypoint indices, their pixels (n, 2), the 3D points (n, 3) they match through the
    verified matches to registered images of `rec` and those points' ids; each keypoint and each 3D point once
    (first found, partners in id order)."""
    idx: list[int] = []
    pids: list[int] = []
    mine_seen: set[int] = set()
    seen: set[int] = set()
    for other, m in sorted(partners.get(iid, []), key=lambda x: x[0]):
        if not rec.exists_image(other) or not rec.image(other).has_pose:
            continue
        im = rec.image(other)
        for mine, theirs in m:
            p = im.point2D(int(theirs))
            if p.has_point3D() and int(mine) not in mine_seen and p.point3D_id not in seen:
                idx.append(int(mine))
                mine_seen.add(int(mine))
                pids.append(p.point3D_id)
                seen.add(p.point3D_id)
    xyz = np.array([rec.point3D(p).xyz for p in pids], float).reshape(-1, 3)
    return np.array(idx, int), np.asarray(keypoints, float)[idx, :2].reshape(-1, 2), xyz, np.array(pids, int)


def _refine_options(gps: np.ndarray, sigma_h_m: float, sigma_v_m: float) -> pycolmap.AbsolutePoseRefinementOptions:
    o = pycolmap.AbsolutePoseRefinementOptions()
    o.use_position_prior = True
    o.position_prior_in_world = np.asarray(gps, float)
    o.position_prior_covariance = np.diag([sigma_h_m**2, sigma_h_m**2, sigma_v_m**2])
    return o


def pose_by_ransac(xy: np.ndarray, xyz: np.ndarray, camera: pycolmap.Camera, refine: pycolmap.AbsolutePoseRefinementOptions,
                   seed: int) -> tuple[pycolmap.Rigid3d, np.ndarray] | None:
    """LO-RANSAC absolute pose refined under the position prior in `refine`: (cam_from_world, inlier mask)."""
    est = pycolmap.AbsolutePoseEstimationOptions()
    est.ransac.max_error = MAX_ERROR_PX
    est.ransac.random_seed = seed
    got = pycolmap.estimate_and_refine_absolute_pose(xy, xyz, camera, est, refine)
    if got is None:
        return None
    return got["cam_from_world"], np.asarray(got["inlier_mask"], bool).ravel()


def pose_at_centre(centre: np.ndarray, xy: np.ndarray, xyz: np.ndarray, camera: pycolmap.Camera,
                   refine: pycolmap.AbsolutePoseRefinementOptions, seed: int) -> tuple[pycolmap.Rigid3d, np.ndarray] | None:
    """The camera centre held at `centre`: its rotation by RANSAC over two-bearing Kabsch fits (the world
    directions to the 3D points onto the image rays), then the pose refined under the prior in `refine`."""
    ray = np.column_stack([camera.cam_from_img(xy), np.ones(len(xy))])
    ray /= np.linalg.norm(ray, axis=1, keepdims=True)
    d = xyz - centre
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cos_max = np.cos(MAX_ERROR_PX / float(camera.mean_focal_length()))
    rng = np.random.default_rng(seed)
    best = np.zeros(len(xy), bool)
    for _ in range(ROTATION_TRIALS):
        k = rng.choice(len(xy), 2, replace=False)
        if abs(float(d[k[0]] @ d[k[1]])) > 0.9999:  # two near-parallel directions leave the turn about them open
            continue
        r = umeyama(d[k], ray[k], with_scale=False).rotation
        inl = np.sum((d @ r.T) * ray, axis=1) > cos_max
        if inl.sum() > best.sum():
            best = inl
    if best.sum() < 3:
        return None
    r = umeyama(d[best], ray[best], with_scale=False).rotation
    best = np.sum((d @ r.T) * ray, axis=1) > cos_max
    start = pycolmap.Rigid3d(pycolmap.Rotation3d(r), -r @ centre)
    got = pycolmap.refine_absolute_pose(start, xy, xyz, best, camera, refine)
    return (got["cam_from_world"], best) if got is not None else None


def _inliers(pose: pycolmap.Rigid3d, xy: np.ndarray, xyz: np.ndarray, camera: pycolmap.Camera) -> np.ndarray:
    """Reprojection inliers (MAX_ERROR_PX) of `pose`, points in front of the camera only."""
    cam = xyz @ pose.rotation.matrix().T + pose.translation
    front = cam[:, 2] > 1e-9
    px = np.full_like(xy, np.inf)
    if front.any():
        px[front] = camera.img_from_cam(cam[front])
    return front & (np.linalg.norm(px - xy, axis=1) <= MAX_ERROR_PX)


def replace(rec: pycolmap.Reconstruction, database: Path, names: list[str], gps_by_name: dict[str, np.ndarray],
            gate: float, sigma_h_m: float, sigma_v_m: float, *, seed: int = 0) -> list[Replaced]:
    """Estimate the pose of every named image again against `rec` (in ENU metres, where GPS lives) and register
    it where it lands within `gate` metres of its GPS position; the rest are left unregistered. In place."""
    before = {n: np.asarray(im.projection_center()) for n in names
              if (im := rec.find_image_with_name(n)) is not None and im.has_pose}
    take_out(rec, names)
    partners = by_image(read_matches(database, min_matches=15))
    db = pycolmap.Database.open(database)
    out: list[Replaced] = []
    try:
        for name in names:
            row = db.read_image_with_name(name)
            gps = gps_by_name.get(name)
            if row is None or gps is None:
                out.append(Replaced(name, False, np.nan, np.nan, 0, "no GPS position or no features"))
                continue
            iid = row.image_id
            keypoints = db.read_keypoints(iid)
            idx, xy, xyz, pids = correspondences(rec, iid, partners, keypoints)
            moved = before.get(name)
            if len(idx) < MIN_INLIERS:
                out.append(Replaced(name, False, np.nan, np.nan, 0,
                                    f"{len(idx)} 2D-3D matches to the model (at least {MIN_INLIERS} needed)"))
                continue
            if not rec.exists_camera(row.camera_id):
                out.append(Replaced(name, False, np.nan, np.nan, 0, "its camera is not in the model"))
                continue
            camera = rec.camera(row.camera_id)
            refine = _refine_options(gps, sigma_h_m, sigma_v_m)
            result = None
            tried = []
            for how, estimate in (("absolute pose (RANSAC) under its GPS prior", pose_by_ransac),
                                  ("camera centre at GPS, rotation by RANSAC", None)):
                got = (estimate(xy, xyz, camera, refine, seed) if estimate is not None
                       else pose_at_centre(gps, xy, xyz, camera, refine, seed))
                if got is None:
                    tried.append(f"{how}: no pose")
                    continue
                pose = got[0]
                inl = _inliers(pose, xy, xyz, camera)
                centre = -pose.rotation.matrix().T @ pose.translation
                err = float(np.linalg.norm(centre - gps))
                if inl.sum() >= MIN_INLIERS and err <= gate:
                    result = (pose, inl, centre, err, how)
                    break
                tried.append(f"{how}: {int(inl.sum())} inliers, {err:.2f} m from GPS")
            if result is None:
                out.append(Replaced(name, False, np.nan, np.nan, int(len(idx)),
                                    f"no pose within {gate:.2f} m of its GPS with {MIN_INLIERS}+ inliers ("
                                    + "; ".join(tried) + ")"))
                continue
            pose, inl, centre, err, how = result
            _register(rec, iid, row.camera_id, name, keypoints, pose, idx[inl], pids[inl])
            out.append(Replaced(name, True, err, float(np.linalg.norm(centre - moved)) if moved is not None else np.nan,
                                int(inl.sum()), how))
    finally:
        db.close()
    for r in out:
        log.info("GPS-rejected image %s: %s (%s)", r.name, "re-placed" if r.placed else "left out", r.reason)
    return out


def _register(rec: pycolmap.Reconstruction, iid: int, camera_id: int, name: str, keypoints: np.ndarray,
              pose: pycolmap.Rigid3d, idx: np.ndarray, pids: np.ndarray) -> None:
    """Register image `iid` at `pose` (adding it to `rec` where it is not there) with the inlier observations."""
    if rec.exists_image(iid):
        frame = rec.frame(rec.image(iid).frame_id)
        frame.rig_from_world = pose
        rec.register_frame(frame.frame_id)
    else:
        new = pycolmap.Image(name=name, keypoints=np.asarray(keypoints, float)[:, :2].reshape(-1, 2),
                             camera_id=camera_id, image_id=iid)
        rec.add_image_with_trivial_frame(new, pose)
    im = rec.image(iid)
    for k, p in zip(idx, pids, strict=True):
        if not im.point2D(int(k)).has_point3D() and rec.exists_point3D(int(p)):
            rec.add_observation(int(p), pycolmap.TrackElement(iid, int(k)))
