"""Point-cloud pre-processing of one connection (seed 000 §3.2). All lengths are metres.

Steps: statistical outlier removal, a RANSAC plane fit of the plate's front face, the split of the cloud by
height above that plane into layers, a crop to the plate, optional voxel downsampling.

Layers, by signed height h above the fitted front-face plane (normal pointing out of the plate, towards the
camera side, i.e. towards the bolt heads):
- *plate layer*: |h| <= band, the front face of the plate (and the visible rim of each hole);
- *proud layer*: h > band, what stands proud of the plate: washers, bolt heads and nuts;
- *behind*: h < -band, the member the plate is bolted to, seen through a hole or beyond the plate's edges.

A present bolt's head and washer stand proud and, projected onto the plane, fill its hole; a missing bolt
leaves a void. The *front layer* (plate + proud) projected onto the plane is what the 2D Alpha complex sees.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree


class PointCloudError(ValueError):
    """Input that cannot be analysed; the message names the connection."""

    def __init__(self, connection_id: str, reason: str, *, kind: str = "invalid") -> None:
        super().__init__(f"connection {connection_id!r}: {reason}")
        self.connection_id = connection_id
        self.reason = reason
        self.kind = kind  # "too_few_points", "no_plane" or "invalid" (empty, non-finite, unreadable)


def validate_points(points: np.ndarray, *, connection_id: str = "", min_points: int = 200) -> np.ndarray:
    """Return ``points`` as a float64 (N, 3) array or raise :class:`PointCloudError` naming the connection."""
    arr = np.asarray(points)
    if arr.ndim != 2 or arr.shape[1] < 3:
        raise PointCloudError(connection_id, f"expected an (N, 3) array of points, got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise PointCloudError(connection_id, "no points (the region is empty)", kind="too_few_points")
    arr = np.asarray(arr[:, :3], dtype=np.float64)
    finite = np.isfinite(arr).all(axis=1)
    if not finite.all():
        raise PointCloudError(connection_id, f"{int((~finite).sum())} of {len(arr)} points are not finite (NaN or inf)")
    if arr.shape[0] < min_points:
        raise PointCloudError(connection_id, f"too few points: {arr.shape[0]} < {min_points} needed for a connection",
                              kind="too_few_points")
    return arr


def statistical_outlier_mask(points: np.ndarray, *, k: int = 12, std_ratio: float = 6.0) -> np.ndarray:
    """Inlier mask: mean distance to the k nearest neighbours within median + std_ratio * robust std."""
    k = min(k, len(points) - 1)
    d, _ = cKDTree(points).query(points, k=k + 1)
    mean_d = d[:, 1:].mean(axis=1)
    # Median/MAD instead of mean/std: the outliers themselves must not inflate the cut.
    med = np.median(mean_d)
    mad = 1.4826 * np.median(np.abs(mean_d - med)) + 1e-12
    return mean_d <= med + std_ratio * mad


@dataclass(frozen=True)
class Plane:
    """A plane n . x = d with unit normal n; (u, v) span it; origin is a point on it (metres)."""

    normal: np.ndarray
    origin: np.ndarray
    u: np.ndarray
    v: np.ndarray
    residual_sigma_m: float

    def height(self, points: np.ndarray) -> np.ndarray:
        """Signed height above the plane along the normal (metres)."""
        return (points - self.origin) @ self.normal

    def to_plane(self, points: np.ndarray) -> np.ndarray:
        """In-plane coordinates (u, v) of the points' orthogonal projections (metres)."""
        rel = points - self.origin
        return np.column_stack([rel @ self.u, rel @ self.v])

    def to_world(self, uv: np.ndarray, h: np.ndarray | float = 0.0) -> np.ndarray:
        """World (ENU) coordinates of plane coordinates (u, v) at height h (metres)."""
        uv = np.atleast_2d(uv)
        return self.origin + uv[:, :1] * self.u + uv[:, 1:2] * self.v + np.reshape(h, (-1, 1)) * self.normal


def _refine(points: np.ndarray, inl: np.ndarray, threshold_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Least-squares plane of the inliers, twice with a residual-scaled threshold: (centre, normal, inliers)."""
    for _ in range(2):
        c = points[inl].mean(axis=0)
        _, _, vt = np.linalg.svd(points[inl] - c, full_matrices=False)
        normal = vt[2]
        res = (points - c) @ normal
        sigma = 1.4826 * float(np.median(np.abs(res[inl])))
        inl = np.abs(res) < max(threshold_m, 4 * sigma)
    c = points[inl].mean(axis=0)
    _, _, vt = np.linalg.svd(points[inl] - c, full_matrices=False)
    return c, vt[2], inl


def _fill(uv: np.ndarray, cell_m: float) -> tuple[float, float]:
    """(area of the convex hull, fraction of it covered by occupied cells of side ``cell_m``) of 2D points."""
    from scipy.spatial import ConvexHull, QhullError

    if len(uv) < 10:
        return 0.0, 0.0
    try:
        area = float(ConvexHull(uv).volume)
    except QhullError:
        return 0.0, 0.0
    cells = len(np.unique(np.floor(uv / cell_m).astype(np.int64), axis=0))
    return area, min(cells * cell_m**2 / max(area, 1e-12), 1.0)


def parallel_sheets(
    points: np.ndarray, centre: np.ndarray, normal: np.ndarray, inliers: np.ndarray, *,
    min_offset_m: float = 0.008, max_offset_m: float = 0.1, cell_m: float = 0.01,
) -> list[tuple[float, np.ndarray]]:
    """Other plate-sized sheets parallel to a fitted plane: (height, mask) each, nearest first.

    A twin or photogrammetry region often holds several parallel layers: the cover plate on the far face of a
    web splice, the member behind a plate, the inner plates of a flange splice. A sheet is a 5 mm height slab,
    at least ``min_offset_m`` off the plane, whose points fill their own convex hull (>= 65 % of it in occupied
    ``cell_m`` cells, where bolt heads and nuts, separate discs, fill far less) over at least a quarter of
    the plane's hull area, with at least a fifth as many points as the plane.
    """
    u = np.linalg.svd(points[inliers] - centre, full_matrices=False)[2][0]
    v = np.cross(normal, u)
    rel = points - centre
    h, uv = rel @ normal, np.column_stack([rel @ u, rel @ v])
    plane_area, _ = _fill(uv[inliers], cell_m)
    n_plane = int(inliers.sum())
    edges = np.arange(-max_offset_m, max_offset_m + 1e-9, 0.001)
    counts, _ = np.histogram(h, edges)
    win = np.convolve(counts, np.ones(5, int), mode="same")  # points within +-2.5 mm of each bin centre
    mid = 0.5 * (edges[:-1] + edges[1:])
    out: list[tuple[float, np.ndarray]] = []
    order = np.argsort(-win)
    taken = np.zeros(len(mid), bool)
    for k in order:
        if win[k] < max(n_plane // 5, 50):
            break
        if taken[k] or abs(mid[k]) < min_offset_m:
            continue
        taken[max(k - 10, 0): k + 11] = True  # one sheet per 1 cm of height
        m = np.abs(h - mid[k]) <= 0.0025
        area, fill = _fill(uv[m], cell_m)
        if fill >= 0.65 and area >= 0.25 * plane_area:
            out.append((float(mid[k]), m))
    return sorted(out, key=lambda t: abs(t[0]))


def fit_plane_ransac(
    points: np.ndarray, *, threshold_m: float = 0.003, iterations: int = 200, seed: int = 0,
    normal_hint: np.ndarray | None = None,
) -> tuple[Plane, np.ndarray]:
    """RANSAC plane of the plate's front face; returns it and its inlier mask.

    Layer selection: when the region holds other parallel plate-sized sheets (see :func:`parallel_sheets`),
    the front face is the outermost sheet: the one furthest along ``normal_hint`` (the plate normal pointing
    away from the member, when the caller knows it), else the dominant plane if the other sheets all lie on
    one side of it. The normal then points away from the other sheets. With a single sheet the normal is
    oriented so that what stands close in front of the plate (washers and heads, up to 30 mm) outweighs what
    lies close behind it; the hint does not override that, so a plate seen only from its nut side is analysed
    from that side.
    """
    rng = np.random.default_rng(seed)
    n = len(points)
    sample = points if n <= 4000 else points[rng.choice(n, 4000, replace=False)]
    tri = sample[rng.integers(0, len(sample), size=(iterations, 3))]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12
    normals = normals[ok] / norms[ok, None]
    offsets = np.einsum("ij,ij->i", normals, tri[ok, 0])
    # Score all hypotheses at once on the subsample: inlier counts.
    dist = np.abs(sample @ normals.T - offsets[None, :])
    score = (dist < threshold_m).sum(axis=0)
    if normal_hint is not None and np.linalg.norm(normal_hint) > 0:
        # The caller knows the plate's normal: only planes within 30 degrees of it (a plate edge strip or a
        # perpendicular member is not the plate), unless none is.
        hint = np.asarray(normal_hint, float) / np.linalg.norm(normal_hint)
        aligned = np.abs(normals @ hint) >= np.cos(np.radians(30.0))
        if aligned.any():
            score = np.where(aligned, score, -1)
    best = int(np.argmax(score))
    inl = np.abs(points @ normals[best] - offsets[best]) < threshold_m
    c, normal, inl = _refine(points, inl, threshold_m)
    sheets = parallel_sheets(points, c, normal, inl)
    oriented = False
    if sheets:
        stack = [inl] + [m for _, m in sheets]  # the dominant plane first, then the other sheets
        heights = np.array([0.0] + [t for t, _ in sheets])
        hint = None if normal_hint is None else np.asarray(normal_hint, float)
        if hint is not None and abs(hint @ normal) > 0.5 * np.linalg.norm(hint) > 0:
            k = int(np.argmax(np.sign(hint @ normal) * heights))  # the outermost sheet along the hint
        elif (heights > 0).any() and (heights < 0).any():
            # The dominant plane lies between other sheets: the outer sheet with more points.
            hi, lo = int(np.argmax(heights)), int(np.argmin(heights))
            k = hi if stack[hi].sum() >= stack[lo].sum() else lo
        else:
            k = 0
        if k > 0:
            c, normal, inl = _refine(points, stack[k], threshold_m)
        # The normal points away from the rest of the stack (the member and the far layers lie behind).
        others = np.array([(points[m].mean(axis=0) - c) @ normal for j, m in enumerate(stack) if j != k])
        if (others > 0).sum() > (others < 0).sum():
            normal = -normal
        oriented = True
    u = np.linalg.svd(points[inl] - c, full_matrices=False)[2][0]
    h = (points - c) @ normal
    # Bolt heads stand proud on the camera side. Count what stands well off the plane *inside* the plate:
    # the plate's own edges (up to its thickness deep, all along its perimeter) and the member seen through
    # holes lie behind; washers and heads in front, and outweigh the backing seen through a missing hole.
    rel = points - c
    a, b = rel @ u, rel @ np.cross(normal, u)
    lo_a, hi_a = np.percentile(a[inl], [1, 99])
    lo_b, hi_b = np.percentile(b[inl], [1, 99])
    inner = (a > lo_a + 0.015) & (a < hi_a - 0.015) & (b > lo_b + 0.015) & (b < hi_b - 0.015)
    # Only what is close: a nut side or a member 30 mm or more behind must not outweigh the heads.
    near = np.abs(h) < 0.03
    if not oriented and np.sum(inner & near & (h > 0.006)) < np.sum(inner & near & (h < -0.006)):
        normal = -normal
    v = np.cross(normal, u)
    sigma = 1.4826 * float(np.median(np.abs((points[inl] - c) @ normal)))
    return Plane(normal=normal, origin=c, u=u, v=v, residual_sigma_m=sigma), inl


def plate_band_m(plane: Plane, *, min_band_m: float = 0.0025, max_band_m: float = 0.006) -> float:
    """Half-thickness of the plate layer: 4 residual sigmas, clipped to [min_band_m, max_band_m]."""
    return float(np.clip(4.0 * plane.residual_sigma_m, min_band_m, max_band_m))


def voxel_downsample(points: np.ndarray, voxel_m: float) -> np.ndarray:
    """One point per occupied voxel of side ``voxel_m`` (the centroid of its points)."""
    if voxel_m <= 0:
        return points
    keys = np.floor((points - points.min(axis=0)) / voxel_m).astype(np.int64)
    _, inv, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    out = np.zeros((len(counts), 3))
    np.add.at(out, inv, points)
    return out / counts[:, None]


def voxel_for_max_points(points: np.ndarray, max_points: int) -> float:
    """A voxel side (metres) that brings a roughly planar cloud to about ``max_points`` points; 0 if not needed."""
    if len(points) <= max_points:
        return 0.0
    ext = np.ptp(points, axis=0)
    area = np.prod(np.sort(ext)[1:])  # the two largest extents span the plate
    return float(np.sqrt(area / max_points))


@dataclass
class PreparedConnection:
    """A connection after pre-processing: the plane, layers and projected coordinates (metres)."""

    points: np.ndarray  # (N, 3) cleaned and cropped, world frame
    plane: Plane
    height_m: np.ndarray  # (N,) signed height above the plane
    band_m: float
    uv: np.ndarray  # (N, 2) in-plane coordinates
    n_input: int
    n_outliers: int

    @property
    def plate_mask(self) -> np.ndarray:
        """Points of the plate layer, |h| <= band."""
        return np.abs(self.height_m) <= self.band_m

    @property
    def proud_mask(self) -> np.ndarray:
        """Points standing proud of the plate (washers, heads, nuts), h > band."""
        return self.height_m > self.band_m

    @property
    def front_mask(self) -> np.ndarray:
        """Plate layer and proud layer: what a 2D projection must see (h >= -band)."""
        return self.height_m >= -self.band_m

    @property
    def spacing_m(self) -> float:
        """Mean in-plane point spacing of the front layer: sqrt(area / count) over the plate (metres)."""
        uv = self.uv[self.front_mask]
        lo, hi = np.percentile(uv, [0.5, 99.5], axis=0)
        return float(np.sqrt(np.prod(np.maximum(hi - lo, 1e-6)) / max(len(uv), 1)))


def prepare_connection(
    points: np.ndarray,
    *,
    connection_id: str = "",
    min_points: int = 200,
    max_points: int = 200_000,
    voxel_m: float = 0.0,
    ransac_threshold_m: float = 0.003,
    ransac_iterations: int = 200,
    outlier_k: int = 12,
    outlier_std_ratio: float = 6.0,
    band_m: float | None = None,
    max_proud_m: float = 0.12,
    seed: int = 0,
    normal_hint: np.ndarray | None = None,
) -> PreparedConnection:
    """Validate, clean, fit the plate plane, crop to the plate and split by height (metres throughout).

    Clouds above ``max_points`` are voxel-downsampled to about that many points so that memory per
    connection stays bounded whatever the input density. ``band_m`` overrides the plate layer's half thickness
    (default: 4 plane-residual sigmas, clipped to 2.5-6 mm). ``normal_hint`` (the plate normal pointing away
    from the member, e.g. a region's ``plate_normal``) picks the front face among parallel sheets.
    """
    pts = validate_points(points, connection_id=connection_id, min_points=min_points)
    n_input = len(pts)
    vox = max(voxel_m, voxel_for_max_points(pts, max_points))
    if vox > 0:
        pts = voxel_downsample(pts, vox)
    keep = statistical_outlier_mask(pts, k=outlier_k, std_ratio=outlier_std_ratio)
    n_out = int((~keep).sum())
    pts = pts[keep]
    if len(pts) < min_points:
        raise PointCloudError(connection_id, f"too few points after outlier removal: {len(pts)} < {min_points}",
                              kind="too_few_points")
    plane, inliers = fit_plane_ransac(pts, threshold_m=ransac_threshold_m, iterations=ransac_iterations, seed=seed,
                                      normal_hint=normal_hint)
    if inliers.sum() < min_points // 2:
        raise PointCloudError(connection_id, "no plate plane found (too few coplanar points)", kind="no_plane")
    band = plate_band_m(plane) if band_m is None else float(band_m)
    h = plane.height(pts)
    uv = plane.to_plane(pts)
    # Crop to the plate: the in-plane extent of the plate layer, and heights a bolt head can reach.
    plate_uv = uv[np.abs(h) <= band]
    lo, hi = np.percentile(plate_uv, [0.2, 99.8], axis=0)
    margin = 0.01
    inside = (
        (uv[:, 0] >= lo[0] - margin) & (uv[:, 0] <= hi[0] + margin)
        & (uv[:, 1] >= lo[1] - margin) & (uv[:, 1] <= hi[1] + margin)
        & (h <= max_proud_m) & (h >= -0.1)
    )
    return PreparedConnection(
        points=pts[inside], plane=plane, height_m=h[inside], band_m=band, uv=uv[inside],
        n_input=n_input, n_outliers=n_out,
    )
