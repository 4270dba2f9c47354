"""Plan -> FlightPlan, SurfaceCoverage and the plan JSON (the input format of quality-sim); plan repair's
result -> OptimizationResult."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from google.protobuf import json_format

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.proto_enums import enum_value
from bridgeinspect.planner.v1 import planner_pb2 as pb
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qpb

from .plan import Plan
from .repair import RepairResult
from .tielines import TieRepair


def _geo(llh: np.ndarray) -> common_pb2.GeoPoint:
    return common_pb2.GeoPoint(latitude_deg=float(llh[0]), longitude_deg=float(llh[1]), altitude_m=float(llh[2]))


def flight_plan(plan: Plan, geometry: domain_pb2.BridgeGeometry | None = None) -> domain_pb2.FlightPlan:
    f = plan.frame
    cam = plan.params.camera
    out = domain_pb2.FlightPlan(
        georeference=common_pb2.GeoReference(origin=common_pb2.GeoPoint(
            latitude_deg=f.latitude_deg, longitude_deg=f.longitude_deg, altitude_m=f.height_m), heading_deg=f.heading_deg),
        camera=common_pb2.Camera(camera_id=cam.name, preset=cam.name, make=cam.make, model_name=cam.model,
                                 intrinsics=common_pb2.CameraIntrinsics(
                                     model=common_pb2.CAMERA_MODEL_PINHOLE, width_px=cam.width_px, height_px=cam.height_px,
                                     fx_px=cam.fx_px, fy_px=cam.fy_px, cx_px=cam.cx_px, cy_px=cam.cy_px,
                                     sensor_width_mm=cam.sensor_width_mm, focal_length_mm=cam.focal_length_mm)),
    )  # fmt: skip
    if geometry is not None:
        out.geometry.CopyFrom(geometry)
    out.create_time.GetCurrentTime()
    enu = plan.positions_enu()
    llh = f.enu_to_geodetic(enu)
    heads = plan.headings_deg()
    dwell = int(plan.params.dwell_s * 1e9)
    for i, w in enumerate(plan.waypoints):
        m = out.waypoints.add(index=i, mission_id=w.mission_id, surface=w.surface, position=_geo(llh[i]),
                              position_enu=common_pb2.Vector3(x=enu[i, 0], y=enu[i, 1], z=enu[i, 2]),
                              height_agl_m=float(w.position[2]), heading_deg=float(heads[i]),
                              gimbal_pitch_deg=float(w.pitch_deg), distance_to_surface_m=float(w.distance_m),
                              expected_gsd_mm_per_px=float(w.gsd_mm), speed_mps=plan.params.speed_mps,
                              take_photo=w.take_photo, row=max(w.row, 0), transition=w.transition,
                              added_by_optimizer=w.added_by_optimizer, target_element_id=w.target_element_id)
        if w.take_photo:
            m.dwell.FromNanoseconds(dwell)
    for mi in plan.missions:
        home = f.enu_to_geodetic(plan.to_enu(mi.home))[0]
        op = f.enu_to_geodetic(plan.to_enu(np.r_[mi.operator[:2], 0.0]))[0]
        m = out.missions.add(mission_id=mi.mission_id, surface=mi.surface, first_waypoint_index=mi.first,
                             waypoint_count=mi.count, photo_count=mi.photo_count,
                             capture_distance_m=mi.capture_distance_m, transit_distance_m=mi.transit_distance_m,
                             battery_fraction=mi.battery_fraction, home_position=_geo(home), operator_position=_geo(op),
                             operator_position_recommended=mi.operator_recommended,
                             line_of_sight_angle_deg=mi.los_angle_deg, max_operator_distance_m=mi.max_operator_distance_m)
        m.flight_duration.FromNanoseconds(int(mi.duration_s * 1e9))
    t = out.totals
    t.waypoint_count, t.photo_count, t.mission_count = len(plan.waypoints), plan.photo_count, len(plan.missions)
    t.distance_m, t.battery_count = plan.distance_m, len(plan.missions)
    t.flight_duration.FromNanoseconds(int(plan.duration_s * 1e9))
    return out


def coverage(plan: Plan) -> list[pb.SurfaceCoverage]:
    return [pb.SurfaceCoverage(surface=enum_value(domain_pb2.CaptureSurface, c.surface), offset_m=c.offset_m, gsd_mm_per_px=c.gsd_mm,
                               footprint_width_m=c.footprint_width_m, footprint_height_m=c.footprint_height_m,
                               waypoint_spacing_m=c.waypoint_spacing_m, row_spacing_m=c.row_spacing_m,
                               row_count=c.row_count, photo_count=sum(w.take_photo and w.surface == c.surface
                                                                      for w in plan.waypoints),
                               removed_by_obstacles=c.removed_by_obstacles) for c in plan.coverage]


def plan_json(fp: domain_pb2.FlightPlan) -> dict:
    return json_format.MessageToDict(fp, preserving_proto_field_name=True)


def summary_message(s: dict) -> qpb.EvaluationSummary:
    """repair.table4 dict -> EvaluationSummary."""
    out = qpb.EvaluationSummary(element_count=s["element_count"],
                                region_of_interest_element_count=s["region_of_interest_element_count"])
    for metric, enum in (("visibility", qpb.QUALITY_METRIC_VISIBILITY), ("resolution", qpb.QUALITY_METRIC_RESOLUTION),
                         ("orientation", qpb.QUALITY_METRIC_ORIENTATION)):
        m = out.metrics.add(metric=enum, element_count=s[metric]["element_count"])
        for name, cls in (("not_met", qpb.QUALITY_CLASS_NOT_MET), ("acceptable", qpb.QUALITY_CLASS_ACCEPTABLE),
                          ("satisfactory", qpb.QUALITY_CLASS_SATISFACTORY)):
            m.classes.add(quality_class=cls, count=s[metric][name]["count"], percent=s[metric][name]["percent"])
    out.all_satisfactory = all(s[m]["satisfactory"]["count"] == s[m]["element_count"] for m in ("visibility", "resolution", "orientation"))
    return out


def optimization_message(r: RepairResult) -> pb.OptimizationResult:
    out = pb.OptimizationResult(iterations=r.iterations,
                                stop_reason=enum_value(pb.OptimizeStopReason, r.stop_reason),
                                summary_before=summary_message(r.summary_before),
                                summary_after=summary_message(r.summary_after), added_waypoint_count=r.added,
                                changed_waypoint_indices=r.changed_indices, unsatisfied_element_ids=r.unsatisfied)
    out.added_flight_time.FromNanoseconds(int(max(r.added_time_s, 0.0) * 1e9))
    return out


def add_ties(out: pb.OptimizationResult, ties: TieRepair, before: Iterable[qpb.ConnectivityLink],
             after: Iterable[qpb.ConnectivityLink], changed: list[int]) -> None:
    """Connectivity repair's outcome into the optimisation result (its photos and time added to the totals)."""
    out.connectivity_before.extend(before)
    out.connectivity_after.extend(after)
    out.tie_photo_count = ties.added
    out.tie_flight_time.FromNanoseconds(int(max(ties.added_time_s, 0.0) * 1e9))
    out.added_waypoint_count += ties.added
    total = out.added_flight_time.ToNanoseconds() + out.tie_flight_time.ToNanoseconds()
    out.added_flight_time.FromNanoseconds(total)
    del out.changed_waypoint_indices[:]
    out.changed_waypoint_indices.extend(changed)
    out.unbridged_links.extend(f"{x.a} -> {x.b}" for x in ties.unbridged)
