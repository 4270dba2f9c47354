"""Dense reference views: the working resolution a view is matched at, the images the worker threads share, and
what each view cost."""

from __future__ import annotations

import threading
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np
import pycolmap


class _Sized(Protocol):
    name: str
    size: tuple[int, int]


def working_scale(cam: pycolmap.Camera, max_side: int, median_depth: float = 0.0, target_gsd: float = 0.0) -> float:
    """Scale of a view for stereo: at most max_side pixels along its longer side and, with a target ground sampling
    distance, no finer than it at the view's median scene depth (a pixel spans depth / focal); never above 1."""
    s = min(1.0, max_side / max(cam.width, cam.height))
    if target_gsd > 0 and median_depth > 0:
        s = min(s, median_depth / (cam.mean_focal_length() * target_gsd))
    return s


def median_depth(rec: pycolmap.Reconstruction, im: pycolmap.Image) -> float:
    pts = np.array([rec.points3D[p.point3D_id].xyz for p in im.points2D if p.has_point3D()]).reshape(-1, 3)
    if not len(pts):
        return 0.0
    pose = im.cam_from_world()
    z = pts @ np.asarray(pose.rotation.matrix()).T[:, 2] + float(np.asarray(pose.translation)[2])
    return float(np.median(z[z > 0])) if (z > 0).any() else 0.0


def load_image(image_dir: Path, v: _Sized) -> np.ndarray:
    img = cv2.imread(str(image_dir / v.name), cv2.IMREAD_COLOR)
    if img is None:
        raise FileNotFoundError(image_dir / v.name)
    if img.shape[1] != v.size[0]:
        img = cv2.resize(img, v.size, interpolation=cv2.INTER_AREA)
    return img


@dataclass(frozen=True)
class ViewTiming:
    """One reference view's stereo and fusion: wall seconds, source views used, points kept."""

    image: str
    seconds: float
    sources: int
    points: int
    size_px: int  # longest side matched at


class ImageCache:
    """Decoded images at dense resolution, shared by the worker threads; at most `capacity` kept (oldest out)."""

    def __init__(self, image_dir: Path, views: Mapping[int, _Sized], capacity: int) -> None:
        self._dir, self._views, self._capacity = image_dir, views, capacity
        self._images: dict[int, np.ndarray] = {}
        self._lock = threading.Lock()

    def __call__(self, i: int) -> np.ndarray:
        with self._lock:
            if i in self._images:
                return self._images[i]
        img = load_image(self._dir, self._views[i])  # decoded outside the lock: two threads may both load one image
        with self._lock:
            while len(self._images) >= self._capacity:
                self._images.pop(next(iter(self._images)))
            self._images[i] = img
        return img
