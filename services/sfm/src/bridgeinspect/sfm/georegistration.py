"""Georegistration: a robust similarity from the SfM frame to local ENU (core.geodesy.LocalFrame).

The similarity x_enu = s R x_sfm + t is fitted to camera centres and their EXIF GPS positions (Umeyama's
closed form inside RANSAC, then refitted on the inliers); residuals are reported in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar


@dataclass(frozen=True)
class Similarity:
    """x_dst = scale * rotation @ x_src + translation."""

    scale: float
    rotation: np.ndarray
    translation: np.ndarray

    def apply(self, x: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(x, float) @ self.rotation.T + self.translation

    @staticmethod
    def identity() -> Similarity:
        return Similarity(1.0, np.eye(3), np.zeros(3))


@dataclass(frozen=True)
class GeoFit:
    """A robust similarity fit and its residuals over the inliers, metres."""

    transform: Similarity
    inliers: np.ndarray  # bool per input point
    rmse_m: float
    horizontal_rmse_m: float
    vertical_rmse_m: float
    residuals_m: np.ndarray  # (N, 3) dst - transform(src) for every point
    names: tuple[str, ...] = ()  # the image of each point, where the caller names them

    @property
    def inlier_count(self) -> int:
        return int(self.inliers.sum())


def umeyama(src: np.ndarray, dst: np.ndarray, *, with_scale: bool = True, weights: np.ndarray | None = None) -> Similarity:
    """Least-squares similarity taking src (N, 3) onto dst (N, 3) (Umeyama 1991); with `weights` (N,), the
    weighted least squares (each point's squared residual times its weight, e.g. 1 / sigma^2)."""
    if weights is None:  # the unweighted arithmetic exactly as before weights existed: the same bits
        mu_s, mu_d = src.mean(0), dst.mean(0)
        a, b = src - mu_s, dst - mu_d
        cov = b.T @ a / len(src)
    else:
        w = np.asarray(weights, float) / np.sum(weights)
        mu_s, mu_d = w @ src, w @ dst
        a, b = src - mu_s, dst - mu_d
        cov = (b * w[:, None]).T @ a
    u, d, vt = np.linalg.svd(cov)
    s = np.eye(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        s[2, 2] = -1
    r = u @ s @ vt
    var = (a**2).sum() / len(src) if weights is None else float(w @ (a**2).sum(1))
    scale = float(np.trace(np.diag(d) @ s) / var) if with_scale and var > 0 else 1.0
    return Similarity(scale, r, mu_d - scale * r @ mu_s)


ADAPTIVE_K = 2.5
# A camera layout whose spread across its main axis pins the rotation about that axis to no better than this
# (GPS noise / (cross spread x sqrt(n)), radians) is treated as a line (level_roll).
LINE_ROLL_MAX_RAD = 0.035


def residual_stats(res: np.ndarray) -> tuple[float, float, float]:
    if len(res) == 0:
        return 0.0, 0.0, 0.0
    return (float(np.sqrt((res**2).sum(1).mean())), float(np.sqrt((res[:, :2] ** 2).sum(1).mean())),
            float(np.sqrt((res[:, 2] ** 2).mean())))


def robust_similarity(src: np.ndarray, dst: np.ndarray, *, max_error_m: float = 3.0, iterations: int = 500,
                      seed: int = 0, min_inliers: int = 3, adaptive: bool = False) -> GeoFit | None:
    """RANSAC over minimal 3-point Umeyama fits, refitted on the largest inlier set; None when fewer than
    min_inliers points agree or the points are degenerate (collinear).

    adaptive: the refit's inlier threshold grows to ADAPTIVE_K x the median inlier residual where that is
    larger than max_error_m. GPS noise of 1 m horizontal and 2 m vertical puts a fifth of the fixes beyond 3 m
    (the 3D error norm is 2.4 m RMS); leaving them out biases the fit (on the twin's capture: 0.76 m against
    0.60 m camera error with all of them), while a gross fix (tens of metres) still falls out."""
    src, dst = np.asarray(src, float), np.asarray(dst, float)
    n = len(src)
    if n < 3:
        return None
    rng = np.random.default_rng(seed)
    best = np.zeros(n, dtype=bool)
    best_err = np.inf
    for _ in range(iterations if n > 3 else 1):
        idx = rng.choice(n, 3, replace=False) if n > 3 else np.arange(3)
        s3 = src[idx]
        if np.linalg.matrix_rank(s3 - s3.mean(0), tol=1e-9 * max(1.0, np.abs(s3).max())) < 2:
            continue
        t = umeyama(s3, dst[idx])
        err = np.linalg.norm(dst - t.apply(src), axis=1)
        inl = err < max_error_m
        score = np.minimum(err, max_error_m).sum()
        if inl.sum() > best.sum() or (inl.sum() == best.sum() and score < best_err):
            best, best_err = inl, score
    if best.sum() < max(min_inliers, 3):
        return None
    threshold = max_error_m
    for _ in range(8 if adaptive else 3):  # refit on the inliers, re-select
        t = umeyama(src[best], dst[best])
        err = np.linalg.norm(dst - t.apply(src), axis=1)
        if adaptive:
            threshold = max(max_error_m, ADAPTIVE_K * float(np.median(err[best])))
        new = err < threshold
        if new.sum() < 3 or (new == best).all():
            break
        best = new
    res = dst - t.apply(src)
    rmse, h, v = residual_stats(res[best])
    return GeoFit(t, best, rmse, h, v, res)


def level_roll(t: Similarity, src: np.ndarray, x_axes: np.ndarray, y_axes: np.ndarray, sigma_m: float) -> Similarity:
    """Fix the rotation about the flight line that GPS positions leave open when the cameras lie on a line.

    src: (n, 3) camera centres in the model's frame; x_axes, y_axes: (n, 3) the cameras' image right and down
    directions in that frame; sigma_m: the GPS noise. When the centres' spread across their main axis pins the
    rotation about it (LINE_ROLL_MAX_RAD), `t` is returned as it is. Otherwise the model turns about the line
    through the centres' centroid so that the image x axes are level, as a stabilised gimbal holds them, with the
    image y axes pointing down; where the x axes run along the line (a camera looking across it), the y axes are
    brought closest to down instead.
    """
    q = t.apply(src)
    c = q.mean(0)
    w, v = np.linalg.eigh(np.cov((q - c).T) if len(q) > 1 else np.eye(3))
    axis, cross_spread = v[:, 2], float(np.sqrt(max(w[1], 0.0)))
    if len(q) < 2 or sigma_m / (max(cross_spread, 1e-9) * np.sqrt(len(q))) < LINE_ROLL_MAX_RAD:
        return t
    xw, yw = np.asarray(x_axes, float) @ t.rotation.T, np.asarray(y_axes, float) @ t.rotation.T
    up = np.array([0.0, 0.0, 1.0])

    def level(th: float) -> float:  # mean squared height of the image x axes
        return float(((xw @ _axis_rotation(axis, th).T @ up) ** 2).mean())

    def down(th: float) -> float:  # mean height of the image y axes
        return float((yw @ _axis_rotation(axis, th).T @ up).mean())

    thetas = np.linspace(-np.pi, np.pi, 721)[:-1]
    lv = np.array([level(th) for th in thetas])
    dn = np.array([down(th) for th in thetas])
    if np.ptp(lv) > 0.05:  # the x axes constrain the turn: of the two level turns, the one with y down
        minima = np.flatnonzero((lv <= np.roll(lv, 1)) & (lv <= np.roll(lv, -1)))
        cand = minima[np.argsort(lv[minima])][:2]
        k, cost = int(cand[np.argmin(dn[cand])]), level
    else:
        k, cost = int(np.argmin(dn)), down
    step = thetas[1] - thetas[0]
    theta = float(minimize_scalar(cost, bounds=(thetas[k] - step, thetas[k] + step), method="bounded",
                                  options={"xatol": 1e-9}).x)
    r = _axis_rotation(axis, theta)
    return Similarity(t.scale, r @ t.rotation, r @ (t.translation - c) + c)


def _axis_rotation(axis: np.ndarray, theta: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(theta) * k + (1 - np.cos(theta)) * k @ k


def alignment_rmse(estimated: np.ndarray, truth: np.ndarray) -> tuple[float, np.ndarray]:
    """RMSE (metres) of estimated positions after their least-squares similarity onto truth, and the
    per-point error norms."""
    t = umeyama(estimated, truth)
    err = np.linalg.norm(truth - t.apply(estimated), axis=1)
    return float(np.sqrt((err**2).mean())), err
