"""Local ENU metres to WGS84 through pyproj: the frame tangent to the ellipsoid at a georeference's origin.

ENU -> ECEF is the fixed rotation of the origin's east, north and up axes plus the origin's ECEF position;
ECEF -> geodetic (EPSG:4978 -> EPSG:4979) is pyproj's. The bridge heading does not enter: local ENU is
east-north-up, not bridge-aligned.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from pyproj import Transformer


@lru_cache(maxsize=1)
def _transformers() -> tuple[Transformer, Transformer]:
    to_ecef = Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)  # lon, lat, h -> ECEF
    return to_ecef, Transformer.from_crs("EPSG:4978", "EPSG:4979", always_xy=True)


@dataclass(frozen=True)
class EnuFrame:
    """A local ENU frame by its WGS84 origin (degrees, ellipsoidal metres)."""

    latitude_deg: float
    longitude_deg: float
    height_m: float = 0.0

    def _rotation(self) -> np.ndarray:
        """Rows: the east, north and up unit vectors in ECEF."""
        lat, lon = np.radians(self.latitude_deg), np.radians(self.longitude_deg)
        return np.array([
            [-np.sin(lon), np.cos(lon), 0.0],
            [-np.sin(lat) * np.cos(lon), -np.sin(lat) * np.sin(lon), np.cos(lat)],
            [np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)],
        ])

    def _origin_ecef(self) -> np.ndarray:
        to_ecef, _ = _transformers()
        return np.array(to_ecef.transform(self.longitude_deg, self.latitude_deg, self.height_m))

    def enu_to_wgs84(self, enu: np.ndarray) -> np.ndarray:
        """(N, 3) ENU metres -> (N, 3) longitude deg, latitude deg, ellipsoidal height m (GeoJSON order)."""
        p = np.atleast_2d(np.asarray(enu, float))
        ecef = p @ self._rotation() + self._origin_ecef()
        _, to_geo = _transformers()
        lon, lat, h = to_geo.transform(ecef[:, 0], ecef[:, 1], ecef[:, 2])
        return np.column_stack([lon, lat, h])

    def wgs84_to_enu(self, lon_lat_h: np.ndarray) -> np.ndarray:
        """(N, 3) longitude deg, latitude deg, height m -> (N, 3) ENU metres."""
        q = np.atleast_2d(np.asarray(lon_lat_h, float))
        to_ecef, _ = _transformers()
        x, y, z = to_ecef.transform(q[:, 0], q[:, 1], q[:, 2])
        return (np.column_stack([x, y, z]) - self._origin_ecef()) @ self._rotation().T
