"""One connection end to end and the split of a whole cloud into plate regions (many in parallel: `parallel`).

Coordinates are ENU metres. Pipeline per connection: pre-processing (outliers, RANSAC plane, crop, layers),
H1 persistence (2D Alpha of the projected front layer by default, or the paper's 3D Alpha), calibrated
persistent-entropy threshold, shortest cycles of the significant classes, present bolts from the proud layer,
grid fit, and the classification of each hole as a missing bolt or an anomaly.
"""

from __future__ import annotations

import resource
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .bolt_grid import (
    BoltGrid,
    ConnectionEvidence,
    classify_holes,
    connection_evidence,
    fit_grid,
    plate_angle,
    present_bolts,
)
from .cycles import Cycle, shortest_cycle
from .entropy import Threshold, calibrated_threshold, entropy_contributions, significant
from .homology import H1Diagram, alpha_h1, rips_h1
from .preprocessing import PreparedConnection, prepare_connection

EnuToWgs84 = Callable[[np.ndarray], np.ndarray]
"""Maps (N, 3) ENU metres to (N, 3) longitude (deg), latitude (deg), ellipsoidal height (metres)."""


NO_EVIDENCE_CONFIDENCE = 0.25  # a hole in a region that shows no bolted connection: an anomaly, low confidence


@dataclass(frozen=True)
class AnalysisOptions:
    """Options of one analysis (metres, nats)."""

    complex: str = "alpha2d"  # "alpha2d" (projected front layer), "alpha3d" (the paper's) or "rips" (baseline)
    compare_complexes: tuple[str, ...] = ()  # further complexes computed and summarised, not used to decide
    hole_diameter_range_m: tuple[float, float] = (0.021, 0.028)  # M20-M24, ISO 273 fine..coarse clearance
    max_scale_m: float | None = None  # Alpha radius cap; default 1.5 x the largest expected hole radius
    entropy_threshold: float | None = None  # Th override (nats); default calibrated (see entropy.py)
    lifetime_threshold_m: float | None = None  # l_th override
    min_persistence_m: float = 0.0  # extra floor on a significant feature's lifetime
    min_scale_m: float = 0.0  # a candidate must die above this Alpha radius
    min_points: int = 200
    max_points: int = 200_000  # above this a region is voxel-downsampled (bounded memory per connection)
    voxel_m: float = 0.0
    outlier_k: int = 12
    outlier_std_ratio: float = 6.0  # robust sigmas (median + ratio x 1.4826 MAD)
    ransac_threshold_m: float = 0.003
    ransac_iterations: int = 200
    band_m: float | None = None  # plate-layer half thickness; default from the plane residual (4 sigma, 2.5-6 mm)
    proud_min_m: float | None = None  # height from which a cluster is a present bolt; default max(band + 2, 6.5) mm
    grid_tol_m: float = 0.02
    pitch_range_m: tuple[float, float] = (0.06, 0.15)  # EN 1993-1-8 minimum pitch is 2.2 d0 (48-57 mm)
    seed: int = 0
    plate_normal_hint: tuple[float, float, float] | None = None  # ENU, away from the member: picks the front sheet
    # Evidence of a bolted connection a missing bolt needs (bolt_grid.connection_evidence); holes in a region
    # without it are anomalies, their confidence scaled by NO_EVIDENCE_CONFIDENCE.
    min_present_bolts: int = 1
    min_site_occupancy: float = 0.0

    @property
    def scale_cap_m(self) -> float:
        """The Alpha radius cap in use."""
        return self.max_scale_m if self.max_scale_m is not None else 0.75 * self.hole_diameter_range_m[1]


@dataclass
class Hole:
    """A significant H1 feature: a missing bolt or an anomaly."""

    connection_id: str
    kind: str  # "missing_bolt" or "anomaly"
    position_enu: np.ndarray  # (3,) hole centre on the plate plane
    position_wgs84: np.ndarray | None  # (3,) lon deg, lat deg, h m
    hole_diameter_m: float
    birth_m: float
    death_m: float
    persistence_m: float
    entropy_contribution: float
    confidence: float  # 0..1: lifetime between the noise floor (0) and the expected hole lifetime (1)
    grid_site: tuple[int, int] | None
    polygon_enu: np.ndarray  # (k, 3) shortest representative cycle at mid-interval
    grid_offset_m: float = 0.0  # distance from the centre to its grid site (0 for anomalies)
    normal_enu: np.ndarray | None = None  # (3,) plate normal


@dataclass
class ComplexSummary:
    """Persistence on one complex: size, time, S_L (metres), PE (nats), significant count, peak memory."""

    complex: str
    n_features: int
    sum_lifetimes_m: float
    persistent_entropy: float
    significant_count: int
    seconds: float
    n_simplices: int
    peak_rss_bytes: int


@dataclass
class GridSummary:
    """The fitted bolt grid in ENU: site (0, 0), unit axes, pitch and gauge (metres), RMS of bolts to sites."""

    rows: int
    columns: int
    pitch_m: float
    gauge_m: float
    origin_enu: np.ndarray
    column_axis_enu: np.ndarray
    row_axis_enu: np.ndarray
    rms_residual_m: float


@dataclass
class ConnectionResult:
    """Outcome of one connection; ``error`` is set (and the rest empty) when it could not be analysed."""

    connection_id: str
    missing_bolts: list[Hole] = field(default_factory=list)
    anomalies: list[Hole] = field(default_factory=list)
    present_bolts_enu: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    grid_shape: tuple[int, int] = (0, 0)
    births_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    deaths_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    threshold: Threshold | None = None
    complex: str = ""
    n_points_input: int = 0
    n_points_complex: int = 0
    seconds: dict[str, float] = field(default_factory=dict)
    error: str | None = None
    error_kind: str = ""  # with error: "too_few_points", "no_plane", "invalid", "memory" or "failed"
    n_points_filtered: int = 0  # after outlier removal and crop
    n_plate: int = 0
    n_proud: int = 0
    plane_normal_enu: np.ndarray | None = None
    plane_rmse_m: float = 0.0
    grid: GridSummary | None = None
    complexes: list[ComplexSummary] = field(default_factory=list)
    evidence: ConnectionEvidence | None = None  # of a bolted connection; None when not analysed

    @property
    def persistent_entropy(self) -> float:
        """PE of the H1 diagram (nats)."""
        return self.threshold.persistent_entropy if self.threshold else 0.0


def _diagram(
    prep: PreparedConnection, opts: AnalysisOptions, complex_name: str | None = None
) -> tuple[H1Diagram, np.ndarray, np.ndarray]:
    """The H1 diagram and, per complex vertex, in-plane (u, v) and world coordinates."""
    front = prep.front_mask
    name = complex_name or opts.complex
    if name == "alpha2d":
        dg = alpha_h1(prep.uv[front], max_scale_m=opts.scale_cap_m)
    elif name == "alpha3d":
        dg = alpha_h1(prep.points[front], max_scale_m=opts.scale_cap_m, complex_name="alpha3d")
    elif name == "rips":
        dg = rips_h1(prep.uv[front], max_scale_m=opts.scale_cap_m)
    else:
        raise ValueError(f"unknown complex {name!r}: expected 'alpha2d', 'alpha3d' or 'rips'")
    rows = np.flatnonzero(front)[dg.source_index]
    return dg, prep.uv[rows], prep.points[rows]


def _inside_plate(plate_uv: np.ndarray, uv: np.ndarray, *, margin_m: float) -> np.ndarray:
    """Whether each in-plane point lies inside the plate's minimum-area rectangle by at least ``margin_m``."""
    if len(uv) == 0:
        return np.zeros(0, bool)
    a = plate_angle(plate_uv)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    pr, q = plate_uv @ rot, uv @ rot
    lo, hi = np.percentile(pr, [0.2, 99.8], axis=0)
    return np.all((q >= lo + margin_m) & (q <= hi - margin_m), axis=1)


def _peak_rss_bytes() -> int:
    """Peak resident memory of this process so far (Linux reports KiB)."""
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def _significant_mask(dg: H1Diagram, th: Threshold, opts: AnalysisOptions) -> np.ndarray:
    lt = dg.lifetimes_m
    r_min = opts.hole_diameter_range_m[0] / 2
    sig = significant(lt, th) & (lt >= opts.min_persistence_m)
    # A bolt hole is hole-sized: it dies near its radius, not at a few point spacings.
    sig &= dg.deaths_m >= max(0.6 * r_min, opts.min_scale_m)
    return sig


def _threshold(dg: H1Diagram, prep: PreparedConnection, opts: AnalysisOptions) -> Threshold:
    return calibrated_threshold(
        dg.lifetimes_m, min_hole_radius_m=opts.hole_diameter_range_m[0] / 2, spacing_m=prep.spacing_m,
        lifetime_override_m=opts.lifetime_threshold_m, entropy_override=opts.entropy_threshold,
    )


def _summary(dg: H1Diagram, th: Threshold, sig: np.ndarray) -> ComplexSummary:
    return ComplexSummary(
        complex=dg.complex_name, n_features=len(dg.births_m), sum_lifetimes_m=th.total_lifetime_m,
        persistent_entropy=th.persistent_entropy, significant_count=int(sig.sum()), seconds=dg.seconds,
        n_simplices=int(dg.n_simplices), peak_rss_bytes=_peak_rss_bytes(),
    )


def _grid_summary(grid: BoltGrid, prep: PreparedConnection, bolts_uv: np.ndarray) -> GridSummary | None:
    rows, cols = grid.shape
    if rows == 0 or cols == 0:
        return None
    c, s = np.cos(grid.angle_rad), np.sin(grid.angle_rad)
    plane = prep.plane
    sites = grid.sites_uv()
    rms = 0.0
    if len(bolts_uv):
        d = np.linalg.norm(bolts_uv[:, None, :] - sites[None, :, :], axis=2).min(axis=1)
        rms = float(np.sqrt(np.mean(d**2)))
    return GridSummary(
        rows=rows, columns=cols,
        pitch_m=float(np.median(np.diff(grid.columns_m))) if cols > 1 else 0.0,
        gauge_m=float(np.median(np.diff(grid.rows_m))) if rows > 1 else 0.0,
        origin_enu=plane.to_world(sites[:1])[0],
        column_axis_enu=c * plane.u + s * plane.v,
        row_axis_enu=-s * plane.u + c * plane.v,
        rms_residual_m=rms,
    )


def analyse_prepared(
    prep: PreparedConnection,
    *,
    connection_id: str = "",
    options: AnalysisOptions | None = None,
    enu_to_wgs84: EnuToWgs84 | None = None,
) -> ConnectionResult:
    """Homology, threshold, cycles, grid and classification of a pre-processed connection."""
    opts = options or AnalysisOptions()
    t0 = time.perf_counter()
    dg, uv, xyz = _diagram(prep, opts)
    t1 = time.perf_counter()
    lt = dg.lifetimes_m
    spacing = prep.spacing_m
    r_min = opts.hole_diameter_range_m[0] / 2
    th = _threshold(dg, prep, opts)
    sig = _significant_mask(dg, th, opts)
    complexes = [_summary(dg, th, sig)]
    for other in opts.compare_complexes:
        if other == opts.complex:
            continue
        odg, _, _ = _diagram(prep, opts, other)
        oth = _threshold(odg, prep, opts)
        complexes.append(_summary(odg, oth, _significant_mask(odg, oth, opts)))
        del odg
    t1b = time.perf_counter()
    contrib = entropy_contributions(lt)
    order = np.flatnonzero(sig)[np.argsort(-lt[sig])]
    cycles: list[Cycle] = []
    for f in order:
        cyc = shortest_cycle(dg, int(f), plane_uv=uv, weights_xyz=xyz)
        if cyc is not None:
            cycles.append(cyc)
    t2 = time.perf_counter()
    # Present bolts: what stands well above the washers (heads and nuts), clustered in the plane.
    proud_min = opts.proud_min_m if opts.proud_min_m is not None else max(prep.band_m + 0.002, 0.0065)
    bolts = present_bolts(prep.uv, prep.height_m, min_height_m=proud_min, link_m=max(2.5 * spacing, 0.008))
    holes_uv = np.array([c.centre_uv for c in cycles]).reshape(-1, 2)
    hint = plate_angle(prep.uv[prep.plate_mask]) if len(bolts) < 4 else None
    grid = fit_grid(bolts, holes_uv, tol_m=opts.grid_tol_m, pitch_range_m=opts.pitch_range_m, angle_hint_rad=hint)
    classes = classify_holes(grid, bolts, holes_uv, site_tol_m=opts.grid_tol_m)
    # A bolt hole lies inside the plate with an edge distance (>= 1.2 d0, EN 1993-1-8); a void whose centre is
    # within a hole radius plus a spacing of the plate's outline is a boundary artefact, not a missing bolt.
    inner = _inside_plate(prep.uv[prep.plate_mask], holes_uv, margin_m=r_min + spacing)
    for k, ok in enumerate(inner):
        if not ok and classes[k].kind == "missing_bolt":
            classes[k].kind = "anomaly"
    evidence = connection_evidence(grid, bolts, site_tol_m=opts.grid_tol_m, min_bolts=opts.min_present_bolts,
                                   min_occupancy=opts.min_site_occupancy)
    if not evidence.bolted:
        for cls in classes:
            cls.kind = "anomaly"
    plane = prep.plane
    result = ConnectionResult(
        connection_id=connection_id,
        present_bolts_enu=plane.to_world(bolts) if len(bolts) else np.zeros((0, 3)),
        grid_shape=grid.shape,
        births_m=dg.births_m,
        deaths_m=dg.deaths_m,
        threshold=th,
        complex=dg.complex_name,
        n_points_input=prep.n_input,
        n_points_complex=dg.n_points,
        n_points_filtered=len(prep.points),
        n_plate=int(prep.plate_mask.sum()),
        n_proud=int(prep.proud_mask.sum()),
        plane_normal_enu=np.asarray(plane.normal, float),
        plane_rmse_m=float(np.sqrt(np.mean(prep.height_m[prep.plate_mask] ** 2))) if prep.plate_mask.any() else 0.0,
        grid=_grid_summary(grid, prep, bolts),
        complexes=complexes,
        evidence=evidence,
    )
    span = max(th.expected_hole_lifetime_m - th.noise_floor_m, 1e-9)
    for cyc, cls in zip(cycles, classes, strict=True):
        f = cyc.feature
        pos = plane.to_world(cyc.centre_uv[None, :])[0]
        hole = Hole(
            connection_id=connection_id,
            kind=cls.kind,
            position_enu=pos,
            position_wgs84=None if enu_to_wgs84 is None else np.asarray(enu_to_wgs84(pos[None, :]))[0],
            hole_diameter_m=cyc.diameter_m,
            birth_m=float(dg.births_m[f]),
            death_m=float(dg.deaths_m[f]),
            persistence_m=float(lt[f]),
            entropy_contribution=float(contrib[f]),
            confidence=float(np.clip((lt[f] - th.noise_floor_m) / span, 0.0, 1.0))
            * (1.0 if evidence.bolted else NO_EVIDENCE_CONFIDENCE),
            grid_site=cls.site,
            polygon_enu=xyz[cyc.vertices] if opts.complex == "alpha3d" else plane.to_world(cyc.polygon_uv),
            grid_offset_m=float(cls.site_distance_m) if cls.kind == "missing_bolt" else 0.0,
            normal_enu=np.asarray(plane.normal, float),
        )
        (result.missing_bolts if cls.kind == "missing_bolt" else result.anomalies).append(hole)
    result.seconds.update(homology=t1 - t0, compare=t1b - t1, cycles=t2 - t1b, grid=time.perf_counter() - t2)
    return result


def analyse_connection(
    points: np.ndarray,
    *,
    connection_id: str = "",
    options: AnalysisOptions | None = None,
    enu_to_wgs84: EnuToWgs84 | None = None,
) -> ConnectionResult:
    """Analyse one connection's cloud (ENU metres); raises :class:`PointCloudError` on bad input."""
    opts = options or AnalysisOptions()
    t0 = time.perf_counter()
    prep = prepare_connection(
        points, connection_id=connection_id, min_points=opts.min_points, max_points=opts.max_points,
        voxel_m=opts.voxel_m, ransac_threshold_m=opts.ransac_threshold_m, ransac_iterations=opts.ransac_iterations,
        outlier_k=opts.outlier_k, outlier_std_ratio=opts.outlier_std_ratio, band_m=opts.band_m, seed=opts.seed,
        normal_hint=None if opts.plate_normal_hint is None else np.asarray(opts.plate_normal_hint, float),
    )
    t1 = time.perf_counter()
    res = analyse_prepared(prep, connection_id=connection_id, options=opts, enu_to_wgs84=enu_to_wgs84)
    res.seconds["preprocessing"] = t1 - t0
    res.seconds["total"] = time.perf_counter() - t0
    return res


def split_into_plates(points: np.ndarray, *, voxel_m: float = 0.03, min_points: int = 200) -> list[np.ndarray]:
    """Split a whole cloud into plate regions: connected components of occupied voxels (26-neighbourhood).

    Returns index arrays into ``points``, largest region first. Gaps wider than about one voxel separate
    regions; plates that touch share a region.
    """
    pts = np.asarray(points, float)
    if len(pts) == 0:
        return []
    keys = np.floor((pts - pts.min(axis=0)) / voxel_m).astype(np.int64)
    span = keys.max(axis=0) + 3
    code = ((keys[:, 0] + 1) * span[1] + (keys[:, 1] + 1)) * span[2] + (keys[:, 2] + 1)
    uniq, inv = np.unique(code, return_inverse=True)
    inv = inv.ravel()
    src, dst = [], []
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            for dz in (-1, 0, 1):
                if (dx, dy, dz) <= (0, 0, 0):
                    continue  # each neighbour pair once
                nb = uniq + (dx * span[1] + dy) * span[2] + dz
                pos = np.searchsorted(uniq, nb)
                pos = np.minimum(pos, len(uniq) - 1)
                hit = uniq[pos] == nb
                src.append(np.flatnonzero(hit))
                dst.append(pos[hit])
    s, d = np.concatenate(src), np.concatenate(dst)
    g = coo_matrix((np.ones(len(s)), (s, d)), shape=(len(uniq), len(uniq)))
    _, lab = connected_components(g, directed=False)
    point_lab = lab[inv]
    order = np.argsort(point_lab, kind="stable")
    bounds = np.flatnonzero(np.diff(point_lab[order])) + 1
    regions = [r for r in np.split(order, bounds) if len(r) >= min_points]
    return sorted(regions, key=len, reverse=True)


def crop_box(points: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Points inside the axis-aligned ENU box [lo, hi] (metres), e.g. a user box or one around located bolts."""
    pts = np.asarray(points, float)
    m = np.all((pts >= np.asarray(lo)) & (pts <= np.asarray(hi)), axis=1)
    return pts[m]
