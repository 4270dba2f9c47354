"""Synthetic posed cameras and objects on plain arrays, for the algorithm tests (no twin, no rendering)."""

from __future__ import annotations

import numpy as np

from bridgeinspect.mapper.boxes import Detections
from bridgeinspect.mapper.cameras import Intrinsics, Views

BOLT = 6


def look_at(eye: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-to-camera (R, t) of a camera at eye looking at target, image up towards +z."""
    z = target - eye
    z = z / np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.95 else np.array([0.0, 1.0, 0.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    r = np.stack([x, y, z])
    return r, -r @ eye


def camera_line(n: int, *, start: np.ndarray, step: np.ndarray, target_offset: np.ndarray,
                lens: Intrinsics) -> Views:
    """n cameras along a line, each looking at its position + target_offset."""
    rs, ts = [], []
    for k in range(n):
        eye = start + k * step
        r, t = look_at(eye, eye + target_offset)
        rs.append(r)
        ts.append(t)
    return Views([f"img-{k:03d}" for k in range(n)], [lens], np.zeros(n), np.array(rs), np.array(ts))


def grid_plate(rows: int, cols: int, *, pitch: float, gauge: float, origin: np.ndarray) -> np.ndarray:
    """Bolt centres on a vertical plate (x along the bridge, z up) facing -y."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    return np.column_stack([origin[0] + c.ravel() * gauge, np.full(r.size, origin[1]), origin[2] + r.ravel() * pitch])


def boxes_of(views: Views, points: np.ndarray, size_m: float, *, rng: np.random.Generator, centre_sigma_px: float,
             cls: int = BOLT) -> Detections:
    """A box per (view, point) where the point projects inside the image: centred on the projection (plus
    noise), as wide as size_m at its depth."""
    nv, npt = len(views), len(points)
    vi = np.repeat(np.arange(nv), npt)
    pi = np.tile(np.arange(npt), nv)
    uv, z = views.project(vi, points[pi])
    ok = (z > 0) & views.inside(vi, uv, margin_px=2)
    vi, pi, uv, z = vi[ok], pi[ok], uv[ok], z[ok]
    half = 0.5 * size_m * views.focal[vi] / z
    uv = uv + rng.normal(0, centre_sigma_px, uv.shape)
    box = np.column_stack([uv[:, 0] - half, uv[:, 1] - half, uv[:, 0] + half, uv[:, 1] + half])
    ids = [f"{views.image_ids[v]}/{p}" for v, p in zip(vi, pi, strict=True)]
    det = Detections(vi, np.full(len(vi), cls), box, rng.uniform(0.6, 0.95, len(vi)), ids)
    det.truth = pi  # type: ignore[attr-defined]
    return det
