"""Lengths and areas of points picked in the viewer (seed 002: distance, polyline and area measurements).

Points are local ENU metres. The area of a closed polygon is the norm of its vector area, half the sum of the
cross products of consecutive vertices: exact for a planar polygon, and for a polygon picked on a surface that
is not quite planar it is the area of its projection on the best plane, independent of where the origin is.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

Kind = Literal["distance", "polyline", "area"]
MIN_POINTS: dict[str, int] = {"distance": 2, "polyline": 2, "area": 3}


def polyline_length(points: ArrayLike) -> float:
    """Sum of the segment lengths of an open polyline, metres."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


def polygon_area(points: ArrayLike) -> float:
    """Area of the closed polygon through `points` (square metres), as the norm of its vector area."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(p) < 3:
        return 0.0
    q = p - p.mean(axis=0)  # centred: the cross products stay small and exact for far-away bridges
    return float(0.5 * np.linalg.norm(np.cross(q, np.roll(q, -1, axis=0)).sum(axis=0)))


def measure(kind: Kind, points: ArrayLike) -> float:
    """The value of a measurement: metres for distance and polyline, square metres for area."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    if len(p) < MIN_POINTS[kind] or (kind == "distance" and len(p) != 2):
        raise ValueError(f"a {kind} needs {'exactly' if kind == 'distance' else 'at least'} {MIN_POINTS[kind]} points")
    return polygon_area(p) if kind == "area" else polyline_length(p)

