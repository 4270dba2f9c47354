"""Triangle meshes with per-face element, material, bolt and defect ids; primitives; PLY and glTF writers.

All lengths are metres. Frames are right-handed; primitives take an origin and orthonormal axes.
"""

from __future__ import annotations

import base64
import json
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int32]


class Material(IntEnum):
    """Surface materials; the renderer picks a procedural texture for each."""

    CONCRETE = 0
    STEEL_PAINT = 1
    GALVANISED = 2
    ELASTOMER = 3
    GROUND = 4
    ASPHALT = 5
    REBAR = 6
    STEEL_BARE = 7


@dataclass
class TriangleMesh:
    """A triangle soup with per-face attributes (ids are -1 where not applicable)."""

    vertices: FloatArray  # (N, 3) metres
    faces: IntArray  # (M, 3) vertex indices
    element_ids: IntArray  # (M,) element index
    materials: IntArray  # (M,) Material
    bolt_ids: IntArray  # (M,) bolt index or -1
    defect_ids: IntArray  # (M,) defect index or -1

    @property
    def face_count(self) -> int:
        return int(self.faces.shape[0])

    def face_normals(self) -> FloatArray:
        """Unit normals (right-hand rule over the vertex order)."""
        v = self.vertices[self.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-18)

    def face_areas(self) -> FloatArray:
        """Face areas in square metres."""
        v = self.vertices[self.faces]
        return 0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1)

    def transformed(self, rotation: FloatArray, translation: FloatArray) -> TriangleMesh:
        """Return a copy with vertices mapped by x' = R x + t."""
        return TriangleMesh(
            self.vertices @ rotation.T + translation,
            self.faces.copy(),
            self.element_ids.copy(),
            self.materials.copy(),
            self.bolt_ids.copy(),
            self.defect_ids.copy(),
        )


@dataclass
class MeshBuilder:
    """Accumulates primitives into one TriangleMesh."""

    _verts: list[FloatArray] = field(default_factory=list)
    _faces: list[IntArray] = field(default_factory=list)
    _attrs: list[tuple[int, int, int, int, int]] = field(default_factory=list)
    _count: int = 0

    def add(
        self,
        vertices: FloatArray,
        faces: IntArray,
        *,
        element: int,
        material: Material,
        bolt: int = -1,
        defect: int = -1,
    ) -> None:
        """Append triangles; faces index into `vertices`."""
        vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
        faces = np.asarray(faces, dtype=np.int32).reshape(-1, 3)
        self._verts.append(vertices)
        self._faces.append(faces + self._count)
        self._attrs.append((faces.shape[0], element, int(material), bolt, defect))
        self._count += vertices.shape[0]

    def build(self) -> TriangleMesh:
        """Concatenate everything added so far."""
        counts = np.array([a[0] for a in self._attrs], dtype=np.int64)

        def rep(k: int) -> IntArray:
            return np.repeat(np.array([a[k] for a in self._attrs], dtype=np.int32), counts)

        return TriangleMesh(
            np.concatenate(self._verts) if self._verts else np.zeros((0, 3)),
            np.concatenate(self._faces) if self._faces else np.zeros((0, 3), np.int32),
            rep(1),
            rep(2),
            rep(3),
            rep(4),
        )


def frame_from_normal(normal: FloatArray, up_hint: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
    """Two unit axes (u, v) with u x v = normal."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    hint = np.array([0.0, 0.0, 1.0]) if up_hint is None else np.asarray(up_hint, float)
    if abs(np.dot(hint, n)) > 0.95:
        hint = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(hint, n)
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    return u, v


def quad(origin: FloatArray, u: FloatArray, v: FloatArray) -> tuple[FloatArray, IntArray]:
    """A parallelogram origin + [0,1]u + [0,1]v, facing u x v."""
    o = np.asarray(origin, float)
    verts = np.array([o, o + u, o + u + v, o + v])
    return verts, np.array([[0, 1, 2], [0, 2, 3]], np.int32)


def box(center: ArrayLike, size: ArrayLike, rotation: ArrayLike | None = None) -> tuple[FloatArray, IntArray]:
    """An oriented box; `rotation` columns are the box axes in the parent frame."""
    r = np.eye(3) if rotation is None else np.asarray(rotation, float)
    s = np.asarray(size, float) / 2
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float) * s
    verts = corners @ r.T + np.asarray(center, float)
    faces = np.array(
        [
            [0, 1, 3], [0, 3, 2],  # -x
            [4, 6, 7], [4, 7, 5],  # +x
            [0, 4, 5], [0, 5, 1],  # -y
            [2, 3, 7], [2, 7, 6],  # +y
            [0, 2, 6], [0, 6, 4],  # -z
            [1, 5, 7], [1, 7, 3],  # +z
        ],
        np.int32,
    )  # fmt: skip
    return verts, faces


def prism(
    base_center: ArrayLike, axis: ArrayLike, radius: float, height: float, sides: int, phase: float = 0.0
) -> tuple[FloatArray, IntArray]:
    """A capped prism with `sides` sides (a cylinder for many sides; a hex head for 6) along `axis`."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    u, v = frame_from_normal(a)
    ang = phase + np.arange(sides) * 2 * np.pi / sides
    ring = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v
    b = np.asarray(base_center, float)
    bottom = b + radius * ring
    top = bottom + height * a
    verts = np.vstack([bottom, top, b, b + height * a])
    i = np.arange(sides)
    j = (i + 1) % sides
    side = np.concatenate([np.stack([i, j, sides + j], 1), np.stack([i, sides + j, sides + i], 1)])
    cb = np.stack([np.full(sides, 2 * sides), j, i], 1)
    ct = np.stack([np.full(sides, 2 * sides + 1), sides + i, sides + j], 1)
    return verts, np.concatenate([side, cb, ct]).astype(np.int32)


def tube(p0: FloatArray, p1: FloatArray, radius: float, sides: int = 10) -> tuple[FloatArray, IntArray]:
    """A capped cylinder from p0 to p1."""
    d = np.asarray(p1, float) - np.asarray(p0, float)
    return prism(p0, d, radius, float(np.linalg.norm(d)), sides)


@dataclass(frozen=True)
class Hole:
    """A circular hole in plate coordinates (metres)."""

    u: float
    v: float
    radius: float


def perforated_plate(
    origin: ArrayLike,
    u_axis: FloatArray,
    v_axis: FloatArray,
    *,
    width: float,
    height: float,
    thickness: float,
    holes: list[Hole],
    segments: int = 16,
) -> tuple[FloatArray, IntArray]:
    """A plate of size width x height x thickness with through holes.

    The plate spans origin + [0,width]u + [0,height]v, centred on that plane in thickness along n = u x v.
    The plate is cut into a rectilinear grid of cells, one hole at most per cell, with every cell edge
    split into the same number of points so neighbouring cells share vertices (watertight).
    """
    o = np.asarray(origin, float)
    u = np.asarray(u_axis, float)
    v = np.asarray(v_axis, float)
    n = np.cross(u, v)
    k = max(segments // 4, 1)
    hu = sorted({h.u for h in holes})
    hv = sorted({h.v for h in holes})

    def cuts(centres: list[float], extent: float) -> list[float]:
        inner = [(a + b) / 2 for a, b in zip(centres[:-1], centres[1:], strict=False)]
        return [0.0, *inner, extent]

    xs = cuts(hu, width)
    ys = cuts(hv, height)
    hole_at = {(h.u, h.v): h for h in holes}
    verts2: list[FloatArray] = []
    tris: list[IntArray] = []
    rim: list[tuple[FloatArray, FloatArray]] = []  # 2D polylines of hole rims (for walls)
    count = 0
    for ix in range(len(xs) - 1):
        for iy in range(len(ys) - 1):
            x0, x1, y0, y1 = xs[ix], xs[ix + 1], ys[iy], ys[iy + 1]
            t = np.arange(k) / k
            boundary = np.concatenate(
                [
                    np.stack([x0 + (x1 - x0) * t, np.full(k, y0)], 1),
                    np.stack([np.full(k, x1), y0 + (y1 - y0) * t], 1),
                    np.stack([x1 - (x1 - x0) * t, np.full(k, y1)], 1),
                    np.stack([np.full(k, x0), y1 - (y1 - y0) * t], 1),
                ]
            )
            m = boundary.shape[0]
            cu = hu[ix] if ix < len(hu) else None
            cv = hv[iy] if iy < len(hv) else None
            h = hole_at.get((cu, cv)) if cu is not None and cv is not None else None
            if h is None:
                centre = np.array([[(x0 + x1) / 2, (y0 + y1) / 2]])
                verts2.append(np.vstack([boundary, centre]))
                i = np.arange(m)
                tris.append(np.stack([np.full(m, m), i, (i + 1) % m], 1) + count)
                count += m + 1
            else:
                ang = np.arctan2(boundary[:, 1] - h.v, boundary[:, 0] - h.u)
                ang = np.unwrap(ang)
                circle = np.stack([h.u + h.radius * np.cos(ang), h.v + h.radius * np.sin(ang)], 1)
                verts2.append(np.vstack([boundary, circle]))
                i = np.arange(m)
                j = (i + 1) % m
                tris.append(np.concatenate([np.stack([i, j, m + j], 1), np.stack([i, m + j, m + i], 1)]) + count)
                rim.append((circle, circle[np.r_[1:m, 0]]))
                count += 2 * m
    p2 = np.concatenate(verts2)
    f2 = np.concatenate(tris).astype(np.int32)
    # vertex order (u, v) ccw gives normal +n; bottom face is reversed.
    top = o + p2[:, :1] * u + p2[:, 1:] * v + n * thickness / 2
    bot = top - n * thickness
    verts = [top, bot]
    faces = [f2, f2[:, ::-1] + p2.shape[0]]
    base = 2 * p2.shape[0]
    walls_v: list[FloatArray] = []
    walls_f: list[IntArray] = []

    def add_wall(a2: FloatArray, b2: FloatArray, outward: bool) -> None:
        nonlocal base
        a = o + a2[:, :1] * u + a2[:, 1:] * v
        b = o + b2[:, :1] * u + b2[:, 1:] * v
        ring = np.concatenate([a + n * thickness / 2, b + n * thickness / 2, b - n * thickness / 2, a - n * thickness / 2])
        s = a.shape[0]
        i = np.arange(s)
        f = np.concatenate([np.stack([i, s + i, 2 * s + i], 1), np.stack([i, 2 * s + i, 3 * s + i], 1)])
        if not outward:
            f = f[:, ::-1]
        walls_v.append(ring)
        walls_f.append(f + base)
        base += 4 * s

    # outer rim: walk the plate boundary ccw (outward normals)
    edge_pts = []
    for (ax, ay), (bx, by) in (((0, 0), (width, 0)), ((width, 0), (width, height)), ((width, height), (0, height)), ((0, height), (0, 0))):
        edge_pts.append(np.array([[ax, ay], [bx, by]], float))
    for e in edge_pts:
        add_wall(e[:1], e[1:], outward=False)
    for a2, b2 in rim:
        add_wall(a2, b2, outward=True)
    return np.concatenate(verts + walls_v), np.concatenate(faces + walls_f).astype(np.int32)


def heightfield_patch(
    origin: FloatArray,
    u_axis: FloatArray,
    v_axis: FloatArray,
    *,
    width: float,
    height: float,
    depth: NDArray[np.float64],
) -> tuple[FloatArray, IntArray]:
    """A grid patch over origin + [0,w]u + [0,h]v displaced by -depth along n = u x v (depth shape (ny, nx))."""
    o = np.asarray(origin, float)
    u = np.asarray(u_axis, float)
    v = np.asarray(v_axis, float)
    n = np.cross(u, v)
    ny, nx = depth.shape
    gx, gy = np.meshgrid(np.linspace(0, width, nx), np.linspace(0, height, ny))
    verts = o + gx.reshape(-1, 1) * u + gy.reshape(-1, 1) * v - depth.reshape(-1, 1) * n
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return verts, faces.astype(np.int32)


def face_with_openings(
    origin: FloatArray, u_axis: FloatArray, v_axis: FloatArray, *, width: float, height: float, openings: list[tuple[float, float, float, float]]
) -> tuple[FloatArray, IntArray]:
    """A flat rectangle with rectangular openings (u0, v0, u1, v1) left out (filled by patches elsewhere)."""
    xs = sorted({0.0, width, *[a for o in openings for a in (o[0], o[2])]})
    ys = sorted({0.0, height, *[a for o in openings for a in (o[1], o[3])]})
    o = np.asarray(origin, float)
    u = np.asarray(u_axis, float)
    v = np.asarray(v_axis, float)
    vs: list[FloatArray] = []
    fs: list[IntArray] = []
    for x0, x1 in zip(xs[:-1], xs[1:], strict=False):
        for y0, y1 in zip(ys[:-1], ys[1:], strict=False):
            cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
            if any(a <= cx <= c and b <= cy <= d for a, b, c, d in openings):
                continue
            qv, qf = quad(o + x0 * u + y0 * v, (x1 - x0) * u, (y1 - y0) * v)
            fs.append(qf + 4 * len(vs))
            vs.append(qv)
    return np.concatenate(vs), np.concatenate(fs).astype(np.int32)


def write_ply(mesh: TriangleMesh, path: Path) -> None:
    """Binary little-endian PLY with face properties element_id, material, bolt_id, defect_id."""
    path = Path(path)
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"comment bridgeinspect quality-sim digital twin, local ENU metres\n"
        f"element vertex {mesh.vertices.shape[0]}\nproperty float x\nproperty float y\nproperty float z\n"
        f"element face {mesh.face_count}\nproperty list uchar int vertex_indices\n"
        "property int element_id\nproperty int material\nproperty int bolt_id\nproperty int defect_id\nend_header\n"
    )
    fdt = np.dtype([("n", "u1"), ("v", "<i4", (3,)), ("e", "<i4"), ("m", "<i4"), ("b", "<i4"), ("d", "<i4")])
    fa = np.empty(mesh.face_count, fdt)
    fa["n"] = 3
    fa["v"] = mesh.faces
    fa["e"], fa["m"], fa["b"], fa["d"] = mesh.element_ids, mesh.materials, mesh.bolt_ids, mesh.defect_ids
    with path.open("wb") as fh:
        fh.write(header.encode())
        fh.write(mesh.vertices.astype("<f4").tobytes())
        fh.write(fa.tobytes())


def read_ply_face_ids(path: Path) -> tuple[FloatArray, IntArray, IntArray]:
    """Read back vertices, faces and element ids from a PLY written by write_ply."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    head = data[:end].decode().splitlines()
    nv = int(next(h for h in head if h.startswith("element vertex")).split()[-1])
    nf = int(next(h for h in head if h.startswith("element face")).split()[-1])
    verts = np.frombuffer(data, "<f4", nv * 3, end).reshape(nv, 3).astype(np.float64)
    fdt = np.dtype([("n", "u1"), ("v", "<i4", (3,)), ("e", "<i4"), ("m", "<i4"), ("b", "<i4"), ("d", "<i4")])
    fa = np.frombuffer(data, fdt, nf, end + nv * 12)
    return verts, fa["v"].astype(np.int32), fa["e"].astype(np.int32)


def write_gltf(mesh: TriangleMesh, path: Path, element_names: list[str] | None = None) -> None:
    """Self-contained glTF 2.0 (.gltf with embedded buffer); one primitive per element.

    glTF is y-up: the ENU z-up vertices are rotated (x, y, z) -> (x, z, -y) by the root node.
    Each mesh carries extras.element_id; per-face ids are also in the _ELEMENT_ID vertex attribute.
    """
    order = np.argsort(mesh.element_ids, kind="stable")
    tri = mesh.vertices[mesh.faces[order]].reshape(-1, 3).astype("<f4")
    eid = np.repeat(mesh.element_ids[order], 3).astype("<f4")
    buf = tri.tobytes() + eid.tobytes()
    uniq, starts = np.unique(mesh.element_ids[order], return_index=True)
    ends = np.r_[starts[1:], len(order)]
    accessors: list[dict] = []
    views = [
        {"buffer": 0, "byteOffset": 0, "byteLength": tri.nbytes, "target": 34962},
        {"buffer": 0, "byteOffset": tri.nbytes, "byteLength": eid.nbytes, "target": 34962},
    ]
    meshes = []
    for e, s, t in zip(uniq, starts, ends, strict=False):
        p = tri[3 * s : 3 * t]
        accessors.append(
            {"bufferView": 0, "byteOffset": int(3 * s * 12), "componentType": 5126, "count": int(3 * (t - s)), "type": "VEC3",
             "min": p.min(0).tolist(), "max": p.max(0).tolist()}
        )  # fmt: skip
        accessors.append({"bufferView": 1, "byteOffset": int(3 * s * 4), "componentType": 5126, "count": int(3 * (t - s)), "type": "SCALAR"})
        name = element_names[int(e)] if element_names and 0 <= e < len(element_names) else f"element_{int(e)}"
        meshes.append(
            {"name": name, "extras": {"element_id": int(e)},
             "primitives": [{"attributes": {"POSITION": len(accessors) - 2, "_ELEMENT_ID": len(accessors) - 1}, "mode": 4}]}
        )  # fmt: skip
    doc = {
        "asset": {"version": "2.0", "generator": "bridgeinspect quality-sim"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "bridge_enu", "matrix": [1, 0, 0, 0, 0, 0, -1, 0, 0, 1, 0, 0, 0, 0, 0, 1], "children": list(range(1, len(meshes) + 1))}]
        + [{"mesh": i, "name": m["name"]} for i, m in enumerate(meshes)],
        "meshes": meshes,
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
    }
    Path(path).write_text(json.dumps(doc))

