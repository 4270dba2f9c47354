"""The surface boxes are ray-cast onto: a triangle mesh, or a point cloud turned into surfels, in one open3d
RaycastingScene; PLY reading that keeps per-face (or per-point) element ids.

A point cloud has no faces to hit, so each point becomes a small square (two triangles) across its normal,
sized by the local point spacing: rays then stop on the cloud as they would on the surface it samples, and
occlusion tests work the same way on both.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

MAX_SURFEL_POINTS = 4_000_000  # clouds above this are voxel-thinned first (memory: ~100 bytes per triangle)
SURFEL_SCALE = 1.6  # surfel side over the median nearest-neighbour spacing: gaps close, edges barely grow
_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2", "ushort": "u2",
    "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4",
    "double": "f8", "float64": "f8",
}


class SurfaceError(ValueError):
    """The file is not a mesh or point cloud this service can use; the message says why."""


@dataclass
class PlyData:
    """What a PLY holds: vertices (V, 3), optional normals, faces (F, 3) and per-element extra properties."""

    vertices: FloatArray
    normals: FloatArray | None
    faces: NDArray[np.int32]
    vertex_props: dict[str, np.ndarray]
    face_props: dict[str, np.ndarray]


def _header(data: bytes) -> tuple[str, list[tuple[str, int, list[tuple[str, ...]]]], int]:
    if not data.startswith(b"ply"):
        raise SurfaceError("not a PLY file (no 'ply' magic)")
    end = data.find(b"end_header")
    if end < 0:
        raise SurfaceError("PLY header has no end_header")
    nl = data.find(b"\n", end)
    body = nl + 1 if nl >= 0 else len(data)
    fmt = ""
    elements: list[tuple[str, int, list[tuple[str, ...]]]] = []
    for line in data[:end].decode("latin-1").splitlines()[1:]:
        parts = line.split()
        if not parts or parts[0] in ("comment", "obj_info"):
            continue
        if parts[0] == "format":
            fmt = parts[1]
        elif parts[0] == "element":
            elements.append((parts[1], int(parts[2]), []))
        elif parts[0] == "property" and elements:
            elements[-1][2].append(tuple(parts[1:]))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise SurfaceError(f"unknown PLY format {fmt!r}")
    return fmt, elements, body


def _binary_element(data: bytes, offset: int, count: int, props: list[tuple[str, ...]], endian: str
                    ) -> tuple[dict[str, np.ndarray], int]:
    """One binary element; a list property is read as fixed-length when every row has the first row's length."""
    fields: list[tuple] = []
    lists: dict[str, int] = {}
    for p in props:
        if p[0] == "list":
            ctype, itype, name = _PLY_TYPES[p[1]], _PLY_TYPES[p[2]], p[3]
            before = np.dtype(fields).itemsize if fields else 0
            first = int(np.frombuffer(data, endian + ctype, 1, offset + before)[0]) if count else 0
            lists[name] = first
            fields.append((f"{name}__n", endian + ctype))
            fields.append((name, endian + itype, (first,)))
        else:
            fields.append((p[1], endian + _PLY_TYPES[p[0]]))
    dt = np.dtype(fields)
    if offset + dt.itemsize * count > len(data):
        raise SurfaceError("PLY body is shorter than its header says")
    arr = np.frombuffer(data, dt, count, offset)
    for name, n in lists.items():
        if count and not (arr[f"{name}__n"] == n).all():
            raise SurfaceError(f"PLY list property {name!r} has rows of different lengths (only triangles, or "
                               "all polygons of one size, are read)")
    return {name: arr[name] for name in dt.names or () if not name.endswith("__n")}, offset + dt.itemsize * count


def read_ply(data: bytes) -> PlyData:
    """Parse a PLY (ASCII or binary) with a vertex element and an optional face element."""
    fmt, elements, offset = _header(data)
    found: dict[str, dict[str, np.ndarray]] = {}
    if fmt == "ascii":
        lines = data[offset:].decode("latin-1").split("\n")
        row = 0
        for name, count, props in elements:
            rows = [ln.split() for ln in lines[row:row + count]]
            row += count
            if len(rows) < count:
                raise SurfaceError("PLY body is shorter than its header says")
            cols: dict[str, list] = {}
            for r in rows:
                k = 0
                for p in props:
                    if p[0] == "list":
                        n = int(r[k])
                        cols.setdefault(p[3], []).append([float(x) for x in r[k + 1:k + 1 + n]])
                        k += 1 + n
                    else:
                        cols.setdefault(p[1], []).append(float(r[k]))
                        k += 1
            try:
                found[name] = {k: np.array(v) for k, v in cols.items()}
            except ValueError:
                raise SurfaceError(f"PLY {name} rows of different lengths") from None
    else:
        endian = "<" if fmt == "binary_little_endian" else ">"
        for name, count, props in elements:
            found[name], offset = _binary_element(data, offset, count, props, endian)
    vert = found.get("vertex")
    if vert is None or not all(k in vert for k in "xyz"):
        raise SurfaceError("PLY has no vertex element with x, y, z")
    v = np.column_stack([vert["x"], vert["y"], vert["z"]]).astype(np.float64)
    normals = None
    if all(k in vert for k in ("nx", "ny", "nz")):
        normals = np.column_stack([vert["nx"], vert["ny"], vert["nz"]]).astype(np.float64)
    faces = np.zeros((0, 3), np.int32)
    face_props: dict[str, np.ndarray] = {}
    face = found.get("face")
    if face:
        key = "vertex_indices" if "vertex_indices" in face else "vertex_index" if "vertex_index" in face else ""
        if not key:
            raise SurfaceError("PLY face element has no vertex_indices")
        idx = np.asarray(face[key])
        if idx.ndim != 2 or idx.shape[1] < 3:
            raise SurfaceError("PLY faces must have at least three vertices")
        # polygons as fans of triangles
        tri = [idx[:, [0, k, k + 1]] for k in range(1, idx.shape[1] - 1)]
        faces = np.concatenate(tri).astype(np.int64)
        reps = idx.shape[1] - 2
        face_props = {k: np.tile(np.asarray(a), reps) for k, a in face.items() if k != key}
        if len(faces) and (faces.min() < 0 or faces.max() >= len(v)):
            raise SurfaceError("PLY faces index vertices that do not exist")
        faces = faces.astype(np.int32)
    vertex_props = {k: np.asarray(a) for k, a in vert.items() if k not in ("x", "y", "z", "nx", "ny", "nz")}
    return PlyData(v, normals, faces, vertex_props, face_props)


class Surface:
    """A ray-casting scene of a mesh or a surfel cloud, with an element id per triangle when known (-1 else)."""

    def __init__(self, vertices: FloatArray, faces: NDArray[np.int32], *, face_element: IntArray | None = None,
                 from_cloud: bool = False, spacing_m: float = 0.0) -> None:
        import open3d as o3d

        self.vertices = np.asarray(vertices, np.float64)
        self.faces = np.asarray(faces, np.int32)
        self.from_cloud = from_cloud
        self.spacing_m = spacing_m
        self.face_element = (np.full(len(self.faces), -1, np.int64) if face_element is None
                             else np.asarray(face_element, np.int64))
        self.scene = o3d.t.geometry.RaycastingScene()
        mesh = o3d.t.geometry.TriangleMesh()
        mesh.vertex.positions = o3d.core.Tensor(self.vertices.astype(np.float32))
        mesh.triangle.indices = o3d.core.Tensor(self.faces)
        self.scene.add_triangles(mesh)
        lo, hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        self.bounds = (lo, hi)

    @property
    def triangle_count(self) -> int:
        return len(self.faces)

    def cast(self, origins: FloatArray, dirs: FloatArray) -> tuple[FloatArray, IntArray, FloatArray]:
        """First hits of rays (unit directions): distance (inf where none), triangle (-1), unit normal."""
        import open3d as o3d

        n = len(origins)
        if n == 0:
            return np.zeros(0), np.zeros(0, np.int64), np.zeros((0, 3))
        rays = np.concatenate([origins, dirs], axis=1).astype(np.float32)
        ans = self.scene.cast_rays(o3d.core.Tensor(rays))
        t = ans["t_hit"].numpy().astype(np.float64)
        prim = ans["primitive_ids"].numpy().astype(np.int64)
        nrm = ans["primitive_normals"].numpy().astype(np.float64)
        miss = ~np.isfinite(t)
        prim[miss] = -1
        # Face the normal towards the ray: a surfel or a mesh face may be wound either way.
        flip = np.einsum("ij,ij->i", nrm, dirs) > 0
        nrm[flip] *= -1
        return t, prim, nrm

    def hit_points(self, origins: FloatArray, dirs: FloatArray) -> tuple[FloatArray, IntArray, FloatArray]:
        """Hit points (NaN where none), triangles and normals of rays."""
        t, prim, nrm = self.cast(origins, dirs)
        pts = origins + dirs * np.where(np.isfinite(t), t, np.nan)[:, None]
        return pts, prim, nrm

    def visible(self, eyes: FloatArray, points: FloatArray, tolerance_m: float) -> NDArray[np.bool_]:
        """True where nothing on the surface lies between each eye and its point (closer by > tolerance)."""
        d = points - eyes
        dist = np.linalg.norm(d, axis=1)
        ok = dist > 1e-9
        dirs = np.where(ok[:, None], d / np.where(ok, dist, 1.0)[:, None], np.array([0.0, 0.0, 1.0]))
        t, _, _ = self.cast(eyes, dirs)
        return ok & ~(t < dist - tolerance_m)

    def closest(self, points: FloatArray) -> tuple[FloatArray, IntArray]:
        """Closest surface points (M, 3) and their triangles."""
        import open3d as o3d

        if len(points) == 0:
            return np.zeros((0, 3)), np.zeros(0, np.int64)
        ans = self.scene.compute_closest_points(o3d.core.Tensor(np.asarray(points, np.float32)))
        return ans["points"].numpy().astype(np.float64), ans["primitive_ids"].numpy().astype(np.int64)

    def elements(self, prim: IntArray) -> IntArray:
        """Element ids of triangles (-1 for no triangle or no id)."""
        prim = np.asarray(prim, np.int64)
        out = np.full(len(prim), -1, np.int64)
        ok = (prim >= 0) & (prim < len(self.face_element))
        out[ok] = self.face_element[prim[ok]]
        return out


def _element_ids(props: dict[str, np.ndarray]) -> IntArray | None:
    for key in ("element_id", "element", "elementid"):
        if key in props:
            return np.asarray(props[key]).astype(np.int64)
    return None


def surfels(points: FloatArray, normals: FloatArray | None, *, point_element: IntArray | None = None
            ) -> Surface:
    """A surfel surface from a point cloud: a square of SURFEL_SCALE x the local spacing across each normal."""
    import open3d as o3d

    pts = np.asarray(points, np.float64)
    if len(pts) > MAX_SURFEL_POINTS:
        # Thin evenly: keep every k-th point (the cloud's order is spatially mixed enough for a surface).
        step = int(np.ceil(len(pts) / MAX_SURFEL_POINTS))
        sel = np.arange(0, len(pts), step)
        pts = pts[sel]
        normals = None if normals is None else normals[sel]
        point_element = None if point_element is None else point_element[sel]
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    tree = o3d.geometry.KDTreeFlann(pcd)
    sample = np.linspace(0, len(pts) - 1, min(len(pts), 2000)).astype(int)
    nn = []
    for i in sample:
        _, idx, d2 = tree.search_knn_vector_3d(pts[i], 2)
        if len(d2) > 1:
            nn.append(np.sqrt(d2[1]))
    spacing = float(np.median(nn)) if nn else 0.01
    n = None if normals is None else np.asarray(normals, np.float64)
    if n is None or not np.isfinite(n).all() or (np.linalg.norm(n, axis=1) < 0.5).any():
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=max(6 * spacing, 0.02), max_nn=20))
        n = np.asarray(pcd.normals)
    n = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    helper = np.where(np.abs(n[:, 2:3]) < 0.9, np.array([[0.0, 0.0, 1.0]]), np.array([[1.0, 0.0, 0.0]]))
    u = np.cross(n, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(n, u)
    h = 0.5 * SURFEL_SCALE * spacing
    corners = np.stack([pts - h * u - h * v, pts + h * u - h * v, pts + h * u + h * v, pts - h * u + h * v], 1)
    verts = corners.reshape(-1, 3)
    base = 4 * np.arange(len(pts))[:, None]
    faces = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]]).astype(np.int32)
    elem = None if point_element is None else np.concatenate([point_element, point_element])
    return Surface(verts, faces, face_element=elem, from_cloud=True, spacing_m=spacing)


def load_surface(data: bytes, *, name: str = "surface") -> Surface:
    """A Surface from PLY bytes: a mesh when it has faces, else a surfel cloud. Raises SurfaceError."""
    try:
        ply = read_ply(data)
    except SurfaceError:
        raise
    except (ValueError, KeyError, IndexError, UnicodeDecodeError) as exc:
        raise SurfaceError(f"not a readable PLY: {exc}") from None
    if len(ply.vertices) == 0:
        raise SurfaceError("has no vertices")
    if not np.isfinite(ply.vertices).all():
        raise SurfaceError(f"{int((~np.isfinite(ply.vertices).all(axis=1)).sum())} vertices are not finite")
    if len(ply.faces):
        return Surface(ply.vertices, ply.faces, face_element=_element_ids(ply.face_props))
    if len(ply.vertices) < 3:
        raise SurfaceError("has fewer than 3 points and no faces")
    return surfels(ply.vertices, ply.normals, point_element=_element_ids(ply.vertex_props))


def load_surface_file(path: Path) -> Surface:
    return load_surface(Path(path).read_bytes(), name=Path(path).name)
