"""Picking a point on a cloud or a mesh by ray casting (seed 002, "Interactive Web-Based Viewers": measurements
by ray casting with a cylindrical ray that returns the first hit along its direction).

The pick volume is a cylinder of radius r0 around the ray, widened by `slope` metres per metre of depth: slope 0
is the paper's cylinder; slope = pixel radius x the camera's angle per pixel makes it a fixed radius in screen
pixels at every depth, which is what a user's click means in a perspective view. The paper stops at the first
point inside the volume, so a pick can be off by the cloud's spacing, and more where the cloud is sparse or
noisy. Here the points of the front surface near that first hit (within a depth window) get a least-squares
plane, and the ray is intersected with it: the picked position lies on the clicked ray itself, with the depth
of the local surface, so its error no longer depends on the point spacing. Where the neighbourhood has no
plane (fewer than 3 points, or a line, or a plane seen edge-on), the position is still taken on the ray, at the
first hit's depth ("ray_depth"); `refine=False` returns the paper's first-hit point itself.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class Ray:
    """A ray in local ENU metres; `direction` is normalised on creation."""

    origin: Vec
    direction: Vec

    @staticmethod
    def of(origin: Iterable[float], direction: Iterable[float]) -> Ray:
        d = np.asarray(list(direction), dtype=float)
        norm = float(np.linalg.norm(d))
        if not np.isfinite(norm) or norm == 0:
            raise ValueError("the ray direction must be a non-zero finite vector")
        return Ray(np.asarray(list(origin), dtype=float), d / norm)

    def at(self, t: float) -> Vec:
        return self.origin + t * self.direction


@dataclass(frozen=True)
class Pick:
    """A picked surface point: position, unit normal towards the ray origin (None for a first-hit pick), depth
    along the ray, the points the plane was fitted to and how the position was found ("plane" or "first_hit")."""

    position: Vec
    normal: Vec | None
    depth_m: float
    support: int
    method: str


def radius_at(t: NDArray[np.float64] | float, r0: float, slope: float) -> NDArray[np.float64] | float:
    """Pick radius (metres) at depth t along the ray."""
    return r0 + slope * t


def in_volume(points: Vec, ray: Ray, *, r0: float, slope: float, t_min: float = 0.0
              ) -> tuple[NDArray[np.bool_], Vec, Vec]:
    """Which points lie in the pick volume: (mask, depth along the ray, distance from the ray)."""
    rel = points - ray.origin
    t = rel @ ray.direction
    perp = np.linalg.norm(rel - t[:, None] * ray.direction, axis=1)
    return (t > t_min) & (perp <= radius_at(t, r0, slope)), t, perp


def fit_plane(points: Vec) -> tuple[Vec, Vec, float] | None:
    """Least-squares plane (centroid, unit normal, rms distance) of >= 3 points; None when they form no plane."""
    if len(points) < 3:
        return None
    c = points.mean(axis=0)
    _, s, vt = np.linalg.svd(points - c, full_matrices=False)
    # A line or a point (second singular value ~ 0) has no unique plane.
    if s[1] <= 1e-9 * max(s[0], 1e-12):
        return None
    return c, vt[2], float(s[2] / np.sqrt(len(points)))


def pick_points(points: Vec, ray: Ray, *, r0: float, slope: float, depth_window_m: float | None = None,
                t_min: float = 0.0, refine: bool = True) -> Pick | None:
    """The first surface the pick volume meets in `points` ((n, 3) metres); None when it meets none.

    The front surface is every point in the volume within `depth_window_m` behind the first hit (default:
    twice the pick radius there, at least 5 mm, enough for a surface tilted 60 degrees to the ray).
    `refine=False` returns the paper's first hit.
    """
    if len(points) == 0:
        return None
    inside, t, _ = in_volume(points, ray, r0=r0, slope=slope, t_min=t_min)
    if not inside.any():
        return None
    ti = t[inside]
    first = int(np.argmin(ti))
    t_first = float(ti[first])
    window = depth_window_m if depth_window_m is not None else max(2.0 * float(radius_at(t_first, r0, slope)),
                                                                   0.005)
    front = points[inside][ti <= t_first + window]
    plane = fit_plane(front) if refine else None
    if plane is not None:
        c, n, _ = plane
        denom = float(n @ ray.direction)
        # A plane seen edge-on (within ~6 degrees) gives an unstable intersection: keep the first hit there.
        if abs(denom) > 0.1:
            t_hit = float(n @ (c - ray.origin)) / denom
            if t_first - window <= t_hit <= t_first + window:
                normal = -n if denom > 0 else n
                return Pick(ray.at(t_hit), normal, t_hit, len(front), "plane")
    if not refine:
        return Pick(points[inside][first], None, t_first, len(front), "first_hit")
    return Pick(ray.at(t_first), None, t_first, len(front), "ray_depth")


def ray_triangles(ray: Ray, v0: Vec, v1: Vec, v2: Vec, *, chunk: int = 262_144) -> tuple[float, int] | None:
    """Nearest intersection of a ray with triangles (Moller-Trumbore): (depth m, triangle index), or None."""
    best_t, best_i = np.inf, -1
    for s in range(0, len(v0), chunk):
        a, b, c = v0[s:s + chunk], v1[s:s + chunk], v2[s:s + chunk]
        e1, e2 = b - a, c - a
        p = np.cross(ray.direction, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        tv = ray.origin - a
        u = np.einsum("ij,ij->i", tv, p) * inv
        q = np.cross(tv, e1)
        v = (q @ ray.direction) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9)
        if hit.any():
            k = int(np.argmin(np.where(hit, t, np.inf)))
            if t[k] < best_t:
                best_t, best_i = float(t[k]), s + k
    return (best_t, best_i) if best_i >= 0 else None
