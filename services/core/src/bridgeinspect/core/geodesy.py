"""The local ENU frame every contract uses, and its link to WGS84 (pyproj), written once for all services.

Local ENU is the Cartesian frame tangent to the WGS84 ellipsoid at a bridge's georeference origin: x east,
y north, z up, metres. ENU -> ECEF is the origin's fixed east/north/up rotation plus the origin's ECEF
position; ECEF <-> geodetic (EPSG:4978 <-> EPSG:4979, ellipsoidal heights) is pyproj's. Exact at any
distance, unlike a flat-earth approximation. A frame also carries the bridge heading (the contract's
GeoReference: origin and heading), which turns the bridge frame (x along the bridge axis, z up) into ENU.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pyproj import Transformer

FloatArray = NDArray[np.float64]


class GeoPointLike(Protocol):
    """What a bridgeinspect.common.v1.GeoPoint offers (degrees; ellipsoidal height in metres)."""

    @property
    def latitude_deg(self) -> float: ...
    @property
    def longitude_deg(self) -> float: ...
    @property
    def altitude_m(self) -> float: ...


class GeoReferenceLike(Protocol):
    """What a bridgeinspect.common.v1.GeoReference offers: the ENU origin and the bridge heading."""

    @property
    def origin(self) -> GeoPointLike: ...
    @property
    def heading_deg(self) -> float: ...


@lru_cache(maxsize=1)
def _transformers() -> tuple[Transformer, Transformer]:
    to_ecef = Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)  # lon, lat, h -> X, Y, Z
    return to_ecef, Transformer.from_crs("EPSG:4978", "EPSG:4979", always_xy=True)


@dataclass(frozen=True)
class LocalFrame:
    """A local ENU frame by its WGS84 origin (degrees; ellipsoidal height in metres) and the bridge heading.

    `heading_deg` is the azimuth of the bridge axis (bridge-frame +x), degrees clockwise from north; the
    default 90 makes the bridge frame ENU itself, so frames that know no bridge need not name one.
    """

    latitude_deg: float
    longitude_deg: float
    height_m: float = 0.0
    heading_deg: float = 90.0

    @classmethod
    def from_geo_point(cls, point: GeoPointLike) -> LocalFrame:
        """From a bridgeinspect.common.v1.GeoPoint (or anything with the same fields); heading 90 degrees."""
        return cls(float(point.latitude_deg), float(point.longitude_deg), float(point.altitude_m))

    @classmethod
    def from_geo_reference(cls, ref: GeoReferenceLike) -> LocalFrame:
        """From a bridgeinspect.common.v1.GeoReference: its origin and its heading as given."""
        o = ref.origin
        return cls(float(o.latitude_deg), float(o.longitude_deg), float(o.altitude_m), float(ref.heading_deg))

    @classmethod
    def along_polygon(cls, lat_lon_deg: FloatArray, height_m: float) -> LocalFrame:
        """The frame of a WGS84 polygon ((N, 2+) latitude, longitude degrees): origin at its ENU centroid at
        `height_m`, heading along its longest edge (how a bridge outline without a georeference is framed)."""
        ll = np.asarray(lat_lon_deg, dtype=float)[:, :2]
        probe = cls(float(ll[:, 0].mean()), float(ll[:, 1].mean()), height_m, 90.0)
        enu = probe.geodetic_to_enu(np.c_[ll, np.full(len(ll), height_m)])
        edges = np.roll(enu, -1, 0) - enu
        k = int(np.argmax(np.linalg.norm(edges[:, :2], axis=1)))
        heading = float(np.degrees(np.arctan2(edges[k, 0], edges[k, 1])) % 360)
        c = enu[:, :2].mean(0)
        lat, lon, _ = probe.enu_to_geodetic(np.array([[c[0], c[1], 0.0]]))[0]
        return cls(float(lat), float(lon), height_m, heading)

    def bridge_to_enu(self) -> FloatArray:
        """3x3 rotation taking bridge-frame vectors (x along the heading, y to its left, z up) to ENU."""
        return heading_rotation(self.heading_deg)

    def rotation(self) -> FloatArray:
        """3x3 matrix whose rows are the east, north and up unit vectors in ECEF."""
        lat, lon = np.radians(self.latitude_deg), np.radians(self.longitude_deg)
        return np.array([
            [-np.sin(lon), np.cos(lon), 0.0],
            [-np.sin(lat) * np.cos(lon), -np.sin(lat) * np.sin(lon), np.cos(lat)],
            [np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)],
        ])

    def origin_ecef(self) -> FloatArray:
        to_ecef, _ = _transformers()
        return np.array(to_ecef.transform(self.longitude_deg, self.latitude_deg, self.height_m), dtype=float)

    # The conversions take any (N, 3) or (3,) array-like (numpy.asarray): a list of points is common (pins).
    def enu_to_geodetic(self, enu: ArrayLike) -> FloatArray:
        """(N, 3) ENU metres -> (N, 3) latitude deg, longitude deg, ellipsoidal height m."""
        p = np.atleast_2d(np.asarray(enu, dtype=float))
        ecef = p @ self.rotation() + self.origin_ecef()
        _, to_geo = _transformers()
        lon, lat, h = to_geo.transform(ecef[:, 0], ecef[:, 1], ecef[:, 2])
        return np.column_stack([lat, lon, h])

    def enu_to_lon_lat_h(self, enu: ArrayLike) -> FloatArray:
        """(N, 3) ENU metres -> (N, 3) longitude deg, latitude deg, height m (GeoJSON axis order)."""
        return self.enu_to_geodetic(enu)[:, [1, 0, 2]]

    def geodetic_to_enu(self, lat_lon_h: ArrayLike) -> FloatArray:
        """(N, 3) latitude deg, longitude deg, ellipsoidal height m -> (N, 3) ENU metres."""
        q = np.atleast_2d(np.asarray(lat_lon_h, dtype=float))
        to_ecef, _ = _transformers()
        x, y, z = to_ecef.transform(q[:, 1], q[:, 0], q[:, 2])
        return np.asarray((np.column_stack([x, y, z]) - self.origin_ecef()) @ self.rotation().T)


def heading_rotation(heading_deg: float) -> FloatArray:
    """Rotation taking bridge-frame vectors (x along the axis at `heading_deg` clockwise from north, z up) to ENU."""
    a = np.radians(90.0 - heading_deg)
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
