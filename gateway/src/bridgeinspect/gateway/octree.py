"""A Potree-style level-of-detail octree of a point cloud, and its binary tiles (seed 002, "Interactive Web-Based
Viewers for Inspection": an octree of hierarchical levels of detail, loaded lazily as the user approaches).

Each node keeps a subsample of the points in its cube on a grid of 2^grid_bits cells per edge (one point per
occupied cell, chosen at random with a seeded generator, so coarse levels look uniform rather than corner-
biased); the rest go down to its eight children, and a node holding at most `max_node_points` keeps them all
(a leaf). Every point is in exactly one node, so the deepest visible nodes and their ancestors together are
the full-resolution cloud. Built level by level over Morton-sorted points: one sort, then O(n) per level.

Tile layout (little-endian, `TILE_BYTES_PER_POINT` bytes a point): uint16 x, y, z quantised in the node's cube
(step = node size / 65535), uint16 element id (65535 = none), uint8 red, green, blue.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

KEY_BITS = 21  # Morton bits per axis: 63 in all
NO_ELEMENT = 65535
TILE_BYTES_PER_POINT = 11
QMAX = 65535
DEFAULT_RGB = (190, 190, 190)


@dataclass
class Node:
    """One octree node: its name ("r" and one octant digit 0-7 per level), cube, point spacing (metres: the grid
    cell of an inner node, the density of a leaf) and point indices."""

    name: str
    level: int
    box_min: NDArray[np.float64]
    size: float
    spacing: float
    indices: NDArray[np.int64]


@dataclass
class Octree:
    """Nodes breadth first (the root first) over a cube of edge `size` metres at `box_min`."""

    box_min: NDArray[np.float64]
    size: float
    grid_bits: int
    nodes: list[Node]
    point_count: int

    @property
    def depth(self) -> int:
        return max(n.level for n in self.nodes) if self.nodes else 0


def _spread(v: NDArray[np.uint64]) -> NDArray[np.uint64]:
    """Insert two zero bits between each of the low 21 bits (Morton "part 1 by 2")."""
    v = v & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def morton_keys(points: NDArray[np.float64], box_min: NDArray[np.float64], size: float) -> NDArray[np.uint64]:
    """63-bit Morton keys of points in the cube (x in the top bit of each triple, so octant = 4x + 2y + z)."""
    q = np.floor((points - box_min) * ((1 << KEY_BITS) / size))
    q = np.clip(q, 0, (1 << KEY_BITS) - 1).astype(np.uint64)
    return (_spread(q[:, 0]) << np.uint64(2)) | (_spread(q[:, 1]) << np.uint64(1)) | _spread(q[:, 2])


def _assign_levels(keys: NDArray[np.uint64], *, grid_bits: int, max_node_points: int, seed: int
                   ) -> NDArray[np.int8]:
    """Level of each (Morton-sorted) point: the first level whose node samples it or keeps it as a leaf."""
    n = len(keys)
    rng = np.random.default_rng(seed)
    prio = rng.integers(0, 1 << 31, n, dtype=np.uint64)
    level = np.full(n, -1, np.int8)
    alive = np.ones(n, bool)
    max_level = KEY_BITS - grid_bits
    for lv in range(max_level + 1):
        idx = np.flatnonzero(alive)
        if idx.size == 0:
            break
        node = keys[idx] >> np.uint64(3 * (KEY_BITS - lv))
        starts = np.flatnonzero(np.r_[True, node[1:] != node[:-1]])
        counts = np.diff(np.r_[starts, idx.size])
        leaf = (counts <= max_node_points) | (lv == max_level)
        whole = np.repeat(leaf, counts)
        chosen = [idx[whole]]
        big = idx[~whole]
        if big.size:
            # One point per occupied grid cell of each big node: the one with the lowest random priority.
            cell = keys[big] >> np.uint64(3 * (KEY_BITS - lv - grid_bits))
            cstarts = np.flatnonzero(np.r_[True, cell[1:] != cell[:-1]])
            packed = (prio[big] << np.uint64(32)) | np.arange(big.size, dtype=np.uint64)
            best = np.minimum.reduceat(packed, cstarts) & np.uint64(0xFFFFFFFF)
            chosen.append(big[best.astype(np.int64)])
        taken = np.concatenate(chosen)
        level[taken] = lv
        alive[taken] = False
    return level


def build_octree(points: NDArray[np.float64], *, grid_bits: int = 7, max_node_points: int = 50_000,
                 seed: int = 0) -> Octree:
    """The octree of an (n, 3) cloud in metres; node grids have 2^grid_bits cells per edge."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(pts) == 0:
        raise ValueError("the cloud has no points")
    if not np.isfinite(pts).all():
        raise ValueError("the cloud has non-finite coordinates")
    if len(pts) >= 1 << 32:
        raise ValueError("at most 2^32 - 1 points")
    lo = pts.min(axis=0)
    size = float((pts.max(axis=0) - lo).max()) * (1 + 1e-9) or 1e-3
    keys = morton_keys(pts, lo, size)
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    level = _assign_levels(sorted_keys, grid_bits=grid_bits, max_node_points=max_node_points, seed=seed)
    node_key = sorted_keys >> (np.uint64(3 * KEY_BITS) - np.uint64(3) * level.astype(np.uint64))
    group = (level.astype(np.uint64) << np.uint64(56)) | node_key
    by_node = np.argsort(group, kind="stable")  # stable: Morton order inside each node
    g = group[by_node]
    starts = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
    ends = np.r_[starts[1:], len(g)]
    nodes = []
    for s, e in zip(starts, ends, strict=True):
        lv = int(level[by_node[s]])
        nk = int(node_key[by_node[s]])
        digits = [(nk >> (3 * (lv - 1 - j))) & 7 for j in range(lv)]
        edge = size / (1 << lv)
        corner = np.zeros(3)
        for j, d in enumerate(digits):
            corner += (size / (2 << j)) * np.array([(d >> 2) & 1, (d >> 1) & 1, d & 1])
        nodes.append(Node(name="r" + "".join(map(str, digits)), level=lv, box_min=lo + corner, size=edge,
                          spacing=edge / (1 << grid_bits), indices=order[by_node[s:e]]))
    # A leaf keeps every point, so its spacing is its density's, not its grid's: for points on a surface through
    # the cube, edge / sqrt(count) (the viewer sizes points by it).
    parents = {n.name[:-1] for n in nodes if n.level}
    for n in nodes:
        if n.name not in parents:
            n.spacing = min(n.spacing, n.size / np.sqrt(len(n.indices)))
    nodes.sort(key=lambda n: (n.level, n.name))
    return Octree(box_min=lo, size=size, grid_bits=grid_bits, nodes=nodes, point_count=len(pts))


def encode_tile(points: NDArray[np.float64], box_min: NDArray[np.float64], size: float, *,
                colors: NDArray[np.uint8] | None = None, elements: NDArray[np.integer] | None = None) -> bytes:
    """One node's points as a tile (positions quantised in the node's cube)."""
    k = len(points)
    q = np.rint((np.asarray(points, dtype=np.float64) - box_min) * (QMAX / size))
    pos = np.clip(q, 0, QMAX).astype("<u2")
    el = np.full(k, NO_ELEMENT, "<u2")
    if elements is not None:
        e = np.asarray(elements, dtype=np.int64)
        el = np.where((e >= 0) & (e < NO_ELEMENT), e, NO_ELEMENT).astype("<u2")
    rgb = np.empty((k, 3), np.uint8)
    rgb[:] = DEFAULT_RGB if colors is None else np.asarray(colors, dtype=np.uint8)
    return pos.tobytes() + el.tobytes() + rgb.tobytes()


def decode_tile(data: bytes, count: int, box_min: NDArray[np.float64], size: float
                ) -> tuple[NDArray[np.float64], NDArray[np.uint16], NDArray[np.uint8]]:
    """A tile's (points metres, element ids, rgb)."""
    if len(data) != count * TILE_BYTES_PER_POINT:
        raise ValueError(f"a tile of {count} points has {count * TILE_BYTES_PER_POINT} bytes, not {len(data)}")
    pos = np.frombuffer(data, "<u2", 3 * count).reshape(count, 3).astype(np.float64)
    el = np.frombuffer(data, "<u2", count, 6 * count)
    rgb = np.frombuffer(data, np.uint8, 3 * count, 8 * count).reshape(count, 3)
    return box_min + pos * (size / QMAX), el, rgb
