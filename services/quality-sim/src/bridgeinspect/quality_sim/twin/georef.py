"""Georeference: WGS84 origin of the local ENU frame and the bridge heading; ENU <-> WGS84 via pyproj."""

from __future__ import annotations

from dataclasses import dataclass

from bridgeinspect.core.geodesy import LocalFrame, heading_rotation

from .meshing import FloatArray


@dataclass(frozen=True)
class Georeference:
    """Origin of local ENU metres (x east, y north, z up) on the WGS84 ellipsoid, and the bridge heading.

    `heading_deg` is the azimuth of the bridge axis (its local +x), clockwise from north, degrees.
    """

    latitude_deg: float = -33.8166
    longitude_deg: float = 150.8710
    height_m: float = 30.0
    heading_deg: float = 90.0

    @property
    def _frame(self) -> LocalFrame:
        return LocalFrame(self.latitude_deg, self.longitude_deg, self.height_m)

    def enu_to_wgs84(self, enu: FloatArray) -> FloatArray:
        """(N,3) ENU metres -> (N,3) latitude deg, longitude deg, ellipsoidal height m (core geodesy)."""
        return self._frame.enu_to_geodetic(enu)

    def wgs84_to_enu(self, llh: FloatArray) -> FloatArray:
        """(N,3) latitude deg, longitude deg, ellipsoidal height m -> (N,3) ENU metres (core geodesy)."""
        return self._frame.geodetic_to_enu(llh)

    def bridge_to_enu_rotation(self) -> FloatArray:
        """Rotation taking bridge-frame vectors (x along the axis, z up) to ENU."""
        return heading_rotation(self.heading_deg)
