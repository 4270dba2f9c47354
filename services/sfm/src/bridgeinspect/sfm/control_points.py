"""Ground control points: triangulated in a registered model from their image observations, then one similarity
onto local ENU fitted to them and to the GPS camera centres, each weighted by the inverse of its variance.

A surveyed point (centimetres) outweighs a GPS fix (metres) by about 10^4, so with 3 or more control points the
fit is theirs and GPS only breaks ties; with fewer, GPS holds the scale and rotation and the control points pull
the translation. Check points are triangulated and reported but left out of the fit, so their error is an
independent estimate of the georeferencing accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pycolmap
from scipy.optimize import least_squares

from .georegistration import GeoFit, Similarity, residual_stats, umeyama

if TYPE_CHECKING:
    from .sparse import SparseModel

# A control point is left out only when its distance from the fit of the others is this many times the others'
# own RMS spread (and over its stated-accuracy limit): far off from points that agree, not merely off.
OUTLIER_RATIO = 4.0


@dataclass(frozen=True)
class ControlPoint:
    """A surveyed point in local ENU metres and where it appears (image file name, x px, y px; COLMAP's pixel
    convention, centre of the first pixel at 0.5)."""

    gcp_id: str
    enu: np.ndarray
    observations: tuple[tuple[str, float, float], ...]
    check: bool = False
    sigma_h_m: float = 0.02
    sigma_v_m: float = 0.03

    @property
    def weight(self) -> float:
        """Inverse mean variance per axis, 1 / m^2."""
        return 3.0 / (2 * self.sigma_h_m**2 + self.sigma_v_m**2)


@dataclass(frozen=True)
class ControlResidual:
    """A triangulated control or check point after the fit: surveyed minus reconstructed, ENU metres."""

    gcp_id: str
    check: bool
    residual_enu_m: np.ndarray
    observations: int
    reprojection_px: float
    in_fit: bool = True  # False for check points and for a control point left out as mis-marked

    @property
    def error_m(self) -> float:
        return float(np.linalg.norm(self.residual_enu_m))


@dataclass(frozen=True)
class ControlFit:
    """The similarity from the model's current frame onto ENU and what it left."""

    transform: Similarity
    source: str  # "gcp", "gcp+gps"
    residuals: list[ControlResidual]
    gps: GeoFit | None  # GPS camera centres' residuals under `transform` (None without GPS in the fit)

    def rmse(self, check: bool) -> float:
        """RMS error of the check points (check) or of the control points in the fit, metres."""
        r = [p.error_m for p in self.residuals if (p.check if check else p.in_fit)]
        return float(np.sqrt(np.mean(np.square(r)))) if r else 0.0

    @property
    def control_count(self) -> int:
        """Control points in the fit."""
        return sum(p.in_fit for p in self.residuals)


def triangulate(rec: pycolmap.Reconstruction, observations: tuple[tuple[str, float, float], ...]
                ) -> tuple[np.ndarray, int, float] | None:
    """A point's position in the model's frame from its observations in registered images (linear, then refined
    on pixel residuals), the observations used and the RMS reprojection error (px); None when fewer than 2
    registered images see it or it falls behind a camera."""
    by_name = {im.name: im for im in rec.images.values() if im.has_pose}
    used = [(by_name[n], x, y) for n, x, y in observations if n in by_name]
    if len(used) < 2:
        return None
    cams = [rec.cameras[im.camera_id] for im, _, _ in used]
    poses = [np.asarray(im.cam_from_world().matrix(), float) for im, _, _ in used]  # (3, 4) each
    pix = np.array([[x, y] for _, x, y in used], float)
    norm = np.array([np.asarray(c.cam_from_img(p[None]), float).reshape(2) for c, p in zip(cams, pix, strict=True)])
    rows = []
    for P, (u, v) in zip(poses, norm, strict=True):
        rows += [u * P[2] - P[0], v * P[2] - P[1]]
    _, _, vt = np.linalg.svd(np.array(rows))
    if abs(vt[-1, 3]) < 1e-12:
        return None
    x0 = vt[-1, :3] / vt[-1, 3]

    def residuals(x: np.ndarray) -> np.ndarray:
        out = []
        for c, P, p in zip(cams, poses, pix, strict=True):
            xc = P[:, :3] @ x + P[:, 3]
            out.append(np.asarray(c.img_from_cam(xc[None]), float).reshape(2) - p if xc[2] > 0 else np.full(2, 1e3))
        return np.concatenate(out)

    x = least_squares(residuals, x0, method="lm").x
    if any((P[:, :3] @ x + P[:, 3])[2] <= 0 for P in poses):
        return None
    r = residuals(x).reshape(-1, 2)
    return x, len(used), float(np.sqrt((r**2).sum(1).mean()))


def fit_control(rec: pycolmap.Reconstruction, points: list[ControlPoint], gps_src: np.ndarray, gps_dst: np.ndarray,
                gps_sigma_m: float) -> tuple[ControlFit | None, list[str]]:
    """The weighted similarity from the model's frame to ENU over the triangulated control points and the GPS camera
    centres (gps_src in the model's frame, gps_dst ENU, both (n, 3)); and warnings. None when the control points
    cannot fix the frame: fewer than 3 triangulated (non-collinear) ones without GPS, or none at all."""
    warnings: list[str] = []
    tri: list[tuple[ControlPoint, np.ndarray, int, float]] = []
    for p in points:
        got = triangulate(rec, p.observations)
        if got is None:
            warnings.append(f"ground control point {p.gcp_id!r}: seen in fewer than 2 registered images, not used")
            continue
        tri.append((p, *got))
    control = [t for t in tri if not t[0].check]
    gps_src, gps_dst = np.asarray(gps_src, float).reshape(-1, 3), np.asarray(gps_dst, float).reshape(-1, 3)
    if not control or (len(control) < 3 and len(gps_src) < 3):
        warnings.append(f"{len(control)} ground control points triangulated (check points aside): 3 are needed "
                        "without GPS, 1 with it; georeferenced from GPS only, if at all")
        return None, warnings
    src = np.array([t[1] for t in control])
    if len(gps_src) < 3 and np.linalg.matrix_rank(src - src.mean(0), tol=1e-6 * max(np.ptp(src), 1e-9)) < 2:
        warnings.append("the ground control points lie on a line: they leave the rotation about it open")
        return None, warnings
    enu = np.array([t[0].enu for t in control])
    w = np.r_[[t[0].weight for t in control], np.full(len(gps_src), 1.0 / gps_sigma_m**2)]
    limit = np.array([max(10 * np.sqrt(2 * t[0].sigma_h_m**2 + t[0].sigma_v_m**2), 0.1) for t in control])
    use = np.ones(len(control), bool)
    gps_w = np.ones(len(gps_src), bool)

    def fit_of(keep: np.ndarray) -> Similarity:
        return umeyama(np.vstack([src[keep], gps_src]), np.vstack([enu[keep], gps_dst]), weights=w[np.r_[keep, gps_w]])

    while True:  # a mis-marked point: the one farthest from the fit of the others, while 3 others remain
        t = fit_of(use)
        if use.sum() < 4 or (np.linalg.norm(enu - t.apply(src), axis=1)[use] <= limit[use]).all():
            break
        loo_m = np.full(len(control), -np.inf)
        without: dict[int, tuple[np.ndarray, Similarity]] = {}  # each point's leave-one-out fit, kept for the worst
        for i in np.flatnonzero(use):
            keep = use.copy()
            keep[i] = False
            without[int(i)] = (keep, fit_of(keep))
            loo_m[i] = np.linalg.norm(enu[i] - without[int(i)][1].apply(src[i][None])[0])
        worst = int(np.argmax(loo_m / limit))
        if loo_m[worst] <= limit[worst]:
            break
        keep, t_keep = without[worst]
        # Only an outlier among points that agree: a survey less accurate than stated (hand-held GPS, metres)
        # makes every point miss a centimetre limit, and dropping them in turn would leave three that agree by
        # chance (seen on real kite photos: 5 of 8 points left out, the rest 3-6 m off at check).
        if loo_m[worst] <= OUTLIER_RATIO * _spread(enu[keep], t_keep.apply(src[keep]), len(gps_src)):
            break
        use[worst] = False
    dropped = {c[0].gcp_id for c, u in zip(control, use, strict=True) if not u}
    residuals = [ControlResidual(p.gcp_id, p.check, np.asarray(p.enu, float) - t.apply(x[None])[0], n, e,
                                 not p.check and p.gcp_id not in dropped) for p, x, n, e in tri]
    spread = _spread(enu[use], t.apply(src[use]), len(gps_src))
    stated = float(np.median([np.sqrt(2 * c[0].sigma_h_m**2 + c[0].sigma_v_m**2) for c in control]))
    for r, (p, *_rest) in zip(residuals, tri, strict=True):
        sigma = float(np.sqrt(2 * p.sigma_h_m**2 + p.sigma_v_m**2))
        if not r.check and (r.gcp_id in dropped or r.error_m > max(10 * sigma, 0.1, OUTLIER_RATIO * spread)):
            warnings.append(f"ground control point {r.gcp_id!r}: {r.error_m:.3f} m from the fit (sigma {sigma:.3f} m)"
                            + (", left out of it" if r.gcp_id in dropped else "")
                            + ": a mis-marked observation or a wrong survey?")
    if use.sum() >= 4 and spread > max(10 * stated, 0.1):
        warnings.append(f"the {int(use.sum())} control points agree with each other only to {spread:.3f} m RMS, "
                        f"{spread / stated:.0f} x their stated accuracy ({stated:.3f} m): the survey is less accurate "
                        "than stated (state its accuracy), or the model is distorted")
    gps = None
    if len(gps_src):
        res = gps_dst - t.apply(gps_src)
        rmse, h, v = residual_stats(res)
        gps = GeoFit(t, np.ones(len(res), bool), rmse, h, v, res)
    return ControlFit(t, "gcp+gps" if len(gps_src) else "gcp", residuals, gps), warnings


def _spread(enu: np.ndarray, fitted: np.ndarray, gps_count: int) -> float:
    """RMS distance between surveyed and fitted control points, metres, corrected for the similarity's 7
    parameters when the control points alone fix it (no GPS centres in the fit)."""
    if not len(enu):
        return 0.0
    ms = float(np.mean(np.sum((enu - fitted) ** 2, axis=1)))
    dof = 3 * len(enu) - (0 if gps_count >= 3 else 7)
    return float(np.sqrt(ms * 3 * len(enu) / max(dof, 1)))


def compose(after: Similarity, before: Similarity) -> Similarity:
    """after(before(x)) as one similarity."""
    return Similarity(after.scale * before.scale, after.rotation @ before.rotation,
                      after.scale * after.rotation @ before.translation + after.translation)


def georeference(model: SparseModel, points: list[ControlPoint], gps_by_name: dict[str, np.ndarray],
                 gps_sigma_m: float) -> tuple[ControlFit | None, list[str]]:
    """Fit and apply the control-point similarity to a sparse.SparseModel (its reconstruction transformed, its
    georegistration replaced by the composed transform from the SfM frame); the GPS centres in the fit are the
    inliers of the model's GPS georegistration where it had one, else every registered image with GPS."""
    from .sparse import to_sim3d

    rec = model.reconstruction
    images = [im for im in rec.images.values() if im.has_pose and im.name in gps_by_name]
    if model.georegistration is not None and len(model.georegistration.inliers) == len(images):
        images = [im for im, ok in zip(images, model.georegistration.inliers, strict=True) if ok]
    src = np.array([im.projection_center() for im in images], float).reshape(-1, 3)
    dst = np.array([gps_by_name[im.name] for im in images], float).reshape(-1, 3)
    fit, warnings = fit_control(rec, points, src, dst, gps_sigma_m)
    if fit is None:
        return None, warnings
    rec.transform(to_sim3d(fit.transform))
    before = model.georegistration.transform if model.georegistration is not None else Similarity.identity()
    total = compose(fit.transform, before)
    g = fit.gps
    model.georegistration = (GeoFit(total, g.inliers, g.rmse_m, g.horizontal_rmse_m, g.vertical_rmse_m, g.residuals_m)
                             if g is not None else GeoFit(total, np.zeros(0, bool), 0.0, 0.0, 0.0, np.zeros((0, 3))))
    return fit, warnings
