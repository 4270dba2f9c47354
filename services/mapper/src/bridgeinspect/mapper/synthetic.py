"""Synthetic posed cameras, bolt grids and walls on plain arrays, with their detections and images: the
ground truth of the algorithm and contract tests (no twin, no renderer)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from bridgeinspect.mapper.boxes import Detections, IntArray
from bridgeinspect.mapper.cameras import Intrinsics, Views

if TYPE_CHECKING:
    from bridgeinspect.mapper.surface import Surface

BOLT = 6


@dataclass
class LabelledDetections(Detections):
    """Synthetic detections with, per detection, the index of the true object it shows (what tests score by)."""

    truth: IntArray = field(default_factory=lambda: np.zeros(0, np.int64))


def look_at(eye: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World-to-camera (R, t) of a camera at eye looking at target, image up towards +z."""
    z = target - eye
    z = z / np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.95 else np.array([0.0, 1.0, 0.0])
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    r = np.stack([x, y, z])
    return r, -r @ eye


def camera_line(n: int, *, start: np.ndarray, step: np.ndarray, target_offset: np.ndarray,
                lens: Intrinsics) -> Views:
    """n cameras along a line, each looking at its position + target_offset."""
    rs, ts = [], []
    for k in range(n):
        eye = start + k * step
        r, t = look_at(eye, eye + target_offset)
        rs.append(r)
        ts.append(t)
    return Views([f"img-{k:03d}" for k in range(n)], [lens], np.zeros(n, np.int64), np.array(rs), np.array(ts))


def grid_plate(rows: int, cols: int, *, pitch: float, gauge: float, origin: np.ndarray) -> np.ndarray:
    """Bolt centres on a vertical plate (x along the bridge, z up) facing -y."""
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    return np.column_stack([origin[0] + c.ravel() * gauge, np.full(r.size, origin[1]), origin[2] + r.ravel() * pitch])


def boxes_of(views: Views, points: np.ndarray, size_m: float, *, rng: np.random.Generator, centre_sigma_px: float,
             cls: int = BOLT) -> LabelledDetections:
    """A box per (view, point) where the point projects inside the image: centred on the projection (plus
    noise), as wide as size_m at its depth."""
    nv, npt = len(views), len(points)
    vi = np.repeat(np.arange(nv), npt)
    pi = np.tile(np.arange(npt), nv)
    uv, z = views.project(vi, points[pi])
    ok = (z > 0) & views.inside(vi, uv, margin_px=2)
    vi, pi, uv, z = vi[ok], pi[ok], uv[ok], z[ok]
    half = 0.5 * size_m * views.focal[vi] / z
    uv = uv + rng.normal(0, centre_sigma_px, uv.shape)
    box = np.column_stack([uv[:, 0] - half, uv[:, 1] - half, uv[:, 0] + half, uv[:, 1] + half])
    ids = [f"{views.image_ids[v]}/{p}" for v, p in zip(vi, pi, strict=True)]
    return LabelledDetections(vi, np.full(len(vi), cls), box, rng.uniform(0.6, 0.95, len(vi)), ids, truth=pi)


def wall_mesh(*, y: float = 0.0, x: tuple[float, float] = (-10.0, 10.0), z: tuple[float, float] = (-2.0, 5.0)
              ) -> tuple[np.ndarray, np.ndarray]:
    """A vertical wall (the plane y = const) as two triangles: vertices (4, 3) and faces (2, 3)."""
    v = np.array([[x[0], y, z[0]], [x[1], y, z[0]], [x[1], y, z[1]], [x[0], y, z[1]]])
    return v, np.array([[0, 1, 2], [0, 2, 3]], np.int32)


def mesh_ply(vertices: np.ndarray, faces: np.ndarray, element_id: int) -> bytes:
    """Binary PLY of a mesh with a per-face element_id (the twin's layout)."""
    head = ("ply\nformat binary_little_endian 1.0\n"
            f"element vertex {len(vertices)}\nproperty float x\nproperty float y\nproperty float z\n"
            f"element face {len(faces)}\nproperty list uchar int vertex_indices\nproperty int element_id\nend_header\n")
    fdt = np.dtype([("n", "u1"), ("v", "<i4", (3,)), ("e", "<i4")])
    fa = np.empty(len(faces), fdt)
    fa["n"], fa["v"], fa["e"] = 3, faces, element_id
    return head.encode() + vertices.astype("<f4").tobytes() + fa.tobytes()


def render_wall(views: Views, view: int, surface: Surface, square: tuple[float, float, float], *,
                rng: np.random.Generator) -> np.ndarray:
    """An RGB image of a grey wall (y = 0) with a rust-coloured square (centre x, centre z, half size) on it."""
    w, h = (int(s) for s in views.sizes[view])
    ys, xs = np.mgrid[0:h, 0:w]
    uv = np.column_stack([xs.ravel() + 0.5, ys.ravel() + 0.5]).astype(float)
    o, d = views.rays(np.full(len(uv), view), uv)
    p, _, _ = surface.hit_points(o, d)
    cx, cz, r = square
    inside = (np.abs(p[:, 0] - cx) <= r) & (np.abs(p[:, 2] - cz) <= r)
    img = np.full((len(uv), 3), (128.0, 126.0, 120.0))
    img[inside] = (140.0, 70.0, 30.0)
    img[~np.isfinite(p).all(axis=1)] = (180.0, 200.0, 230.0)
    img += rng.normal(0, 3.0, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8).reshape(h, w, 3)


def square_boxes(views: Views, square: tuple[float, float, float], cls: int) -> Detections:
    """The boxes of a square on the wall y = 0 in every view that holds all of it."""
    cx, cz, r = square
    corners = np.array([[cx + a, 0.0, cz + b] for a in (-r, r) for b in (-r, r)])
    rows = []
    for v in range(len(views)):
        uv, z = views.project(np.full(4, v), corners)
        if (z > 0).all() and views.inside(np.full(4, v), uv, margin_px=1).all():
            rows.append((v, *uv.min(0), *uv.max(0)))
    r_ = np.array(rows, float).reshape(-1, 5)
    return Detections(r_[:, 0], np.full(len(r_), cls), r_[:, 1:], np.ones(len(r_)),
                      [f"{views.image_ids[int(v)]}/square" for v in r_[:, 0]])


def long_wall(n_images: int, *, seed: int = 0
              ) -> tuple[Views, np.ndarray, np.ndarray, np.ndarray, list[tuple[float, float, float]]]:
    """A long wall (y = 0) photographed by two parallel camera lines 0.8 m apart along it, bolt plates every
    3 m and square defects every 2 m: views, wall mesh (vertices, faces) and bolt centres and squares. The
    scene grows with the number of images at a constant density (the benchmark's capture)."""
    rng = np.random.default_rng(seed)
    per_line = max(n_images // 2, 1)
    length = 0.8 * per_line
    lens = Intrinsics(1024, 768, 700.0, 700.0, 512.0, 384.0)
    a = camera_line(per_line, start=np.array([0.0, -4.0, 1.2]), step=np.array([0.8, 0.0, 0.0]),
                    target_offset=np.array([0.0, 4.0, 0.0]), lens=lens)
    b = camera_line(n_images - per_line, start=np.array([0.4, -3.0, 0.2]), step=np.array([0.8, 0.0, 0.0]),
                    target_offset=np.array([0.0, 3.0, 1.0]), lens=lens)
    views = Views([*a.image_ids, *[f"low-{i}" for i in b.image_ids]], [lens], np.zeros(n_images, np.int64),
                  np.concatenate([a.R, b.R]), np.concatenate([a.t, b.t]))
    plates = [grid_plate(9, 4, pitch=0.09, gauge=0.08, origin=np.array([x, 0.0, 0.6]))
              for x in np.arange(1.0, length - 1.0, 3.0)]
    bolts = np.vstack(plates) if plates else np.zeros((0, 3))
    squares = [(float(x), float(rng.uniform(1.6, 2.4)), float(rng.uniform(0.05, 0.2)))
               for x in np.arange(2.0, length - 1.0, 2.0)]
    v, f = wall_mesh(x=(-5.0, length + 5.0))
    return views, v, f, bolts, squares


def squares_boxes(views: Views, squares: list[tuple[float, float, float]], cls: int) -> LabelledDetections:
    """Boxes of many squares on the wall y = 0 in every view that holds all of it (vectorised)."""
    if not squares:
        return LabelledDetections(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 4)), np.zeros(0), [])
    s = np.array(squares, float)
    off = np.array([[a, b] for a in (-1, 1) for b in (-1, 1)], float)
    corners = np.concatenate([np.column_stack([s[:, 0] + o[0] * s[:, 2], np.zeros(len(s)), s[:, 1] + o[1] * s[:, 2]])
                              for o in off])  # (4S, 3), corner-major
    nv, ns = len(views), len(s)
    vi = np.repeat(np.arange(nv), 4 * ns)
    uv, z = views.project(vi, np.tile(corners, (nv, 1)))
    ok = (z > 0) & views.inside(vi, uv, margin_px=1)
    uv = uv.reshape(nv, 4, ns, 2)
    whole = ok.reshape(nv, 4, ns).all(axis=1)
    v_idx, s_idx = np.nonzero(whole)
    lo = uv[v_idx, :, s_idx].min(axis=1)
    hi = uv[v_idx, :, s_idx].max(axis=1)
    return LabelledDetections(v_idx, np.full(len(v_idx), cls), np.column_stack([lo, hi]), np.ones(len(v_idx)),
                              [f"{views.image_ids[v]}/sq-{k}" for v, k in zip(v_idx, s_idx, strict=True)],
                              truth=s_idx)


def checker_albedo(p: np.ndarray, *, square_m: float = 0.07, offset_m: float = 0.013,
                   rust: tuple[float, float, float, float] = (0.35, 0.55, 1.15, 1.35)) -> np.ndarray:
    """Paint of a wall y = 0 at points (N, 3): a checkerboard of two greys (`square_m` squares, edges shifted by
    `offset_m`) with a rust rectangle (x0, x1, z0, z1)."""
    q = (p - offset_m) / square_m
    k = (np.floor(q[:, 0]) + np.floor(q[:, 2])).astype(np.int64) % 2
    col = np.where(k[:, None] == 0, [[90.0, 90.0, 90.0]], [[170.0, 170.0, 165.0]])
    x0, x1, z0, z1 = rust
    col[(p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 2] > z0) & (p[:, 2] < z1)] = (150.0, 70.0, 30.0)
    return col


def photograph(views: Views, surface: Surface, albedo: Callable[[np.ndarray], np.ndarray], gains: np.ndarray, *, seed: int = 3) -> list[np.ndarray]:
    """RGB images of a surface painted by `albedo(points)`, each scaled by its exposure gain, with noise."""
    rng = np.random.default_rng(seed)
    out = []
    for v in range(len(views)):
        w, h = (int(s) for s in views.sizes[v])
        ys, xs = np.mgrid[0:h, 0:w]
        o, d = views.rays(np.full(h * w, v), np.column_stack([xs.ravel(), ys.ravel()]).astype(float))
        p, _, _ = surface.hit_points(o, d)
        ok = np.isfinite(p).all(axis=1)
        img = np.full((h * w, 3), 200.0)
        img[ok] = albedo(p[ok])
        img = img * gains[v] + rng.normal(0, 2.0, img.shape)
        out.append(np.clip(img, 0, 255).astype(np.uint8).reshape(h, w, 3))
    return out


def photographed_wall(*, square_m: float = 0.07, offset_m: float = 0.013
                      ) -> tuple[Views, object, list[np.ndarray], object]:
    """A 6 m x 2.5 m checkered wall (y = 0) with a rust square, photographed by 8 distorted 640x480 cameras
    2.5 m in front of it, 0.4 m apart, their exposures differing by up to a quarter: views, surface, photos and
    the albedo function (the orthoview tests' and benchmark's scene)."""
    from .cameras import Intrinsics
    from .surface import Surface

    lens = Intrinsics(640, 480, 500.0, 500.0, 320.0, 240.0, (-0.03, 0.01, 0.0005, -0.0003, 0.0, 0.0, 0.0, 0.0))
    views = camera_line(8, start=np.array([-1.4, -2.5, 1.2]), step=np.array([0.4, 0.0, 0.0]),
                        target_offset=np.array([0.0, 2.5, 0.0]), lens=lens)
    v, f = wall_mesh(x=(-3.0, 3.0), z=(0.0, 2.5))
    surface = Surface(v, f)
    gains = 1 + 0.12 * np.sin(np.arange(len(views)) * 1.7)

    def albedo(p: np.ndarray) -> np.ndarray:
        return checker_albedo(p, square_m=square_m, offset_m=offset_m)

    return views, surface, photograph(views, surface, albedo, gains), albedo
