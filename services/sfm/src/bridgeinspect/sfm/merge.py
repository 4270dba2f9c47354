"""Merging models that share registered images (COLMAP's models may overlap by up to 20 images).

A piece is brought into the base model's frame by a robust similarity between the camera centres of the
shared images, then its images and 3D points join the base (image ids are the database's, common to every
model). Pieces with fewer than MIN_SHARED shared images stay separate models.
"""

from __future__ import annotations

import numpy as np
import pycolmap

from .georegistration import robust_similarity

MIN_SHARED = 3


def _centres(rec: pycolmap.Reconstruction) -> dict[int, np.ndarray]:
    return {i: np.asarray(im.projection_center(), float) for i, im in rec.images.items() if im.has_pose}


def merge_into(base: pycolmap.Reconstruction, piece: pycolmap.Reconstruction) -> int | None:
    """Merge `piece` into `base` in place; returns the number of shared images used, or None if too few."""
    cb, cp = _centres(base), _centres(piece)
    shared = sorted(set(cb) & set(cp))
    if len(shared) < MIN_SHARED:
        return None
    src, dst = np.array([cp[i] for i in shared]), np.array([cb[i] for i in shared])
    spread = float(np.linalg.norm(dst - dst.mean(0), axis=1).mean()) or 1.0
    fit = robust_similarity(src, dst, max_error_m=0.1 * spread, min_inliers=MIN_SHARED)
    if fit is None:
        return None
    from .sparse import to_sim3d

    piece.transform(to_sim3d(fit.transform))
    for cam_id, cam in piece.cameras.items():
        if not base.exists_camera(cam_id):
            base.add_camera_with_trivial_rig(cam)
    for img_id, im in piece.images.items():
        if not im.has_pose or base.exists_image(img_id):
            continue
        new = pycolmap.Image(name=im.name, keypoints=np.array([p.xy for p in im.points2D]).reshape(-1, 2),
                             camera_id=im.camera_id, image_id=img_id)
        base.add_image_with_trivial_frame(new, im.cam_from_world())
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
    return len(shared)


def merge_models(recs: list[pycolmap.Reconstruction]) -> tuple[list, list[str]]:
    """Models (largest first) after merging overlapping pieces, and human-readable findings."""
    from .sparse import SparseModel

    models = [SparseModel(recs[0], merged_from=[])]
    warnings: list[str] = []
    for k, rec in enumerate(recs[1:], start=1):
        done = False
        for m in models:
            n = merge_into(m.reconstruction, rec)
            if n is not None:
                m.merged_from = m.merged_from or [models.index(m)]
                m.merged_from.append(k)
                warnings.append(f"model {k} ({rec.num_reg_images()} images) merged through {n} shared images")
                done = True
                break
        if not done:
            models.append(SparseModel(rec))
    if len(recs) > 1:
        warnings.insert(0, f"images split into {len(recs)} models; {len(models)} returned after merging")
    return models, warnings
