"""OpenDroneMap's ground control point file, gcp_list.txt.

Its documented format: the first line is the coordinate reference system of every point ("WGS84", an EPSG code
such as "EPSG:32633", or a PROJ string such as "+proj=utm +zone=33 +datum=WGS84 +units=m +no_defs"); each further
line is ``geo_x geo_y geo_z im_x im_y image_name [gcp_name] [extra ...]`` separated by white space, one line per
observation of a point in an image. geo_x / geo_y are easting / northing, or longitude / latitude in degrees for
WGS84; geo_z is the height (ellipsoidal for WGS84). im_x / im_y are pixels from the top-left of the image with
whole numbers at pixel centres (OpenSfM's reader); they are shifted by 0.5 into COLMAP's convention (the centre of
the first pixel at 0.5). Lines that are empty or start with '#' are skipped. A line without gcp_name belongs to the
point at its coordinates (rows with identical geo_x geo_y geo_z are one point), named by them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from pyproj import Transformer

PIXEL_SHIFT = 0.5  # ODM / OpenSfM pixel centres at whole numbers -> COLMAP's at half numbers


class GcpListError(ValueError):
    """A gcp_list.txt that does not follow the format; the message names the line."""


@dataclass
class ListedPoint:
    """One ground control point of a gcp_list.txt: WGS84 position and its observations."""

    name: str
    latitude_deg: float
    longitude_deg: float
    height_m: float
    observations: list[tuple[str, float, float]] = field(default_factory=list)  # (image name, x px, y px), COLMAP's


def _transformer(crs: str) -> Transformer:
    from pyproj import CRS, Transformer

    try:
        src = CRS.from_user_input(crs)
    except Exception as exc:  # pyproj raises its own CRSError; any failure is a bad header
        raise GcpListError(f"line 1: unknown coordinate reference system {crs!r}: {exc}") from None
    return Transformer.from_crs(src, CRS.from_epsg(4979), always_xy=True)


def parse_gcp_list(text: str) -> list[ListedPoint]:
    """The points of a gcp_list.txt in the order they first appear, positions converted to WGS84 (lat, lon,
    ellipsoidal height)."""
    lines = [(k + 1, ln.strip()) for k, ln in enumerate(text.splitlines())]
    lines = [(k, ln) for k, ln in lines if ln and not ln.startswith("#")]
    if not lines:
        raise GcpListError("empty file: the first line must name the coordinate reference system")
    header_no, header = lines[0]
    wgs84 = header.upper() in ("WGS84", "EPSG:4326", "EPSG:4979")
    tf = None if wgs84 else _transformer(header)
    points: dict[str, ListedPoint] = {}
    positions: dict[str, tuple[float, float, float]] = {}
    for no, ln in lines[1:]:
        parts = ln.split()
        if len(parts) < 6:
            raise GcpListError(f"line {no}: expected 'geo_x geo_y geo_z im_x im_y image_name [gcp_name]', "
                               f"got {len(parts)} fields")
        try:
            gx, gy, gz, ix, iy = (float(p) for p in parts[:5])
        except ValueError:
            raise GcpListError(f"line {no}: the first five fields must be numbers") from None
        if not np.isfinite([gx, gy, gz, ix, iy]).all():
            raise GcpListError(f"line {no}: coordinates must be finite")
        name = parts[6] if len(parts) > 6 else f"{parts[0]}_{parts[1]}_{parts[2]}"
        if name in positions and positions[name] != (gx, gy, gz):
            raise GcpListError(f"line {no}: point {name!r} has two positions")
        if name not in points:
            if tf is None:  # WGS84
                lon, lat, h = gx, gy, gz
            else:
                lon, lat, h = tf.transform(gx, gy, gz)
            if not (-90 <= lat <= 90 and -180 <= lon <= 180):
                raise GcpListError(f"line {no}: position outside WGS84 (latitude {lat}, longitude {lon}); "
                                   "WGS84 rows are longitude first")
            points[name] = ListedPoint(name, float(lat), float(lon), float(h))
            positions[name] = (gx, gy, gz)
        points[name].observations.append((parts[5], ix + PIXEL_SHIFT, iy + PIXEL_SHIFT))
    return list(points.values())
