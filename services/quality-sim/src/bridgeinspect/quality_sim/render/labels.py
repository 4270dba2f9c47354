"""Per-image labels of visible bolts and defects: boxes, masks and visible fractions, occlusion handled.

Masks come from the rendered id buffers, so a bolt behind a plate has no pixels and no label. The
visible fraction is the share of an object's camera-facing sample points that pass a depth test.
Boxes are (x0, y0, x1, y1) in pixels with pixel centres at integer coordinates, inclusive extents
padded by half a pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..twin.bridges import Bridge
from ..twin.connections import BOLT_SIZES, Bolt
from ..twin.defects import Defect
from ..twin.meshing import FloatArray, frame_from_normal
from .cameras import Camera, Pose
from .raycaster import Frame


@dataclass
class Instance:
    """One labelled object in one image."""

    kind: str  # "bolt" or a defect class
    object_id: int  # bolt id or defect id in the ground truth
    bbox: tuple[float, float, float, float]
    pixel_count: int
    visible_fraction: float
    mask: NDArray[np.bool_]


def bolt_samples(bolt: Bolt) -> tuple[FloatArray, FloatArray]:
    """Sample points (N,3) and outward normals on a bolt's head, washer and nut."""
    s = BOLT_SIZES[bolt.size]
    a = bolt.axis / np.linalg.norm(bolt.axis)
    u, v = frame_from_normal(a)
    ang = np.arange(6) * np.pi / 3 + 0.3
    ring = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v
    top = bolt.centre + a * (s.washer_thickness + s.head_height)
    r = s.head_across_flats * 0.45
    pts = [top[None], top + 0.6 * r * ring, bolt.centre + a * (s.washer_thickness + s.head_height / 2) + r * ring]
    nrm = [a[None], np.repeat(a[None], 6, 0), ring]
    back = bolt.centre - a * (bolt.grip + s.washer_thickness + s.nut_height)
    pts += [back[None], back + a * s.nut_height / 2 + r * ring]
    nrm += [-a[None], ring]
    return np.concatenate(pts), np.concatenate(nrm)


def defect_samples(bridge: Bridge, d: Defect) -> tuple[FloatArray, FloatArray]:
    """Sample points on a defect's surface region (crack: along its polyline)."""
    s = bridge.surfaces[d.surface]
    if d.cls == "crack":
        uv = d.outline_uv
    else:
        u0, v0, u1, v1 = d.bbox_uv
        g = np.stack(np.meshgrid(np.linspace(u0, u1, 9), np.linspace(v0, v1, 9)), -1).reshape(-1, 2)
        uv = g[d.inside(g)]
        if uv.shape[0] == 0:
            uv = d.centre_uv[None]
    return s.to_3d(uv), np.repeat(s.normal[None], uv.shape[0], 0)


def _visible_fraction(camera: Camera, pose: Pose, frame: Frame, pts: FloatArray, nrm: FloatArray, tol: float) -> float:
    c = pose.centre
    facing = ((c - pts) * nrm).sum(1) > 0
    pc = pose.to_camera(pts)
    front = facing & (pc[:, 2] > 0.05)
    if not front.any():
        return 0.0
    uv = camera.project(pc[front])
    ij = np.round(uv).astype(int)
    inside = (ij[:, 0] >= 0) & (ij[:, 0] < camera.width) & (ij[:, 1] >= 0) & (ij[:, 1] < camera.height)
    if not inside.any():
        return 0.0
    z = pc[front][inside, 2]
    dm = frame.depth[ij[inside, 1], ij[inside, 0]]
    visible = z <= dm + tol + 0.004 * z
    return float(visible.sum() / front.sum())


def _bbox(mask: NDArray[np.bool_]) -> tuple[float, float, float, float]:
    ys, xs = np.nonzero(mask)
    return float(xs.min() - 0.5), float(ys.min() - 0.5), float(xs.max() + 0.5), float(ys.max() + 0.5)


def frame_labels(bridge: Bridge, camera: Camera, pose: Pose, frame: Frame, *, min_pixels: int = 6) -> list[Instance]:
    """Labels of the bolts and defects visible in a frame (at least `min_pixels` pixels)."""
    out: list[Instance] = []
    ids, counts = np.unique(frame.bolt_id[frame.bolt_id >= 0], return_counts=True)
    for bid, cnt in zip(ids, counts, strict=False):
        if cnt < min_pixels:
            continue
        b = bridge.bolts[int(bid)]
        mask = frame.bolt_id == bid
        pts, nrm = bolt_samples(b)
        head_side = float(np.dot(pose.centre - b.centre, b.axis)) > 0  # the far end is behind the plates
        keep = slice(0, 13) if head_side else slice(13, None)
        pts, nrm = pts[keep], nrm[keep]
        vf = _visible_fraction(camera, pose, frame, pts, nrm, 0.006)
        out.append(Instance("bolt", int(bid), _bbox(mask), int(cnt), vf, mask))
    dids = np.unique(frame.defect_id[frame.defect_id >= 0])
    rebar_of = {d.host_defect: d.id for d in bridge.defects if d.cls == "exposed_rebar"}
    for did in dids:
        d = bridge.defects[int(did)]
        mask = frame.defect_id == did
        if d.cls == "spall" and d.id in rebar_of:
            mask |= frame.defect_id == rebar_of[d.id]
        cnt = int(mask.sum())
        if cnt < min_pixels:
            continue
        pts, nrm = defect_samples(bridge, d)
        vf = _visible_fraction(camera, pose, frame, pts, nrm, 0.02 + d.depth)
        out.append(Instance(d.cls, int(did), _bbox(mask), cnt, vf, mask))
    return out


def rle_encode(mask: NDArray[np.bool_]) -> dict:
    """COCO uncompressed RLE (column-major counts, starting with zeros)."""
    flat = np.asfortranarray(mask).ravel(order="F").astype(np.int8)
    change = np.flatnonzero(np.diff(np.r_[0, flat, 0]))
    runs = np.diff(np.r_[0, change, flat.size])
    counts = runs.tolist()
    if counts and counts[-1] == 0:
        counts = counts[:-1]
    return {"size": [int(mask.shape[0]), int(mask.shape[1])], "counts": counts}


def rle_decode(rle: dict) -> NDArray[np.bool_]:
    """Inverse of rle_encode."""
    h, w = rle["size"]
    flat = np.zeros(h * w, bool)
    pos, val = 0, False
    for c in rle["counts"]:
        if val:
            flat[pos : pos + c] = True
        pos += c
        val = not val
    return flat.reshape((h, w), order="F")
