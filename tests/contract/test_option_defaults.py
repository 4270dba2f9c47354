"""Each option default a contract states ("0 means ...", "when absent, ...") is the one the service applies: the
comment is read from the .proto and the value from the service's one resolver of that message (requests.py), so
code and contract cannot drift apart. No network."""

from __future__ import annotations

import functools
import re
from collections.abc import Callable
from datetime import datetime, timedelta
from pathlib import Path
from types import SimpleNamespace

import pytest

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.detector import requests as detector_requests
from bridgeinspect.detector.v1 import detector_pb2
from bridgeinspect.mapper import orthorequests, segrequests
from bridgeinspect.mapper import requests as mapper_requests
from bridgeinspect.mapper.v1 import mapper_pb2
from bridgeinspect.planner import requests as planner_requests
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim import requests as qs_requests
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb
from bridgeinspect.reporter import requests as reporter_requests
from bridgeinspect.reporter.v1 import reporter_pb2
from bridgeinspect.sfm import requests as sfm_requests
from bridgeinspect.sfm.v1 import sfm_pb2

PROTO = Path(__file__).resolve().parents[2] / "proto/bridgeinspect"


def field_comment(package: str, message: str, field: str) -> str:
    """The comment above `field` in `message` of <package>.proto, joined into one line."""
    text = (PROTO / package / "v1" / f"{package}.proto").read_text()
    body = re.search(rf"^message {message} {{\n(.*?)^}}", text, re.S | re.M)
    assert body, message
    comment: list[str] = []
    for line in body.group(1).splitlines():
        s = line.strip()
        if s.startswith("//"):
            comment.append(s[2:].strip())
        elif re.match(rf"(repeated |optional )?[\w.]+ {field} = \d+", s):
            return " ".join(comment)
        else:
            comment = []
    raise AssertionError(f"{message}.{field} not found")


# Each resolver of an all-default message.
def _capture() -> qs_requests.CaptureOptions:
    return qs_requests.capture_options(pb.SimulateCaptureOptions())


def _cloud() -> qs_requests.CloudOptions:
    return qs_requests.cloud_options(pb.SamplePointCloudOptions())


def _evaluation() -> qs_requests.EvaluationOptions:
    return qs_requests.evaluation_options(pb.EvaluatePlanOptions())


def _thresholds() -> object:
    return qs_requests.resolved_thresholds(pb.QualityThresholds())


def _plan() -> object:
    req = planner_pb2.PlanFlightRequest()
    req.geometry.deck_top_height_m, req.geometry.deck_bottom_height_m = 6.8, 4.5
    return planner_requests.plan_params(req)


def _repair() -> planner_requests.RepairOptions:
    return planner_requests.repair_options(planner_pb2.OptimizeOptions())


Row = tuple[str, str, str, str, Callable[[], object], str, object]
# (proto package, message, field, what its comment says, the message's resolver, resolved attribute, default)
QUALITY_SIM: list[Row] = [
    ("quality_sim", "SimulateCaptureOptions", "noise_sigma", "0 means 0.01", _capture, "noise", 0.01),
    ("quality_sim", "SimulateCaptureOptions", "gps_horizontal_sigma_m", "0 means 1 m", _capture, "gps_horizontal_sigma_m", 1.0),
    ("quality_sim", "SimulateCaptureOptions", "gps_vertical_sigma_m", "0 means 2 m", _capture, "gps_vertical_sigma_m", 2.0),
    ("quality_sim", "SimulateCaptureOptions", "capture_start_time", "When absent, 2025-06-01 10:00:00 UTC", _capture, "start",
     datetime(2025, 6, 1, 10)),
    ("quality_sim", "SimulateCaptureOptions", "capture_interval", "when absent, 2 s", _capture, "interval", timedelta(seconds=2)),
    ("quality_sim", "SimulateCaptureOptions", "min_visible_pixels", "0 means 6 pixels", _capture, "min_visible_pixels", 6),
    ("quality_sim", "SimulateCaptureOptions", "min_visible_fraction", "0 means no fraction limit", _capture, "min_visible_fraction", 0.0),
    ("quality_sim", "SimulateCaptureOptions", "jpeg_quality", "0 means 92", _capture, "jpeg_quality", 92),
    ("quality_sim", "SamplePointCloudOptions", "point_spacing_mm", "0 means 3 mm", _cloud, "spacing_m", 0.003),
    ("quality_sim", "SamplePointCloudOptions", "noise_sigma_mm", "0 means 1 mm", _cloud, "noise_m", 0.001),
    ("quality_sim", "SamplePointCloudOptions", "outlier_fraction", "0 means 0.005", _cloud, "outlier_fraction", 0.005),
    ("quality_sim", "SamplePointCloudOptions", "min_views", "0 means 2", _cloud, "min_views", 2),
    ("quality_sim", "SamplePointCloudOptions", "max_view_angle_deg", "0 means 80", _cloud, "max_incidence_deg", 80.0),
    ("quality_sim", "SamplePointCloudOptions", "max_view_distance_m", "0 means 50 m", _cloud, "max_range_m", 50.0),
    ("quality_sim", "EvaluatePlanOptions", "target_element_count", "0 means 45", _evaluation, "target_element_count", 45),
    ("quality_sim", "EvaluatePlanOptions", "min_visible_pixels", "0 means 500 pixels", _evaluation, "min_visible_pixels", 500),
    ("quality_sim", "EvaluatePlanOptions", "ray_grid_columns", "0 means 192 columns", _evaluation, "ray_grid_columns", 192),
    ("quality_sim", "EvaluatePlanOptions", "max_depth_m", "0 means 200 m", _evaluation, "max_depth_m", 200.0),
    ("quality_sim", "QualityThresholds", "visibility_acceptable_min_observations", "0 means 3", _thresholds, "visibility_acceptable", 3),
    ("quality_sim", "QualityThresholds", "visibility_satisfactory_min_observations", "0 means 8", _thresholds, "visibility_satisfactory", 8),
    ("quality_sim", "QualityThresholds", "resolution_satisfactory_max_mm_per_px", "0 means 5 mm/px", _thresholds,
     "resolution_satisfactory_mm", 5.0),
    ("quality_sim", "QualityThresholds", "resolution_acceptable_max_mm_per_px", "0 means 10 mm/px", _thresholds,
     "resolution_acceptable_mm", 10.0),
    ("quality_sim", "QualityThresholds", "orientation_satisfactory_max_deg", "0 means 15", _thresholds, "orientation_satisfactory_deg", 15.0),
    ("quality_sim", "QualityThresholds", "orientation_acceptable_max_deg", "0 means 45 degrees", _thresholds, "orientation_acceptable_deg", 45.0),
]


PLANNER: list[Row] = [
    ("planner", "PlanFlightOptions", "top_offset_m", "0 means 5 m", _plan, "top_offset_m", 5.0),
    ("planner", "PlanFlightOptions", "bottom_offset_m", "0 means 3 m", _plan, "bottom_offset_m", 3.0),
    ("planner", "PlanFlightOptions", "side_offset_m", "0 means 3 m", _plan, "side_offset_m", 3.0),
    ("planner", "PlanFlightOptions", "min_offset_m", "0 means 2 m", _plan, "min_offset_m", 2.0),
    ("planner", "PlanFlightOptions", "obstacle_margin_m", "0 means 2 m", _plan, "obstacle_margin_m", 2.0),
    ("planner", "PlanFlightOptions", "front_overlap", "0 means 0.75", _plan, "front_overlap", 0.75),
    ("planner", "PlanFlightOptions", "side_overlap", "0 means 0.75", _plan, "side_overlap", 0.75),
    ("planner", "PlanFlightOptions", "speed_mps", "0 means 6.944 m/s (25 km/h", _plan, "speed_mps", 25 / 3.6),
    ("planner", "PlanFlightOptions", "transit_speed_mps", "0 means speed_mps", _plan, "transit_speed_mps", 25 / 3.6),
    ("planner", "PlanFlightOptions", "battery_flight_time", "when absent, 20 min", _plan, "battery_s", 1200.0),
    ("planner", "PlanFlightOptions", "battery_reserve", "when absent, 3 min", _plan, "reserve_s", 180.0),
    ("planner", "PlanFlightOptions", "dwell_per_photo", "when absent, 2 s", _plan, "dwell_s", 2.0),
    ("planner", "PlanFlightOptions", "line_of_sight_fov_deg", "0 means 45 degrees", _plan, "los_fov_deg", 45.0),
    ("planner", "PlanFlightOptions", "max_operator_distance_m", "0 means 400 m", _plan, "max_operator_distance_m", 400.0),
    ("planner", "PlanFlightOptions", "transition_row_pitch_deg", "0 means -45", _plan, "transition_pitch_deg", -45.0),
    ("planner", "PlanFlightOptions", "max_heading_step_deg", "0 means 15 degrees", _plan, "max_heading_step_deg", 15.0),
    ("planner", "PlanFlightOptions", "min_height_agl_m", "0 means 1.5 m", _plan, "min_height_agl_m", 1.5),
    ("planner", "PlanFlightOptions", "max_height_agl_m", "0 means 120 m", _plan, "max_height_agl_m", 120.0),
    ("planner", "OptimizeOptions", "max_iterations", "0 means 8", _repair, "max_iterations", 8),
    ("planner", "OptimizeOptions", "min_connectivity_percent", "0 means 20 %", _repair, "min_link_share", 0.2),
]


# -- sfm, mapper, detector, reporter: each resolver of an all-default message (one per options message) -------
def _sparse() -> object:
    return sfm_requests.sparse_options(sfm_pb2.ReconstructRequest(), "")


def _dense() -> object:
    return sfm_requests.dense_options(sfm_pb2.ReconstructRequest(), cuda=False, georeferenced=True, full_side=6000)


def _sfm_cloud() -> sfm_requests.CloudOptions:
    return sfm_requests.cloud_options(sfm_pb2.ReconstructOptions())


def _gcp() -> object:
    req = sfm_pb2.ReconstructRequest()
    req.ground_control_points.add(gcp_id="g1").local_enu_m.x = 1.0
    return sfm_requests.control_points(req, None, {})[0]


def _locate() -> object:
    o = mapper_requests.locate_options(mapper_pb2.LocateObjectsRequest())
    return SimpleNamespace(o=o, bolt_distance=o.association_distance_m[common_pb2.OBJECT_CLASS_BOLT])


def _defect_distance() -> object:
    req = mapper_pb2.LocateObjectsRequest()
    req.options.classes.append(common_pb2.OBJECT_CLASS_CRACK)
    return SimpleNamespace(d=mapper_requests.locate_options(req).association_distance_m[common_pb2.OBJECT_CLASS_CRACK])


def _connections() -> object:
    return mapper_requests.connection_options(mapper_pb2.LocateObjectsRequest())


def _mapping() -> object:
    return mapper_requests.mapping_options(mapper_pb2.MapDetectionsRequest())


def _evaluation_thresholds() -> object:
    iou, score = mapper_requests.evaluation_thresholds(mapper_pb2.MapDetectionsRequest())
    return SimpleNamespace(iou=iou, score=score)


def _view() -> object:
    return orthorequests.view_request(mapper_pb2.OrthoviewSpec(kind=mapper_pb2.ORTHOVIEW_KIND_UNDER_DECK))


def _supervoxels() -> object:
    return segrequests.supervoxel_params(mapper_pb2.SupervoxelOptions())


def _recognition() -> object:
    return segrequests.recognition_params(mapper_pb2.SegmentComponentsRequest())


def _graph_radius() -> object:
    # 0 takes the recipe of the model that runs: the bundled one here (its card states 0.6 m).
    req = mapper_pb2.SegmentComponentsRequest()
    return SimpleNamespace(radius_m=segrequests.graph_radius_m(req, segrequests.load_model(None)))


def _model_defaults(arch: int) -> Callable[[], object]:
    def resolve() -> object:
        m = detector_pb2.Model(architecture=arch)
        return SimpleNamespace(score=detector_requests.model_score_threshold(m),
                               nms=detector_requests.model_nms_iou(m), most=detector_requests.model_max_detections(m))
    return resolve


_frcnn = _model_defaults(detector_pb2.MODEL_ARCHITECTURE_FASTER_RCNN_R50_FPN)
_yolo = _model_defaults(detector_pb2.MODEL_ARCHITECTURE_YOLOV8)


def _detect() -> object:
    # tile_overlap applies only with tiling, the cross-class IoU only with class_agnostic_nms.
    req = detector_pb2.DetectRequest()
    req.options.tile_size_px, req.options.class_agnostic_nms = 640, True
    return detector_requests.settings(req)


def _report() -> object:
    return reporter_requests.options(reporter_pb2.BuildReportRequest())


R = reporter_pb2
SERVICES: list[Row] = [
    ("sfm", "ReconstructOptions", "sequential_window", "0 means 10", _sparse, "pairing.window", 10),
    ("sfm", "ReconstructOptions", "spatial_neighbors", "0 means 30", _sparse, "pairing.spatial_neighbors", 30),
    ("sfm", "ReconstructOptions", "spatial_max_distance_m", "0 means 50 m", _sparse, "pairing.spatial_max_distance_m", 50.0),
    ("sfm", "ReconstructOptions", "max_feature_image_size_px", "0 means 3200", _sparse, "max_image_size_px", 3200),
    ("sfm", "ReconstructOptions", "max_features", "0 means 8192", _sparse, "max_features", 8192),
    ("sfm", "ReconstructOptions", "gps_prior_horizontal_sigma_m", "0 means 3 m", _sparse, "gps_sigma_h_m", 3.0),
    ("sfm", "ReconstructOptions", "gps_prior_vertical_sigma_m", "0 means 5 m", _sparse, "gps_sigma_v_m", 5.0),
    ("sfm", "ReconstructOptions", "georegistration_max_error_m", "0 means 3 m", _sparse, "georegistration_max_error_m", 3.0),
    ("sfm", "ReconstructOptions", "max_images_per_submodel", "0 means 1,500", _sparse, "max_images_per_submodel", 1500),
    ("sfm", "ReconstructOptions", "submodel_overlap_images", "0 means 30", _sparse, "submodel_overlap_images", 30),
    ("sfm", "ReconstructOptions", "dense_image_size_px", "0 means 2000", _dense, "image_size_px", 2000),
    ("sfm", "ReconstructOptions", "dense_neighbor_views", "0 means 4", _dense, "neighbor_views", 4),
    ("sfm", "ReconstructOptions", "dense_min_triangulation_angle_deg", "0 means 3 degrees", _dense, "min_triangulation_angle_deg", 3.0),
    ("sfm", "ReconstructOptions", "fusion_min_views", "0 means 3", _dense, "min_views", 3),
    ("sfm", "ReconstructOptions", "fusion_max_reprojection_error_px", "0 means 2 px", _dense, "max_reprojection_error_px", 2.0),
    ("sfm", "ReconstructOptions", "dense_target_gsd_m", "0 means no target", _dense, "target_gsd", 0.0),
    ("sfm", "ReconstructOptions", "outlier_neighbors", "0 means 20", _sfm_cloud, "neighbors", 20),
    ("sfm", "ReconstructOptions", "outlier_std_ratio", "0 means 2.0", _sfm_cloud, "std_ratio", 2.0),
    ("sfm", "ReconstructOptions", "outlier_min_neighbors", "0 means 8", _sfm_cloud, "min_neighbors", 8),
    ("sfm", "ReconstructOptions", "voxel_size_m", "0 means no downsampling", _sfm_cloud, "voxel_m", 0.0),
    ("sfm", "ReconstructOptions", "poisson_depth", "0 means 11", _sfm_cloud, "poisson_depth", 11),
    ("sfm", "ReconstructOptions", "poisson_trim_quantile", "0 means 0.02", _sfm_cloud, "trim_quantile", 0.02),
    ("sfm", "ReconstructOptions", "mesh", "default: no mesh", _sfm_cloud, "mesh", False),
    ("sfm", "GroundControlPoint", "horizontal_sigma_m", "0 means 0.02 m", _gcp, "sigma_h_m", 0.02),
    ("sfm", "GroundControlPoint", "vertical_sigma_m", "0 means 0.03 m", _gcp, "sigma_v_m", 0.03),
    ("mapper", "LocateObjectsOptions", "classes", "empty means OBJECT_CLASS_BOLT and OBJECT_CLASS_MISSING_BOLT", _locate, "o.classes", (common_pb2.OBJECT_CLASS_BOLT, common_pb2.OBJECT_CLASS_MISSING_BOLT)),
    ("mapper", "LocateObjectsOptions", "min_score", "0 means 0.25", _locate, "o.min_score", 0.25),
    ("mapper", "LocateObjectsOptions", "min_views", "0 means 3", _locate, "o.min_views", 3),
    ("mapper", "LocateObjectsOptions", "association_distance_m", "0 means 0.02 m for bolts", _locate, "bolt_distance", 0.02),
    ("mapper", "LocateObjectsOptions", "association_distance_m", "0.25 m for defect classes", _defect_distance, "d", 0.25),
    ("mapper", "LocateObjectsOptions", "max_reprojection_error_px", "0 means 4 px", _locate, "o.max_reprojection_error_px", 4.0),
    ("mapper", "LocateObjectsOptions", "robust_loss_scale_px", "0 means 1.5 px", _locate, "o.robust_scale_px", 1.5),
    ("mapper", "LocateObjectsOptions", "min_triangulation_angle_deg", "0 means 2", _locate, "o.min_triangulation_angle_deg", 2.0),
    ("mapper", "LocateObjectsOptions", "connection_link_distance_m", "0 means 0.2 m", _connections, "link_m", 0.2),
    ("mapper", "LocateObjectsOptions", "connection_margin_m", "0 means 0.08 m", _connections, "margin_m", 0.08),
    ("mapper", "MapDetectionsOptions", "iou_threshold", "0 means 0.3", _mapping, "iou_threshold", 0.3),
    ("mapper", "MapDetectionsOptions", "max_camera_distance_m", "0 means 10 m", _mapping, "max_camera_distance_m", 10.0),
    ("mapper", "MapDetectionsOptions", "max_camera_angle_deg", "0 means 60", _mapping, "max_camera_angle_deg", 60.0),
    ("mapper", "MapDetectionsOptions", "reprojection_count_threshold", "0 means 2", _mapping, "reprojection_count_threshold", 2),
    ("mapper", "MapDetectionsOptions", "nms_iou_threshold", "0 means 0.2", _mapping, "nms_iou_threshold", 0.2),
    ("mapper", "MapDetectionsOptions", "min_score", "0 means 0.3", _mapping, "min_score", 0.3),
    ("mapper", "MapDetectionsOptions", "occlusion_tolerance_m", "0 means 0.05 m", _mapping, "occlusion_tolerance_m", 0.05),
    ("mapper", "MapDetectionsOptions", "evaluation_iou_threshold", "0 means 0.5", _evaluation_thresholds, "iou", 0.5),
    ("mapper", "MapDetectionsOptions", "evaluation_score_threshold", "0 means 0.3", _evaluation_thresholds, "score", 0.3),
    ("mapper", "OrthoviewSpec", "gsd_mm_per_px", "0 means 5 mm/px", _view, "gsd_m", 0.005),
    ("mapper", "OrthoviewSpec", "max_size_px", "0 means 16,384 px", _view, "max_size_px", 16384),
    ("mapper", "SupervoxelOptions", "voxel_size_m", "0 means 0.02 m", _supervoxels, "voxel_size_m", 0.02),
    ("mapper", "SupervoxelOptions", "seed_resolution_m", "0 means 0.15 m", _supervoxels, "seed_resolution_m", 0.15),
    ("mapper", "SupervoxelOptions", "normal_neighbors", "0 means 20", _supervoxels, "normal_neighbors", 20),
    ("mapper", "SupervoxelOptions", "density_radius_m", "0 means 0.05 m", _supervoxels, "density_radius_m", 0.05),
    ("mapper", "SupervoxelOptions", "weight_spatial", "0 means 0.4", _supervoxels, "weight_spatial", 0.4),
    ("mapper", "SupervoxelOptions", "weight_normal", "0 means 0.3", _supervoxels, "weight_normal", 0.3),
    ("mapper", "SupervoxelOptions", "weight_density", "0 means 0.2", _supervoxels, "weight_density", 0.2),
    ("mapper", "SupervoxelOptions", "weight_response", "0 means 0.1", _supervoxels, "weight_response", 0.1),
    ("mapper", "SupervoxelOptions", "weight_color", "0 means 0.1", _supervoxels, "weight_color", 0.1),
    ("mapper", "SupervoxelOptions", "similarity_threshold", "0 means 0.6", _supervoxels, "similarity_threshold", 0.6),
    ("mapper", "SegmentComponentsOptions", "confidence_threshold", "0 means 0.5", _recognition, "confidence_threshold", 0.5),
    ("mapper", "SegmentComponentsOptions", "nms_iou_threshold", "0 means 0.6", _recognition, "nms_iou_threshold", 0.6),
    ("mapper", "SegmentComponentsOptions", "min_instance_points", "0 means 50", _recognition, "min_instance_points", 50),
    ("mapper", "SegmentComponentsOptions", "graph_radius_m", "0 means the model's own", _graph_radius, "radius_m", 0.6),
    ("detector", "Model", "default_score_threshold", "0 means 0.3", _frcnn, "score", 0.3),
    ("detector", "Model", "default_score_threshold", "0.25 for YOLOv8", _yolo, "score", 0.25),
    ("detector", "Model", "default_nms_iou_threshold", "0 means 0.2 for Faster R-CNN", _frcnn, "nms", 0.2),
    ("detector", "Model", "default_nms_iou_threshold", "0.7 for YOLOv8", _yolo, "nms", 0.7),
    ("detector", "Model", "default_max_detections", "0 means 80", _frcnn, "most", 80),
    ("detector", "Model", "default_max_detections", "300 for YOLOv8", _yolo, "most", 300),
    ("detector", "DetectOptions", "tile_overlap", "0 means 0.2", _detect, "overlap", 0.2),
    ("detector", "DetectOptions", "batch_size", "0 means 4", _detect, "batch_size", 4),
    ("detector", "DetectOptions", "class_agnostic_nms", "0 means 0.7 there", _detect, "agnostic_iou", 0.7),
    ("reporter", "BuildReportOptions", "formats", "empty means PDF, XLSX and JSON", _report, "formats", (R.REPORT_FORMAT_PDF, R.REPORT_FORMAT_XLSX, R.REPORT_FORMAT_JSON)),
    ("reporter", "BuildReportOptions", "photos_per_finding", "0 means 2", _report, "photos_per_finding", 2),
    ("reporter", "BuildReportOptions", "photo_crop_margin", "0 means 0.5", _report, "crop_margin", 0.5),
    ("reporter", "BuildReportOptions", "min_confidence", "0 means 0.5", _report, "min_confidence", 0.5),
    ("reporter", "CrackWidthLimits", "cs2_min_mm", "0 means 0.3 mm", _report, "limits.cs2_min_mm", 0.3),
    ("reporter", "CrackWidthLimits", "cs3_min_mm", "0 means 1.3 mm", _report, "limits.cs3_min_mm", 1.3),
    ("reporter", "ComparisonOptions", "match_distance_m", "0 means 0.5 m", _report, "match_m", 0.5),
    ("reporter", "ComparisonOptions", "growth_fraction", "0 means 0.2", _report, "growth_fraction", 0.2),
]
ALL = QUALITY_SIM + PLANNER + SERVICES


@pytest.mark.parametrize(("package", "message", "field", "phrase", "resolve", "attr", "default"), ALL,
                         ids=[f"{p}.{m}.{f}:{a}" for p, m, f, _, _, a, _ in ALL])
def test_each_default_is_the_one_its_proto_comment_states(package: str, message: str, field: str, phrase: str,
                                                         resolve: Callable[[], object], attr: str, default: object) -> None:
    assert phrase in field_comment(package, message, field)
    got = functools.reduce(getattr, attr.split("."), resolve())
    assert got == (pytest.approx(default) if isinstance(default, float) else default)


def test_dataset_image_size_defaults() -> None:
    assert "0 means 1024" in field_comment("quality_sim", "GenerateDatasetOptions", "width_px")
    assert "0 means 768" in field_comment("quality_sim", "GenerateDatasetOptions", "height_px")
    d = qs_requests.dataset_options(pb.GenerateDatasetOptions())
    assert (d.width, d.height) == (1024, 768)
