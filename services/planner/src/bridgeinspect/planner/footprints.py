"""Camera presets, image footprints, ground sampling distance and waypoint spacing (pinhole, metres)."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole camera: image size and focal lengths in pixels, gimbal pitch limits in degrees."""

    name: str
    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    min_pitch_deg: float = -90.0
    max_pitch_deg: float = 90.0
    make: str = "bridgeinspect"
    model: str = "SimCam"
    sensor_width_mm: float = 0.0
    focal_length_mm: float = 0.0

    @property
    def cx_px(self) -> float:
        return self.width_px / 2.0

    @property
    def cy_px(self) -> float:
        return self.height_px / 2.0

    def footprint(self, distance_m: float) -> tuple[float, float]:
        """Footprint (along the image width, along the image height) in metres on a plane facing the camera."""
        return distance_m * self.width_px / self.fx_px, distance_m * self.height_px / self.fy_px

    def gsd_mm(self, distance_m: float) -> float:
        """Ground sampling distance in mm/px at `distance_m` (seed 002 eq. 2: 2 tan(F/2) D / H = D / f_y)."""
        return 1000.0 * distance_m / self.fy_px

    def distance_for_gsd(self, gsd_mm: float) -> float:
        """Distance in metres at which the GSD is `gsd_mm`."""
        return gsd_mm * self.fy_px / 1000.0


def _preset(name: str, make: str, model: str, sw: float, f: float, w: int, h: int, lo: float, hi: float) -> CameraSpec:
    fpx = f / sw * w
    return CameraSpec(name, w, h, fpx, fpx, lo, hi, make, model, sw, f)


# Gimbal limits from the makers' specifications; the planner clamps to [-90, max].
CAMERA_PRESETS: dict[str, CameraSpec] = {
    "dji-phantom-4-pro": _preset("dji-phantom-4-pro", "DJI", "FC6310", 13.2, 8.8, 5472, 3648, -90.0, 30.0),
    "dji-mavic-3-enterprise": _preset("dji-mavic-3-enterprise", "DJI", "M3E", 17.3, 12.29, 5280, 3956, -90.0, 35.0),
    "dji-zenmuse-h20-wide": _preset("dji-zenmuse-h20-wide", "DJI", "ZH20", 6.17, 4.5, 4056, 3040, -90.0, 30.0),
    "generic": _preset("generic", "bridgeinspect", "SimCam", 6.4, 4.8, 4080, 3060, -90.0, 90.0),
}


def spacing(footprint_m: float, overlap: float) -> float:
    """Largest spacing in metres between neighbouring photos that keeps `overlap` (fraction) of the footprint."""
    return footprint_m * (1.0 - overlap)


def stations(length_m: float, max_step_m: float) -> int:
    """Number of equally spaced stations covering `length_m` with steps of at most `max_step_m` (ends included)."""
    if length_m <= 1e-9:
        return 1
    return int(math.ceil(length_m / max_step_m - 1e-9)) + 1
