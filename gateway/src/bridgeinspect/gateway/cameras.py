"""Camera models of an inspection's photos: projection, back-projection of a pixel to a ray, and which photos
see a point, ranked by resolution and viewing angle (seed 002 Table 4's resolution and orientation metrics).

Poses are world-to-camera (x_cam = R x + t, OpenCV camera: x right, y down, z forward) in local ENU metres.
Lenses follow OpenCV's model (radial k1 k2 k3, rational k4 k5 k6, tangential p1 p2), which covers COLMAP's
SIMPLE_PINHOLE .. FULL_OPENCV and quality-sim's Brown model.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from bridgeinspect.gateway.picking import Ray

Vec = NDArray[np.float64]
# Table 4 of seed 002: resolution satisfactory at <= 5 mm/px, acceptable to 10 mm/px; orientation <= 15, 45 deg.
RESOLUTION_CLASSES = ((0.005, "satisfactory"), (0.01, "acceptable"))
ORIENTATION_CLASSES = ((15.0, "satisfactory"), (45.0, "acceptable"))
_COLMAP = {"SIMPLE_PINHOLE": ("f", "cx", "cy"), "PINHOLE": ("fx", "fy", "cx", "cy"),
           "SIMPLE_RADIAL": ("f", "cx", "cy", "k1"), "RADIAL": ("f", "cx", "cy", "k1", "k2"),
           "OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"),
           "FULL_OPENCV": ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6")}


@dataclass(frozen=True)
class CameraView:
    """One posed photo: pixels width x height, focal lengths and principal point in pixels, distortion."""

    image_id: str
    image_key: str
    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    rotation: Vec
    translation: Vec
    dist: tuple[float, ...] = (0.0,) * 8  # k1 k2 p1 p2 k3 k4 k5 k6
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def centre(self) -> Vec:
        return np.asarray(-self.rotation.T @ self.translation)

    def _distort(self, x: Vec, y: Vec) -> tuple[Vec, Vec]:
        k1, k2, p1, p2, k3, k4, k5, k6 = self.dist
        r2 = x * x + y * y
        radial = (1 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1 + r2 * (k4 + r2 * (k5 + r2 * k6)))
        return (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y)

    def project(self, points: Vec) -> tuple[Vec, Vec]:
        """(n, 2) pixel positions of (n, 3) points and their depth along the optical axis (metres)."""
        cam = np.atleast_2d(points) @ self.rotation.T + self.translation
        z = cam[:, 2]
        safe = np.where(z > 1e-9, z, 1e-9)
        xd, yd = self._distort(cam[:, 0] / safe, cam[:, 1] / safe)
        return np.column_stack([self.fx * xd + self.cx, self.fy * yd + self.cy]), z

    def ray(self, u: float, v: float) -> Ray:
        """The ray through pixel (u, v) of the image as captured (lens distortion undone iteratively)."""
        xd, yd = (u - self.cx) / self.fx, (v - self.cy) / self.fy
        x, y = np.array([xd]), np.array([yd])
        for _ in range(50):
            fx, fy = self._distort(x, y)
            x, y = x + (xd - fx), y + (yd - fy)
        d_cam = np.array([x[0], y[0], 1.0])
        return Ray.of(self.centre, self.rotation.T @ d_cam)


@dataclass(frozen=True)
class PhotoHit:
    """A photo that sees a point: where (pixels), ground sampling distance (m/px) and the angle between the
    viewing ray and the surface normal (degrees; None without a normal), with their Table 4 classes."""

    camera: CameraView
    u: float
    v: float
    distance_m: float
    gsd_m: float
    angle_deg: float | None
    score: float

    def classes(self) -> tuple[str, str]:
        res = next((name for limit, name in RESOLUTION_CLASSES if self.gsd_m <= limit), "not met")
        if self.angle_deg is None:
            return res, "unknown"
        ori = next((name for limit, name in ORIENTATION_CLASSES if self.angle_deg <= limit), "not met")
        return res, ori


def photos_seeing(point: Vec, cameras: list[CameraView], *, normal: Vec | None = None, oriented: bool = True,
                  visible: Callable[[CameraView, Vec], bool] | None = None, limit: int = 24) -> list[PhotoHit]:
    """The photos whose image holds `point` (in front of the camera, inside the frame, facing the surface when an
    oriented normal is given, and not occluded per `visible`), best first. An unoriented normal (a plane fitted
    around the point) measures the angle to whichever side the camera is on.

    The score is the pixel's footprint along the surface's steepest direction, GSD / cos(angle) (metres): small
    when the photo is close and square to the surface, the two Table 4 criteria in one number.
    """
    p = np.asarray(point, dtype=float)
    hits = []
    for cam in cameras:
        (uv,), (z,) = cam.project(p[None])
        if z <= 0 or not (0 <= uv[0] < cam.width and 0 <= uv[1] < cam.height):
            continue
        to_cam = cam.centre - p
        dist = float(np.linalg.norm(to_cam))
        gsd = float(z / (0.5 * (cam.fx + cam.fy)))
        angle = None
        score = gsd
        if normal is not None:
            cos = float(np.clip(to_cam @ normal / max(dist, 1e-12), -1, 1))
            cos = cos if oriented else abs(cos)
            if cos <= 0.05:  # behind the surface or grazing it
                continue
            angle = float(np.degrees(np.arccos(cos)))
            score = gsd / cos
        hits.append(PhotoHit(cam, float(uv[0]), float(uv[1]), dist, gsd, angle, score))
    hits.sort(key=lambda h: (h.score, h.camera.image_id))
    if visible is None:
        return hits[:limit]
    seen = []
    for h in hits[:4 * limit]:  # the occlusion test is a ray cast: bounded, best candidates first
        if visible(h.camera, p):
            seen.append(h)
            if len(seen) >= limit:
                break
    return seen


def _intrinsics(model: str, params: list[float]) -> tuple[float, float, float, float, tuple[float, ...]]:
    names = _COLMAP.get(model)
    if names is None or len(params) < len(names):
        raise ValueError(f"camera model {model!r} with {len(params)} parameters is not supported")
    v = dict(zip(names, params, strict=False))
    fx, fy = v.get("fx", v.get("f", 0.0)), v.get("fy", v.get("f", 0.0))
    dist = tuple(float(v.get(k, 0.0)) for k in ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6"))
    return fx, fy, v["cx"], v["cy"], dist


def from_ground_truth(doc: dict[str, Any], key_of: Callable[[str], str]) -> list[CameraView]:
    """quality-sim's cameras_ground_truth.json; `key_of` turns an image's relative path into its object key."""
    intr = doc["camera"]["intrinsics"]
    get = lambda name: float(intr.get(name, intr.get(_snake(name), 0.0)))  # noqa: E731
    dist = tuple(get(k) for k in ("k1", "k2", "p1", "p2", "k3")) + (0.0, 0.0, 0.0)
    out = []
    for rec in doc["images"]:
        rel = str(rec["image"])
        out.append(CameraView(image_id=rel.rsplit("/", 1)[-1].rsplit(".", 1)[0], image_key=key_of(rel),
                              width=int(get("widthPx")), height=int(get("heightPx")), fx=get("fxPx"),
                              fy=get("fyPx"), cx=get("cxPx"), cy=get("cyPx"), rotation=np.asarray(rec["R"], float),
                              translation=np.asarray(rec["t"], float), dist=dist,
                              extra={"taken": rec.get("taken", "")}))
    return out


def from_sfm(doc: dict[str, Any], key_of: Callable[[str], str]) -> list[CameraView]:
    """sfm's cameras.json (COLMAP models); `key_of` turns an image's file name into its object key."""
    models = {c["camera_id"]: c for c in doc.get("cameras", [])}
    out = []
    for im in doc.get("images", []):
        cam = models[im["camera_id"]]
        fx, fy, cx, cy, dist = _intrinsics(cam["model"], cam["params"])
        out.append(CameraView(image_id=str(im["image_id"]), image_key=key_of(str(im["file"])),
                              width=int(cam["width"]), height=int(cam["height"]), fx=fx, fy=fy, cx=cx, cy=cy,
                              rotation=np.asarray(im["rotation_matrix"], float),
                              translation=np.asarray(im["translation"], float), dist=dist))
    return out


def _snake(camel: str) -> str:
    return "".join(f"_{c.lower()}" if c.isupper() else c for c in camel)
