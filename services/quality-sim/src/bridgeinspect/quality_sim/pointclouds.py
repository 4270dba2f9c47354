"""Point clouds sampled from the twin the way photogrammetry sees it.

Only surfaces some camera of a capture sees get points: points are drawn uniformly at the chosen
density (points per square metre) on the twin's faces within range of the cameras, and a point is kept
when at least `min_views` cameras have it inside their frame, facing it (within `max_incidence_deg`), within
`max_range_m` and unoccluded (a ray from the camera centre reaches it). Kept points get Gaussian
noise, a share of outliers is added (uniform in the cloud's box, ids -1), colours come from the
renderer's textures (albedo, sRGB), and every point carries its element id, bolt id and defect id
(face ids from the twin; -1 where none).

PLY output: binary little-endian, vertex properties x y z (float32), nx ny nz (float32), red green
blue (uint8), element_id bolt_id defect_id (int32), outlier (uint8).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .render.cameras import Camera, Pose
from .render.raycaster import _SRGB_LUT, Renderer
from .render.textures import albedo, surface_uv
from .twin.bridges import Bridge
from .twin.meshing import Material


@dataclass
class PointCloud:
    """Points with normals, colours and per-point ground-truth ids."""

    points: NDArray[np.float32]  # (N, 3) ENU metres
    normals: NDArray[np.float32]  # (N, 3)
    colors: NDArray[np.uint8]  # (N, 3) sRGB
    element_id: NDArray[np.int32]
    bolt_id: NDArray[np.int32]
    defect_id: NDArray[np.int32]
    outlier: NDArray[np.bool_]

    def __len__(self) -> int:
        return int(self.points.shape[0])


def _subdivide(tri: NDArray[np.float64], face: NDArray[np.int64], max_area: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Split triangles (N,3,3) at their edge midpoints until every piece is below max_area."""
    out_t, out_f = [], []
    while tri.shape[0]:
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        small = area <= max_area
        out_t.append(tri[small])
        out_f.append(face[small])
        t, f = tri[~small], face[~small]
        if t.shape[0] == 0:
            break
        a, b, c = t[:, 0], t[:, 1], t[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tri = np.concatenate([np.stack(x, 1) for x in ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
        face = np.tile(f, 4)
    return np.concatenate(out_t), np.concatenate(out_f)


def sample_point_cloud(
    bridge: Bridge, camera: Camera, poses: list[Pose], *, density: float = 2000.0, noise_m: float = 0.002,
    outlier_fraction: float = 0.01, seed: int = 0, max_range_m: float = 12.0, max_incidence_deg: float = 80.0,
    renderer: Renderer | None = None, min_views: int = 1, element_ids: set[int] | None = None,
    crop: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> PointCloud:  # fmt: skip
    """Sample the surfaces seen from `poses` with `camera` at `density` points per square metre.

    Faces are split into pieces of at most 0.25 m^2 and only pieces within `max_range_m` of some
    camera are sampled, so memory follows the seen area, not the size of the twin.
    """
    r = renderer or Renderer(bridge)
    mesh = bridge.mesh
    rng = np.random.default_rng(seed)
    centres = np.array([p.centre for p in poses])
    faces = np.arange(mesh.face_count)
    if element_ids is not None:  # only the requested elements (e.g. a connection's plates)
        faces = faces[np.isin(mesh.element_ids, np.fromiter(element_ids, np.int64))]
    tri, fi = _subdivide(mesh.vertices[mesh.faces[faces]], faces, 0.25)
    if crop is not None:  # oriented box: centre, axes (columns), half extents
        c0, axes, half = crop
        local = np.abs((tri.mean(1) - c0) @ axes)
        inside = np.all(local <= half + np.linalg.norm(tri - tri.mean(1)[:, None], axis=2).max(1)[:, None], axis=1)
        tri, fi = tri[inside], fi[inside]
    cen = tri.mean(1)
    rad = np.linalg.norm(tri - cen[:, None], axis=2).max(1)
    near = cKDTree(centres).query(cen, k=1)[0] <= max_range_m + rad
    tri, fi = tri[near], fi[near]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    counts = rng.poisson(areas * density)
    sel = np.repeat(np.arange(fi.size), counts)
    t3 = tri[sel]
    fi = fi[sel]
    a, b = rng.random(fi.size), rng.random(fi.size)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    pts = t3[:, 0] + a[:, None] * (t3[:, 1] - t3[:, 0]) + b[:, None] * (t3[:, 2] - t3[:, 0])
    del t3
    fn = mesh.face_normals()[fi]
    views = np.zeros(fi.size, np.int32)
    facing_ok = np.cos(np.radians(max_incidence_deg))
    normal_out = fn.copy()
    tree = cKDTree(pts) if pts.shape[0] else None
    for pose in poses:
        if tree is None:
            break
        c = pose.centre
        todo = np.asarray(tree.query_ball_point(c, max_range_m), np.int64)
        todo = todo[views[todo] < min_views] if todo.size else todo
        if todo.size == 0:
            continue
        v = c - pts[todo]
        dist = np.linalg.norm(v, axis=1)
        cosang = (fn[todo] * v).sum(1) / np.maximum(dist, 1e-9)
        pc = pose.to_camera(pts[todo])
        z = pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = camera.fx * pc[:, 0] / z + camera.cx
            w = camera.fy * pc[:, 1] / z + camera.cy
        ok = (z > 0.05) & (np.abs(cosang) > facing_ok)
        ok &= (u >= 0) & (u < camera.width) & (w >= 0) & (w < camera.height)
        cand = todo[ok]
        if cand.size == 0:
            continue
        d = (pts[cand] - c) / dist[ok][:, None]
        # unoccluded: the first hit along the ray from the camera is (about) the point itself
        h = r.cast(c.astype(np.float32), d.astype(np.float32))
        vis = np.abs(h.t - dist[ok]) < 2e-3 + 1e-4 * dist[ok]
        got = cand[vis]
        first = views[got] == 0
        views[got] += 1
        normal_out[got[first]] *= np.where(cosang[ok][vis][first] < 0, -1.0, 1.0)[:, None]  # towards the camera side
    keep = np.flatnonzero(views >= min_views)
    fi, pts, nrm = fi[keep], pts[keep], normal_out[keep]
    colors = _colors(r, pts, nrm, fi, 1.0 / np.sqrt(max(density, 1e-6)))
    pts_noisy = pts + rng.normal(0, noise_m, pts.shape)
    n_out = int(round(outlier_fraction * pts.shape[0]))
    if n_out and pts.shape[0]:
        lo, hi = pts.min(0), pts.max(0)
        pad = 0.1 * (hi - lo) + 0.05
        opts = rng.uniform(lo - pad, hi + pad, (n_out, 3))
        onrm = rng.normal(size=(n_out, 3))
        onrm /= np.linalg.norm(onrm, axis=1, keepdims=True)
        ocol = rng.integers(0, 256, (n_out, 3)).astype(np.uint8)
    else:
        opts, onrm, ocol = np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3), np.uint8)
    minus = np.full(n_out, -1, np.int32)
    return PointCloud(
        points=np.concatenate([pts_noisy, opts]).astype(np.float32),
        normals=np.concatenate([nrm, onrm]).astype(np.float32),
        colors=np.concatenate([colors, ocol]).astype(np.uint8),
        element_id=np.concatenate([mesh.element_ids[fi].astype(np.int32), minus]),
        bolt_id=np.concatenate([mesh.bolt_ids[fi].astype(np.int32), minus]),
        defect_id=np.concatenate([mesh.defect_ids[fi].astype(np.int32), minus]),
        outlier=np.concatenate([np.zeros(pts.shape[0], bool), np.ones(n_out, bool)]),
    )


def _colors(r: Renderer, pts: NDArray[np.float64], nrm: NDArray[np.float64], fi: NDArray[np.int64], footprint: float) -> NDArray[np.uint8]:
    """Texture colour (albedo at mid exposure, sRGB) of surface points."""
    if pts.shape[0] == 0:
        return np.zeros((0, 3), np.uint8)
    p32 = pts.astype(np.float32)
    pb = p32 @ r._rot
    ax = r._ax[fi]
    u, v = surface_uv(pb, ax)
    mat = r._mat[fi]
    gnd = mat == Material.GROUND
    u[gnd] = u[gnd] * np.float32(0.45) + np.float32(13.1)
    v[gnd] = v[gnd] * np.float32(0.45) - np.float32(7.7)
    fp = np.full(pts.shape[0], footprint, np.float32)
    det = r.bank.detail.sample(u, v, fp)
    tone = r.bank.tone.sample(u, v, fp)
    alb = albedo(mat, u, v, ax, det, tone, fp, r._bolt[fi])
    lin = np.clip(alb * np.float32(1.6), 0, 1)
    return np.take(_SRGB_LUT, (lin * 16383 + 0.5).astype(np.int32))


_PLY_FIELDS = [
    ("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4"),
    ("red", "u1"), ("green", "u1"), ("blue", "u1"), ("element_id", "<i4"), ("bolt_id", "<i4"), ("defect_id", "<i4"),
    ("outlier", "u1"),
]  # fmt: skip
_PLY_TYPES = {"<f4": "float", "u1": "uchar", "<i4": "int"}


def write_ply(cloud: PointCloud, path: Path) -> Path:
    """Binary little-endian PLY with normals, colours and the per-point id properties."""
    arr = np.empty(len(cloud), dtype=_PLY_FIELDS)
    for k, col in enumerate("xyz"):
        arr[col] = cloud.points[:, k]
        arr["n" + col] = cloud.normals[:, k]
    for k, col in enumerate(("red", "green", "blue")):
        arr[col] = cloud.colors[:, k]
    arr["element_id"], arr["bolt_id"], arr["defect_id"] = cloud.element_id, cloud.bolt_id, cloud.defect_id
    arr["outlier"] = cloud.outlier.astype(np.uint8)
    head = ["ply", "format binary_little_endian 1.0", "comment bridgeinspect quality-sim point cloud (ENU metres)",
            f"element vertex {len(cloud)}"] + [f"property {_PLY_TYPES[t]} {n}" for n, t in _PLY_FIELDS] + ["end_header"]  # fmt: skip
    path = Path(path)
    with path.open("wb") as f:
        f.write(("\n".join(head) + "\n").encode("ascii"))
        f.write(arr.tobytes())
    return path


def read_ply(path: Path) -> PointCloud:
    """Read a PLY written by write_ply."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    n = int(next(ln for ln in data[:end].decode().splitlines() if ln.startswith("element vertex")).split()[-1])
    arr = np.frombuffer(data[end:], dtype=_PLY_FIELDS, count=n)
    return PointCloud(
        points=np.stack([arr["x"], arr["y"], arr["z"]], 1), normals=np.stack([arr["nx"], arr["ny"], arr["nz"]], 1),
        colors=np.stack([arr["red"], arr["green"], arr["blue"]], 1), element_id=arr["element_id"].astype(np.int32),
        bolt_id=arr["bolt_id"].astype(np.int32), defect_id=arr["defect_id"].astype(np.int32), outlier=arr["outlier"].astype(bool),
    )  # fmt: skip
