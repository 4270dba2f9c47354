"""Image intake: format check, EXIF (orientation, GPS, focal length, sensor, capture time), intrinsics priors.

Corrupt or non-image files raise :class:`ImageError` naming the file and a machine-readable reason; callers
skip them and report them. Orientation is applied to the pixels (COLMAP ignores EXIF orientation), so every
image handed to feature extraction is upright.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from PIL import Image, ImageOps, UnidentifiedImageError

from .cameradb import lookup

FORMATS = {"JPEG", "PNG", "TIFF", "MPO"}
DEFAULT_FOCAL_FACTOR = 1.2  # focal length = 1.2 x the longer side when nothing better is known (COLMAP's)
_TAG_ORIENTATION = 0x0112
_TAG_MAKE, _TAG_MODEL = 0x010F, 0x0110
_EXIF_IFD, _GPS_IFD = 0x8769, 0x8825
_FOCAL, _FOCAL35 = 0x920A, 0xA405
_FP_XRES, _FP_UNIT, _PIX_X = 0xA20E, 0xA210, 0xA002
_DATETIME_ORIGINAL, _DATETIME = 0x9003, 0x0132
_UNIT_MM = {2: 25.4, 3: 10.0, 4: 1.0, 5: 1e-3}  # EXIF FocalPlaneResolutionUnit -> millimetres per unit


class ImageError(Exception):
    """An input that cannot be used, with a machine-readable reason (NOT_AN_IMAGE, CORRUPT, UNSUPPORTED)."""

    def __init__(self, name: str, reason: str, message: str) -> None:
        super().__init__(f"{name}: {message}")
        self.name = name
        self.reason = reason
        self.message = message


@dataclass(frozen=True)
class ImageInfo:
    """What an image says about itself; sizes are after EXIF orientation, pixels."""

    name: str
    format: str
    width: int
    height: int
    orientation: int = 1
    make: str = ""
    model: str = ""
    focal_length_mm: float = 0.0
    focal_length_35mm: float = 0.0
    sensor_width_mm: float = 0.0  # along the stored (unrotated) image x axis
    latitude_deg: float | None = None
    longitude_deg: float | None = None
    altitude_m: float | None = None
    capture_time: datetime | None = None

    @property
    def has_gps(self) -> bool:
        return self.latitude_deg is not None and self.longitude_deg is not None

    def camera_key(self) -> tuple:
        """Images with the same key come from one physical camera and share intrinsics."""
        return (self.make, self.model, round(self.focal_length_mm, 2), self.width, self.height)

    def focal_length_px(self) -> tuple[float, str]:
        """Prior focal length in pixels and where it came from ("exif_sensor", "camera_db", "exif_35mm",
        "default"), best first: the maker's own focal-plane resolution, the camera database's sensor width, the
        35 mm equivalent (a rounded number over a guessed crop factor), 1.2 x the longer side."""
        long_side = max(self.width, self.height)
        if self.focal_length_mm > 0 and self.sensor_width_mm > 0:
            # The sensor width is along the stored x axis; a 90 degree orientation swaps the axes.
            stored_w = self.height if self.orientation in (5, 6, 7, 8) else self.width
            return self.focal_length_mm / self.sensor_width_mm * stored_w, "exif_sensor"
        sensor = lookup(self.make, self.model) if self.focal_length_mm > 0 else None
        if sensor is not None:
            return self.focal_length_mm / sensor.width_mm * long_side, "camera_db"  # the database's width is the long side
        if self.focal_length_35mm > 0:
            return self.focal_length_35mm / 36.0 * long_side, "exif_35mm"
        return DEFAULT_FOCAL_FACTOR * long_side, "default"


def _ratio(v: object) -> float:
    if isinstance(v, tuple) and len(v) == 2:
        return float(v[0]) / float(v[1]) if v[1] else 0.0
    try:
        return float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError, ZeroDivisionError):
        return 0.0


def _dms(v: object) -> float | None:
    try:
        d, m, s = (_ratio(x) for x in v)  # type: ignore[attr-defined]  # not iterable: the TypeError below
    except (TypeError, ValueError):
        return None
    return d + m / 60.0 + s / 3600.0


def _text(v: object) -> str:
    if isinstance(v, bytes):
        v = v.decode(errors="replace")
    return str(v or "").strip("\x00 ").strip()


def read_image_info(path: Path, *, name: str | None = None) -> ImageInfo:
    """Read format, size and EXIF of one image; raises ImageError for anything that is not a usable image."""
    name = name or path.name
    try:
        with Image.open(path) as im:
            fmt = im.format or ""
            if fmt not in FORMATS:
                raise ImageError(name, "UNSUPPORTED", f"format {fmt or 'unknown'} is not JPEG, PNG or TIFF")
            exif = im.getexif()
            im.load()  # decodes the pixels: a truncated or damaged file fails here, not in COLMAP
            w, h = im.size
    except ImageError:
        raise
    except UnidentifiedImageError:
        raise ImageError(name, "NOT_AN_IMAGE", "not an image file") from None
    except (OSError, ValueError, SyntaxError) as exc:
        raise ImageError(name, "CORRUPT", f"image data is damaged: {exc}") from None
    orientation = int(exif.get(_TAG_ORIENTATION, 1) or 1)
    if orientation in (5, 6, 7, 8):
        w, h = h, w
    sub = exif.get_ifd(_EXIF_IFD)
    gps = exif.get_ifd(_GPS_IFD)
    focal = _ratio(sub.get(_FOCAL, 0))
    sensor_w = 0.0
    xres, unit, pix_x = _ratio(sub.get(_FP_XRES, 0)), int(sub.get(_FP_UNIT, 2) or 2), int(sub.get(_PIX_X, 0) or 0)
    if xres > 0 and unit in _UNIT_MM:
        stored_w = h if orientation in (5, 6, 7, 8) else w
        sensor_w = (pix_x or stored_w) / xres * _UNIT_MM[unit]
    lat = lon = alt = None
    if gps:
        lat, lon = _dms(gps.get(2)), _dms(gps.get(4))
        if lat is not None and _text(gps.get(1)).upper() == "S":
            lat = -lat
        if lon is not None and _text(gps.get(3)).upper() == "W":
            lon = -lon
        if 6 in gps:
            alt = _ratio(gps[6]) * (-1.0 if gps.get(5) in (1, b"\x01") else 1.0)
        if lat is not None and not (-90 <= lat <= 90 and -180 <= (lon or 0) <= 180):
            lat = lon = None
    taken = None
    stamp = _text(sub.get(_DATETIME_ORIGINAL) or exif.get(_DATETIME) or "")
    if stamp:
        try:
            taken = datetime.strptime(stamp[:19], "%Y:%m:%d %H:%M:%S")
        except ValueError:
            taken = None
    return ImageInfo(
        name=name, format=fmt, width=w, height=h, orientation=orientation, make=_text(exif.get(_TAG_MAKE)),
        model=_text(exif.get(_TAG_MODEL)), focal_length_mm=focal, focal_length_35mm=float(sub.get(_FOCAL35, 0) or 0),
        sensor_width_mm=sensor_w, latitude_deg=lat, longitude_deg=lon, altitude_m=alt, capture_time=taken,
    )  # fmt: skip


def normalise_image(src: Path, dst_dir: Path, info: ImageInfo, *, stem: str) -> Path:
    """An upright copy for COLMAP in dst_dir: JPEGs without rotation are copied byte for byte, others are
    rotated by their EXIF orientation and written as PNG (lossless). Returns the written path."""
    dst_dir.mkdir(parents=True, exist_ok=True)
    if info.format == "JPEG" and info.orientation == 1:
        dst = dst_dir / f"{stem}.jpg"
        shutil.copyfile(src, dst)
        return dst
    dst = dst_dir / f"{stem}.png"
    with Image.open(src) as im:
        up = ImageOps.exif_transpose(im)
        if up.mode not in ("RGB", "L"):
            up = up.convert("RGB")
        up.save(dst, format="PNG")
    return dst
