"""SegmentComponents' request rules and defaults: the request checked field by field, the options turned into
the recogniser's parameters (each default applied here once), the stored cloud and ground truth read."""

from __future__ import annotations

import json
from dataclasses import dataclass

import grpc
import numpy as np
from scipy.spatial import cKDTree

from bridgeinspect.common.v1 import domain_pb2
from bridgeinspect.core.errors import FieldViolation, ServiceError, bad_field
from bridgeinspect.core.validation import Violations
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

from .recognition import RecognitionParams
from .regiongrowing import GrowParams
from .requests import _check_ref
from .scmodel import BUILTIN, ModelError, SCModel
from .segmentation_eval import Truth, truth_from_twin
from .supervoxels import SupervoxelParams
from .surface import SurfaceError, read_ply

SERVICE = "mapper"
METHODS = {pb.SEGMENTATION_METHOD_UNSPECIFIED: pb.SEGMENTATION_METHOD_SC_TRANSFORMER,
           pb.SEGMENTATION_METHOD_SC_TRANSFORMER: pb.SEGMENTATION_METHOD_SC_TRANSFORMER,
           pb.SEGMENTATION_METHOD_REGION_GROWING: pb.SEGMENTATION_METHOD_REGION_GROWING}
WEIGHTS = ("weight_spatial", "weight_normal", "weight_density", "weight_response", "weight_color")
MAX_POINTS = 30_000_000
GT_MATCH_M = 0.05  # a ground-truth point farther than this from every cloud point labels nothing


def method(req: pb.SegmentComponentsRequest) -> pb.SegmentationMethod:
    return METHODS.get(req.options.method, req.options.method)


def check_segment_components(req: pb.SegmentComponentsRequest, v: Violations) -> None:
    """SegmentComponents' own rules (REQUIRED fields and finite numbers are core's)."""
    o, s = req.options, req.options.supervoxels
    if req.HasField("point_cloud"):
        _check_ref(v, req.point_cloud, "point_cloud")
    if o.method not in METHODS:
        v.add("options.method", f"unknown SegmentationMethod {o.method}")
    for name in WEIGHTS:
        val = getattr(s, name)
        v.check(0.0 <= val <= 1.0, f"options.supervoxels.{name}", f"must be in [0, 1] (got {val:g}; 0: the default)")
    v.check(0.0 <= s.similarity_threshold < 1.0, "options.supervoxels.similarity_threshold",
            f"must be in [0, 1) (got {s.similarity_threshold:g}; 0: 0.6)")
    v.check(0.0 <= s.voxel_size_m <= 1.0, "options.supervoxels.voxel_size_m", "must be in [0, 1] m (0: 0.02 m)")
    v.check(0.0 <= s.seed_resolution_m <= 5.0, "options.supervoxels.seed_resolution_m", "must be in [0, 5] m (0: 0.15 m)")
    if s.seed_resolution_m and s.seed_resolution_m < supervoxel_params(s).voxel_size_m:
        v.add("options.supervoxels.seed_resolution_m", "must be at least the voxel size")
    v.check(0 <= s.normal_neighbors <= 200, "options.supervoxels.normal_neighbors", "must be in [0, 200] (0: 20)")
    v.check(0.0 <= s.density_radius_m <= 2.0, "options.supervoxels.density_radius_m", "must be in [0, 2] m (0: 0.05 m)")
    v.check(o.graph_radius_m >= 0, "options.graph_radius_m", "must be >= 0 (0: the model's recipe)")
    v.check(0.0 <= o.confidence_threshold <= 1.0, "options.confidence_threshold", "must be in [0, 1] (0: 0.5)")
    v.check(0.0 <= o.nms_iou_threshold <= 1.0, "options.nms_iou_threshold", "must be in (0, 1] (0: 0.6)")
    v.check(o.min_instance_points >= 0, "options.min_instance_points", "must be >= 0 (0: 50)")
    v.check(0.0 <= o.downsample_voxel_m <= 1.0, "options.downsample_voxel_m", "must be in [0, 1] m (0: none)")
    for i, t in enumerate(o.types):
        if t == domain_pb2.COMPONENT_TYPE_UNSPECIFIED or t not in domain_pb2.ComponentType.values():
            v.add(f"options.types[{i}]", f"must be a known ComponentType other than UNSPECIFIED (got {t})")
    if req.HasField("ground_truth"):
        _check_ref(v, req.ground_truth, "ground_truth")
        if not req.HasField("ground_truth_labels"):
            v.add("ground_truth_labels", "is required with ground_truth (the legend maps its element ids to types)")
    if req.HasField("structural_response"):
        v.add("structural_response", "is not read yet: the response feature (seed 001 eq. 9-10) needs a FE field "
              "format nobody produces here; leave it out (weight_response is then 0)")


def check_method_runs(req: pb.SegmentComponentsRequest) -> None:
    """FAILED_PRECONDITION when the SC-Transformer is asked for without weights and no model is bundled (an
    installation without the models folder): never a silent fallback to region growing."""
    if method(req) == pb.SEGMENTATION_METHOD_SC_TRANSFORMER and not req.HasField("model_weights") \
            and not BUILTIN.exists():
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "MODEL_NOT_BUNDLED", "model_weights: not set and "
                           f"this installation has no bundled SC-Transformer ({BUILTIN.name})", SERVICE,
                           {"field": "model_weights"}, (FieldViolation("model_weights", "no bundled model"),))


def load_model(data: bytes | None) -> SCModel:
    """The SC-Transformer of `model_weights` (bytes) or the bundled one (None); INVALID_ARGUMENT naming the
    field when the bytes are no SC-Transformer graph."""
    try:
        return SCModel.load(BUILTIN.read_bytes() if data is None else data)
    except ModelError as exc:
        raise bad_field("model_weights", str(exc), service=SERVICE) from None


def check_model_options(req: pb.SegmentComponentsRequest, model: SCModel) -> None:
    """The SC-Transformer runs on the supervoxels and graph its model was trained on: a supervoxel option or
    graph radius set to another value than the model's recipe is refused, naming the field."""
    v = Violations(SERVICE)
    s, sp = req.options.supervoxels, model.graph.supervoxels
    for name in ("voxel_size_m", "seed_resolution_m", "normal_neighbors", "density_radius_m", *WEIGHTS,
                 "similarity_threshold"):
        got, want = getattr(s, name), getattr(sp, name)
        v.check(not got or abs(got - want) < 1e-9, f"options.supervoxels.{name}", f"must be unset or {want:g} (the "
                f"model's recipe: it was trained on those supervoxels; got {got:g})")
    r = graph_radius_m(req, model)
    v.check(abs(r - model.graph.radius_m) < 1e-9, "options.graph_radius_m",
            f"must be unset or {model.graph.radius_m:g} m (the model's recipe; got {r:g})")
    v.raise_if_any()


def graph_radius_m(req: pb.SegmentComponentsRequest, model: SCModel) -> float:
    """The SC-Transformer's graph radius, metres (seed 001: edges join supervoxels by centroid distance): the
    option, 0 meaning the model's recipe. Only the recipe's value is accepted (check_model_options), so the graph
    is always built from `model.graph`; region growing builds no graph."""
    return req.options.graph_radius_m or model.graph.radius_m


def supervoxel_params(s: pb.SupervoxelOptions) -> SupervoxelParams:
    """The supervoxel options with every documented default applied."""
    return SupervoxelParams(
        voxel_size_m=s.voxel_size_m or 0.02, seed_resolution_m=s.seed_resolution_m or 0.15,
        normal_neighbors=s.normal_neighbors or 20, density_radius_m=s.density_radius_m or 0.05,
        weight_spatial=s.weight_spatial or 0.4, weight_normal=s.weight_normal or 0.3,
        weight_density=s.weight_density or 0.2, weight_response=s.weight_response or 0.1,
        weight_color=s.weight_color or 0.1, similarity_threshold=s.similarity_threshold or 0.6,
    )  # fmt: skip


def recognition_params(req: pb.SegmentComponentsRequest, model: SCModel | None = None) -> RecognitionParams:
    """The options with every documented default applied (with a model: its recipe's supervoxels)."""
    o = req.options
    sp = model.graph.supervoxels if model is not None else supervoxel_params(o.supervoxels)
    return RecognitionParams(supervoxels=sp, grow=GrowParams(), nms_iou_threshold=o.nms_iou_threshold or 0.6,
                             confidence_threshold=o.confidence_threshold or 0.5,
                             min_instance_points=o.min_instance_points or 50, types=tuple(int(t) for t in o.types),
                             model=model)


@dataclass
class Cloud:
    """A point cloud as arrays (local ENU metres)."""

    points: np.ndarray  # (N, 3)
    normals: np.ndarray | None
    colors: np.ndarray | None  # (N, 3) uint8


def read_cloud(data: bytes, field: str, *, need_normals: bool) -> Cloud:
    """A PLY point cloud; INVALID_ARGUMENT naming the field when it is none, empty or lacks needed normals."""
    try:
        ply = read_ply(data)
    except SurfaceError as exc:
        raise bad_field(field, f"is not a PLY point cloud: {exc}", service=SERVICE) from None
    pts = np.asarray(ply.vertices, np.float64)
    if pts.shape[0] == 0:
        raise bad_field(field, "holds no points", service=SERVICE)
    if pts.shape[0] > MAX_POINTS:
        raise bad_field(field, f"holds {pts.shape[0]} points; at most {MAX_POINTS} (set options.downsample_voxel_m "
                        "upstream)", service=SERVICE)
    if not np.isfinite(pts).all():
        raise bad_field(field, "has non-finite coordinates", service=SERVICE)
    nrm = None if ply.normals is None else np.asarray(ply.normals, np.float64)
    if nrm is not None and not (np.linalg.norm(nrm, axis=1) > 0.5).mean() > 0.9:
        nrm = None  # all-zero normal columns carry no orientation
    if need_normals and nrm is None:
        raise bad_field(field, "has no normals (vertex nx, ny, nz): region growing needs normals oriented towards "
                        "the sensor (up- and down-facing surfaces tell the deck top from its soffit), which a "
                        "PCA of neighbours cannot orient", service=SERVICE)
    p = ply.vertex_props
    col = None
    if all(k in p for k in ("red", "green", "blue")):
        c = np.column_stack([p["red"], p["green"], p["blue"]]).astype(np.float64)
        col = np.clip(c * 255 if c.max(initial=0) <= 1.0 else c, 0, 255).astype(np.uint8)
    return Cloud(pts, nrm, col)


def downsample(cloud: Cloud, voxel_m: float) -> tuple[Cloud, np.ndarray]:
    """First point of each voxel (keeps the cloud's own normals and colours); indices kept into the input."""
    if voxel_m <= 0:
        return cloud, np.arange(cloud.points.shape[0])
    from .supervoxels import cell_keys

    _, first = np.unique(cell_keys(cloud.points, voxel_m), return_index=True)
    first = np.sort(first)
    return Cloud(cloud.points[first], None if cloud.normals is None else cloud.normals[first],
                 None if cloud.colors is None else cloud.colors[first]), first


def read_truth(cloud_data: bytes, labels_data: bytes, points: np.ndarray) -> Truth:
    """Ground truth per point of `points`: the same order when the counts match, else nearest within 5 cm."""
    try:
        ply = read_ply(cloud_data)
    except SurfaceError as exc:
        raise bad_field("ground_truth", f"is not a PLY point cloud: {exc}", service=SERVICE) from None
    if "element_id" not in ply.vertex_props:
        raise bad_field("ground_truth", "has no per-point element_id (quality-sim's sampled cloud has)", service=SERVICE)
    try:
        legend = json.loads(labels_data)
        types = {int(k): str(e["type"]) for k, e in legend["elements"].items()}
    except (ValueError, KeyError, TypeError) as exc:
        raise bad_field("ground_truth_labels", f"is not a legend JSON with elements {{id: {{type}}}}: {exc}",
                        service=SERVICE) from None
    eid = np.asarray(ply.vertex_props["element_id"], np.int64)
    gp = np.asarray(ply.vertices, np.float64)
    if gp.shape[0] != points.shape[0] or not np.allclose(gp, points, atol=1e-4):
        if gp.shape[0] == 0:
            raise bad_field("ground_truth", "holds no points", service=SERVICE)
        d, j = cKDTree(gp).query(points)
        eid = np.where(d <= GT_MATCH_M, eid[j], -1)
    return truth_from_twin(eid, types)
