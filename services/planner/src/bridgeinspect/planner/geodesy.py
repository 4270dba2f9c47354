"""Headings, the region polygons in the bridge frame and their checks.

The local ENU frame (bridgeinspect.core.geodesy.LocalFrame) has its origin on the ground under the region (x east,
y north, z up, metres). The bridge frame turns ENU about z so that u runs along the bridge heading and v to its
left (z unchanged), the frame of every path computation.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import Point, Polygon
from shapely.validation import explain_validity

FloatArray = NDArray[np.float64]


class GeometryError(ValueError):
    """A request field breaks a rule; `field` is the request's field path, `rule` says which rule."""

    def __init__(self, field: str, rule: str) -> None:
        super().__init__(f"{field}: {rule}")
        self.field = field
        self.rule = rule


def heading_of(direction_enu: FloatArray) -> float:
    """Heading in degrees clockwise from north, [0, 360), of an ENU direction (its horizontal part)."""
    return float(np.degrees(np.arctan2(direction_enu[0], direction_enu[1])) % 360.0)


def check_lat_lon(llh: FloatArray, field: str) -> None:
    """Finite latitudes in [-90, 90] and longitudes in [-180, 180]; raises GeometryError naming `field`."""
    a = np.atleast_2d(np.asarray(llh, float))
    for i, (lat, lon, alt) in enumerate(a):
        if not (np.isfinite(lat) and np.isfinite(lon) and np.isfinite(alt)):
            raise GeometryError(f"{field}[{i}]", "coordinates must be finite (no NaN or infinity)")
        if not -90.0 <= lat <= 90.0:
            raise GeometryError(f"{field}[{i}].latitude_deg", "must be in [-90, 90]")
        if not -180.0 <= lon <= 180.0:
            raise GeometryError(f"{field}[{i}].longitude_deg", "must be in [-180, 180]")


@dataclass
class Region:
    """The inspection region and obstacles in the bridge frame (u, v metres; heights above ground)."""

    polygon: Polygon  # region, bridge frame
    piers: list[Polygon] = field(default_factory=list)
    exclusions: list[Polygon] = field(default_factory=list)

    @property
    def vertices(self) -> FloatArray:
        return np.asarray(self.polygon.exterior.coords)[:-1]


def check_polygon(uv: FloatArray, field: str, *, convex: bool) -> Polygon:
    """A simple polygon of at least 3 distinct vertices, counter-clockwise; convex when asked."""
    if len(uv) < 3:
        raise GeometryError(f"{field}.vertices", "needs at least 3 vertices")
    poly = Polygon(uv)
    if not poly.is_valid:
        raise GeometryError(field, f"must be a simple polygon, not self-intersecting ({explain_validity(poly)})")
    if poly.area < 1e-6:
        raise GeometryError(field, "has zero area")
    if not poly.exterior.is_ccw:
        poly = Polygon(uv[::-1])
    if convex and poly.convex_hull.area - poly.area > 1e-6 * max(poly.area, 1.0):
        raise GeometryError(field, "must be convex (seed 002 assumes a convex inspection region); split a "
                                   "concave outline into convex regions and plan each")
    return poly


def build_region(region_uv: FloatArray, piers_uv: list[FloatArray], exclusions_uv: list[FloatArray]) -> Region:
    """Check the polygons (region convex and simple, piers simple and inside it) and return the Region."""
    poly = check_polygon(region_uv, "geometry.region", convex=True)
    piers = []
    for i, p in enumerate(piers_uv):
        pp = check_polygon(p, f"geometry.piers[{i}]", convex=False)
        if not poly.buffer(1e-6).contains(pp):
            raise GeometryError(f"geometry.piers[{i}]", "must lie inside geometry.region")
        piers.append(pp)
    excl = [check_polygon(p, f"geometry.exclusion_zones[{i}]", convex=False) for i, p in enumerate(exclusions_uv)]
    return Region(poly, piers, excl)


def inside_any(points_uv: FloatArray, polygons: list[Polygon], margin: float) -> NDArray[np.bool_]:
    """True for points closer than `margin` metres to (or inside) any polygon.

    Exact distances, not a buffered polygon: a buffer approximates its rounded corners by chords, which lets
    points a fraction of a millimetre inside the margin through.
    """
    out = np.zeros(len(points_uv), bool)
    if not polygons:
        return out
    import shapely

    pts = shapely.points(np.asarray(points_uv)[:, :2])
    for poly in polygons:
        out |= shapely.distance(poly, pts) < margin
    return out


def distance_to_polygon(point_uv: FloatArray, poly: Polygon) -> float:
    """Horizontal distance in metres from a point to a polygon (0 inside)."""
    return float(poly.distance(Point(point_uv[0], point_uv[1])))
