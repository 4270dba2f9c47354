"""Georeference: WGS84 origin of the local ENU frame and the bridge heading; ENU <-> WGS84 via pyproj."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from pyproj import Transformer

from .meshing import FloatArray


@lru_cache(maxsize=1)
def _transformers() -> tuple[Transformer, Transformer]:
    fwd = Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True)  # lon, lat, h -> ECEF
    return fwd, Transformer.from_crs("EPSG:4978", "EPSG:4979", always_xy=True)


@dataclass(frozen=True)
class Georeference:
    """Origin of local ENU metres (x east, y north, z up) on the WGS84 ellipsoid, and the bridge heading.

    `heading_deg` is the azimuth of the bridge axis (its local +x), clockwise from north, degrees.
    """

    latitude_deg: float = -33.8166
    longitude_deg: float = 150.8710
    height_m: float = 30.0
    heading_deg: float = 90.0

    def _ecef_rotation(self) -> FloatArray:
        lat, lon = np.radians(self.latitude_deg), np.radians(self.longitude_deg)
        return np.array(
            [
                [-np.sin(lon), np.cos(lon), 0.0],
                [-np.sin(lat) * np.cos(lon), -np.sin(lat) * np.sin(lon), np.cos(lat)],
                [np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)],
            ]
        )

    def _origin_ecef(self) -> FloatArray:
        fwd, _ = _transformers()
        return np.array(fwd.transform(self.longitude_deg, self.latitude_deg, self.height_m))

    def enu_to_wgs84(self, enu: FloatArray) -> FloatArray:
        """(N,3) ENU metres -> (N,3) latitude deg, longitude deg, ellipsoidal height m."""
        p = np.atleast_2d(np.asarray(enu, float))
        ecef = p @ self._ecef_rotation() + self._origin_ecef()
        _, inv = _transformers()
        lon, lat, h = inv.transform(ecef[:, 0], ecef[:, 1], ecef[:, 2])
        return np.stack([lat, lon, h], 1)

    def wgs84_to_enu(self, llh: FloatArray) -> FloatArray:
        """(N,3) latitude deg, longitude deg, ellipsoidal height m -> (N,3) ENU metres."""
        q = np.atleast_2d(np.asarray(llh, float))
        fwd, _ = _transformers()
        x, y, z = fwd.transform(q[:, 1], q[:, 0], q[:, 2])
        return (np.stack([x, y, z], 1) - self._origin_ecef()) @ self._ecef_rotation().T

    def bridge_to_enu_rotation(self) -> FloatArray:
        """Rotation taking bridge-frame vectors (x along the axis, z up) to ENU."""
        a = np.radians(90.0 - self.heading_deg)
        c, s = np.cos(a), np.sin(a)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
