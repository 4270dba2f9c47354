"""JPEG writing with EXIF (GPS latitude, longitude, altitude; focal length; make, model; capture time) via piexif.

GPSAltitude holds the WGS84 ellipsoidal height in metres (documented deviation: no geoid model here).
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from datetime import datetime
from fractions import Fraction
from pathlib import Path

import numpy as np
import piexif
from numpy.typing import NDArray
from PIL import Image

from .cameras import Camera


def _rational(x: float, den: int = 10000) -> tuple[int, int]:
    f = Fraction(x).limit_denominator(den)
    return f.numerator, f.denominator


def _dms(deg: float) -> tuple[tuple[int, int], tuple[int, int], tuple[int, int]]:
    deg = abs(deg)
    d = int(deg)
    m = int((deg - d) * 60)
    s = (deg - d - m / 60) * 3600
    return (d, 1), (m, 1), (int(round(s * 100000)), 100000)


def exif_bytes(*, camera: Camera, latitude: float, longitude: float, altitude: float, taken: datetime) -> bytes:
    """An EXIF block for one image."""
    stamp = taken.strftime("%Y:%m:%d %H:%M:%S")
    zeroth = {
        piexif.ImageIFD.Make: camera.make.encode(),
        piexif.ImageIFD.Model: camera.model.encode(),
        piexif.ImageIFD.Software: b"bridgeinspect quality-sim",
        piexif.ImageIFD.DateTime: stamp.encode(),
    }
    exif = {
        piexif.ExifIFD.DateTimeOriginal: stamp.encode(),
        piexif.ExifIFD.SubSecTimeOriginal: f"{taken.microsecond // 1000:03d}".encode(),
        piexif.ExifIFD.FocalLength: _rational(camera.focal_length_mm),
        piexif.ExifIFD.FocalLengthIn35mmFilm: int(round(camera.focal_35mm)),
        piexif.ExifIFD.PixelXDimension: camera.width,
        piexif.ExifIFD.PixelYDimension: camera.height,
        piexif.ExifIFD.FocalPlaneXResolution: _rational(camera.width / camera.sensor_width_mm if camera.sensor_width_mm else 1.0),
        piexif.ExifIFD.FocalPlaneYResolution: _rational(camera.width / camera.sensor_width_mm if camera.sensor_width_mm else 1.0),
        piexif.ExifIFD.FocalPlaneResolutionUnit: 4,  # mm
    }
    gps = {
        piexif.GPSIFD.GPSVersionID: (2, 3, 0, 0),
        piexif.GPSIFD.GPSLatitudeRef: b"N" if latitude >= 0 else b"S",
        piexif.GPSIFD.GPSLatitude: _dms(latitude),
        piexif.GPSIFD.GPSLongitudeRef: b"E" if longitude >= 0 else b"W",
        piexif.GPSIFD.GPSLongitude: _dms(longitude),
        piexif.GPSIFD.GPSAltitudeRef: 0 if altitude >= 0 else 1,
        piexif.GPSIFD.GPSAltitude: _rational(abs(altitude), 1000),
    }
    return piexif.dump({"0th": zeroth, "Exif": exif, "GPS": gps})


def jpeg_bytes(image: NDArray[np.uint8], exif: bytes, quality: int = 92) -> bytes:
    """Encode an sRGB image as JPEG with the EXIF block (deterministic for the same input)."""
    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="JPEG", quality=quality, exif=exif, subsampling=0)
    return buf.getvalue()


@dataclass
class ExifRecord:
    """What read_exif returns."""

    make: str
    model: str
    focal_length_mm: float
    latitude: float
    longitude: float
    altitude: float
    taken: datetime


def read_exif(path_or_bytes: Path | bytes) -> ExifRecord:
    """Read back the fields exif_bytes writes."""
    data = path_or_bytes if isinstance(path_or_bytes, bytes) else Path(path_or_bytes).read_bytes()
    ex = piexif.load(data)

    def dms(v: tuple) -> float:
        return sum(n / d / 60**i for i, (n, d) in enumerate(v))

    g = ex["GPS"]
    lat = dms(g[piexif.GPSIFD.GPSLatitude]) * (1 if g[piexif.GPSIFD.GPSLatitudeRef] == b"N" else -1)
    lon = dms(g[piexif.GPSIFD.GPSLongitude]) * (1 if g[piexif.GPSIFD.GPSLongitudeRef] == b"E" else -1)
    n, d = g[piexif.GPSIFD.GPSAltitude]
    alt = n / d * (-1 if g.get(piexif.GPSIFD.GPSAltitudeRef, 0) == 1 else 1)
    fn, fd = ex["Exif"][piexif.ExifIFD.FocalLength]
    stamp = ex["Exif"][piexif.ExifIFD.DateTimeOriginal].decode()
    ms = int(ex["Exif"].get(piexif.ExifIFD.SubSecTimeOriginal, b"0").decode() or 0)
    taken = datetime.strptime(stamp, "%Y:%m:%d %H:%M:%S").replace(microsecond=ms * 1000)
    return ExifRecord(ex["0th"][piexif.ImageIFD.Make].decode(), ex["0th"][piexif.ImageIFD.Model].decode(), fn / fd, lat, lon, alt, taken)
