"""Cameras and posed views: COLMAP/OpenCV lens models, projection and viewing rays, neighbour views.

Frames follow the contract: world is local ENU metres, a pose is world-to-camera (x_cam = R x + t), the camera
frame is OpenCV's (x right, y down, z forward) and pixels are image-frame coordinates. Distortion is OpenCV's
rational Brown model (k1 k2 p1 p2 k3 k4 k5 k6), which holds COLMAP's SIMPLE_RADIAL, RADIAL, OPENCV and
FULL_OPENCV as special cases. Everything here works on arrays of many observations at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from bridgeinspect.core.cameras_document import ColmapLens

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_DIST_NAMES = ("k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6")
UNDISTORT_ITERATIONS = 20


@dataclass(frozen=True)
class Intrinsics:
    """One lens: size (px), focal lengths and principal point (px), distortion (k1 k2 p1 p2 k3 k4 k5 k6)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    dist: tuple[float, ...] = (0.0,) * 8

    @classmethod
    def from_colmap(cls, model: str, width: int, height: int, params: list[float]) -> Intrinsics:
        """From a COLMAP model name and parameter list; raises ValueError for other models or counts."""
        p = ColmapLens(model, int(width), int(height), tuple(params)).named()
        fx = p.get("fx", p.get("f", 0.0))
        fy = p.get("fy", p.get("f", 0.0))
        return cls(int(width), int(height), fx, fy, p["cx"], p["cy"], tuple(p.get(n, 0.0) for n in _DIST_NAMES))

    @property
    def distorted(self) -> bool:
        return any(self.dist)

    def check(self) -> str:
        """The first thing wrong with these intrinsics, or '' when they are usable."""
        if self.width <= 0 or self.height <= 0:
            return "width and height must be positive"
        if not (self.fx > 0 and self.fy > 0):
            return "focal lengths must be positive"
        if not all(np.isfinite([self.fx, self.fy, self.cx, self.cy, *self.dist])):
            return "every parameter must be finite"
        return ""


@dataclass
class Views:
    """Posed images: per view its image id, lens index and world-to-camera pose, as stacked arrays."""

    image_ids: list[str]
    intrinsics: list[Intrinsics]
    lens: IntArray  # (N,) index into intrinsics
    R: FloatArray  # (N, 3, 3)
    t: FloatArray  # (N, 3)
    _index: dict[str, int] = field(default_factory=dict, repr=False)
    _tree: cKDTree | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        self.lens = np.asarray(self.lens, np.int64).reshape(-1)
        self.R = np.asarray(self.R, float).reshape(-1, 3, 3)
        self.t = np.asarray(self.t, float).reshape(-1, 3)
        self._index = {name: i for i, name in enumerate(self.image_ids)}
        k = np.array([[c.fx, c.fy, c.cx, c.cy, c.width, c.height] for c in self.intrinsics], float).reshape(-1, 6)
        d = np.array([c.dist for c in self.intrinsics], float).reshape(-1, 8)
        self._k = k[self.lens] if len(self.lens) else np.zeros((0, 6))
        self._d = d[self.lens] if len(self.lens) else np.zeros((0, 8))

    def __len__(self) -> int:
        return len(self.image_ids)

    def index(self, image_id: str) -> int:
        """Index of an image id; -1 when the views do not hold it."""
        return self._index.get(image_id, -1)

    @property
    def centres(self) -> FloatArray:
        """(N, 3) camera centres, ENU metres."""
        return -np.einsum("nji,nj->ni", self.R, self.t)

    @property
    def axes(self) -> FloatArray:
        """(N, 3) optical axes (unit, world frame)."""
        return self.R[:, 2, :].copy()

    @property
    def sizes(self) -> FloatArray:
        """(N, 2) image width and height, pixels."""
        return self._k[:, 4:6].copy()

    @property
    def focal(self) -> FloatArray:
        """(N,) mean focal length, pixels."""
        return 0.5 * (self._k[:, 0] + self._k[:, 1])

    # -- projection ------------------------------------------------------------------------------------------
    def to_camera(self, view: IntArray, points: FloatArray) -> FloatArray:
        """(M, 3) world points seen from views `view` (M,) -> camera-frame points."""
        view = np.asarray(view, np.int64)
        return np.einsum("mij,mj->mi", self.R[view], np.asarray(points, float)) + self.t[view]

    def project(self, view: IntArray, points: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Pixels (M, 2) and depths along the optical axis (M,) of world points in views `view`.

        Points at or behind the camera get NaN pixels."""
        view = np.asarray(view, np.int64).reshape(-1)
        pc = self.to_camera(view, np.asarray(points, float).reshape(-1, 3))
        z = pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = pc[:, :2] / np.where(z > 1e-9, z, np.nan)[:, None]
        return self.distort_to_pixels(view, xy), z

    def distort_to_pixels(self, view: IntArray, xy: FloatArray) -> FloatArray:
        """Ideal normalised coordinates (M, 2) -> distorted pixels in views `view`."""
        k, d = self._k[view], self._d[view]
        x, y = xy[:, 0], xy[:, 1]
        r2 = x * x + y * y
        radial = (1 + r2 * (d[:, 0] + r2 * (d[:, 1] + r2 * d[:, 4]))) / (1 + r2 * (d[:, 5] + r2 * (d[:, 6] + r2 * d[:, 7])))
        xd = x * radial + 2 * d[:, 2] * x * y + d[:, 3] * (r2 + 2 * x * x)
        yd = y * radial + d[:, 2] * (r2 + 2 * y * y) + 2 * d[:, 3] * x * y
        return np.column_stack([k[:, 0] * xd + k[:, 2], k[:, 1] * yd + k[:, 3]])

    def normalise(self, view: IntArray, uv: FloatArray) -> FloatArray:
        """Distorted pixels (M, 2) in views `view` -> ideal normalised coordinates (fixed-point undistortion)."""
        view = np.asarray(view, np.int64).reshape(-1)
        uv = np.asarray(uv, float).reshape(-1, 2)
        k, d = self._k[view], self._d[view]
        xd = (uv[:, 0] - k[:, 2]) / k[:, 0]
        yd = (uv[:, 1] - k[:, 3]) / k[:, 1]
        if not d.any():
            return np.column_stack([xd, yd])
        x, y = xd.copy(), yd.copy()
        for _ in range(UNDISTORT_ITERATIONS):
            r2 = x * x + y * y
            radial = (1 + r2 * (d[:, 0] + r2 * (d[:, 1] + r2 * d[:, 4]))) / (1 + r2 * (d[:, 5] + r2 * (d[:, 6] + r2 * d[:, 7])))
            dx = 2 * d[:, 2] * x * y + d[:, 3] * (r2 + 2 * x * x)
            dy = d[:, 2] * (r2 + 2 * y * y) + 2 * d[:, 3] * x * y
            x = (xd - dx) / radial
            y = (yd - dy) / radial
        return np.column_stack([x, y])

    def rays(self, view: IntArray, uv: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Viewing rays through pixels: origins (M, 3, the camera centres) and unit world directions (M, 3)."""
        view = np.asarray(view, np.int64).reshape(-1)
        xy = self.normalise(view, uv)
        dc = np.column_stack([xy, np.ones(len(xy))])
        dw = np.einsum("mji,mj->mi", self.R[view], dc)
        dw /= np.linalg.norm(dw, axis=1, keepdims=True)
        return self.centres[view], dw

    def inside(self, view: IntArray, uv: FloatArray, margin_px: float = 0.0) -> NDArray[np.bool_]:
        """True where pixels lie inside their image (shrunk by `margin_px`)."""
        view = np.asarray(view, np.int64).reshape(-1)
        wh = self._k[view, 4:6]
        ok = np.isfinite(uv).all(axis=1)
        with np.errstate(invalid="ignore"):
            return ok & (uv[:, 0] >= margin_px) & (uv[:, 1] >= margin_px) & (uv[:, 0] <= wh[:, 0] - margin_px) \
                & (uv[:, 1] <= wh[:, 1] - margin_px)

    # -- neighbours -------------------------------------------------------------------------------------------
    def neighbour_pairs(self, *, max_distance_m: float, max_angle_deg: float) -> IntArray:
        """(P, 2) pairs i < j of views whose centres are within `max_distance_m` and whose optical axes differ
        by at most `max_angle_deg`: a k-d tree of centres, so the cost grows with N times the neighbours."""
        if len(self) < 2:
            return np.zeros((0, 2), np.int64)
        if self._tree is None:
            self._tree = cKDTree(self.centres)
        pairs = self._tree.query_pairs(max_distance_m, output_type="ndarray").astype(np.int64)
        if not len(pairs):
            return pairs.reshape(0, 2)
        ax = self.axes
        cos = np.einsum("ij,ij->i", ax[pairs[:, 0]], ax[pairs[:, 1]])
        keep = cos >= np.cos(np.radians(max_angle_deg)) - 1e-12
        out = pairs[keep]
        return out[np.lexsort((out[:, 1], out[:, 0]))]

    def neighbours_of(self, pairs: IntArray) -> list[IntArray]:
        """For each view, the views paired with it in `pairs` (both directions), sorted."""
        out: list[list[int]] = [[] for _ in range(len(self))]
        for a, b in pairs.tolist():
            out[a].append(b)
            out[b].append(a)
        return [np.array(sorted(x), np.int64) for x in out]


def rotation_from_quaternion(w: float, x: float, y: float, z: float) -> FloatArray:
    """Rotation matrix of a Hamilton quaternion (scalar first); normalised first."""
    q = np.array([w, x, y, z], float)
    n = np.linalg.norm(q)
    if not n > 0:
        raise ValueError("the quaternion is zero")
    w, x, y, z = q / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def quaternion_from_rotation(r: FloatArray) -> tuple[float, float, float, float]:
    """Hamilton quaternion (w, x, y, z) of a rotation matrix, w >= 0."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(np.asarray(r, float)).as_quat()
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    return float(w), float(x), float(y), float(z)
