"""Camera models: sensor presets, pinhole intrinsics with Brown radial + tangential distortion, poses.

Camera frame is OpenCV (x right, y down, z forward); a pose is world-to-camera (R, t) with
x_cam = R x_world + t. Distortion follows OpenCV/COLMAP's OPENCV model (k1, k2, p1, p2, k3).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import cv2
import numpy as np

from ..twin.meshing import FloatArray


@dataclass(frozen=True)
class SensorPreset:
    """A drone camera: sensor size (mm), focal length (mm), full resolution (px), typical distortion."""

    make: str
    model: str
    sensor_width_mm: float
    sensor_height_mm: float
    focal_length_mm: float
    width: int
    height: int
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)  # k1 k2 p1 p2 k3


SENSORS: dict[str, SensorPreset] = {
    "phantom4pro": SensorPreset("DJI", "FC6310", 13.2, 8.8, 8.8, 5472, 3648, (-0.0125, 0.0105, 0.0004, -0.0003, 0.0)),
    "mavic3e": SensorPreset("DJI", "M3E", 17.3, 13.0, 12.29, 5280, 3956, (-0.0108, 0.0072, 0.0002, 0.0002, 0.0)),
    "zenmuse_h20": SensorPreset("DJI", "ZH20", 6.17, 4.55, 4.5, 4056, 3040, (-0.032, 0.018, -0.0006, 0.0004, 0.0)),
    "generic": SensorPreset("bridgeinspect", "SimCam", 6.4, 4.8, 4.8, 4080, 3060, (-0.02, 0.01, 0.0, 0.0, 0.0)),
}


@dataclass(frozen=True)
class Camera:
    """Intrinsics in pixels (pixel centres at integer + 0.5 ... OpenCV convention: (0,0) is the first pixel centre)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    k1: float = 0.0
    k2: float = 0.0
    p1: float = 0.0
    p2: float = 0.0
    k3: float = 0.0
    make: str = "bridgeinspect"
    model: str = "SimCam"
    focal_length_mm: float = 0.0
    sensor_width_mm: float = 0.0

    @property
    def K(self) -> FloatArray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    @property
    def dist(self) -> FloatArray:
        return np.array([self.k1, self.k2, self.p1, self.p2, self.k3])

    @property
    def focal_35mm(self) -> float:
        """35 mm equivalent focal length (mm) from the sensor diagonal."""
        sh = self.sensor_width_mm * self.height / self.width
        return self.focal_length_mm * 43.2666 / float(np.hypot(self.sensor_width_mm, sh)) if self.sensor_width_mm else 0.0

    def project(self, points_cam: FloatArray) -> FloatArray:
        """(N,3) camera-frame points -> (N,2) distorted pixel coordinates."""
        p = np.asarray(points_cam, float).reshape(-1, 1, 3)
        uv, _ = cv2.projectPoints(p, np.zeros(3), np.zeros(3), self.K, self.dist)
        return np.asarray(uv, float).reshape(-1, 2)

    def pixel_rays(self, uv: FloatArray) -> FloatArray:
        """(N,2) distorted pixel coordinates -> (N,3) unit ray directions in the camera frame."""
        und = cv2.undistortPoints(
            np.asarray(uv, np.float64).reshape(-1, 1, 2), self.K, self.dist,
            criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 20, 1e-10),
        ).reshape(-1, 2)  # fmt: skip
        d = np.concatenate([und, np.ones((und.shape[0], 1))], 1)
        return d / np.linalg.norm(d, axis=1, keepdims=True)


def camera_from_preset(name: str, *, width: int | None = None, height: int | None = None) -> Camera:
    """Camera for a sensor preset, optionally rendered at a smaller size.

    The focal length in mm and the sensor width stay; the pixel pitch scales to `width`, and a
    different aspect ratio crops (or extends) the sensor height.
    """
    s = SENSORS[name]
    w = width or s.width
    h = height or (round(s.height * w / s.width))
    pitch_mm = s.sensor_width_mm / w
    f = s.focal_length_mm / pitch_mm
    k1, k2, p1, p2, k3 = s.distortion
    return Camera(w, h, f, f, w / 2, h / 2, k1, k2, p1, p2, k3, s.make, s.model, s.focal_length_mm, s.sensor_width_mm)


def scaled(camera: Camera, factor: float) -> Camera:
    """Same camera at `factor` times the resolution (distortion is in normalised units, so it stays)."""
    return replace(
        camera, width=round(camera.width * factor), height=round(camera.height * factor), fx=camera.fx * factor,
        fy=camera.fy * factor, cx=camera.cx * factor, cy=camera.cy * factor,
    )  # fmt: skip


@dataclass(frozen=True)
class Pose:
    """World-to-camera: x_cam = R x_world + t."""

    R: FloatArray
    t: FloatArray

    @property
    def centre(self) -> FloatArray:
        """Camera centre in the world frame, metres."""
        return -self.R.T @ self.t

    def to_camera(self, points: FloatArray) -> FloatArray:
        return np.asarray(points) @ self.R.T + self.t


def look_at(eye: FloatArray, target: FloatArray, up: FloatArray | None = None) -> Pose:
    """Pose of a camera at `eye` looking at `target`, image 'up' towards `up` (default ENU z)."""
    eye = np.asarray(eye, float)
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    up_v = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, float)
    if abs(np.dot(up_v, z)) > 0.98:
        up_v = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(z, up_v)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    return Pose(R, -R @ eye)
