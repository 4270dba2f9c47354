"""PLY files (ASCII and binary) into numpy structured arrays, one per element, with every property kept.

The project's clouds and meshes are PLY: quality-sim's sampled cloud (vertex colours, element/bolt/defect ids),
sfm's dense cloud and mesh, the twin mesh (per-face element ids) and bolt-tda's cycle edges. Lists of a fixed
length (triangle faces) are read as one (n, k) field; lists of varying length are refused with ValueError.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
         "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
         "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


@dataclass
class _Element:
    name: str
    count: int
    props: list[tuple[str, str, str | None]]  # (name, item type, list count type or None)


def _header(data: bytes) -> tuple[str, list[_Element], int]:
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise ValueError("not a PLY file")
    body = data.index(b"\n", end) + 1
    fmt, elements = "", []
    for line in data[:end].decode("ascii", "replace").splitlines():
        t = line.split()
        if not t or t[0] in ("comment", "obj_info", "ply"):
            continue
        try:
            if t[0] == "format":
                fmt = t[1]
            elif t[0] == "element":
                elements.append(_Element(t[1], int(t[2]), []))
            elif t[0] == "property" and elements:
                if t[1] == "list":
                    elements[-1].props.append((t[4], TYPES[t[3]], TYPES[t[2]]))
                else:
                    elements[-1].props.append((t[2], TYPES[t[1]], None))
        except (IndexError, KeyError, ValueError):
            raise ValueError(f"malformed PLY header line {line[:80]!r}") from None
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise ValueError(f"unknown PLY format {fmt!r}")
    # Every record takes at least one byte, so a count beyond the file's size is a lie: refused before
    # anything is allocated for it (a 60-byte header claiming 10^11 vertices asked for a terabyte).
    for el in elements:
        if not 0 <= el.count <= len(data) - body:
            raise ValueError(f"PLY element {el.name} claims {el.count} records in a {len(data)}-byte file")
    return fmt, elements, body


def _binary(data: bytes, pos: int, el: _Element, endian: str) -> tuple[np.ndarray, int]:
    fields: list[tuple[str, str] | tuple[str, str, tuple[int]]] = []
    offset = pos
    for name, item, count_type in el.props:
        if count_type is None:
            fields.append((name, endian + item))
            offset += np.dtype(item).itemsize
            continue
        # A list's length is read from the first record and then required of every record.
        k = int(np.frombuffer(data, endian + count_type, 1, offset)[0]) if el.count else 0
        fields.append((f"_{name}_n", endian + count_type))
        fields.append((name, endian + item, (k,)))
        offset += np.dtype(count_type).itemsize + k * np.dtype(item).itemsize
    dt = np.dtype(fields)
    if pos + dt.itemsize * el.count > len(data):
        raise ValueError(f"PLY element {el.name} is truncated (or its lists vary in length)")
    arr = np.frombuffer(data, dt, el.count, pos)
    for name, _, count_type in el.props:
        if count_type is not None and el.count and not np.all(arr[f"_{name}_n"] == arr[name].shape[1]):
            raise ValueError(f"PLY list {el.name}.{name} varies in length")
    return arr, pos + dt.itemsize * el.count


def _ascii(lines: list[str], start: int, el: _Element) -> tuple[np.ndarray, int]:
    rows = [ln.split() for ln in lines[start:start + el.count]]
    if len(rows) != el.count:
        raise ValueError(f"PLY element {el.name} declares {el.count} records but the file holds {len(rows)}")
    fields: list[tuple[str, str] | tuple[str, str, tuple[int]]] = []
    col, spans = 0, []
    for name, item, count_type in el.props:
        if count_type is None:
            fields.append((name, item))
            spans.append((name, col, 1))
            col += 1
        else:
            k = int(rows[0][col]) if rows else 0
            fields.append((name, item, (k,)))
            spans.append((name, col + 1, k))
            col += 1 + k
    arr = np.zeros(el.count, np.dtype(fields))
    if rows:
        if min(len(r) for r in rows) < col:
            raise ValueError(f"PLY element {el.name} has records shorter than its {col} values")
        table = np.array([r[:col] for r in rows], dtype=float)
        for name, first, k in spans:
            arr[name] = table[:, first] if k == 1 and arr[name].ndim == 1 else table[:, first:first + k]
    return arr, start + el.count


def read_ply(data: bytes) -> dict[str, np.ndarray]:
    """Every element of a PLY file as a structured array (fixed-length lists as (n, k) fields)."""
    fmt, elements, pos = _header(data)
    out: dict[str, np.ndarray] = {}
    if fmt == "ascii":
        lines = [ln for ln in data[pos:].decode("ascii", "replace").splitlines() if ln.strip()]
        start = 0
        for el in elements:
            out[el.name], start = _ascii(lines, start, el)
        return out
    endian = "<" if fmt == "binary_little_endian" else ">"
    for el in elements:
        out[el.name], pos = _binary(data, pos, el, endian)
    return out


def vertex_columns(vertex: np.ndarray, *names: str) -> np.ndarray | None:
    """The named vertex properties stacked as columns, or None when one is missing."""
    if vertex.dtype.names is None or not all(n in vertex.dtype.names for n in names):
        return None
    return np.column_stack([vertex[n] for n in names])
