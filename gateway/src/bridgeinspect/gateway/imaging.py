"""Checks that an uploaded file is an image, and reads what EXIF says about it."""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

from PIL import ExifTags, Image, ImageOps, UnidentifiedImageError

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

Image.MAX_IMAGE_PIXELS = 200_000_000  # large drone frames are fine; decompression bombs are not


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
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, ZeroDivisionError):
        return 0.0


def _dms(values: tuple[object, object, object], ref: object) -> float:
    d, m, s = (_rational(v) for v in values)
    deg = d + m / 60 + s / 3600
    return -deg if str(ref).upper() in ("S", "W") else deg


def inspect_image(path: Path) -> gw.ImageInfo:
    """Decode fully (so a truncated or fake file fails) and read size, camera, time and GPS."""
    with path.open("rb") as fh:
        if sniff_image(fh.read(16)) is None:
            raise ImageCheckError("not a JPEG, PNG or TIFF file")
    try:
        with Image.open(path) as img:
            img.verify()
        with Image.open(path) as img:
            img.load()
            exif = img.getexif()
            oriented = ImageOps.exif_transpose(img) if exif.get(0x0112, 1) != 1 else img
            width, height = oriented.size
    except (UnidentifiedImageError, OSError, SyntaxError) as exc:
        raise ImageCheckError(f"does not decode as an image ({exc})") from None
    info = gw.ImageInfo(width_px=width, height_px=height)
    info.make = str(exif.get(ExifTags.Base.Make, "")).strip("\x00 ")
    info.model = str(exif.get(ExifTags.Base.Model, "")).strip("\x00 ")
    sub = exif.get_ifd(ExifTags.IFD.Exif)
    info.focal_length_mm = _rational(sub.get(ExifTags.Base.FocalLength, 0))
    taken = sub.get(ExifTags.Base.DateTimeOriginal) or exif.get(ExifTags.Base.DateTime)
    if taken:
        try:
            stamp = datetime.strptime(str(taken).strip("\x00"), "%Y:%m:%d %H:%M:%S").replace(tzinfo=UTC)
            info.capture_time.FromDatetime(stamp)
        except ValueError:
            pass
    gps = exif.get_ifd(ExifTags.IFD.GPSInfo)
    if gps and 2 in gps and 4 in gps:
        alt = _rational(gps.get(6, 0.0))
        if gps.get(5) in (1, b"\x01"):
            alt = -alt
        info.gps_position.CopyFrom(common_pb2.GeoPoint(
            latitude_deg=_dms(gps[2], gps.get(1, "N")), longitude_deg=_dms(gps[4], gps.get(3, "E")),
            altitude_m=alt,
        ))
    return info
