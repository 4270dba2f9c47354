"""Intrinsics by provenance: a calibrated camera is held, a focal length from EXIF or the camera database is refined
with its prior kept as a Gaussian soft constraint, and a guessed one is left to the mapper.

COLMAP's bundle adjustment has no residual for an intrinsics prior, so the prior enters through the focal length's
profile: bundle adjustment with the focal length free gives the data's estimate f_d; two more with it held at
f_d (1 +- delta) give the curvature k of the profile chi-square (everything else re-optimised, chi-square in units
of the residuals' own variance); the posterior of a Gaussian prior f0 +- sigma and that quadratic profile is

    f* = (k f_d + f0 / sigma^2) / (k + 1 / sigma^2)

and a last adjustment holds the focal length at f* and refines the rest. A flight line over a flat soffit, where
the data cannot tell the focal length from the depth, has k close to 0 and keeps the prior; eleven photos around
a building, where it can, follow the data. Cameras are profiled one at a time, the others held at their f_d.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
import pycolmap

if TYPE_CHECKING:
    from .sparse import CameraPrior

# Relative standard deviation of a focal-length prior by where it came from. The maker's focal-plane resolution
# and a database sensor width are exact up to the nominal focal length in millimetres (rounded in EXIF, and a
# zoom or focus shifts it by a few per cent); a 35 mm equivalent adds a rounded integer and a crop factor.
PRIOR_SIGMA = {"exif_sensor": 0.03, "camera_db": 0.03, "exif_35mm": 0.08}
PROFILE_STEP = 0.02  # delta: the profile's half-width, relative to f_d


@dataclass(frozen=True)
class Calibration:
    """What refinement did to one camera (pixels; change relative to the prior)."""

    camera_id: str  # the pipeline's camera id
    source: str  # provenance: "hint", "exif_sensor", "camera_db", "exif_35mm", "default"
    treatment: str  # "held" (calibrated), "soft_prior", "free" (refined by the mapper alone), "fixed_focal"
    prior_focal_px: float
    refined_focal_px: float
    data_focal_px: float = 0.0  # the data's own estimate (focal free), soft_prior only
    prior_sigma_px: float = 0.0
    data_sigma_px: float = 0.0  # 1 / sqrt(k): the data's standard deviation of the focal length; inf when flat
    prior_params: tuple[float, ...] = ()
    refined_params: tuple[float, ...] = ()
    reprojection_before_px: float = 0.0
    reprojection_after_px: float = 0.0

    @property
    def focal_change(self) -> float:
        """Refined over prior focal length, minus one."""
        return self.refined_focal_px / self.prior_focal_px - 1.0 if self.prior_focal_px else 0.0

    def as_dict(self) -> dict:
        d = asdict(self)
        d["focal_change_percent"] = 100.0 * self.focal_change
        d["data_sigma_px"] = d["data_sigma_px"] if np.isfinite(d["data_sigma_px"]) else None
        return d


def posterior_focal(f_data: float, curvature: float, f_prior: float, sigma_prior: float) -> float:
    """Focal length minimising curvature (f - f_data)^2 + ((f - f_prior) / sigma_prior)^2; the prior where the
    profile is flat or not convex."""
    if not np.isfinite(curvature) or curvature <= 0:
        return f_prior
    w = 1.0 / sigma_prior**2
    return (curvature * f_data + w * f_prior) / (curvature + w)


def profile_curvature(costs: tuple[float, float, float], f_data: float, step: float, variance: float) -> float:
    """k of chi^2(f) ~ chi^2(f_d) + k (f - f_d)^2 from Ceres costs (half the squared residuals) at f_d (1 - step),
    f_d and f_d (1 + step); variance: of one residual component, px^2."""
    lo, mid, hi = (2.0 * c / variance for c in costs)
    h = f_data * step
    return (lo + hi - 2.0 * mid) / (2.0 * h * h)


def _adjust(rec: pycolmap.Reconstruction, *, refine_focal: bool, constant: set[int]) -> tuple[float, int]:
    """Global bundle adjustment of every registered image on one thread (reproducible); (Ceres final cost,
    residuals). Cameras in `constant` keep all their intrinsics."""
    bo = pycolmap.BundleAdjustmentOptions()
    bo.refine_focal_length = refine_focal
    bo.refine_extra_params = True
    bo.refine_principal_point = False
    bo.print_summary = False
    bo.ceres.solver_options.num_threads = 1
    cfg = pycolmap.BundleAdjustmentConfig()
    for iid in rec.reg_image_ids():
        cfg.add_image(iid)
    for cid in constant:
        cfg.set_constant_cam_intrinsics(cid)
    cfg.fix_gauge(pycolmap.BundleAdjustmentGauge.THREE_POINTS)
    summary = pycolmap.create_default_bundle_adjuster(bo, cfg, rec).solve()
    rec.update_point_3d_errors()  # the reconstruction's reprojection figures read each point's stored error
    return float(summary.todict()["ceres_summary"]["final_cost"]), int(summary.num_residuals)


def _focal(cam: pycolmap.Camera) -> float:
    return float(np.mean(cam.params[list(cam.focal_length_idxs())]))


def _set_focal(rec: pycolmap.Reconstruction, cid: int, f: float) -> None:
    cam = rec.cameras[cid]
    p = np.asarray(cam.params, float).copy()
    idx = list(cam.focal_length_idxs())
    p[idx] *= f / float(np.mean(p[idx]))  # fx and fy scale together: the profile is over the focal length
    cam.params = p.tolist()
    rec.cameras[cid] = cam


def refine_with_priors(rec: pycolmap.Reconstruction, soft: dict[int, tuple[str, float, float]],
                       held: set[int]) -> dict[int, tuple[float, float, float]]:
    """Refine the model in place: every camera in `soft` (COLMAP id -> (pipeline camera id, prior focal px, prior
    sigma px)) under its prior, the `held` ones constant. Returns per soft camera (f_d, data sigma px, f*)."""
    if not soft or rec.num_reg_images() < 3:
        return {}
    work = pycolmap.Reconstruction(rec)
    c_mid, n = _adjust(work, refine_focal=True, constant=held)
    variance = 2.0 * c_mid / max(n, 1)
    f_data = {cid: _focal(work.cameras[cid]) for cid in soft}
    # Cameras not in `soft` and not held (a guessed focal length) keep their free estimate while one is profiled.
    fixed_rest = held | {cid for cid in work.cameras if cid not in soft and cid not in held}
    out: dict[int, tuple[float, float, float]] = {}
    for cid, (_, f0, sigma) in soft.items():
        costs = []
        for s in (-PROFILE_STEP, PROFILE_STEP):
            trial = pycolmap.Reconstruction(work)
            _set_focal(trial, cid, f_data[cid] * (1 + s))
            costs.append(_adjust(trial, refine_focal=False, constant=fixed_rest)[0])
        k = profile_curvature((costs[0], c_mid, costs[1]), f_data[cid], PROFILE_STEP, variance)
        f_star = posterior_focal(f_data[cid], k, f0, sigma)
        out[cid] = (f_data[cid], 1 / np.sqrt(k) if k > 0 else float("inf"), f_star)
    # The model handed on: the mapper's, with every soft camera at its posterior focal length and the rest adjusted.
    for cid, (_, _, f_star) in out.items():
        _set_focal(rec, cid, f_star)
    _adjust(rec, refine_focal=False, constant=held)
    return out


def refine_intrinsics(rec: pycolmap.Reconstruction, priors: dict[str, CameraPrior], colmap_cam: dict[str, int],
                      mode: str) -> list[Calibration]:
    """Intrinsics by provenance after mapping ("auto"): calibrated cameras and caller focal lengths held, EXIF and
    camera-database focal lengths refined under their priors (intrinsics.py), guessed ones as the mapper left
    them. Returns what happened to each camera of the model."""
    present = {c: cid for c, cid in colmap_cam.items() if cid in rec.cameras}
    soft = {}
    if mode == "auto":
        soft = {cid: (c, priors[c].params[0], PRIOR_SIGMA[priors[c].source] * priors[c].params[0])
                for c, cid in present.items() if not priors[c].fixed and priors[c].source in PRIOR_SIGMA}
    held = {cid for c, cid in present.items() if priors[c].source == "hint" or priors[c].fixed}
    before = float(rec.compute_mean_reprojection_error()) if rec.num_points3D() else 0.0
    got = refine_with_priors(rec, soft, held)
    after = float(rec.compute_mean_reprojection_error()) if rec.num_points3D() else 0.0
    out = []
    for c, cid in present.items():
        p, cam = priors[c], rec.cameras[cid]
        f = float(np.mean(np.asarray(cam.params)[list(cam.focal_length_idxs())]))
        if cid in got:
            f_data, data_sigma, _ = got[cid]
            how, extra = "soft_prior", {"data_focal_px": f_data, "data_sigma_px": data_sigma,
                                        "prior_sigma_px": soft[cid][2]}
        else:
            how = ("held" if p.fixed else "fixed_focal" if p.source == "hint" or mode == "none" else
                   "free" if mode == "all" or p.source == "default" else "fixed_focal")
            extra = {}
        out.append(Calibration(c, p.source, how, float(p.params[0]), f, prior_params=tuple(p.params),
                               refined_params=tuple(float(x) for x in cam.params), reprojection_before_px=before,
                               reprojection_after_px=after, **extra))
    return out
