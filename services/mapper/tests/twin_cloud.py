"""Point clouds of quality-sim twins for the segmentation tests and study: the twin's faces sampled uniformly
at a spacing (no capture's visibility: every face that is not in contact with another solid gets points,
faces a drone would not see too), 2 mm noise, the faces' outward normals, a grey or material colour, and the per-point element id;
the ground only within a margin of the bridge. Writes PLYs shaped like quality-sim's sampled cloud and legend.
"""

from __future__ import annotations

import json

import numpy as np

from bridgeinspect.quality_sim.pointclouds import _subdivide
from bridgeinspect.quality_sim.twin.bridges import Bridge, BridgeParams, build_bridge

MARGIN_M = 4.0  # ground kept around the deck's footprint


def twin_cloud(params: BridgeParams, seed: int, *, spacing_m: float = 0.04, noise_m: float = 0.002
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Bridge]:
    """Points (N,3) ENU, normals, colours (uint8), element id per point, and the twin."""
    b = build_bridge(params, seed)
    m = b.mesh
    rng = np.random.default_rng(seed)
    tri, fid = _subdivide(m.vertices[m.faces], np.arange(m.face_count), 1.0)  # the ground is two huge triangles
    local = b.to_bridge_frame(tri.reshape(-1, 3)).reshape(-1, 3, 3).mean(1)
    w = params.deck_width / 2 + MARGIN_M
    keep = (local[:, 0] > -MARGIN_M) & (local[:, 0] < params.length + MARGIN_M) & (np.abs(local[:, 1]) < w)
    tri, fid = tri[keep], fid[keep]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    counts = rng.poisson(area / spacing_m**2)
    face = np.repeat(np.arange(fid.size), counts)
    a, c = rng.random(face.size), rng.random(face.size)
    flip = a + c > 1
    a[flip], c[flip] = 1 - a[flip], 1 - c[flip]
    t = tri[face]
    pts = t[:, 0] + a[:, None] * (t[:, 1] - t[:, 0]) + c[:, None] * (t[:, 2] - t[:, 0])
    pts += rng.normal(0, noise_m, pts.shape)
    nrm = m.face_normals()[fid[face]]
    # Faces in contact with another solid (a girder's top under the deck, a backwall on its abutment) are never
    # seen: a point 1 cm out along its normal that lies inside some solid is dropped.
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(m.vertices.astype(np.float32)), o3d.core.Tensor(m.faces.astype(np.uint32)))
    probe = o3d.core.Tensor((pts + 0.01 * nrm).astype(np.float32))
    seen = scene.compute_occupancy(probe, nsamples=3).numpy() < 0.5
    pts, nrm, face = pts[seen], nrm[seen], face[seen]
    mat = m.materials[fid[face]].astype(np.int64)
    col = (np.array([[150, 150, 150], [110, 110, 120], [170, 90, 60], [60, 60, 60], [100, 120, 70]], np.uint8)
           [mat % 5])
    return pts, nrm, col, m.element_ids[fid[face]].astype(np.int64), b


def cloud_ply(points: np.ndarray, normals: np.ndarray | None, colors: np.ndarray, element_id: np.ndarray | None = None
              ) -> bytes:
    """Binary PLY: x y z, nx ny nz (unless None), red green blue, element_id (unless None)."""
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if normals is not None:
        fields += [("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")]
    fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    if element_id is not None:
        fields += [("element_id", "<i4")]
    a = np.empty(points.shape[0], np.dtype(fields))
    a["x"], a["y"], a["z"] = points.T
    if normals is not None:
        a["nx"], a["ny"], a["nz"] = normals.T
    a["red"], a["green"], a["blue"] = colors.T
    if element_id is not None:
        a["element_id"] = element_id
    kinds = {"<f4": "float", "u1": "uchar", "<i4": "int"}
    head = f"ply\nformat binary_little_endian 1.0\nelement vertex {points.shape[0]}\n" + "".join(
        f"property {kinds[t]} {n}\n" for n, t in fields) + "end_header\n"
    return head.encode() + a.tobytes()


def legend(bridge: Bridge) -> bytes:
    """quality-sim's sampled-cloud legend: element id -> type and name."""
    return json.dumps({"elements": {str(e.id): {"type": e.type, "name": e.name} for e in bridge.elements}}).encode()
