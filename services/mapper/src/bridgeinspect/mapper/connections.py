"""Located bolts grouped into bolted connections, each with a fitted bolt grid and a plate region (the input of
bolt-tda's FindMissingBolts).

Grouping is single linkage within the link distance, between bolts seen from the same side (their facing
directions within 75 degrees: a plate's heads and the nuts behind it are two groups). The plate plane is the
least-squares plane of the group, its normal towards the cameras (away from the member). The grid's two
directions come from the nearest-neighbour offsets (their angles modulo 90 degrees, averaged on the circle);
bolt lines are clusters of the in-plane coordinates, so unevenly spaced lines (bolt groups either side of a
splice joint, rows either side of a web) are kept as they are; a gap of about two spacings gets the line of
missing bolts it holds. Rows stack along the row axis, columns along the column axis, the most horizontal
in-plane direction (on a horizontal plate, the longer extent).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .boxes import components

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

FACING_LIMIT_DEG = 75.0
LINE_TOLERANCE_FRACTION = 0.35  # of the median nearest-neighbour spacing: two bolts closer across are one line
MIN_LINE_TOLERANCE_M = 0.012
GAP_FILL_RANGE = (1.85, 2.15)  # a gap of this many spacings holds one line of missing bolts
PLATE_OFFSET_M = 0.012  # from a located head's centre back to the plate face (washer + half a head)
REGION_DEPTH_M = 0.06  # half depth of the plate region along the normal: both cover plates and the heads
PLANE_TOLERANCE_M = 0.02  # bolts of one plate side lie within this of its plane (heads 36+ mm from nuts)
PLANE_RANSAC_TRIALS = 200


@dataclass
class Grid:
    """A fitted bolt grid: line positions along the column and row axes (metres in the plate frame)."""

    column_axis: FloatArray
    row_axis: FloatArray
    normal: FloatArray
    origin: FloatArray  # site (0, 0), ENU
    column_lines: FloatArray  # along column_axis, relative to origin
    row_lines: FloatArray  # along row_axis
    sites: IntArray  # (n, 2) row, column of each bolt
    residual_m: FloatArray  # per bolt, distance to its site
    filled_lines: int = 0

    @property
    def rows(self) -> int:
        return len(self.row_lines)

    @property
    def columns(self) -> int:
        return len(self.column_lines)

    @property
    def pitch_m(self) -> float:
        """Median spacing along a row (between columns)."""
        return float(np.median(np.diff(self.column_lines))) if self.columns > 1 else 0.0

    @property
    def gauge_m(self) -> float:
        """Median spacing between rows."""
        return float(np.median(np.diff(self.row_lines))) if self.rows > 1 else 0.0

    @property
    def rms_m(self) -> float:
        return float(np.sqrt(np.mean(self.residual_m**2))) if len(self.residual_m) else 0.0

    def site_position(self, row: int, col: int) -> FloatArray:
        return self.origin + self.column_lines[col] * self.column_axis + self.row_lines[row] * self.row_axis

    def empty_sites(self) -> list[tuple[int, int]]:
        taken = {(int(r), int(c)) for r, c in self.sites}
        return [(r, c) for r in range(self.rows) for c in range(self.columns) if (r, c) not in taken]


@dataclass
class Connection:
    """A group of located bolts (indices into the objects given) with its plane, grid and region."""

    members: IntArray
    normal: FloatArray
    centre: FloatArray  # region centre, ENU (on the plate face)
    axes: FloatArray  # columns: column axis, row axis, normal
    half_extents: FloatArray
    grid: Grid | None = None
    element: int = -1
    notes: list[str] = field(default_factory=list)


def group_bolts(centres: FloatArray, facing: FloatArray, *, link_m: float) -> IntArray:
    """Group label per bolt (single linkage within link_m between bolts facing the same side)."""
    n = len(centres)
    if n == 0:
        return np.zeros(0, np.int64)
    pairs = cKDTree(centres).query_pairs(link_m, output_type="ndarray")
    if len(pairs):
        cos = np.einsum("ij,ij->i", facing[pairs[:, 0]], facing[pairs[:, 1]])
        pairs = pairs[cos >= np.cos(np.radians(FACING_LIMIT_DEG))]
    return components(n, pairs)


def _lines(values: FloatArray, tol: float) -> tuple[FloatArray, IntArray]:
    """1D clusters (gap > tol splits): their mean positions and each value's cluster."""
    order = np.argsort(values)
    v = values[order]
    cut = np.r_[0, np.flatnonzero(np.diff(v) > tol) + 1]
    lab_sorted = np.zeros(len(v), np.int64)
    lab_sorted[cut[1:]] = 1
    lab_sorted = np.cumsum(lab_sorted)
    lines = np.array([v[lab_sorted == k].mean() for k in range(lab_sorted[-1] + 1)])
    lab = np.empty(len(v), np.int64)
    lab[order] = lab_sorted
    return lines, lab


def _fill_gaps(lines: FloatArray) -> tuple[FloatArray, int]:
    if len(lines) < 3:
        return lines, 0
    gaps = np.diff(lines)
    spacing = float(np.median(gaps))
    out = [lines[0]]
    added = 0
    for a, g in zip(lines[:-1], gaps, strict=True):
        if GAP_FILL_RANGE[0] * spacing <= g <= GAP_FILL_RANGE[1] * spacing:
            out.append(a + g / 2)
            added += 1
        out.append(a + g)
    return np.array(out), added


def _grid_angle(uv: FloatArray, tol: float) -> float:
    """The in-plane rotation (radians, [0, pi/2)) that lines the bolts up best: a 1-degree search for the angle
    at which most pairs of bolts share a coordinate along one of the two axes (a Gaussian kernel of width
    tol / 2 on the pairwise differences; a rectangular grid repeats every 90 degrees)."""
    sigma = 0.5 * tol
    best, best_score = 0.0, -np.inf
    du = uv[:, None, 0] - uv[None, :, 0]
    dv = uv[:, None, 1] - uv[None, :, 1]
    for theta in np.radians(np.arange(0.0, 90.0, 1.0)):
        ca, sa = np.cos(theta), np.sin(theta)
        da = du * ca + dv * sa
        db = -du * sa + dv * ca
        score = float(np.exp(-(da / sigma) ** 2).sum() + np.exp(-(db / sigma) ** 2).sum())
        if score > best_score:
            best, best_score = float(theta), score
    return best


def split_planes(points: FloatArray, *, tolerance_m: float, min_points: int = 2) -> IntArray:
    """Label per point of its plate: the plane holding most points first (RANSAC over point triples), then the
    next among the rest; bolts in front of and behind a plate (heads, nuts) end up apart. -1: in no plane."""
    n = len(points)
    labels = np.full(n, -1, np.int64)
    rest = np.arange(n)
    rng = np.random.default_rng(0)
    k = 0
    while len(rest) >= max(3, min_points):
        pts = points[rest]
        best = np.zeros(len(rest), bool)
        for _ in range(PLANE_RANSAC_TRIALS):
            tri = pts[rng.choice(len(rest), 3, replace=False)]
            nrm = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            if np.linalg.norm(nrm) < 1e-9:
                continue
            nrm /= np.linalg.norm(nrm)
            inl = np.abs((pts - tri[0]) @ nrm) <= tolerance_m
            if inl.sum() > best.sum():
                best = inl
        if best.sum() < max(3, min_points):
            break
        labels[rest[best]] = k
        k += 1
        rest = rest[~best]
    if len(rest) >= min_points and len(rest) < 3:
        labels[rest] = k
    return labels


def plane(points: FloatArray, towards: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Least-squares plane: centroid and unit normal, the normal on the side of `towards` (a direction)."""
    c = points.mean(axis=0)
    if len(points) < 3:
        n = towards / max(float(np.linalg.norm(towards)), 1e-12)
        return c, n
    _, s, vt = np.linalg.svd(points - c, full_matrices=False)
    n = vt[-1] if s[1] > 1e-6 else towards / max(float(np.linalg.norm(towards)), 1e-12)
    if len(points) < 4 and s[-1] > 0.3 * s[1]:
        n = towards / max(float(np.linalg.norm(towards)), 1e-12)
    if np.dot(n, towards) < 0:
        n = -n
    return c, n / np.linalg.norm(n)


def fit_grid(points: FloatArray, normal: FloatArray) -> Grid | None:
    """The bolt grid of a plate's bolts (n >= 3, ENU metres) in the plane of `normal`."""
    if len(points) < 3:
        return None
    n = normal / np.linalg.norm(normal)
    helper = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    c = points.mean(axis=0)
    uv = np.column_stack([(points - c) @ e1, (points - c) @ e2])
    dist, _ = cKDTree(uv).query(uv, 2)
    spacing = float(np.median(dist[:, 1]))
    tol = max(MIN_LINE_TOLERANCE_M, LINE_TOLERANCE_FRACTION * spacing)
    theta = _grid_angle(uv, tol)
    a = np.cos(theta) * e1 + np.sin(theta) * e2
    b = np.cross(n, a)
    # The column axis: the most horizontal in-plane direction; on a horizontal plate the longer extent.
    pa, pb = (points - c) @ a, (points - c) @ b
    swap = np.ptp(pb) > np.ptp(pa) if abs(n[2]) > 0.9 else abs(b[2]) < abs(a[2])
    if swap:
        a, b, pa, pb = b, a, pb, pa
    # A stable sign for the column axis (east-north on a horizontal plate, up x n on a vertical one); the row
    # axis completes a right-handed frame with the normal.
    ref = np.array([1.0, 1.0, 0.0]) if abs(n[2]) > 0.9 else np.cross(np.array([0.0, 0.0, 1.0]), n)
    if a @ ref < 0:
        a = -a
    b = np.cross(n, a)
    pa, pb = (points - c) @ a, (points - c) @ b
    cols, _ = _lines(pa, tol)
    rows, _ = _lines(pb, tol)
    cols, fc = _fill_gaps(cols)
    rows, fr = _fill_gaps(rows)
    ci = np.abs(pa[:, None] - cols[None]).argmin(axis=1)
    ri = np.abs(pb[:, None] - rows[None]).argmin(axis=1)
    depth = float(np.mean((points - c) @ n))
    origin = c + depth * n + cols[0] * a + rows[0] * b
    cols, rows = cols - cols[0], rows - rows[0]
    site = origin + cols[ci, None] * a + rows[ri, None] * b
    resid = np.linalg.norm((points - site) - ((points - site) @ n)[:, None] * n, axis=1)
    return Grid(a, b, n, origin, cols, rows, np.column_stack([ri, ci]), resid, fc + fr)


def build_connections(centres: FloatArray, facing: FloatArray, *, link_m: float, margin_m: float,
                      elements: IntArray | None = None, min_bolts: int = 2) -> list[Connection]:
    """Connections from located bolt centres (ENU metres) and their facing directions."""
    labels = group_bolts(centres, facing, link_m=link_m)
    groups: list[IntArray] = []
    for g in range(int(labels.max()) + 1 if len(labels) else 0):
        members = np.flatnonzero(labels == g)
        if len(members) < 3:
            groups.append(members)
            continue
        # Facing directions chain across a plate's edge (heads seen from the side, nuts from below, objects
        # seen from straight below linking both): split the group into its plate planes, then by distance.
        planes = split_planes(centres[members], tolerance_m=PLANE_TOLERANCE_M, min_points=min_bolts)
        for p in range(int(planes.max()) + 1 if len(planes) else 0):
            part = members[planes == p]
            sub = group_bolts(centres[part], facing[part], link_m=link_m)
            groups += [part[sub == q] for q in range(int(sub.max()) + 1)]
    out: list[Connection] = []
    for members in groups:
        if len(members) < min_bolts:
            continue
        pts = centres[members]
        towards = facing[members].mean(axis=0)
        _, n = plane(pts, towards)
        grid = fit_grid(pts, n)
        if grid is not None:
            a, b = grid.column_axis, grid.row_axis
        else:
            helper = np.array([0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
            a = np.cross(helper, n)
            a /= np.linalg.norm(a)
            b = np.cross(n, a)
        axes = np.column_stack([a, b, n])
        local = (pts - pts.mean(axis=0)) @ axes
        lo, hi = local.min(axis=0), local.max(axis=0)
        mid = pts.mean(axis=0) + axes @ ((lo + hi) / 2 * np.array([1, 1, 0]))
        centre = mid + (local[:, 2].mean() - PLATE_OFFSET_M) * n
        half = np.array([(hi[0] - lo[0]) / 2 + margin_m, (hi[1] - lo[1]) / 2 + margin_m, REGION_DEPTH_M])
        conn = Connection(members, n, centre, axes, half, grid)
        if elements is not None:
            e = elements[members]
            e = e[e >= 0]
            if len(e):
                vals, counts = np.unique(e, return_counts=True)
                conn.element = int(vals[np.argmax(counts)])
        out.append(conn)
    return out
