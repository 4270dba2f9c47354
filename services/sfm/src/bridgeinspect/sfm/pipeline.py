"""From image files to a georegistered sparse model: intake one image at a time, then the sparse pipeline.

Free of gRPC and storage: the service passes a `fetch` per image that writes the file to a local path; the
original is deleted as soon as its upright copy is written, so at most one source image is on disk besides
the working set and none is held in RAM.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from datetime import datetime
from pathlib import Path

import numpy as np

from bridgeinspect.core.geodesy import LocalFrame

from .images import ImageError, ImageInfo, normalise_image, read_image_info
from .sparse import CameraPrior, InputImage, default_camera_prior, params_for

Fetch = Callable[[Path], None]


@dataclass(frozen=True)
class ImageSource:
    """One input image: its id, how to fetch it, and caller overrides of EXIF."""

    image_id: str
    fetch: Fetch
    suffix: str = ""
    camera_id: str = ""
    position_wgs84: tuple[float, float, float] | None = None  # latitude deg, longitude deg, height m
    capture_time: datetime | None = None


@dataclass(frozen=True)
class CameraHint:
    """Caller intrinsics for a camera id (pixels); zero fields are taken from EXIF or the default."""

    camera_id: str
    fx: float = 0.0
    fy: float = 0.0
    cx: float = 0.0
    cy: float = 0.0
    width: int = 0
    height: int = 0
    distortion: tuple[float, ...] = ()


@dataclass
class Skipped:
    image_id: str
    reason: str
    message: str


@dataclass
class Intake:
    images: list[InputImage]
    priors: dict[str, CameraPrior]
    skipped: list[Skipped] = field(default_factory=list)
    frame: LocalFrame | None = None
    image_ids: dict[str, str] = field(default_factory=dict)  # COLMAP file name -> caller image id


def _safe_stem(k: int, image_id: str) -> str:
    keep = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in image_id)[:80]
    return f"{k:05d}_{keep}"


def intake(sources: Iterable[ImageSource], image_dir: Path, *, hints: dict[str, CameraHint] | None = None,
           camera_model: str = "RADIAL", camera_per_image: bool = False, frame: LocalFrame | None = None,
           progress: Callable[[int, str], None] | None = None) -> Intake:
    """Fetch, check and normalise every image; unusable ones are skipped and named, never fatal."""
    hints = hints or {}
    image_dir.mkdir(parents=True, exist_ok=True)
    staging = image_dir.parent / "staging"
    staging.mkdir(parents=True, exist_ok=True)
    rows: list[tuple[int, ImageSource, ImageInfo, str]] = []
    skipped: list[Skipped] = []
    for k, src in enumerate(sources):
        raw = staging / f"raw{src.suffix}"
        try:
            src.fetch(raw)
            info = read_image_info(raw, name=src.image_id)
            out = normalise_image(raw, image_dir, info, stem=_safe_stem(k, src.image_id))
            rows.append((k, src, info, out.name))
        except ImageError as exc:
            skipped.append(Skipped(src.image_id, exc.reason, exc.message))
        except OSError as exc:
            skipped.append(Skipped(src.image_id, "UNREADABLE", f"cannot be read: {exc}"))
        finally:
            raw.unlink(missing_ok=True)
        if progress:
            progress(k + 1, src.image_id)
    staging.rmdir()
    # Capture order: EXIF or caller time where every image has one, else the request order.
    times = [src.capture_time or info.capture_time for _, src, info, _ in rows]
    if rows and all(t is not None for t in times):
        order = sorted(range(len(rows)), key=lambda i: (times[i], rows[i][0]))
        rows = [rows[i] for i in order]
    gps: list[tuple[float | None, float | None, float] | None] = []
    for _, src, info, _ in rows:
        if src.position_wgs84 is not None:
            gps.append(src.position_wgs84)
        elif info.has_gps:
            gps.append((info.latitude_deg, info.longitude_deg, info.altitude_m or 0.0))
        else:
            gps.append(None)
    known = np.array([g for g in gps if g is not None], float).reshape(-1, 3)
    if frame is None and len(known):
        # Origin at the mean GPS position, at the lowest recorded height (the ground is not known here).
        frame = LocalFrame(float(known[:, 0].mean()), float(known[:, 1].mean()), float(known[:, 2].min()))
    images: list[InputImage] = []
    priors: dict[str, CameraPrior] = {}
    image_ids: dict[str, str] = {}
    for (_, src, info, name), g in zip(rows, gps, strict=True):
        cam_id = src.camera_id or ("image:" + src.image_id if camera_per_image else
                                   "/".join(str(x) for x in info.camera_key()))
        if camera_per_image and src.camera_id:
            cam_id = f"{src.camera_id}:{src.image_id}"
        if cam_id not in priors:
            priors[cam_id] = _prior(cam_id, info, hints.get(src.camera_id), camera_model)
        elif (priors[cam_id].width, priors[cam_id].height) != (info.width, info.height):
            cam_id = f"{cam_id}/{info.width}x{info.height}"  # one camera id, several image sizes
            priors.setdefault(cam_id, _prior(cam_id, info, hints.get(src.camera_id), camera_model))
        enu = frame.geodetic_to_enu(np.array([g]))[0] if (g is not None and frame is not None) else None
        images.append(InputImage(src.image_id, name, info, cam_id, enu))
        image_ids[name] = src.image_id
    return Intake(images, priors, skipped, frame, image_ids)


def _prior(cam_id: str, info: ImageInfo, hint: CameraHint | None, model: str) -> CameraPrior:
    base = default_camera_prior(cam_id, info, model)
    if hint is None or not (hint.fx or hint.fy):
        return base
    sx = info.width / hint.width if hint.width else 1.0  # hints at another resolution scale with the image
    sy = info.height / hint.height if hint.height else 1.0
    fx = (hint.fx or hint.fy) * sx
    fy = (hint.fy or hint.fx) * sy
    cx = hint.cx * sx if hint.cx else info.width / 2
    cy = hint.cy * sy if hint.cy else info.height / 2
    # A hint with distortion is a calibration: mapping holds that camera as given (see SparseOptions.refine_intrinsics).
    calibrated = any(abs(float(k)) > 0 for k in hint.distortion)
    return replace(base, params=params_for(model, fx, fy, cx, cy, hint.distortion), source="hint", fixed=calibrated)
