"""Checks that an uploaded file is an image, and reads what EXIF says about it."""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from PIL import ExifTags, Image, ImageOps

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

# Large drone frames (100 MP and more) are fine; decompression bombs are not.
MAX_PIXELS = 200_000_000
Image.MAX_IMAGE_PIXELS = MAX_PIXELS


class ImageCheckError(ValueError):
    """The file does not decode as a supported image."""


def sniff_image(head: bytes) -> str | None:
    """Image kind from the first bytes: "jpeg", "png", "tiff" or None."""
    if head.startswith(b"\xff\xd8\xff"):
        return "jpeg"
    if head.startswith(b"\x89PNG\r\n\x1a\n"):
        return "png"
    if head[:4] in (b"II*\x00", b"MM\x00*"):
        return "tiff"
    return None


def _rational(value: object) -> float:
    """An EXIF number (int, float, or PIL's IFDRational) as a float; 0.0 when it is none of them."""
    if not isinstance(value, (int, float, numbers.Rational, numbers.Real)):
        return 0.0
    try:
        return float(value)
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        return 0.0


def _dms(values: tuple[object, object, object], ref: object) -> float:
    d, m, s = (_rational(v) for v in values)
    deg = d + m / 60 + s / 3600
    return -deg if str(ref).upper() in ("S", "W") else deg


@dataclass(frozen=True)
class CheckedImage:
    """An image that decoded completely: its kind ("jpeg", "png", "tiff") and what EXIF says about it."""

    kind: str
    info: gw.ImageInfo


MEDIA_TYPES = {"jpeg": "image/jpeg", "png": "image/png", "tiff": "image/tiff"}
EXTENSIONS = {"jpeg": {".jpg", ".jpeg"}, "png": {".png"}, "tiff": {".tif", ".tiff"}}


def inspect_image(path: Path) -> CheckedImage:
    """Decode fully (so a truncated or fake file fails) and read size, camera, time and GPS.

    The pixel count the header declares is checked before any pixel is decoded, so a 74-byte PNG that claims
    30,000 x 30,000 pixels costs nothing; any error the decoder raises (a bomb, a truncated stream, a
    malformed chunk) is an ImageCheckError, never an exception that escapes.
    """
    with path.open("rb") as fh:
        kind = sniff_image(fh.read(16))
    if kind is None:
        raise ImageCheckError("not a JPEG, PNG or TIFF file")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            with Image.open(path) as img:
                w, h = img.size
                if w <= 0 or h <= 0 or w * h > MAX_PIXELS:
                    raise ImageCheckError(f"declares {w} x {h} pixels; at most {MAX_PIXELS:,} pixels are accepted")
                img.verify()
            with Image.open(path) as img:
                img.load()
                exif = img.getexif()
                oriented = ImageOps.exif_transpose(img) if exif.get(0x0112, 1) != 1 else img
                width, height = oriented.size
    except ImageCheckError:
        raise
    except Exception as exc:  # PIL raises many types on crafted input; each means "not a usable image"
        raise ImageCheckError(f"does not decode as an image ({type(exc).__name__}: {str(exc)[:200]})") from None
    info = gw.ImageInfo(width_px=width, height_px=height)
    _read_exif(exif, info)
    return CheckedImage(kind, info)


def _read_exif(exif: Image.Exif, info: gw.ImageInfo) -> None:
    """Camera, time and GPS from EXIF; a malformed or absurd entry is left out, never fatal to the image."""
    try:
        info.make = str(exif.get(ExifTags.Base.Make, "")).strip("\x00 ")[:100]
        info.model = str(exif.get(ExifTags.Base.Model, "")).strip("\x00 ")[:100]
        sub = exif.get_ifd(ExifTags.IFD.Exif)
        focal = _rational(sub.get(ExifTags.Base.FocalLength, 0))
        info.focal_length_mm = focal if math.isfinite(focal) and 0 < focal < 10_000 else 0.0
        taken = sub.get(ExifTags.Base.DateTimeOriginal) or exif.get(ExifTags.Base.DateTime)
    except Exception:
        return
    if taken:
        try:
            stamp = datetime.strptime(str(taken).strip("\x00"), "%Y:%m:%d %H:%M:%S").replace(tzinfo=UTC)
            info.capture_time.FromDatetime(stamp)
        except (ValueError, OverflowError):
            pass
    try:
        gps = exif.get_ifd(ExifTags.IFD.GPSInfo)
        if gps and 2 in gps and 4 in gps:
            lat, lon = _dms(gps[2], gps.get(1, "N")), _dms(gps[4], gps.get(3, "E"))
            alt = _rational(gps.get(6, 0.0))
            if gps.get(5) in (1, b"\x01"):
                alt = -alt
            if -90 <= lat <= 90 and -180 <= lon <= 180 and math.isfinite(alt) and abs(alt) < 100_000:
                info.gps_position.CopyFrom(common_pb2.GeoPoint(latitude_deg=lat, longitude_deg=lon, altitude_m=alt))
    except Exception:
        info.ClearField("gps_position")
