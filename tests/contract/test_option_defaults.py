"""Each option default a contract states ("0 means ...", "when absent, ...") is the one the service applies: the
comment is read from the .proto and the value from the service's one resolver of that message (requests.py), so
code and contract cannot drift apart. No network."""

from __future__ import annotations

import re
from collections.abc import Callable
from datetime import datetime, timedelta
from pathlib import Path

import pytest

from bridgeinspect.planner import requests as planner_requests
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim import requests as qs_requests
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb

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
        elif re.match(rf"[\w.]+ {field} = \d+", s):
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


@pytest.mark.parametrize(("package", "message", "field", "phrase", "resolve", "attr", "default"), QUALITY_SIM + PLANNER,
                         ids=[f"{p}.{m}.{f}" for p, m, f, *_ in QUALITY_SIM + PLANNER])
def test_each_default_is_the_one_its_proto_comment_states(package: str, message: str, field: str, phrase: str,
                                                         resolve: Callable[[], object], attr: str, default: object) -> None:
    assert phrase in field_comment(package, message, field)
    got = getattr(resolve(), attr)
    assert got == (pytest.approx(default) if isinstance(default, float) else default)


def test_dataset_image_size_defaults() -> None:
    assert "0 means 1024" in field_comment("quality_sim", "GenerateDatasetOptions", "width_px")
    assert "0 means 768" in field_comment("quality_sim", "GenerateDatasetOptions", "height_px")
    d = qs_requests.dataset_options(pb.GenerateDatasetOptions())
    assert (d.width, d.height) == (1024, 768)
