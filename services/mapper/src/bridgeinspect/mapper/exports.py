"""Exports of located objects and mapped defects: GeoJSON in WGS84 and PLY line sets in local ENU.

WGS84 comes from a caller-supplied function ((N, 3) ENU metres -> (N, 3) longitude deg, latitude deg, height m),
so this module knows no site origin or projection.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
EnuToLonLatH = Callable[[FloatArray], FloatArray]

CLASS_COLOURS = {  # ObjectClass -> RGB
    1: (230, 30, 30), 2: (240, 140, 20), 3: (150, 60, 200), 4: (80, 200, 240), 5: (200, 90, 30),
    6: (40, 180, 60), 7: (255, 0, 255),
}
_BOX_EDGES = [(0, 1), (0, 2), (1, 3), (2, 3), (4, 5), (4, 6), (5, 7), (6, 7), (0, 4), (1, 5), (2, 6), (3, 7)]
_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def box_corners(centre: FloatArray, axes: FloatArray, half: FloatArray) -> FloatArray:
    """The 8 corners (ENU) of an oriented box (axes as columns)."""
    return centre + (_CORNERS * half) @ axes.T


def line_set_ply(polylines: Iterable[tuple[FloatArray, bool, int]], points: Iterable[tuple[FloatArray, int]] = ()
                 ) -> bytes:
    """ASCII PLY of polylines ((K, 3) vertices, closed, class) as edges and of single points, coloured by class."""
    verts: list[tuple[float, ...]] = []  # x, y, z, red, green, blue
    edges: list[tuple[int, int]] = []
    for p, cls in points:
        verts.append((*map(float, p), *CLASS_COLOURS.get(cls, (255, 255, 255))))
    for poly, closed, cls in polylines:
        base = len(verts)
        colour = CLASS_COLOURS.get(cls, (255, 255, 255))
        verts += [(*map(float, q), *colour) for q in poly]
        k = len(poly)
        edges += [(base + i, base + i + 1) for i in range(k - 1)]
        if closed and k > 2:
            edges.append((base + k - 1, base))
    head = (
        "ply\nformat ascii 1.0\ncomment bridgeinspect mapper, local ENU metres\n"
        f"element vertex {len(verts)}\nproperty double x\nproperty double y\nproperty double z\n"
        "property uchar red\nproperty uchar green\nproperty uchar blue\n"
        f"element edge {len(edges)}\nproperty int vertex1\nproperty int vertex2\nend_header\n"
    )
    body = "".join(f"{x:.5f} {y:.5f} {z:.5f} {r} {g} {b}\n" for x, y, z, r, g, b in verts)
    body += "".join(f"{a} {b}\n" for a, b in edges)
    return (head + body).encode()


def boxes_ply(items: Iterable[tuple[FloatArray, FloatArray | None, FloatArray | None, int]]) -> bytes:
    """Centres and oriented-box wireframes of located objects: (centre, axes, half extents, class)."""
    lines, points = [], []
    for centre, axes, half, cls in items:
        points.append((centre, cls))
        if axes is not None and half is not None:
            c = box_corners(centre, axes, half)
            for a, b in _BOX_EDGES:
                lines.append((c[[a, b]], False, cls))
    return line_set_ply(lines, points)


def _coords(enu: FloatArray, to_wgs84: EnuToLonLatH) -> list[list[float]]:
    return [[round(float(x), 9) for x in p] for p in to_wgs84(np.asarray(enu, float).reshape(-1, 3))]


def feature(geometry: str, enu: FloatArray, to_wgs84: EnuToLonLatH, properties: dict) -> dict:
    """One GeoJSON feature: Point, LineString or Polygon (closed by repeating the first vertex)."""
    if geometry == "Point":
        coords: object = _coords(enu, to_wgs84)[0]
    elif geometry == "LineString":
        coords = _coords(enu, to_wgs84)
    else:
        ring = _coords(enu, to_wgs84)
        coords = [ring + ring[:1]]
    return {"type": "Feature", "geometry": {"type": geometry, "coordinates": coords}, "properties": properties}


def collection(features: list[dict]) -> dict:
    return {"type": "FeatureCollection", "features": features}
