"""Occlusion and support tests of a located object against the dense surface, through the boxes that show it.

A view sees an object when some ray through its box reaches the object: the first surface hit along one of a
few rays through the box lies no nearer than the object's depth less the tolerance. Testing only the ray to
the object's centre is wrong for an object that wraps round a plate: a flange bolt seen edge-on is boxed from
its nut above the plates to its head below, so the centre of what the box bounds lies inside the plates, and
the plate's edge hides that centre though the nut and the head are in plain view.

An object lies on the surface: its views' rays, continued through it, meet the surface within its own half
size (from its boxes and depth) and the tolerance behind it. A point they pass farther in front of the surface
floats in the air: the crossing of rays of neighbouring objects of a regular row (a ghost), which would
otherwise take its neighbours' boxes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .cameras import Views
from .surface import Surface

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

# Where the rays go through a box, in half extents from its centre: the centre and four points inside it.
BOX_SAMPLES = np.array([[0.0, 0.0], [-0.5, 0.0], [0.5, 0.0], [0.0, -0.5], [0.0, 0.5]])


def box_sample_rays(views: Views, view: IntArray, boxes: FloatArray) -> FloatArray:
    """Unit world directions (M, K, 3) of the rays through each box's BOX_SAMPLES: one batched undistortion for
    all the boxes of a run, so an occlusion test only casts."""
    view = np.asarray(view, np.int64)
    k = len(BOX_SAMPLES)
    if len(view) == 0:
        return np.zeros((0, k, 3))
    centre = 0.5 * (boxes[:, :2] + boxes[:, 2:4])
    half = 0.5 * (boxes[:, 2:4] - boxes[:, :2])
    uv = (centre[:, None, :] + BOX_SAMPLES[None] * half[:, None, :]).reshape(-1, 2)
    return views.rays(np.repeat(view, k), uv)[1].reshape(len(view), k, 3)


def seen_through_boxes(views: Views, surface: Surface, view: IntArray, boxes: FloatArray, point: FloatArray,
                       tolerance_m: float, *, sample_rays: FloatArray | None = None) -> NDArray[np.bool_]:
    """Per (view, box), whether a ray through the box reaches `point` (metres) unoccluded (see the module
    docstring); a ray that hits nothing counts as reaching it. `sample_rays` (M, K, 3): the boxes'
    `box_sample_rays`, when the caller has them."""
    view = np.asarray(view, np.int64)
    m = len(view)
    if m == 0:
        return np.zeros(0, bool)
    eyes = views.centres[view]
    axis = views.R[view, 2, :]
    to_point = point[None] - eyes
    depth_point = np.einsum("ij,ij->i", to_point, axis)
    front = depth_point > 0
    # The ray to the point itself first (the box's centre ray misses it by the reprojection error), cast straight
    # at it; the rays through the box only where that one is stopped (few).
    reach = front.copy()
    if front.any():
        d = to_point[front] / np.linalg.norm(to_point[front], axis=1, keepdims=True)
        reach[front] = _reaches(surface, eyes[front], d, axis[front], depth_point[front], tolerance_m)
    again = np.flatnonzero(front & ~reach)
    if len(again):
        k = len(BOX_SAMPLES)
        rays = sample_rays[again] if sample_rays is not None else box_sample_rays(views, view[again], boxes[again])
        ok = _reaches(surface, np.repeat(eyes[again], k, axis=0), rays.reshape(-1, 3), np.repeat(axis[again], k, axis=0),
                      np.repeat(depth_point[again], k), tolerance_m)
        reach[again] = ok.reshape(len(again), k).any(axis=1)
    return reach


def _reaches(surface: Surface, origins: FloatArray, dirs: FloatArray, axes: FloatArray, depth: FloatArray,
             tolerance_m: float) -> NDArray[np.bool_]:
    """Per ray (unit `dirs` from `origins`): its first surface hit lies no nearer along its camera's optical axis
    (`axes`) than `depth` less the tolerance, or it hits nothing."""
    t, _, _ = surface.cast(origins, dirs)
    hit_depth = np.where(np.isfinite(t), t * np.einsum("ij,ij->i", dirs, axes), np.inf)
    return hit_depth >= depth - tolerance_m


def half_size_m(views: Views, view: IntArray, boxes: FloatArray, point: FloatArray) -> float:
    """The object's half size (metres): half its boxes' larger side at its depth over the focal length
    (median over the views)."""
    depth = views.to_camera(view, np.repeat(point[None], len(view), 0))[:, 2]
    side = np.maximum(boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1])
    return float(np.median(0.5 * side * np.maximum(depth, 0.0) / views.focal[view])) if len(view) else 0.0


def floating(views: Views, surface: Surface, view: IntArray, point: FloatArray, half_size: float,
             tolerance_m: float) -> bool:
    """Whether `point` floats in front of the surface: the rays of its views, continued through it, meet the
    surface farther than its half size and the tolerance behind it, in every view whose ray meets the surface
    (at least half of them: where the surface has a hole, as a sparse sfm mesh behind bolts does, it says
    nothing)."""
    eyes = views.centres[view]
    d = point - eyes
    dist = np.linalg.norm(d, axis=1)
    t, _, _ = surface.cast(eyes, d / np.maximum(dist, 1e-12)[:, None])
    hit = np.isfinite(t)
    if 2 * int(hit.sum()) < len(view) or not hit.any():
        return False
    return bool((t[hit] - dist[hit] > half_size + tolerance_m).all())
