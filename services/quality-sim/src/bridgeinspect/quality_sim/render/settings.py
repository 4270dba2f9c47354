"""What the renderer is asked for and what it returns: lighting, per-frame settings, the frame, and the
sky and ambient-grid constants."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..twin.meshing import FloatArray

SKY_TOP = np.array([0.55, 0.70, 1.00], np.float32)  # colours of the visible sky (zenith, horizon) ...
SKY_HORIZON = np.array([0.85, 0.90, 1.00], np.float32)
# ... times this radiance: a clear sky near the horizon about 0.7 times as bright as sunlit grey
# concrete, its mean about that of the sky light in `Lighting.sky` (a sky at 1.0 would be twice as
# bright as sunlit concrete and burn out wherever the exposure is set for the shade under a deck)
SKY_RADIANCE = 0.37
AMBIENT_RAYS = 4  # per quarter-resolution sample; a 3x3 filter makes it 36 directions in effect
GRID = 4  # ambient / tone grid step in pixels
# Bumped whenever a change alters rendered pixels, so that caches of renders (the mapper's captures) are rebuilt:
# 2 = cracks drawn with their true coverage of each pixel (revision 1 darkened a crack to about a third of it).
RENDER_REVISION = 2

@dataclass(frozen=True)
class Lighting:
    """Sun direction (azimuth clockwise from north, elevation, degrees) and relative intensities."""

    sun_azimuth_deg: float = 140.0
    sun_elevation_deg: float = 48.0
    sun: tuple[float, float, float] = (1.0, 0.96, 0.88)
    sky: tuple[float, float, float] = (0.30, 0.36, 0.46)  # irradiance on an open, upward face
    bounce: tuple[float, float, float] = (0.16, 0.15, 0.11)  # analytic ambient only (with ray-traced ambient the bounce is traced)

    @property
    def sun_direction(self) -> FloatArray:
        """Unit ENU vector towards the sun."""
        az, el = np.radians(self.sun_azimuth_deg), np.radians(self.sun_elevation_deg)
        return np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])


@dataclass(frozen=True)
class RenderSettings:
    """What the renderer does per frame."""

    shadows: bool = True
    sky_visibility: bool = True  # ray-traced ambient (sky, ground bounce); False: analytic ambient
    antialias: bool = True
    exposure_ev: float | None = None  # None: auto exposure (median luminance to mid grey); set one per capture
    noise: float = 0.01  # read noise std, fraction of full scale; shot noise scales with it
    motion_blur_m: tuple[float, float, float] | None = None  # camera displacement during exposure (ENU m)
    motion_samples: int = 4
    depth: bool = True
    seed: int = 0  # noise seed


@dataclass
class Frame:
    """One rendered image with per-pixel ground truth (pixel centres at integer OpenCV coordinates)."""

    image: NDArray[np.uint8]  # (H, W, 3) sRGB
    depth: NDArray[np.float32]  # (H, W) z-depth along the optical axis, metres; inf where nothing was hit
    element_id: NDArray[np.int32]  # (H, W), -1 for sky
    bolt_id: NDArray[np.int32]  # (H, W), -1 where no bolt
    defect_id: NDArray[np.int32]  # (H, W), -1 where no defect; a defect under another shows the top one
    exposure_ev: float = 0.0
    rays_cast: int = 0
