"""quality-sim requests to library inputs: the service rules of each request (the contract-level ones, REQUIRED
and finite numbers, are core's), twin specs to bridge parameters, and each request's options with every default
applied here, once (the proto comment states the same default). Viewpoints and geometry: see `viewpoints`.
"""

from __future__ import annotations

import dataclasses
import math
from datetime import datetime, timedelta
from functools import lru_cache
from typing import Any

import numpy as np
from google.protobuf import json_format
from scipy.spatial.transform import Rotation

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.errors import bad_field
from bridgeinspect.core.geodesy import FloatArray, LocalFrame
from bridgeinspect.core.validation import Violations
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb

from . import evaluation as ev
from .meshfiles import MESH_SUFFIXES
from .render.cameras import Camera
from .twin.bridges import Bridge, BridgeParams, build_bridge, preset
from .twin.groundtruth import fingerprint
from .viewpoints import CAMERA_PRESETS, camera_from, known_camera, photo_waypoints

SERVICE = "quality-sim"
PRESETS = {0: "default", 1: "default", 2: "concrete-beam", 3: "seed002-project1", 4: "seed002-project2", 5: "benchmark-35"}
DATASET_NAMES = {1: "splice-plate", 2: "girder-span", 3: "detector-train", 4: "detector-val"}
MAX_IMAGE_PX = 8192


# -- twins ----------------------------------------------------------------------------------------------------
def bridge_params(spec: pb.TwinSpec) -> BridgeParams:
    """TwinSpec -> BridgeParams (preset, then every non-zero override)."""
    p = preset(PRESETS[spec.preset])
    q = spec.parameters
    over: dict[str, Any] = {}
    if q.structure_type:
        over["structure"] = "concrete_beam" if q.structure_type == pb.STRUCTURE_TYPE_CONCRETE_BEAM else "steel_plate_girder"
    if q.span_lengths_m:
        over["span_lengths"] = tuple(float(x) for x in q.span_lengths_m)
    for src, dst in (("deck_width_m", "deck_width"), ("deck_thickness_m", "deck_thickness"), ("girder_depth_m", "girder_depth"),
                     ("cross_frame_spacing_m", "cross_frame_spacing")):  # fmt: skip
        if getattr(q, src):
            over[dst] = float(getattr(q, src))
    if q.girder_count:
        over["girder_count"] = int(q.girder_count)
    if q.deck_top_height_m:
        over["soffit_height"] = float(q.deck_top_height_m) - float(q.deck_thickness_m or p.deck_thickness)
    if spec.defects.none:
        over["defect_counts"] = tuple((c, 0) for c, _ in p.defect_counts)
    if spec.HasField("georeference"):
        over["georef"] = LocalFrame.from_geo_reference(spec.georeference)
    return dataclasses.replace(p, **over)


@lru_cache(maxsize=4)
def _bridge_cached(spec_bytes: bytes) -> Bridge:
    spec = pb.TwinSpec.FromString(spec_bytes)
    return build_bridge(bridge_params(spec), int(spec.seed))


def twin_from(source: pb.TwinSource) -> Bridge:
    """The twin of a TwinSource's spec (built once per spec; the last four are kept)."""
    return _bridge_cached(source.spec.SerializeToString(deterministic=True))


def spec_from_ground_truth(doc: object, field: str) -> pb.TwinSpec:
    """The TwinSpec recorded in a GenerateTwin ground-truth document, after checking that it still rebuilds the
    same twin (fingerprint of mesh and bolts); `field` names the request's twin source in errors."""
    if not isinstance(doc, dict) or not isinstance(doc.get("twin_spec"), dict):
        raise bad_field(f"{field}.ground_truth", "the document records no twin_spec (written by GenerateTwin from schema 1 with spec)", service=SERVICE)
    try:
        spec = json_format.ParseDict(doc["twin_spec"], pb.TwinSpec())
    except json_format.ParseError as exc:
        raise bad_field(f"{field}.ground_truth", f"its twin_spec is not a TwinSpec: {exc}", service=SERVICE) from None
    v = Violations(service=SERVICE)
    check_twin(v, pb.TwinSource(spec=spec), f"{field}.ground_truth.twin_spec")
    v.raise_if_any()
    if doc.get("fingerprint") and doc["fingerprint"] != fingerprint(twin_from(pb.TwinSource(spec=spec))):
        raise bad_field(f"{field}.ground_truth", "its spec no longer rebuilds the same twin (fingerprint differs): regenerate it", service=SERVICE)
    return spec


# -- the service rules of each request ------------------------------------------------------------------------
def check_twin(v: Violations, twin: pb.TwinSource, field: str) -> None:
    if twin.WhichOneof("source") == "ground_truth":
        if not twin.ground_truth.key:
            v.add(f"{field}.ground_truth.key", "required: the twin_ground_truth artifact of an earlier GenerateTwin")
    elif twin.WhichOneof("source") is None:
        v.add(field, "required: a twin spec")
    elif twin.spec.preset not in PRESETS:
        v.add(f"{field}.spec.preset", "unknown preset")
    elif any(s <= 0 for s in twin.spec.parameters.span_lengths_m):
        v.add(f"{field}.spec.parameters.span_lengths_m", "every span must be positive")


def check_geometry(v: Violations, g: domain_pb2.BridgeGeometry, field: str) -> None:
    if len(g.region.vertices) < 3:
        v.add(f"{field}.region.vertices", "at least 3 vertices")
    for i, poly in enumerate(g.piers):
        if len(poly.vertices) < 3:
            v.add(f"{field}.piers[{i}].vertices", "at least 3 vertices")
    if not g.deck_bottom_height_m > 0:
        v.add(f"{field}.deck_bottom_height_m", "must be positive")
    if not g.deck_bottom_height_m < g.deck_top_height_m:
        v.add(f"{field}.deck_bottom_height_m", "must be below deck_top_height_m")
    for i, poly in enumerate([g.region, *g.piers]):
        for k, p in enumerate(poly.vertices):
            if not (-90 <= p.latitude_deg <= 90 and -180 <= p.longitude_deg <= 180):
                name = "region" if i == 0 else f"piers[{i - 1}]"
                v.add(f"{field}.{name}.vertices[{k}]", "latitude in [-90, 90], longitude in [-180, 180]")


def _check_image_size(v: Violations, o: pb.SimulateCaptureOptions | pb.GenerateDatasetOptions) -> None:
    for f in ("width_px", "height_px"):
        if not 0 <= getattr(o, f) <= MAX_IMAGE_PX:
            v.add(f"options.{f}", f"in [0, {MAX_IMAGE_PX}]")


def check_simulate_capture(req: pb.SimulateCaptureRequest, v: Violations) -> None:
    check_twin(v, req.twin, "twin")
    if req.WhichOneof("viewpoints") == "viewpoint_list" and not req.viewpoint_list.viewpoints:
        v.add("viewpoint_list.viewpoints", "at least one viewpoint")
    o = req.options
    if o.camera.preset and o.camera.preset not in CAMERA_PRESETS:
        v.add("options.camera.preset", f"unknown preset; one of {sorted(CAMERA_PRESETS)}")
    _check_image_size(v, o)
    if not 0 <= o.noise_sigma <= 0.2:
        v.add("options.noise_sigma", "in [0, 0.2]")
    if o.jpeg_quality and not 1 <= o.jpeg_quality <= 100:
        v.add("options.jpeg_quality", "in [1, 100]")
    if o.HasField("plan_share"):
        sh = o.plan_share
        if req.WhichOneof("viewpoints") not in ("flight_plan", "flight_plan_artifact"):
            v.add("options.plan_share", "only with flight_plan or flight_plan_artifact")
        if any(n < 1 for n in sh.span_numbers):
            v.add("options.plan_share.span_numbers", "span numbers start at 1")
        if not (math.isfinite(sh.span_margin_m) and sh.span_margin_m >= 0):
            v.add("options.plan_share.span_margin_m", "finite and not negative")
        if any(s not in (1, 2, 3, 4) for s in sh.surfaces):
            v.add("options.plan_share.surfaces", "TOP, BOTTOM, LEFT_SIDE or RIGHT_SIDE")


def check_generate_twin(req: pb.GenerateTwinRequest, v: Violations) -> None:
    check_twin(v, pb.TwinSource(spec=req.spec), "spec")


def check_generate_dataset(req: pb.GenerateDatasetRequest, v: Violations) -> None:
    if req.dataset not in DATASET_NAMES:
        v.add("dataset", "required: one of the named datasets")
    _check_image_size(v, req.options)
    if req.options.image_count < 0:
        v.add("options.image_count", "not negative")


def check_sample_point_cloud(req: pb.SamplePointCloudRequest, v: Violations) -> None:
    check_twin(v, req.twin, "twin")
    if req.WhichOneof("visibility") is None:
        v.add("visibility", "required: flight_plan, viewpoint_list or cameras")
    elif req.WhichOneof("visibility") == "cameras" and not req.cameras.key:
        v.add("cameras.key", "required: a cameras JSON artifact (role cameras_ground_truth)")
    for i, e in enumerate(req.options.element_ids):
        if not e.isdigit():
            v.add(f"options.element_ids[{i}]", "must be a twin element id (an integer)")
    o = req.options
    if o.point_spacing_mm < 0 or (0 < o.point_spacing_mm < 0.5):
        v.add("options.point_spacing_mm", "0 (default 3 mm) or at least 0.5 mm")
    if not 0 <= o.outlier_fraction <= 0.5:
        v.add("options.outlier_fraction", "in [0, 0.5]")


def _check_viewpoints(v: Violations, req: pb.EvaluatePlanRequest) -> None:
    which = req.WhichOneof("viewpoints")
    if which is None:
        v.add("viewpoints", "required: one of flight_plan, flight_plan_artifact or viewpoint_list")
    elif which == "flight_plan":
        if not photo_waypoints(req.flight_plan):
            v.add("flight_plan.waypoints", "at least one waypoint with take_photo")
        if req.flight_plan.HasField("camera") and not known_camera(req.flight_plan.camera):
            v.add("flight_plan.camera", "intrinsics (width, height, fx) or a known preset")
    elif which == "flight_plan_artifact" and not req.flight_plan_artifact.key:
        v.add("flight_plan_artifact.key", "required: a flight plan JSON artifact (role flight_plan)")
    elif which == "viewpoint_list":
        if not req.viewpoint_list.viewpoints:
            v.add("viewpoint_list.viewpoints", "at least one viewpoint")
        if req.viewpoint_list.HasField("camera") and not known_camera(req.viewpoint_list.camera):
            v.add("viewpoint_list.camera", "intrinsics (width, height, fx) or a known preset")


def _check_prior_model(v: Violations, req: pb.EvaluatePlanRequest) -> None:
    which, src = req.WhichOneof("viewpoints"), req.prior_model.WhichOneof("source")
    if src == "twin":
        check_twin(v, req.prior_model.twin, "prior_model.twin")
    elif src == "mesh":
        key = req.prior_model.mesh.key
        if not key:
            v.add("prior_model.mesh.key", "required: a PLY, OBJ or glTF mesh artifact")
        elif not key.lower().endswith(MESH_SUFFIXES):
            v.add("prior_model.mesh.key", f"a mesh file ending in one of {', '.join(MESH_SUFFIXES)}")
    elif src == "block_model_geometry":
        check_geometry(v, req.prior_model.block_model_geometry, "prior_model.block_model_geometry")
    elif which == "viewpoint_list" or (which == "flight_plan" and not req.flight_plan.HasField("geometry")):
        v.add("prior_model", "required: the viewpoints carry no bridge geometry to build a block model from")


def _check_thresholds(v: Violations, t: pb.QualityThresholds) -> None:
    names = ("visibility_acceptable_min_observations", "visibility_satisfactory_min_observations",
             "resolution_satisfactory_max_mm_per_px", "resolution_acceptable_max_mm_per_px",
             "orientation_satisfactory_max_deg", "orientation_acceptable_max_deg")  # fmt: skip
    bad = False
    for f in names:
        if getattr(t, f) < 0:
            v.add(f"options.thresholds.{f}", "not negative (0 means the Table 4 default)")
            bad = True
    for f in ("orientation_satisfactory_max_deg", "orientation_acceptable_max_deg"):
        if getattr(t, f) > 90:
            v.add(f"options.thresholds.{f}", "at most 90 degrees")
            bad = True
    if bad:
        return
    r = resolved_thresholds(t)
    if r.visibility_acceptable > r.visibility_satisfactory:
        v.add("options.thresholds.visibility_acceptable_min_observations",
              f"must not exceed visibility_satisfactory_min_observations ({r.visibility_satisfactory})")
    if r.resolution_satisfactory_mm > r.resolution_acceptable_mm:
        v.add("options.thresholds.resolution_satisfactory_max_mm_per_px",
              f"must not exceed resolution_acceptable_max_mm_per_px ({r.resolution_acceptable_mm})")
    if r.orientation_satisfactory_deg > r.orientation_acceptable_deg:
        v.add("options.thresholds.orientation_satisfactory_max_deg",
              f"must not exceed orientation_acceptable_max_deg ({r.orientation_acceptable_deg})")


def check_evaluate_plan(req: pb.EvaluatePlanRequest, v: Violations) -> None:
    _check_viewpoints(v, req)
    _check_prior_model(v, req)
    o = req.options
    if o.element_split not in pb.ElementSplit.values():
        v.add("options.element_split", "unknown element split")
    if not 0 <= o.target_element_count <= 2000:
        v.add("options.target_element_count", "in [0, 2000] (0 means 45)")
    for f in ("min_visible_pixels", "workers"):
        if getattr(o, f) < 0:
            v.add(f"options.{f}", "not negative (0 means the default)")
    if o.ray_grid_columns < 0 or o.ray_grid_columns > MAX_IMAGE_PX:
        v.add("options.ray_grid_columns", f"in [0, {MAX_IMAGE_PX}] (0 means 192)")
    if o.max_depth_m < 0:
        v.add("options.max_depth_m", "not negative (0 means 200 m)")
    if o.HasField("region_of_interest") and len(o.region_of_interest.vertices) < 3:
        v.add("options.region_of_interest.vertices", "at least 3 vertices")
    _check_thresholds(v, o.thresholds)


# -- options, each default applied once -----------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class CaptureOptions:
    """SimulateCaptureOptions resolved: noise as a fraction of full scale, GPS sigmas in metres."""

    noise: float
    shadows: bool
    exposure_compensation_ev: float
    gps_horizontal_sigma_m: float
    gps_vertical_sigma_m: float
    start: datetime
    interval: timedelta
    min_visible_pixels: int
    min_visible_fraction: float
    jpeg_quality: int
    write_depth_maps: bool
    write_masks: bool


def capture_options(o: pb.SimulateCaptureOptions) -> CaptureOptions:
    return CaptureOptions(
        noise=0.0 if o.disable_noise else (o.noise_sigma or 0.01), shadows=not o.disable_shadows,
        exposure_compensation_ev=o.exposure_compensation_ev,
        gps_horizontal_sigma_m=o.gps_horizontal_sigma_m or 1.0, gps_vertical_sigma_m=o.gps_vertical_sigma_m or 2.0,
        start=o.capture_start_time.ToDatetime() if o.HasField("capture_start_time") else datetime(2025, 6, 1, 10, 0, 0),
        interval=o.capture_interval.ToTimedelta() if o.HasField("capture_interval") else timedelta(seconds=2),
        min_visible_pixels=o.min_visible_pixels or 6, min_visible_fraction=o.min_visible_fraction,
        jpeg_quality=o.jpeg_quality or 92, write_depth_maps=o.write_depth_maps, write_masks=o.write_masks,
    )  # fmt: skip


def capture_camera(o: pb.SimulateCaptureOptions, viewpoint_camera: common_pb2.Camera | None) -> Camera:
    """The options' camera, else the viewpoints' (default P4P), at the render size; distortion dropped when asked."""
    cam = camera_from(o.camera if o.HasField("camera") else viewpoint_camera, o.width_px, o.height_px)
    if o.disable_distortion:
        cam = dataclasses.replace(cam, k1=0.0, k2=0.0, p1=0.0, p2=0.0, k3=0.0)
    return cam


@dataclasses.dataclass(frozen=True)
class DatasetOptions:
    """GenerateDatasetOptions resolved: image size in pixels, image limit (None: the dataset's count)."""

    width: int
    height: int
    limit: int | None
    workers: int
    prefix: str  # under the operation's prefix, "" or ending in "/"


def dataset_options(o: pb.GenerateDatasetOptions) -> DatasetOptions:
    return DatasetOptions(width=o.width_px or 1024, height=o.height_px or 768, limit=o.image_count or None,
                          workers=max(1, o.capture.workers or 1), prefix=o.prefix.strip("/") + "/" if o.prefix else "")  # fmt: skip


@dataclasses.dataclass(frozen=True)
class CloudOptions:
    """SamplePointCloudOptions resolved, in metres and degrees; crop as (centre, axes, half extents)."""

    spacing_m: float
    noise_m: float
    outlier_fraction: float
    max_range_m: float
    max_incidence_deg: float
    min_views: int
    element_ids: set[int] | None
    crop: tuple[FloatArray, FloatArray, FloatArray] | None


def cloud_options(o: pb.SamplePointCloudOptions) -> CloudOptions:
    crop = None
    if o.HasField("crop"):
        b, q = o.crop, o.crop.rotation
        axes = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix() if (q.w or q.x or q.y or q.z) else np.eye(3)
        crop = (np.array([b.centre.x, b.centre.y, b.centre.z]), axes,
                np.array([b.half_extents_m.x, b.half_extents_m.y, b.half_extents_m.z]))
    return CloudOptions(
        spacing_m=(o.point_spacing_mm or 3.0) / 1000, noise_m=0.0 if o.disable_noise else (o.noise_sigma_mm or 1.0) / 1000,
        outlier_fraction=0.0 if o.disable_outliers else (o.outlier_fraction or 0.005),
        max_range_m=o.max_view_distance_m or 50.0, max_incidence_deg=o.max_view_angle_deg or 80.0, min_views=o.min_views or 2,
        element_ids={int(e) for e in o.element_ids} or None, crop=crop,
    )  # fmt: skip


def resolved_thresholds(t: pb.QualityThresholds) -> ev.Thresholds:
    """QualityThresholds with each zero field at its Table 4 default (evaluation.Thresholds' defaults)."""
    d = ev.Thresholds()
    return ev.Thresholds(
        t.visibility_acceptable_min_observations or d.visibility_acceptable,
        t.visibility_satisfactory_min_observations or d.visibility_satisfactory,
        t.resolution_satisfactory_max_mm_per_px or d.resolution_satisfactory_mm,
        t.resolution_acceptable_max_mm_per_px or d.resolution_acceptable_mm,
        t.orientation_satisfactory_max_deg or d.orientation_satisfactory_deg,
        t.orientation_acceptable_max_deg or d.orientation_acceptable_deg,
    )


@dataclasses.dataclass(frozen=True)
class EvaluationOptions:
    """EvaluatePlanOptions resolved (pixels at full camera resolution, metres)."""

    model_elements: bool  # the model's own elements, else a split into target_element_count
    target_element_count: int
    thresholds: ev.Thresholds
    min_visible_pixels: int
    ray_grid_columns: int
    full_resolution: bool
    max_depth_m: float
    excluded_ids: tuple[str, ...]
    workers: int  # 0: one per CPU core (the library's rule)
    renders: bool


def evaluation_options(o: pb.EvaluatePlanOptions) -> EvaluationOptions:
    return EvaluationOptions(
        model_elements=o.element_split == pb.ELEMENT_SPLIT_MODEL_ELEMENTS, target_element_count=o.target_element_count or 45,
        thresholds=resolved_thresholds(o.thresholds), min_visible_pixels=o.min_visible_pixels or 500,
        ray_grid_columns=o.ray_grid_columns or 192, full_resolution=o.full_resolution, max_depth_m=o.max_depth_m or 200.0,
        excluded_ids=tuple(o.excluded_element_ids), workers=o.workers, renders=not o.skip_renders,
    )  # fmt: skip
