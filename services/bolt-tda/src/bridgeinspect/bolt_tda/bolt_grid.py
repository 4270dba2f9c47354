"""Present bolts from the proud layer, the bolt grid, and the classification of holes (seed 000 §3.5).

In-plane coordinates (u, v), metres. A rectangular grid (rows x columns, any in-plane angle, independent pitch
per axis) is fitted to the located bolts: present bolts (clusters of proud points, standing in for the paper's
CNN-located bolts) and detected holes. A hole at a grid site that holds no bolt is a missing bolt; a hole
anywhere else, or at a site that holds a bolt, is an anomaly. Staggered patterns are not modelled.

A missing bolt needs evidence of a bolted connection (``connection_evidence``): present bolts on the fitted
grid, enough of them and filling enough of its sites. Without it (stonework, a concrete soffit, a plate
without bolts) a grid fitted to voids alone would turn every sampling void into a "missing bolt"; such holes
are anomalies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def present_bolts(
    uv: np.ndarray,
    height_m: np.ndarray,
    *,
    min_height_m: float,
    link_m: float,
    min_points: int = 4,
    size_range_m: tuple[float, float] = (0.008, 0.08),
) -> np.ndarray:
    """Centres (k, 2) of clusters of points higher than ``min_height_m`` above the plate: bolt heads, nuts.

    Points closer than ``link_m`` join one cluster; a cluster is a bolt if it has ``min_points`` points and
    its in-plane extent lies in ``size_range_m``.
    """
    sel = height_m > min_height_m
    p = uv[sel]
    if len(p) < min_points:
        return np.zeros((0, 2))
    pairs = cKDTree(p).query_pairs(link_m, output_type="ndarray")
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(p), len(p)))
    n, lab = connected_components(g, directed=False)
    centres = []
    for k in range(n):
        q = p[lab == k]
        if len(q) < min_points:
            continue
        ext = float(np.ptp(q, axis=0).max())
        if size_range_m[0] <= ext <= size_range_m[1]:
            # The head's extreme extent is symmetric about its axis; the mean is biased by uneven sampling.
            centres.append(0.5 * (q.min(axis=0) + q.max(axis=0)) if len(q) < 8 else q.mean(axis=0))
    return np.array(centres).reshape(-1, 2)


@dataclass
class BoltGrid:
    """A fitted rectangular grid: angle of its first axis, column and row coordinates along its axes."""

    angle_rad: float
    columns_m: np.ndarray  # (C,) coordinate along the first axis
    rows_m: np.ndarray  # (R,) coordinate along the second axis

    def rotate(self, uv: np.ndarray) -> np.ndarray:
        """In-plane coordinates into grid-axis coordinates."""
        c, s = np.cos(self.angle_rad), np.sin(self.angle_rad)
        return np.atleast_2d(uv) @ np.array([[c, -s], [s, c]])

    def sites_uv(self) -> np.ndarray:
        """All grid sites (R*C, 2) in in-plane coordinates, row-major."""
        gx, gy = np.meshgrid(self.columns_m, self.rows_m, indexing="xy")
        ab = np.column_stack([gx.ravel(), gy.ravel()])
        c, s = np.cos(self.angle_rad), np.sin(self.angle_rad)
        return ab @ np.array([[c, s], [-s, c]])

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns)."""
        return len(self.rows_m), len(self.columns_m)


def _grid_angle(pos: np.ndarray) -> float:
    """Dominant direction of nearest-neighbour vectors, modulo 90 degrees (radians)."""
    if len(pos) < 2:
        return 0.0
    d, j = cKDTree(pos).query(pos, k=2)
    vec = pos[j[:, 1]] - pos
    th = np.arctan2(vec[:, 1], vec[:, 0])
    return float(np.angle(np.exp(4j * th).mean()) / 4)


def _cluster_1d(x: np.ndarray, gap_m: float) -> np.ndarray:
    """Means of 1D clusters split at gaps wider than ``gap_m``."""
    if len(x) == 0:
        return np.zeros(0)
    xs = np.sort(x)
    cuts = np.flatnonzero(np.diff(xs) > gap_m) + 1
    return np.array([g.mean() for g in np.split(xs, cuts)])


def _merge_close(x: np.ndarray, lines: np.ndarray, min_gap_m: float) -> np.ndarray:
    """Merge neighbouring lines closer than ``min_gap_m``: the mean of the coordinates ``x`` of both."""
    out = [float(v) for v in np.sort(lines)]
    while len(out) >= 2:
        gaps = np.diff(out)
        k = int(np.argmin(gaps))
        if gaps[k] >= min_gap_m:
            break
        lo, hi = out[k] - min_gap_m, out[k + 1] + min_gap_m
        sel = x[(x >= lo) & (x <= hi)]
        out[k: k + 2] = [float(sel.mean()) if len(sel) else 0.5 * (out[k] + out[k + 1])]
    return np.array(out)


def _extend_axis(lines: np.ndarray, extra: np.ndarray, *, tol_m: float, pitch_range_m: tuple[float, float]) -> np.ndarray:
    """Add hole coordinates as new lines where a bolt line could be.

    Between two bolt lines: at least a minimum pitch from both. Beyond the outermost line: one pitch out
    (the smallest gap between bolt lines, or any pitch in ``pitch_range_m`` with a single line). Anything else
    is not a bolt line, so a noise void off the pattern cannot create a site.
    """
    out = sorted(float(x) for x in lines)
    pitch = float(np.min(np.diff(out))) if len(out) >= 2 else None
    for x in sorted(_cluster_1d(extra, tol_m), key=lambda x: np.min(np.abs(np.array(out) - x)) if out else 0.0):
        if not out:
            out.append(float(x))
            continue
        off = float(np.min(np.abs(np.array(out) - x)))
        if min(out) < x < max(out):
            # A whole line missing inside: it halves a gap of two pitches (twice the smallest gap, when the
            # smallest gap is known to be one pitch, i.e. with three or more lines).
            arr = np.array(out)
            d1, d2 = x - arr[arr < x].max(), arr[arr > x].min() - x
            ok = abs(d1 - d2) <= tol_m and min(d1, d2) >= pitch_range_m[0] - tol_m / 2
            if len(lines) >= 3 and pitch is not None:
                ok &= abs(d1 + d2 - 2 * pitch) <= 2 * tol_m
        elif pitch is not None:
            ok = abs(off - pitch) <= tol_m
        else:
            ok = pitch_range_m[0] - tol_m <= off <= pitch_range_m[1] + tol_m
        if ok:
            out.append(float(x))
            out.sort()
    return np.array(out)


def plate_angle(uv: np.ndarray) -> float:
    """Angle (radians, modulo 90 degrees) of the minimum-area bounding rectangle of the plate's points."""
    from scipy.spatial import ConvexHull

    hull = uv[ConvexHull(uv).vertices]
    ed = np.diff(np.vstack([hull, hull[:1]]), axis=0)
    angles = np.mod(np.arctan2(ed[:, 1], ed[:, 0]), np.pi / 2)
    best, best_area = 0.0, np.inf
    for a in angles:
        c, s = np.cos(a), np.sin(a)
        r = hull @ np.array([[c, -s], [s, c]])
        area = float(np.prod(np.ptp(r, axis=0)))
        if area < best_area:
            best, best_area = float(a), area
    return best


def fit_grid(
    bolts_uv: np.ndarray,
    holes_uv: np.ndarray,
    *,
    tol_m: float = 0.02,
    pitch_range_m: tuple[float, float] = (0.05, 0.15),
    angle_hint_rad: float | None = None,
) -> BoltGrid:
    """Fit the grid to present bolts; holes add lines only where a bolt line could be (see _extend_axis).

    The grid's angle comes from the bolts' nearest-neighbour directions when there are at least four bolts,
    else from ``angle_hint_rad`` (the plate's edges), else from bolts and holes together.
    """
    if len(bolts_uv) >= 4 or angle_hint_rad is None:
        base = bolts_uv if len(bolts_uv) >= 2 else np.concatenate([bolts_uv, holes_uv])
        ang = _grid_angle(base)
    else:
        ang = angle_hint_rad
    grid = BoltGrid(ang, np.zeros(0), np.zeros(0))
    ab = grid.rotate(bolts_uv) if len(bolts_uv) else np.zeros((0, 2))
    hab = grid.rotate(holes_uv) if len(holes_uv) else np.zeros((0, 2))
    # Bolt lines closer than half the minimum pitch are one line seen twice (head centres biased by partial
    # views); a spurious close pair would set a tiny pitch and let voids off the pattern add lines.
    cols = _merge_close(ab[:, 0], _cluster_1d(ab[:, 0], tol_m), 0.5 * pitch_range_m[0])
    rows = _merge_close(ab[:, 1], _cluster_1d(ab[:, 1], tol_m), 0.5 * pitch_range_m[0])
    cols = _extend_axis(cols, hab[:, 0], tol_m=tol_m, pitch_range_m=pitch_range_m)
    rows = _extend_axis(rows, hab[:, 1], tol_m=tol_m, pitch_range_m=pitch_range_m)
    return BoltGrid(ang, cols, rows)


@dataclass
class HoleClass:
    """Classification of one hole against the grid."""

    kind: str  # "missing_bolt" or "anomaly"
    site: tuple[int, int] | None  # (row, column) of the nearest grid site
    site_distance_m: float
    site_uv: np.ndarray | None


def classify_holes(
    grid: BoltGrid, bolts_uv: np.ndarray, holes_uv: np.ndarray, *, site_tol_m: float = 0.02
) -> list[HoleClass]:
    """Missing bolt: within ``site_tol_m`` of a grid site holding no bolt (at most one hole per site)."""
    sites = grid.sites_uv()
    out: list[HoleClass] = []
    if len(sites) == 0:
        return [HoleClass("anomaly", None, float("inf"), None) for _ in holes_uv]
    occupied = np.zeros(len(sites), bool)
    if len(bolts_uv):
        d, _ = cKDTree(bolts_uv).query(sites)
        occupied = d <= site_tol_m
    taken = np.zeros(len(sites), bool)
    _, ncols = grid.shape
    for h in np.atleast_2d(holes_uv).reshape(-1, 2):
        d = np.linalg.norm(sites - h, axis=1)
        k = int(np.argmin(d))
        site = (k // ncols, k % ncols)
        if d[k] <= site_tol_m and not occupied[k] and not taken[k]:
            taken[k] = True
            out.append(HoleClass("missing_bolt", site, float(d[k]), sites[k]))
        else:
            out.append(HoleClass("anomaly", site, float(d[k]), sites[k]))
    return out


@dataclass(frozen=True)
class ConnectionEvidence:
    """Whether a region shows a bolted connection: present bolts on the fitted grid (counts, share of sites)."""

    bolts_on_sites: int
    sites: int
    occupancy: float  # bolts_on_sites / sites
    bolted: bool
    reason: str  # why not, when not bolted


def connection_evidence(grid: BoltGrid, bolts_uv: np.ndarray, *, site_tol_m: float, min_bolts: int,
                        min_occupancy: float) -> ConnectionEvidence:
    """Present bolts that sit on grid sites, and whether they make the region a bolted connection.

    A real connection's grid is defined by its bolts: most sites hold one (a handful missing). A grid whose
    sites are mostly empty, or that rests on fewer than ``min_bolts`` bolts, was fitted to voids.
    """
    sites = grid.sites_uv()
    if len(sites) == 0:
        return ConnectionEvidence(0, 0, 0.0, False, "no bolt grid could be fitted")
    on_sites = 0
    if len(bolts_uv):
        d, _ = cKDTree(np.atleast_2d(bolts_uv)).query(sites)
        on_sites = int((d <= site_tol_m).sum())
    occupancy = on_sites / len(sites)
    if on_sites == 0 and min_bolts > 0:
        return ConnectionEvidence(0, len(sites), 0.0, False, "no present bolts (no proud head or nut clusters)")
    if on_sites < min_bolts:
        return ConnectionEvidence(on_sites, len(sites), occupancy, False,
                                  f"{on_sites} present bolts on the grid, fewer than {min_bolts}")
    if occupancy < min_occupancy:
        return ConnectionEvidence(on_sites, len(sites), occupancy, False,
                                  f"present bolts fill {occupancy:.0%} of the grid's sites, less than "
                                  f"{min_occupancy:.0%}")
    return ConnectionEvidence(on_sites, len(sites), occupancy, True, "")
