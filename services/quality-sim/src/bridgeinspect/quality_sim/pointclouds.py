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

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .render.cameras import Camera, Pose
from .render.develop import _SRGB_LUT
from .render.raycaster import Renderer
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
    # Pieces grouped into 2 m cells (points of a cell stored together): a camera tests cells against its
    # frustum, then only the points of the cells it can see. Cells no min_views cameras see get no points.
    _, cell = np.unique(np.floor(cen / CELL_M).astype(np.int64), axis=0, return_inverse=True)
    cell = cell.ravel()
    order = np.argsort(cell, kind="stable")
    tri, fi, cen, rad, cell = tri[order], fi[order], cen[order], rad[order], cell[order]
    cc, cr = _cell_spheres(cell, cen, rad)
    cover = np.zeros(cc.shape[0], np.int32)
    for pose in poses:
        cover += in_frustum(camera, pose, cc, cr, max_range_m)
    near = np.flatnonzero(cover[cell] >= min_views)
    tri, fi, cen, rad, cell = tri[near], fi[near], cen[near], rad[near], cell[near]
    areas = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    counts = rng.poisson(areas * density)
    piece = np.repeat(np.arange(fi.size), counts)
    t3 = tri[piece]
    fi = fi[piece]
    a, b = rng.random(fi.size), rng.random(fi.size)
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    pts = t3[:, 0] + a[:, None] * (t3[:, 1] - t3[:, 0]) + b[:, None] * (t3[:, 2] - t3[:, 0])
    del t3
    per_cell = np.bincount(cell, weights=counts, minlength=cc.shape[0]).astype(np.int64)
    starts = np.concatenate([[0], np.cumsum(per_cell)[:-1]])
    fn = mesh.face_normals()[fi]
    views, sign = count_views(r, camera, poses, pts, fn, fi, min_views=min_views, max_range_m=max_range_m,
                              max_incidence_deg=max_incidence_deg, cells=(starts, per_cell, cc, cr))  # fmt: skip
    normal_out = fn * sign[:, None]  # towards the side the first camera saw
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


CELL_M = 2.0  # edge of the cells that group sampled points for frustum tests, metres


def in_frustum(camera: Camera, pose: Pose, centres: NDArray[np.float64], radii: NDArray[np.float64], max_range_m: float) -> NDArray[np.bool_]:
    """Whether spheres (centres (N,3) ENU m, radii m) reach into the camera's pinhole frustum within range."""
    p = pose.to_camera(centres)
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    ok = (z > 0.05 - radii) & (np.sqrt((p * p).sum(1)) <= max_range_m + radii)
    for a, b, c in ((camera.fx, 0.0, camera.cx + 0.5), (-camera.fx, 0.0, camera.width - 0.5 - camera.cx),
                    (0.0, camera.fy, camera.cy + 0.5), (0.0, -camera.fy, camera.height - 0.5 - camera.cy)):  # fmt: skip
        ok &= (a * x + b * y + c * z) / np.sqrt(a * a + b * b + c * c) >= -radii
    return ok


def _cell_spheres(cell: NDArray[np.int64], cen: NDArray[np.float64], rad: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bounding spheres (centres (C,3), radii (C,)) of the pieces of each cell."""
    n = int(cell.max()) + 1 if cell.size else 0
    cnt = np.maximum(np.bincount(cell, minlength=n), 1)
    cc = np.stack([np.bincount(cell, weights=cen[:, k], minlength=n) for k in range(3)], 1) / cnt[:, None]
    cr = np.zeros(n)
    np.maximum.at(cr, cell, np.linalg.norm(cen - cc[cell], axis=1) + rad)
    return cc, cr


def _ranges(starts: NDArray[np.int64], counts: NDArray[np.int64]) -> NDArray[np.int64]:
    """Concatenation of arange(s, s + c) for each start and count."""
    total = int(counts.sum())
    if total == 0:
        return np.zeros(0, np.int64)
    ends = np.cumsum(counts)
    return np.arange(total, dtype=np.int64) + np.repeat(starts - (ends - counts), counts)


def count_views(
    r: Renderer, camera: Camera, poses: list[Pose], pts: NDArray[np.float64], normals: NDArray[np.float64],
    faces: NDArray[np.int64], *, min_views: int = 1, max_range_m: float = 12.0, max_incidence_deg: float = 80.0,
    cells: tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.int32], NDArray[np.float64]]:  # fmt: skip
    """How many cameras see each point (counting stops at min_views) and the sign (+1/-1) that turns each
    normal towards the first camera that saw it.

    A camera sees a point inside its (pinhole) frame, within range, facing it within max_incidence_deg and
    unoccluded (points on `faces`, the mesh triangle of each). Occlusion is decided against the camera's
    depth map (one primary ray per pixel) where that is unambiguous: its pixel's ray hits the point's own
    triangle at the point's depth (within 2 mm + 0.1 mm/m + the depth change a surface at that incidence
    makes over a pixel) -> seen; every pixel of its 3x3 neighbourhood is nearer by more than twice that ->
    hidden. The remaining points (depth edges, triangle borders, sub-pixel parts) get an exact ray from the
    camera centre, as every point did before. cells: (first point, point count, sphere centre, sphere radius)
    of groups of nearby points stored together; a camera then only looks at the cells inside its frustum.
    """
    import cv2  # the renderer's dependency already

    n = pts.shape[0]
    views = np.zeros(n, np.int32)
    sign = np.ones(n, np.float64)
    if n == 0 or not poses:
        return views, sign
    if cells is None:
        lo, hi = pts.min(0), pts.max(0)
        cells = (np.zeros(1, np.int64), np.array([n]), ((lo + hi) / 2)[None], np.array([np.linalg.norm(hi - lo) / 2]))
    starts, counts, cc, cr = cells
    pin = replace(camera, k1=0.0, k2=0.0, p1=0.0, p2=0.0, k3=0.0)
    dirs_cam = r.camera_rays(pin)
    cos_max = np.float32(np.cos(np.radians(max_incidence_deg)))
    tan_cap = np.float32(np.tan(np.radians(max_incidence_deg)))
    X = [np.ascontiguousarray(pts[:, k], np.float32) for k in range(3)]  # structure of arrays: fast columns
    N = [np.ascontiguousarray(normals[:, k], np.float32) for k in range(3)]
    open_cells = counts > 0  # cells with a point still short of min_views
    filled = np.flatnonzero(open_cells)
    kernel = np.ones((3, 3), np.uint8)
    for k, pose in enumerate(poses):
        vis_cells = np.flatnonzero(open_cells & in_frustum(pin, pose, cc, cr, max_range_m))
        if vis_cells.size == 0:
            continue
        look = _ranges(starts[vis_cells], counts[vis_cells])
        look = look[views[look] < min_views]
        if look.size == 0:
            continue
        c = pose.centre.astype(np.float32)
        R, t = pose.R.astype(np.float32), pose.t.astype(np.float32)
        x, y, zz = (np.take(a, look) for a in X)
        cam = [R[i, 0] * x + R[i, 1] * y + R[i, 2] * zz + t[i] for i in range(3)]
        vx, vy, vz = c[0] - x, c[1] - y, c[2] - zz
        dist = np.sqrt(vx * vx + vy * vy + vz * vz)
        cosang = (np.take(N[0], look) * vx + np.take(N[1], look) * vy + np.take(N[2], look) * vz) / np.maximum(dist, np.float32(1e-9))
        z = cam[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.float32(pin.fx) * cam[0] / z + np.float32(pin.cx)
            w = np.float32(pin.fy) * cam[1] / z + np.float32(pin.cy)
        ok = (z > 0.05) & (dist <= max_range_m) & (np.abs(cosang) > cos_max)
        ok &= (u > -0.5) & (u < pin.width - 0.5) & (w > -0.5) & (w < pin.height - 0.5)
        sel = np.flatnonzero(ok)
        if sel.size:
            hit = r.cast(c, dirs_cam @ R)
            depth = np.where(hit.prim >= 0, hit.t * dirs_cam[:, 2], np.inf).astype(np.float32).reshape(pin.height, pin.width)
            prim_pix = hit.prim.reshape(pin.height, pin.width)
            far = cv2.dilate(np.where(np.isfinite(depth), depth, np.float32(1e9)), kernel)
            iu = np.rint(u[sel]).astype(np.int64).clip(0, pin.width - 1)
            iv = np.rint(w[sel]).astype(np.int64).clip(0, pin.height - 1)
            zs, ds = z[sel], dist[sel]
            ca = np.abs(cosang[sel])
            tan_inc = np.minimum(np.sqrt(np.maximum(1 - ca * ca, 0)) / np.maximum(ca, np.float32(1e-6)), tan_cap)
            tol = np.float32(2e-3) + np.float32(1e-4) * ds + zs / np.float32(pin.fx) * tan_inc
            seen = (prim_pix[iv, iu] == faces[look[sel]]) & (np.abs(zs - depth[iv, iu]) <= tol)
            hidden = far[iv, iu] < zs - 2 * tol
            amb = np.flatnonzero(~seen & ~hidden)
            if amb.size:  # exact: the first hit along the ray from the camera is (about) the point itself
                q = sel[amb]
                d = np.stack([-vx[q], -vy[q], -vz[q]], 1) / dist[q][:, None]
                h = r.cast(c, d.astype(np.float32))
                seen[amb] = np.abs(h.t - dist[q]) < 2e-3 + 1e-4 * dist[q]
            got = look[sel[seen]]
            first = views[got] == 0
            views[got] += 1
            sign[got[first]] = np.where(cosang[sel[seen]][first] < 0, -1.0, 1.0)
        if k % 8 == 7:  # close cells whose points all have min_views
            open_cells[filled] &= np.add.reduceat((views < min_views).astype(np.int64), starts[filled]) > 0
    return views, sign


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
