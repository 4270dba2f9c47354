"""Point-cloud files to (N, 3) float64 arrays (metres): PLY, PCD, XYZ/TXT/CSV natively (Open3D is used for
PLY/PCD variants the native readers do not handle, where it imports), LAS/LAZ via laspy (lazrs backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .preprocessing import PointCloudError

_PLY_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2", "ushort": "u2",
    "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4",
    "double": "f8", "float64": "f8",
}


def _read_ply(data: bytes) -> np.ndarray:
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError("not a PLY file")
    header = data[:end].decode("ascii", "replace").splitlines()
    body = data[data.index(b"\n", end) + 1:]
    props: list[tuple[str, str]] = []  # vertex property names and numpy dtypes
    fmt, n, in_vertex, first = None, 0, False, True
    for line in header:
        t = line.split()
        if not t:
            continue
        if t[0] == "format":
            fmt = t[1]
        elif t[0] == "element":
            in_vertex = t[1] == "vertex"
            if in_vertex:
                n = int(t[2])
            elif first and not props:
                raise ValueError("PLY vertex element must come first")
            first = False
        elif t[0] == "property" and in_vertex:
            if t[1] == "list":
                raise ValueError("list property in vertex element")
            props.append((t[2], _PLY_TYPES[t[1]]))
    names = [p for p, _ in props]
    if not {"x", "y", "z"} <= set(names):
        raise ValueError("PLY has no x, y, z vertex properties")
    if fmt == "ascii":
        arr = np.loadtxt(body.decode().splitlines()[:n], ndmin=2)
        return arr[:, [names.index(c) for c in "xyz"]].astype(float)
    endian = "<" if fmt == "binary_little_endian" else ">"
    dt = np.dtype([(p, endian + t) for p, t in props])
    rec = np.frombuffer(body, dtype=dt, count=n)
    return np.column_stack([rec[c].astype(float) for c in "xyz"])


def _read_pcd(data: bytes) -> np.ndarray:
    lines, pos, fields, sizes, types, counts, n, kind = [], 0, [], [], [], [], 0, "ascii"
    while True:
        nl = data.index(b"\n", pos)
        line = data[pos:nl].decode("ascii", "replace").strip()
        pos = nl + 1
        t = line.split()
        if not t or t[0].startswith("#"):
            continue
        key = t[0].upper()
        if key == "FIELDS":
            fields = t[1:]
        elif key == "SIZE":
            sizes = [int(x) for x in t[1:]]
        elif key == "TYPE":
            types = t[1:]
        elif key == "COUNT":
            counts = [int(x) for x in t[1:]]
        elif key == "POINTS":
            n = int(t[1])
        elif key == "DATA":
            kind = t[1].lower()
            break
        lines.append(line)
    if not {"x", "y", "z"} <= set(fields):
        raise ValueError("PCD has no x, y, z fields")
    if kind == "ascii":
        arr = np.loadtxt(data[pos:].decode().splitlines()[:n], ndmin=2)
        return arr[:, [fields.index(c) for c in "xyz"]].astype(float)
    if kind != "binary":
        raise ValueError(f"PCD DATA {kind} not read natively")
    counts = counts or [1] * len(fields)
    dt = np.dtype([(f, f"<{ {'F': 'f', 'I': 'i', 'U': 'u'}[ty] }{sz}", (c,)) if c > 1 else (f, f"<{ {'F': 'f', 'I': 'i', 'U': 'u'}[ty] }{sz}")
                   for f, sz, ty, c in zip(fields, sizes, types, counts, strict=True)])
    rec = np.frombuffer(data[pos:], dtype=dt, count=n)
    return np.column_stack([rec[c].astype(float) for c in "xyz"])


def _read_open3d(path: Path) -> np.ndarray:
    import open3d as o3d  # optional: needs system libraries (libusb) that a bare machine may lack

    return np.asarray(o3d.io.read_point_cloud(str(path)).points, dtype=float)


def read_point_cloud(path: str | Path, *, connection_id: str = "") -> np.ndarray:
    """Read a point cloud file into (N, 3) float64; raises :class:`PointCloudError` if it is not one."""
    p = Path(path)
    suffix = p.suffix.lower()
    try:
        if suffix in (".las", ".laz"):
            import laspy

            las = laspy.read(str(p))
            pts = np.column_stack([np.asarray(las.x, float), np.asarray(las.y, float), np.asarray(las.z, float)])
        elif suffix in (".ply", ".pcd"):
            data = p.read_bytes()
            try:
                pts = _read_ply(data) if suffix == ".ply" else _read_pcd(data)
            except (ValueError, KeyError, IndexError) as native:
                try:
                    pts = _read_open3d(p)
                except ImportError:
                    raise native from None
        elif suffix in (".xyz", ".txt", ".csv", ".pts"):
            pts = np.loadtxt(p, delimiter="," if suffix == ".csv" else None, ndmin=2)[:, :3].astype(float)
        else:
            raise ValueError(f"unknown point-cloud extension {suffix!r}")
    except Exception as exc:  # any parser failure means: not a point cloud we can read
        raise PointCloudError(connection_id or p.name, f"cannot read {p.name} as a point cloud: {exc}") from exc
    if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0:
        raise PointCloudError(connection_id or p.name, f"{p.name} holds no points")
    return pts


def write_ply(path: str | Path, points: np.ndarray) -> None:
    """Write (N, 3) points as binary little-endian PLY (double x, y, z)."""
    pts = np.ascontiguousarray(points, dtype="<f8")
    head = (
        f"ply\nformat binary_little_endian 1.0\nelement vertex {len(pts)}\n"
        "property double x\nproperty double y\nproperty double z\nend_header\n"
    )
    Path(path).write_bytes(head.encode() + pts.tobytes())
