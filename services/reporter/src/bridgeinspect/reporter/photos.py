"""Finding photographs: the camera model (OpenCV/COLMAP Brown distortion), the best views of a finding by
resolution and angle, and the crop with the finding's box drawn (seed 002 Fig. 2, the damage photograph).

Poses are world-to-camera in local ENU (x_cam = R x + t; camera x right, y down, z forward), pixels in the
image frame of the original image.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw

from bridgeinspect.core.cameras_document import ColmapLens

from .elements import FloatArray

MAX_ANGLE_DEG = 75.0  # a surface seen more obliquely than this shows too little of the finding
MIN_CONTEXT_PX = 160  # smallest crop side: a bolt hole needs its neighbours around it to be recognisable
PHOTO_SIDE_PX = 640  # longest side of a written photo
MIN_VISIBLE = 0.6  # share of a finding's sample points a view must see past the surface


@dataclass(frozen=True)
class CameraModel:
    """Pinhole intrinsics with radial (k1, k2, k3) and tangential (p1, p2) distortion, pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    k1: float = 0.0
    k2: float = 0.0
    k3: float = 0.0
    p1: float = 0.0
    p2: float = 0.0

    def project(self, cam: FloatArray) -> FloatArray:
        """Camera-frame points (N,3), z > 0, to distorted pixel coordinates (N,2)."""
        x, y = cam[:, 0] / cam[:, 2], cam[:, 1] / cam[:, 2]
        r2 = x * x + y * y
        radial = 1 + self.k1 * r2 + self.k2 * r2**2 + self.k3 * r2**3
        xd = x * radial + 2 * self.p1 * x * y + self.p2 * (r2 + 2 * x * x)
        yd = y * radial + self.p1 * (r2 + 2 * y * y) + 2 * self.p2 * x * y
        return np.stack([self.fx * xd + self.cx, self.fy * yd + self.cy], axis=1)


def colmap_camera(model: str, params: list[float], width: int, height: int) -> CameraModel:
    """A camera from COLMAP's model name and parameter list (sfm's cameras JSON)."""
    p = ColmapLens(model, width, height, tuple(params)).named()
    fx = p.get("fx", p.get("f", 0.0))
    fy = p.get("fy", p.get("f", 0.0))
    return CameraModel(width, height, fx, fy, p["cx"], p["cy"], p.get("k1", 0.0), p.get("k2", 0.0),
                       p.get("k3", 0.0), p.get("p1", 0.0), p.get("p2", 0.0))


def quaternion_matrix(w: float, x: float, y: float, z: float) -> FloatArray:
    """Rotation matrix of a (normalised) quaternion."""
    q = np.array([w, x, y, z], float)
    n = np.linalg.norm(q)
    if n == 0:
        raise ValueError("zero quaternion")
    w, x, y, z = q / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


@dataclass(frozen=True)
class View:
    """One posed image."""

    image_id: str
    camera: CameraModel
    rotation: FloatArray  # world-to-camera
    translation: FloatArray

    @property
    def centre(self) -> FloatArray:
        return -self.rotation.T @ self.translation

    def to_camera(self, points: FloatArray) -> FloatArray:
        return np.atleast_2d(points) @ self.rotation.T + self.translation


@dataclass(frozen=True)
class PhotoChoice:
    """A view of a finding: the finding's box in the image, its resolution and viewing angle."""

    image_id: str
    box: tuple[float, float, float, float]  # x0, y0, x1, y1 pixels
    gsd_mm_per_px: float
    angle_deg: float

    @property
    def score(self) -> float:
        """Effective millimetres per pixel across the surface: lower is better."""
        return self.gsd_mm_per_px / max(np.cos(np.radians(self.angle_deg)), 0.05)


@dataclass(frozen=True)
class ViewArrays:
    """Views stacked for ranking every view of a finding at once (rotations, translations, intrinsics)."""

    image_ids: tuple[str, ...]
    rotation: FloatArray  # (V,3,3)
    translation: FloatArray  # (V,3)
    centre: FloatArray  # (V,3)
    intrinsics: FloatArray  # (V,11): width, height, fx, fy, cx, cy, k1, k2, k3, p1, p2

    @classmethod
    def of(cls, views: list[View]) -> ViewArrays:
        k = [[c.width, c.height, c.fx, c.fy, c.cx, c.cy, c.k1, c.k2, c.k3, c.p1, c.p2] for c in (v.camera for v in views)]
        return cls(tuple(v.image_id for v in views), np.array([v.rotation for v in views], float).reshape(-1, 3, 3),
                   np.array([v.translation for v in views], float).reshape(-1, 3),
                   np.array([v.centre for v in views], float).reshape(-1, 3), np.array(k, float).reshape(-1, 11))


def rank_views(points: FloatArray, normal: FloatArray | None, views: list[View] | ViewArrays,
               sight: Callable[[FloatArray, FloatArray], FloatArray] | None = None) -> list[PhotoChoice]:
    """Views that see the whole finding (outline points, ENU) in front of them, best first.

    Resolution is the ground sampling distance at the finding's centre (depth / focal length); the angle is
    between the surface normal and the direction to the camera (0 when the normal is unknown). sight(camera
    centres, points) gives the share of the points each camera sees past the surface (occlusion.LineOfSight);
    views that see less than MIN_VISIBLE of the finding are left out."""
    va = views if isinstance(views, ViewArrays) else ViewArrays.of(views)
    if not va.image_ids:
        return []
    pts = np.atleast_2d(np.asarray(points, float))
    centre = pts.mean(axis=0)
    cam = np.einsum("vij,pj->vpi", va.rotation, pts) + va.translation[:, None, :]  # (V,P,3)
    ok = (cam[:, :, 2] > 0.05).all(axis=1)
    w, h, fx, fy, cx, cy, k1, k2, k3, p1, p2 = (va.intrinsics[:, i:i + 1] for i in range(11))
    z = np.where(cam[:, :, 2] > 0.05, cam[:, :, 2], 1.0)
    x, y = cam[:, :, 0] / z, cam[:, :, 1] / z
    r2 = x * x + y * y
    radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
    u = fx * (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)) + cx
    v = fy * (y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y) + cy
    x0, x1, y0, y1 = u.min(axis=1), u.max(axis=1), v.min(axis=1), v.max(axis=1)
    ok &= (x0 >= 0) & (y0 >= 0) & (x1 <= w[:, 0] - 1) & (y1 <= h[:, 0] - 1)
    depth = (va.rotation @ centre)[:, 2] + va.translation[:, 2]
    gsd = 1e3 * depth / np.maximum(0.5 * (fx[:, 0] + fy[:, 0]), 1e-9)
    angle = np.zeros(len(va.image_ids))
    if normal is not None and np.linalg.norm(normal) > 0:
        to_cam = va.centre - centre
        c = to_cam @ normal / (np.linalg.norm(to_cam, axis=1) * np.linalg.norm(normal))
        angle = np.degrees(np.arccos(np.clip(np.abs(c), 0.0, 1.0)))
        ok &= c >= 0  # a camera behind the surface sees its back
    ok &= angle <= MAX_ANGLE_DEG
    if sight is not None and ok.any():
        idx = np.flatnonzero(ok)
        ok[idx] = sight(va.centre[idx], pts) >= MIN_VISIBLE
    out = [PhotoChoice(va.image_ids[i], (float(x0[i]), float(y0[i]), float(x1[i]), float(y1[i])), float(gsd[i]),
                       float(angle[i])) for i in np.flatnonzero(ok)]
    return sorted(out, key=lambda p: (p.score, p.image_id))


def choose_photos(ranked: list[PhotoChoice], count: int, views: dict[str, View]) -> list[PhotoChoice]:
    """The `count` best views, the later ones from camera positions at least 0.3 m from those chosen (two
    frames from one hover add nothing), falling back to the next best when no such view is left."""
    chosen: list[PhotoChoice] = []
    for p in ranked:
        if len(chosen) >= count:
            break
        c = views[p.image_id].centre
        if all(np.linalg.norm(views[q.image_id].centre - c) >= 0.3 for q in chosen):
            chosen.append(p)
    for p in ranked:
        if len(chosen) >= count:
            break
        if p not in chosen:
            chosen.append(p)
    return chosen


def crop_photo(image: Image.Image, box: tuple[float, float, float, float], *, margin: float, label: str) -> bytes:
    """JPEG of the image around the box (margin x box size on each side, at least MIN_CONTEXT_PX square),
    with the box drawn and the label written in the corner."""
    x0, y0, x1, y1 = box
    w, h = max(x1 - x0, 4.0), max(y1 - y0, 4.0)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    half_w = half_h = max(w * (0.5 + margin), h * (0.5 + margin), MIN_CONTEXT_PX / 2)
    left, top = int(max(cx - half_w, 0)), int(max(cy - half_h, 0))
    right, bottom = int(min(cx + half_w, image.width)), int(min(cy + half_h, image.height))
    crop = image.convert("RGB").crop((left, top, right, bottom))
    side = max(crop.width, crop.height)
    scale = min(PHOTO_SIDE_PX / side, max(1.0, 320 / side))  # big crops down to 640 px, tiny ones up to 320
    if scale != 1.0:
        crop = crop.resize((max(int(crop.width * scale), 1), max(int(crop.height * scale), 1)), Image.Resampling.LANCZOS)
    draw = ImageDraw.Draw(crop)
    bx = [(x0 - left) * scale - 3, (y0 - top) * scale - 3, (x1 - left) * scale + 3, (y1 - top) * scale + 3]
    draw.rectangle(bx, outline=(255, 40, 40), width=max(2, int(round(crop.width / 200))))
    tw = draw.textlength(label)
    draw.rectangle([0, 0, tw + 8, 14], fill=(0, 0, 0))
    draw.text((4, 1), label, fill=(255, 255, 255))
    buf = io.BytesIO()
    crop.save(buf, format="JPEG", quality=85)
    return buf.getvalue()
