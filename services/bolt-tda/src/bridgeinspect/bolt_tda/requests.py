"""FindMissingBolts requests to library inputs: request-specific validation, analysis options, and the
connection regions (user or mapper boxes, boxes around located bolts, or an automatic split of the cloud).

Units: the contract speaks millimetres and bits; the library metres and nats (Th_nats = Th_bits x ln 2).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, replace
from pathlib import PurePosixPath
from typing import Any

import numpy as np
from google.protobuf import json_format

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as pb
from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.validation import Violations

from .connections import AnalysisOptions, split_into_plates

MM = 1e-3
DEFAULT_HOLE_DIAMETER_MM = (22.0, 26.0)  # M20 with ISO 273 fine clearance .. M24 with fine clearance
DEFAULT_CROP_MARGIN_MM = 20.0
BOLT_BOX_PAD_M = 0.06  # around located bolt centres: an edge distance (>= 1.2 d0) plus a washer radius
AUTO_SPLIT_VOXEL_M = 0.03
AUTO_SPLIT_MIN_POINTS = 1000
COMPLEX_NAMES = {
    pb.COMPLEX_MODE_UNSPECIFIED: ("alpha2d", ()),
    pb.COMPLEX_MODE_ALPHA_2D: ("alpha2d", ()),
    pb.COMPLEX_MODE_ALPHA_3D: ("alpha3d", ()),
    pb.COMPLEX_MODE_BOTH: ("alpha2d", ("alpha3d",)),
    pb.COMPLEX_MODE_RIPS: ("rips", ()),
}
COMPLEX_MODES = {"alpha2d": pb.COMPLEX_MODE_ALPHA_2D, "alpha3d": pb.COMPLEX_MODE_ALPHA_3D, "rips": pb.COMPLEX_MODE_RIPS}
_CLOUD_SUFFIXES = {".ply", ".las", ".laz", ".pcd", ".xyz", ".txt", ".csv", ".pts"}
_MEDIA_SUFFIXES = {
    "application/vnd.ply": ".ply", "application/ply": ".ply", "application/vnd.las": ".las",
    "application/vnd.laszip": ".laz", "application/x-pcd": ".pcd", "text/plain": ".xyz", "text/csv": ".csv",
}


# -- validation ---------------------------------------------------------------------------------------------
def check_find_missing_bolts(req: pb.FindMissingBoltsRequest, v: Violations) -> None:
    """Request-specific rules (the contract-level ones, REQUIRED and finite numbers, are checked by core)."""
    if req.HasField("point_cloud") and not req.point_cloud.key:
        v.add("point_cloud.key", "is required: the object key of the point cloud in the artifact store")
    if req.HasField("located_objects") and not req.located_objects.key:
        v.add("located_objects.key", "is required when located_objects is set")
    if req.HasField("georeference"):
        o = req.georeference.origin
        v.check(-90 <= o.latitude_deg <= 90, "georeference.origin.latitude_deg", "must be in [-90, 90]")
        v.check(-180 <= o.longitude_deg <= 180, "georeference.origin.longitude_deg", "must be in [-180, 180]")
    bolt_connections = {b.connection_id for b in req.bolts if b.connection_id}
    bolt_ids = {b.object_id for b in req.bolts}
    seen: set[str] = set()
    for i, c in enumerate(req.connections):
        f = f"connections[{i}]"
        if not c.connection_id:
            v.add(f"{f}.connection_id", "is required")
        elif c.connection_id in seen:
            v.add(f"{f}.connection_id", f"{c.connection_id!r} is given twice; connection ids must be unique")
        seen.add(c.connection_id)
        if c.HasField("region"):
            h = c.region.half_extents_m
            if not (h.x > 0 and h.y > 0 and h.z > 0):
                v.add(f"{f}.region.half_extents_m", "every half extent must be > 0 metres")
            if c.region.HasField("rotation"):
                q = c.region.rotation
                if not any((q.w, q.x, q.y, q.z)):
                    v.add(f"{f}.region.rotation", "must be a unit quaternion (all zero given)")
        elif not (c.connection_id in bolt_connections or set(c.bolt_object_ids) & bolt_ids):
            v.add(f"{f}.region", "is required unless located bolts of the connection are given in bolts")
        if c.bolt_diameter_mm < 0:
            v.add(f"{f}.bolt_diameter_mm", "must be >= 0")
    o = req.options
    p, ident, rob = o.preprocess, o.identification, o.robustness
    for name in ("outlier_neighbors", "plane_iterations", "min_points"):
        v.check(getattr(p, name) >= 0, f"options.preprocess.{name}", "must be >= 0")
    for name in ("outlier_std_ratio", "plane_distance_mm", "crop_margin_mm", "plate_layer_half_thickness_mm",
                 "proud_height_mm", "voxel_size_mm"):
        v.check(getattr(p, name) >= 0, f"options.preprocess.{name}", "must be >= 0")
    if p.outlier_neighbors == 1:
        v.add("options.preprocess.outlier_neighbors", "must be 0 (default) or at least 2")
    if ident.complex not in COMPLEX_NAMES:
        v.add("options.identification.complex", f"unknown ComplexMode {ident.complex}")
    for name in ("min_alpha_mm", "max_alpha_mm", "entropy_threshold", "min_persistence_mm",
                 "expected_hole_diameter_min_mm", "expected_hole_diameter_max_mm", "grid_tolerance_mm"):
        v.check(getattr(ident, name) >= 0, f"options.identification.{name}", "must be >= 0")
    v.check(ident.min_present_bolts >= 0, "options.identification.min_present_bolts", "must be >= 0")
    v.check(0 <= ident.min_site_occupancy <= 1, "options.identification.min_site_occupancy", "must be in [0, 1]")
    if ident.max_alpha_mm > 0 and ident.min_alpha_mm >= ident.max_alpha_mm:
        v.add("options.identification.min_alpha_mm", "must be below max_alpha_mm")
    lo = ident.expected_hole_diameter_min_mm or DEFAULT_HOLE_DIAMETER_MM[0]
    hi = ident.expected_hole_diameter_max_mm or DEFAULT_HOLE_DIAMETER_MM[1]
    if (ident.expected_hole_diameter_min_mm or ident.expected_hole_diameter_max_mm) and lo > hi:
        v.add("options.identification.expected_hole_diameter_min_mm",
              f"the expected hole diameter range is empty: min {lo:g} mm > max {hi:g} mm")
    if ident.entropy_threshold > 1 / (math.e * math.log(2)):
        v.add("options.identification.entropy_threshold",
              "must be at most 1/(e ln 2) = 0.531 bits, the largest value of -p log2 p")
    for i, fr in enumerate(rob.subsample_fractions):
        v.check(0 < fr <= 1, f"options.robustness.subsample_fractions[{i}]", "must be in (0, 1]")
    for i, s in enumerate(rob.noise_sigmas_mm):
        v.check(s >= 0, f"options.robustness.noise_sigmas_mm[{i}]", "must be >= 0")
    v.check(rob.repeats >= 0, "options.robustness.repeats", "must be >= 0")
    v.check(o.workers >= 0, "options.workers", "must be >= 0 (0: one per CPU core)")
    v.check(o.max_memory_per_connection_bytes >= 0, "options.max_memory_per_connection_bytes", "must be >= 0")
    if 0 < o.max_memory_per_connection_bytes < 64 * 2**20:
        v.add("options.max_memory_per_connection_bytes", "must be 0 (1 GiB) or at least 64 MiB")


# -- options ------------------------------------------------------------------------------------------------
# Evidence of a bolted connection a missing bolt needs (present bolts on the grid, share of sites they fill):
# a connection the request names is declared one, so a single present bolt anchors its grid; a plate of the
# automatic split must show a grid its bolts define (a grid fitted to voids in stonework is mostly empty).
DECLARED_EVIDENCE = (1, 0.0)
AUTO_SPLIT_EVIDENCE = (3, 0.5)


def analysis_options(req: pb.FindMissingBoltsRequest) -> AnalysisOptions:
    """Library options from the request; a zero field keeps the library's calibrated default (README)."""
    p, ident = req.options.preprocess, req.options.identification
    complex_name, compare = COMPLEX_NAMES.get(ident.complex, ("alpha2d", ()))
    lo = ident.expected_hole_diameter_min_mm or DEFAULT_HOLE_DIAMETER_MM[0]
    hi = ident.expected_hole_diameter_max_mm or DEFAULT_HOLE_DIAMETER_MM[1]
    opts = AnalysisOptions(
        complex=complex_name,
        compare_complexes=compare,
        hole_diameter_range_m=(lo * MM, hi * MM),
        max_scale_m=ident.max_alpha_mm * MM if ident.max_alpha_mm > 0 else None,
        min_scale_m=ident.min_alpha_mm * MM,
        entropy_threshold=ident.entropy_threshold * math.log(2) if ident.entropy_threshold > 0 else None,
        min_persistence_m=ident.min_persistence_mm * MM,
    )
    changes: dict[str, Any] = {"min_present_bolts": ident.min_present_bolts or DECLARED_EVIDENCE[0],
                                  "min_site_occupancy": ident.min_site_occupancy or DECLARED_EVIDENCE[1]}
    if ident.grid_tolerance_mm > 0:
        changes["grid_tol_m"] = ident.grid_tolerance_mm * MM
    if p.outlier_neighbors > 0:
        changes["outlier_k"] = p.outlier_neighbors
    if p.outlier_std_ratio > 0:
        changes["outlier_std_ratio"] = p.outlier_std_ratio
    if p.plane_distance_mm > 0:
        changes["ransac_threshold_m"] = p.plane_distance_mm * MM
    if p.plane_iterations > 0:
        changes["ransac_iterations"] = p.plane_iterations
    if p.plate_layer_half_thickness_mm > 0:
        changes["band_m"] = p.plate_layer_half_thickness_mm * MM
    if p.proud_height_mm > 0:
        changes["proud_min_m"] = p.proud_height_mm * MM
    if p.voxel_size_mm > 0:
        changes["voxel_m"] = p.voxel_size_mm * MM
    if p.min_points > 0:
        changes["min_points"] = p.min_points
    return replace(opts, **changes) if changes else opts


def connection_options(base: AnalysisOptions, req: pb.FindMissingBoltsRequest,
                       region: domain_pb2.ConnectionRegion | None) -> AnalysisOptions:
    """Per-connection options: a known bolt diameter d sets the hole range to (d + 1, d + 4) mm unless given;
    the region's ``plate_normal`` (away from the member) picks the plate's front face among parallel sheets."""
    ident = req.options.identification
    if region is None:  # a plate of the automatic split: nothing declares it a connection
        return replace(base, min_present_bolts=ident.min_present_bolts or AUTO_SPLIT_EVIDENCE[0],
                       min_site_occupancy=ident.min_site_occupancy or AUTO_SPLIT_EVIDENCE[1])
    changes: dict[str, Any] = {}
    n = region.plate_normal
    if region.HasField("plate_normal") and math.isfinite(n.x + n.y + n.z) and (n.x, n.y, n.z) != (0.0, 0.0, 0.0):
        changes["plate_normal_hint"] = (n.x, n.y, n.z)
    if region.bolt_diameter_mm > 0:
        d = region.bolt_diameter_mm
        lo = ident.expected_hole_diameter_min_mm or d + 1.0
        hi = ident.expected_hole_diameter_max_mm or d + 4.0
        changes["hole_diameter_range_m"] = (lo * MM, max(lo, hi) * MM)
    return replace(base, **changes) if changes else base


# -- regions ------------------------------------------------------------------------------------------------
@dataclass
class Region:
    """One connection to analyse: its id, the points inside its box (ENU metres) and what the request said."""

    connection_id: str
    points: np.ndarray
    source: domain_pb2.ConnectionRegion | None = None

    @property
    def element_id(self) -> str:
        return self.source.element_id if self.source is not None else ""


def _rotation(q: common_pb2.Quaternion) -> np.ndarray:
    """Box axes -> ENU from a Hamilton quaternion (scalar first); an unset (all-zero) one is the identity."""
    w, x, y, z = q.w, q.x, q.y, q.z
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n == 0:
        return np.eye(3)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def crop_oriented_box(points: np.ndarray, box: common_pb2.BoundingBox3D, margin_m: float) -> np.ndarray:
    """Points inside an oriented ENU box grown by ``margin_m`` on every side."""
    c = np.array([box.centre.x, box.centre.y, box.centre.z])
    half = np.array([box.half_extents_m.x, box.half_extents_m.y, box.half_extents_m.z]) + margin_m
    local = (points - c) @ _rotation(box.rotation)
    return points[np.all(np.abs(local) <= half, axis=1)]


def _bolt_box(points: np.ndarray, centres: np.ndarray, margin_m: float) -> np.ndarray:
    lo = centres.min(axis=0) - BOLT_BOX_PAD_M - margin_m
    hi = centres.max(axis=0) + BOLT_BOX_PAD_M + margin_m
    return points[np.all((points >= lo) & (points <= hi), axis=1)]


def located_objects_from_json(data: bytes) -> tuple[list[domain_pb2.ConnectionRegion], list[domain_pb2.LocatedObject]]:
    """The mapper's located-objects JSON: protobuf JSON with "connections" (ConnectionRegion) and "objects"
    (LocatedObject) lists, as in LocateObjectsResponse. Raises ValueError when it is not that."""
    doc = json.loads(data)
    if not isinstance(doc, dict):
        raise ValueError("expected a JSON object with 'connections' and 'objects'")
    regions = [json_format.ParseDict(c, domain_pb2.ConnectionRegion(), ignore_unknown_fields=True)
               for c in doc.get("connections", [])]
    objects = [json_format.ParseDict(o, domain_pb2.LocatedObject(), ignore_unknown_fields=True)
               for o in doc.get("objects", [])]
    return regions, objects


def build_regions(
    points: np.ndarray,
    connections: list[domain_pb2.ConnectionRegion],
    bolts: list[domain_pb2.LocatedObject],
    *,
    crop_margin_mm: float = 0.0,
) -> tuple[list[Region], bool]:
    """Regions in request order; with no connections, the cloud split into plates ("auto-000", ...).

    Returns the regions and whether they were split automatically. A region whose box holds no points is kept
    (it is reported as a connection with too few points).
    """
    margin = (crop_margin_mm or DEFAULT_CROP_MARGIN_MM) * MM
    if not connections:
        parts = split_into_plates(points, voxel_m=AUTO_SPLIT_VOXEL_M, min_points=AUTO_SPLIT_MIN_POINTS)
        return [Region(f"auto-{k:03d}", points[idx]) for k, idx in enumerate(parts)], True
    by_connection: dict[str, list[np.ndarray]] = {}
    by_id = {b.object_id: b for b in bolts}
    for b in bolts:
        if b.connection_id:
            by_connection.setdefault(b.connection_id, []).append(
                np.array([b.centre_enu.x, b.centre_enu.y, b.centre_enu.z]))
    out = []
    for c in connections:
        if c.HasField("region"):
            pts = crop_oriented_box(points, c.region, margin)
        else:
            centres = list(by_connection.get(c.connection_id, []))
            centres += [np.array([by_id[i].centre_enu.x, by_id[i].centre_enu.y, by_id[i].centre_enu.z])
                        for i in c.bolt_object_ids if i in by_id and by_id[i].connection_id != c.connection_id]
            pts = _bolt_box(points, np.array(centres), margin) if centres else points[:0]
        out.append(Region(c.connection_id, pts, c))
    return out, False


def cloud_suffix(ref: common_pb2.ArtifactRef) -> str:
    """The file suffix to read an artifact with: from its key, else its media type, else PLY."""
    suffix = PurePosixPath(ref.key).suffix.lower()
    if suffix in _CLOUD_SUFFIXES:
        return suffix
    return _MEDIA_SUFFIXES.get(ref.media_type.lower(), ".ply")


def safe_name(connection_id: str) -> str:
    """A connection id as one artifact path segment."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", connection_id).strip("._") or "connection"
