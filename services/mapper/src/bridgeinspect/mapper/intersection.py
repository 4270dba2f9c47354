"""Least-squares intersection of viewing rays (seed 000 §3.3.2): a point from its observations in several posed
views, by minimising the reprojection error with a robust loss; its covariance; an oriented 3D box that fits
the observed 2D boxes.

Observations are undistorted once into ideal normalised coordinates, so the adjustment works on a pinhole
model; residuals are scaled by the focal length into pixels. The reported errors are exact (re-distorted).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .cameras import Views

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

LOSSES = ("none", "huber", "cauchy")
GN_ITERATIONS = 12
MIN_SIGMA_PX = 0.3  # the a-posteriori noise is floored: two perfect views would claim a zero covariance
BOX_PRIOR_PX = 2.0


@dataclass
class PointFit:
    """An adjusted point: position, 3x3 covariance (m^2), exact pixel residual per observation, ray angles."""

    point: FloatArray
    covariance: FloatArray
    residual_px: FloatArray
    max_angle_deg: float
    converged: bool


def midpoint(origins: FloatArray, dirs: FloatArray) -> FloatArray:
    """The point closest to a bundle of rays in the least-squares sense (unit directions)."""
    eye = np.eye(3)
    proj = eye[None] - dirs[:, :, None] * dirs[:, None, :]
    a = proj.sum(axis=0)
    b = np.einsum("nij,nj->i", proj, origins)
    return np.linalg.lstsq(a, b, rcond=None)[0]


def ray_pairs(o1: FloatArray, d1: FloatArray, o2: FloatArray, d2: FloatArray
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Closest approach of ray pairs (broadcast): distance, parameters s and u along each ray, and the midpoint."""
    w0 = o1 - o2
    b = np.einsum("...i,...i->...", d1, d2)
    d = np.einsum("...i,...i->...", d1, w0)
    e = np.einsum("...i,...i->...", d2, w0)
    denom = np.maximum(1 - b * b, 1e-12)
    s = (b * e - d) / denom
    u = (e - b * d) / denom
    p1 = o1 + s[..., None] * d1
    p2 = o2 + u[..., None] * d2
    return np.linalg.norm(p1 - p2, axis=-1), s, u, 0.5 * (p1 + p2)


def _weights(r: FloatArray, loss: str, scale: float) -> FloatArray:
    if loss == "huber":
        return np.where(r <= scale, 1.0, scale / np.maximum(r, 1e-12))
    if loss == "cauchy":
        return 1.0 / (1.0 + (r / scale) ** 2)
    return np.ones_like(r)


def max_ray_angle_deg(point: FloatArray, centres: FloatArray) -> float:
    """Largest angle between the rays from the camera centres to the point, degrees."""
    d = centres - point
    d = d / np.maximum(np.linalg.norm(d, axis=1, keepdims=True), 1e-12)
    if len(d) < 2:
        return 0.0
    cos = np.clip(d @ d.T, -1.0, 1.0)
    return float(np.degrees(np.arccos(cos.min())))


def adjust_point(views: Views, view: IntArray, uv: FloatArray, start: FloatArray, *, loss: str = "huber",
                 scale_px: float = 1.5, xy: FloatArray | None = None) -> PointFit:
    """Gauss-Newton with iteratively reweighted residuals: the point whose projections best meet `uv` (pixels)
    in views `view`; `xy`, the observations already undistorted, saves the undistortion."""
    view = np.asarray(view, np.int64)
    xy = views.normalise(view, uv) if xy is None else xy
    f = views.focal[view]
    R, t = views.R[view], views.t[view]
    x = np.asarray(start, float).copy()
    converged = False
    w = np.ones(len(view))
    jac = np.zeros((len(view), 2, 3))
    for _ in range(GN_ITERATIONS):
        pc = np.einsum("nij,j->ni", R, x) + t
        z = np.where(pc[:, 2] > 1e-6, pc[:, 2], 1e-6)
        p = pc[:, :2] / z[:, None]
        res = (p - xy) * f[:, None]
        rn = np.linalg.norm(res, axis=1)
        w = _weights(rn, loss, scale_px)
        # d(p)/d(pc) = [[1/z, 0, -x/z^2], [0, 1/z, -y/z^2]]; d(pc)/dX = R
        dp = np.zeros((len(view), 2, 3))
        dp[:, 0, 0] = 1 / z
        dp[:, 1, 1] = 1 / z
        dp[:, 0, 2] = -pc[:, 0] / z**2
        dp[:, 1, 2] = -pc[:, 1] / z**2
        jac = np.einsum("nab,nbc->nac", dp, R) * f[:, None, None]
        jtj = np.einsum("n,nai,naj->ij", w, jac, jac)
        jtr = np.einsum("n,nai,na->i", w, jac, res)
        try:
            step = np.linalg.solve(jtj + 1e-12 * np.eye(3), -jtr)
        except np.linalg.LinAlgError:
            break
        x = x + step
        if np.linalg.norm(step) < 1e-7:
            converged = True
            break
    uv_hat, depth = views.project(view, np.repeat(x[None], len(view), 0))
    resid = np.linalg.norm(uv_hat - uv, axis=1)
    resid[~(depth > 0)] = np.inf
    jtj = np.einsum("n,nai,naj->ij", w, jac, jac)
    dof = max(2 * len(view) - 3, 1)
    finite = np.isfinite(resid)
    sigma2 = max(float(np.sum(w[finite] * resid[finite] ** 2)) / dof, MIN_SIGMA_PX**2)
    try:
        cov = sigma2 * np.linalg.inv(jtj)
    except np.linalg.LinAlgError:
        cov = np.full((3, 3), np.inf)
    return PointFit(x, cov, resid, max_ray_angle_deg(x, views.centres[view]), converged)


def box_frame(normal: FloatArray) -> FloatArray:
    """Columns u, v, n: n the (unit) facing normal, u horizontal across it (east when n is vertical)."""
    n = np.asarray(normal, float) / max(np.linalg.norm(normal), 1e-12)
    up = np.array([0.0, 0.0, 1.0])
    u = np.cross(up, n)
    if np.linalg.norm(u) < 1e-6:
        u = np.array([1.0, 0.0, 0.0]) - n[0] * n
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return np.column_stack([u, v, n])


_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def _box_residuals(views: Views, view: IntArray, boxes: FloatArray, centre: FloatArray, axes: FloatArray,
                   log_half: FloatArray) -> FloatArray:
    half = np.exp(log_half)
    corners = centre + (_CORNERS * half) @ axes.T  # (8, 3)
    m = len(view)
    uv, depth = views.project(np.repeat(view, 8), np.tile(corners, (m, 1)))
    uv = uv.reshape(m, 8, 2)
    proj = np.concatenate([uv.min(axis=1), uv.max(axis=1)], axis=1)
    res = proj - boxes
    res[~np.isfinite(res)] = 1e3
    return res.ravel()


def fit_box(views: Views, view: IntArray, boxes: FloatArray, centre: FloatArray, normal: FloatArray,
            *, iterations: int = 4) -> tuple[FloatArray, FloatArray, float]:
    """Half extents (m, along u, v, n of box_frame(normal)) of the box about `centre` whose projections best
    fit the observed boxes (least squares on the four edges, Gauss-Newton on log extents with a numeric
    Jacobian); returns the axes, half extents and the RMS edge residual in pixels."""
    view = np.asarray(view, np.int64)
    axes = box_frame(normal)
    pc = views.to_camera(view, np.repeat(centre[None], len(view), 0))
    depth = np.maximum(pc[:, 2], 1e-3)
    size_px = np.median(np.maximum(boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1]))
    start = float(np.median(depth)) * max(float(size_px), 1.0) / float(np.median(views.focal[view])) / 2
    p = np.log(np.full(3, max(start, 1e-4)))
    eps = 1e-3

    def residuals(q: FloatArray) -> FloatArray:
        # The depth along n is barely observed by views facing the object: a weak prior keeps it near the
        # mean of the two observed extents (a compact object), worth BOX_PRIOR_PX of edge error per e-fold.
        prior = BOX_PRIOR_PX * (q[2] - 0.5 * (q[0] + q[1]))
        return np.append(_box_residuals(views, view, boxes, centre, axes, q), prior)

    for _ in range(iterations):
        r0 = residuals(p)
        jac = np.empty((len(r0), 3))
        for k in range(3):
            q = p.copy()
            q[k] += eps
            jac[:, k] = (residuals(q) - r0) / eps
        jtj = jac.T @ jac + 1e-6 * np.eye(3)
        step = np.linalg.solve(jtj, -jac.T @ r0)
        step = np.clip(step, -1.0, 1.0)
        p = np.clip(p + step, np.log(1e-4), np.log(50.0))
        if np.abs(step).max() < 1e-2:  # 1 % of the extent
            break
    r = _box_residuals(views, view, boxes, centre, axes, p)
    return axes, np.exp(p), float(np.sqrt(np.mean(r**2)))
