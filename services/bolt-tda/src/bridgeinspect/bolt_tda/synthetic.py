"""Synthetic point clouds of bolted plates, as photogrammetry sees them (tests, benches and service checks).

Stand-in for the digital twin (services/quality-sim) until it lands. All lengths are metres.

Geometry, in the plate frame (x along the plate width, y along its height, z out of the front face):
- a plate ``width x height x thickness`` whose front face is z = 0 and whose body is -thickness <= z <= 0;
- a ``rows x cols`` grid of holes (diameter 22-26 mm, pitch 75-100 mm) centred on the plate;
- a present bolt: a washer (outer diameter ~1.7 d, 3-4 mm thick) and a hex head on top, together standing
  ``proud_m`` (13-15 mm) above the front face; washer and head cover the hole, and hide the plate under the washer;
- a missing bolt: an open hole; the top few millimetres of its bore are visible, and through it the member the
  plate is bolted to (``backing``) at z = -thickness.

Sampling: stratified (jittered-grid) sampling per surface, as a multi-view-stereo depth map gives roughly one
point per pixel footprint; oblique surfaces (plate edges, bore, head and washer sides) at half density. Gaussian
noise of ``noise_sigma_m`` on every coordinate, a fraction of outliers (floaters), then a rigid pose into ENU.
The total count is exact: the sample is drawn slightly dense and randomly thinned to ``n_points``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

BENCHMARK_POINTS_DENSE = 23_006
BENCHMARK_POINTS_SPARSE = 5_967


@dataclass(frozen=True)
class BoltSpec:
    """One ISO metric bolt size: hole, washer and head dimensions (metres)."""

    name: str
    diameter_m: float
    hole_diameter_m: float
    washer_od_m: float
    washer_t_m: float
    head_af_m: float  # hexagon across flats


M20 = BoltSpec("M20", 0.020, 0.022, 0.037, 0.003, 0.030)
M22 = BoltSpec("M22", 0.022, 0.024, 0.039, 0.003, 0.032)
M24 = BoltSpec("M24", 0.024, 0.026, 0.044, 0.004, 0.036)
BOLT_SPECS = (M20, M22, M24)


@dataclass
class SyntheticConnection:
    """A sampled connection cloud with its ground truth (ENU metres)."""

    points: np.ndarray  # (N, 3) ENU metres
    hole_centres: np.ndarray  # (rows*cols, 3) ENU, hole centre on the front face
    missing: np.ndarray  # (rows*cols,) bool
    plate_origin: np.ndarray  # (3,) ENU of the plate frame origin (front face centre)
    plate_rotation: np.ndarray  # (3, 3) plate frame -> ENU
    bolt: BoltSpec
    rows: int
    cols: int
    pitch_m: tuple[float, float]
    plate_size_m: tuple[float, float, float]
    noise_sigma_m: float
    extra: dict = field(default_factory=dict)

    @property
    def missing_centres(self) -> np.ndarray:
        """ENU centres of the missing bolts' holes, (k, 3)."""
        return self.hole_centres[self.missing]

    @property
    def present_centres(self) -> np.ndarray:
        """ENU centres of the present bolts, (m, 3)."""
        return self.hole_centres[~self.missing]


def _stratified_rect(rng: np.random.Generator, x0: float, x1: float, y0: float, y1: float, spacing: float,
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Jittered-grid sample of a rectangle: one point per cell of side ``spacing``."""
    nx = max(1, int(np.ceil((x1 - x0) / spacing)))
    ny = max(1, int(np.ceil((y1 - y0) / spacing)))
    gx, gy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    x = x0 + (gx.ravel() + rng.random(gx.size)) * spacing
    y = y0 + (gy.ravel() + rng.random(gy.size)) * spacing
    keep = (x < x1) & (y < y1)
    return x[keep], y[keep]


def _stratified_strip(rng: np.random.Generator, length: float, depth: float, spacing: float,
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Jittered-grid sample of a (length x depth) strip, returned as (s along, d across)."""
    return _stratified_rect(rng, 0.0, length, 0.0, depth, spacing)


def _hexagon_inside(x: np.ndarray, y: np.ndarray, af: float, angle: float) -> np.ndarray:
    """Whether (x, y) lies inside a regular hexagon of across-flats ``af`` rotated by ``angle``."""
    inside = np.ones(x.shape, bool)
    for k in range(6):
        a = angle + k * np.pi / 3
        inside &= x * np.cos(a) + y * np.sin(a) <= af / 2
    return inside


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A random proper rotation (plate frame -> ENU): any facing, any in-plane angle."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def sample_connection(
    *,
    rows: int = 5,
    cols: int = 7,
    pitch_m: tuple[float, float] = (0.080, 0.080),
    edge_m: float = 0.045,
    thickness_m: float = 0.016,
    bolt: BoltSpec = M20,
    proud_m: float = 0.014,
    missing: list[int] | np.ndarray | None = None,
    n_points: int = BENCHMARK_POINTS_DENSE,
    noise_sigma_m: float = 0.0005,
    outlier_fraction: float = 0.003,
    bore_depth_m: float = 0.004,
    backing: bool = True,
    rotation: np.ndarray | None = None,
    origin_m: np.ndarray | None = None,
    seed: int = 0,
) -> SyntheticConnection:
    """Sample one bolted plate; ``missing`` lists flat grid indices (row-major) of absent bolts."""
    rng = np.random.default_rng(seed)
    px, py = pitch_m
    width = (cols - 1) * px + 2 * edge_m
    height = (rows - 1) * py + 2 * edge_m
    gx, gy = np.meshgrid(
        (np.arange(cols) - (cols - 1) / 2) * px, (np.arange(rows) - (rows - 1) / 2) * py, indexing="xy"
    )
    centres = np.column_stack([gx.ravel(), gy.ravel()])
    is_missing = np.zeros(rows * cols, bool)
    if missing is not None:
        is_missing[np.asarray(missing, int)] = True
    r_hole = bolt.hole_diameter_m / 2
    r_washer = bolt.washer_od_m / 2
    head_h = proud_m - bolt.washer_t_m
    head_angles = rng.uniform(0, np.pi / 3, rows * cols)

    # Areas decide the spacing that yields ~1.1 * n_points before exact thinning.
    n_present = int((~is_missing).sum())
    n_missing = int(is_missing.sum())
    hex_area = np.sqrt(3) / 2 * bolt.head_af_m**2
    hex_side = bolt.head_af_m / np.sqrt(3)
    area_front = width * height - n_present * np.pi * r_washer**2 - n_missing * np.pi * r_hole**2
    area_oblique = (
        2 * (width + height) * thickness_m
        + n_missing * (2 * np.pi * r_hole * bore_depth_m + (np.pi * r_hole**2 if backing else 0.0))
        + n_present * (2 * np.pi * r_washer * bolt.washer_t_m + 6 * hex_side * head_h)
    )
    area_top = n_present * (np.pi * r_washer**2 - hex_area + hex_area)
    # Oblique surfaces are seen at half density: spacing sqrt(2) larger.
    eff_area = area_front + area_top + 0.5 * area_oblique
    spacing = np.sqrt(eff_area / (1.1 * n_points))
    s_obl = spacing * np.sqrt(2)

    parts: list[np.ndarray] = []
    # Front face, minus holes and minus the plate hidden under washers.
    x, y = _stratified_rect(rng, -width / 2, width / 2, -height / 2, height / 2, spacing)
    d2 = (x[:, None] - centres[None, :, 0]) ** 2 + (y[:, None] - centres[None, :, 1]) ** 2
    hidden_r = np.where(is_missing, r_hole, r_washer)
    keep = (d2 > hidden_r[None, :] ** 2).all(axis=1)
    parts.append(np.column_stack([x[keep], y[keep], np.zeros(keep.sum())]))
    # Plate edges (four side faces).
    for length, place in (
        (width, lambda s, d: np.column_stack([s - width / 2, np.full_like(s, -height / 2), -d])),
        (width, lambda s, d: np.column_stack([s - width / 2, np.full_like(s, height / 2), -d])),
        (height, lambda s, d: np.column_stack([np.full_like(s, -width / 2), s - height / 2, -d])),
        (height, lambda s, d: np.column_stack([np.full_like(s, width / 2), s - height / 2, -d])),
    ):
        s, d = _stratified_strip(rng, length, thickness_m, s_obl)
        parts.append(place(s, d))
    for k, (cx, cy) in enumerate(centres):
        if is_missing[k]:
            # Visible top of the bore, and the backing member through the hole.
            s, d = _stratified_strip(rng, 2 * np.pi * r_hole, bore_depth_m, s_obl)
            a = s / r_hole
            parts.append(np.column_stack([cx + r_hole * np.cos(a), cy + r_hole * np.sin(a), -d]))
            if backing:
                x, y = _stratified_rect(rng, -r_hole, r_hole, -r_hole, r_hole, s_obl)
                inside = x**2 + y**2 < (r_hole * 0.9) ** 2  # the bore rim shadows the outer ring
                parts.append(np.column_stack([cx + x[inside], cy + y[inside], np.full(inside.sum(), -thickness_m)]))
            continue
        ang = head_angles[k]
        # Washer side and top annulus (outside the head).
        s, d = _stratified_strip(rng, 2 * np.pi * r_washer, bolt.washer_t_m, s_obl)
        a = s / r_washer
        parts.append(np.column_stack([cx + r_washer * np.cos(a), cy + r_washer * np.sin(a), d]))
        x, y = _stratified_rect(rng, -r_washer, r_washer, -r_washer, r_washer, spacing)
        top = x**2 + y**2 < r_washer**2
        in_hex = _hexagon_inside(x, y, bolt.head_af_m, ang)
        ann = top & ~in_hex
        parts.append(np.column_stack([cx + x[ann], cy + y[ann], np.full(ann.sum(), bolt.washer_t_m)]))
        # Head top face and six side faces.
        parts.append(np.column_stack([cx + x[in_hex], cy + y[in_hex], np.full(in_hex.sum(), proud_m)]))
        for j in range(6):
            a0 = ang + j * np.pi / 3
            nrm = np.array([np.cos(a0), np.sin(a0)])
            tan = np.array([-nrm[1], nrm[0]])
            s, d = _stratified_strip(rng, hex_side, head_h, s_obl)
            xy = nrm * bolt.head_af_m / 2 + tan * (s[:, None] - hex_side / 2)
            parts.append(np.column_stack([cx + xy[:, 0], cy + xy[:, 1], bolt.washer_t_m + d]))

    pts = np.concatenate(parts)
    if len(pts) > n_points:
        pts = pts[rng.choice(len(pts), n_points, replace=False)]
    else:  # pragma: no cover - the 1.1 margin makes this rare; top up from the front face
        extra = pts[rng.choice(len(pts), n_points - len(pts))] + rng.normal(scale=spacing / 4, size=(n_points - len(pts), 3)) * [1, 1, 0]
        pts = np.concatenate([pts, extra])
    pts = pts + rng.normal(scale=noise_sigma_m, size=pts.shape)
    n_out = int(round(outlier_fraction * n_points))
    if n_out:
        # Floaters: off the plate surface (SfM mismatches sit in front of or behind the surface).
        idx = rng.choice(n_points, n_out, replace=False)
        off = rng.choice([-1.0, 1.0], n_out) * rng.uniform(0.03, 0.15, n_out)
        pts[idx] = pts[idx] + np.column_stack([rng.normal(scale=0.02, size=(n_out, 2)), off])

    rot = _random_rotation(rng) if rotation is None else np.asarray(rotation, float)
    org = rng.uniform(-50, 50, 3) if origin_m is None else np.asarray(origin_m, float)
    to_enu = lambda p: p @ rot.T + org  # noqa: E731
    centres3 = np.column_stack([centres, np.zeros(len(centres))])
    return SyntheticConnection(
        points=to_enu(pts),
        hole_centres=to_enu(centres3),
        missing=is_missing,
        plate_origin=org,
        plate_rotation=rot,
        bolt=bolt,
        rows=rows,
        cols=cols,
        pitch_m=pitch_m,
        plate_size_m=(width, height, thickness_m),
        noise_sigma_m=noise_sigma_m,
        extra={"spacing_m": spacing},
    )


def benchmark_connection(*, n_points: int = BENCHMARK_POINTS_DENSE, intact: bool = False, seed: int = 0, noise_sigma_m: float = 0.0005) -> SyntheticConnection:
    """The seed-000 benchmark: 35 bolts (5 x 7, M20, 80 mm pitch), one missing (row 2, col 4) unless intact."""
    return sample_connection(
        rows=5, cols=7, pitch_m=(0.080, 0.080), bolt=M20, missing=None if intact else [2 * 7 + 4],
        n_points=n_points, noise_sigma_m=noise_sigma_m, seed=seed,
    )


def random_connection(seed: int) -> SyntheticConnection:
    """A random connection: 1-3 missing, grid 2-6 x 2-8, pitch 75-100 mm, noise <= 1 mm, density 20-100 %."""
    rng = np.random.default_rng(10_000 + seed)
    rows, cols = int(rng.integers(2, 7)), int(rng.integers(2, 9))
    while rows * cols < 4:
        rows, cols = int(rng.integers(2, 7)), int(rng.integers(2, 9))
    n_bolts = rows * cols
    n_missing = int(rng.integers(1, 4))
    bolt = BOLT_SPECS[int(rng.integers(0, 3))]
    pitch = float(rng.uniform(0.075, 0.100))
    pitch_y = pitch if rng.random() < 0.5 else float(rng.uniform(0.075, 0.100))
    density = float(rng.uniform(0.2, 1.0))
    noise = float(rng.uniform(0.0, 0.001))
    n_points = int(round(density * BENCHMARK_POINTS_DENSE * n_bolts / 35))
    conn = sample_connection(
        rows=rows, cols=cols, pitch_m=(pitch, pitch_y), edge_m=float(rng.uniform(0.040, 0.055)),
        thickness_m=float(rng.uniform(0.010, 0.025)), bolt=bolt, proud_m=float(rng.uniform(0.013, 0.015)),
        missing=rng.choice(n_bolts, n_missing, replace=False), n_points=n_points, noise_sigma_m=noise,
        seed=seed,
    )
    conn.extra.update(density=density)
    return conn
