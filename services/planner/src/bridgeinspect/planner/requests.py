"""PlanFlightRequest -> checked region, parameters and frames; every broken rule names its request field."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from google.protobuf import duration_pb2

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.validation import Violations
from bridgeinspect.planner.v1 import planner_pb2 as pb

from .flightpaths import ALL_SURFACES, PlanParams
from .footprints import CAMERA_PRESETS, CameraSpec
from .geodesy import GeometryError, Region, build_region, check_lat_lon
from .tielines import MIN_SHARE

SERVICE = "planner"
DEFAULT_PRESET = "dji-phantom-4-pro"


def _llh(poly: common_pb2.GeoPolygon, alt: float) -> np.ndarray:
    return np.array([[v.latitude_deg, v.longitude_deg, alt] for v in poly.vertices], float).reshape(-1, 3)


def camera_spec(cam: common_pb2.Camera, field: str = "options.camera") -> CameraSpec:
    preset = cam.preset or ("" if cam.intrinsics.width_px else DEFAULT_PRESET)
    if preset and preset not in CAMERA_PRESETS:
        raise GeometryError(f"{field}.preset", f"unknown preset {preset!r}; known: {', '.join(CAMERA_PRESETS)}")
    base = CAMERA_PRESETS.get(preset)
    k = cam.intrinsics
    if base is None:
        for name in ("width_px", "height_px", "fx_px", "fy_px"):
            if not getattr(k, name) > 0:
                raise GeometryError(f"{field}.intrinsics.{name}", "must be positive when no preset is named")
        return CameraSpec(cam.camera_id or "custom", k.width_px, k.height_px, k.fx_px, k.fy_px,
                          make=cam.make or "unknown", model=cam.model_name or "unknown")
    return replace(base, width_px=k.width_px or base.width_px, height_px=k.height_px or base.height_px,
                   fx_px=k.fx_px or base.fx_px, fy_px=k.fy_px or base.fy_px)


def _positive_or_default(v: float, default: float, field: str) -> float:
    if not np.isfinite(v):
        raise GeometryError(field, "must be finite")
    if v < 0:
        raise GeometryError(field, "must be positive (0 means the default)")
    return v or default


def _duration(d: duration_pb2.Duration, default: float, field: str, has: bool) -> float:
    if not has:
        return default
    s = d.seconds + d.nanos * 1e-9
    if s < 0:
        raise GeometryError(field, "must not be negative")
    return s


def frame_of(geo: domain_pb2.BridgeGeometry) -> tuple[LocalFrame, float]:
    """The ENU frame (given, or at the region's centroid heading along its longest edge) and the ground altitude."""
    if len(geo.region.vertices) < 3:
        raise GeometryError("geometry.region.vertices", "needs at least 3 vertices")
    raw = np.array([[v.latitude_deg, v.longitude_deg, v.altitude_m] for v in geo.region.vertices], float)
    check_lat_lon(raw, "geometry.region.vertices")
    ground = geo.ground_altitude_m or float(raw[:, 2].mean())
    if geo.HasField("georeference"):
        o = geo.georeference.origin
        check_lat_lon(np.array([[o.latitude_deg, o.longitude_deg, o.altitude_m]]), "geometry.georeference.origin")
        return LocalFrame(o.latitude_deg, o.longitude_deg, o.altitude_m, geo.georeference.heading_deg % 360), ground
    return LocalFrame.along_polygon(raw, ground), ground


def to_bridge_uv(frame: LocalFrame, llh: np.ndarray, ground: float) -> np.ndarray:
    enu = frame.geodetic_to_enu(np.c_[llh[:, :2], np.full(len(llh), ground)])
    return (enu @ frame.bridge_to_enu())[:, :2]  # R^T applied to row vectors


def region_of(geo: domain_pb2.BridgeGeometry, frame: LocalFrame, ground: float) -> Region:
    polys = []
    for name, items in (("piers", geo.piers), ("exclusion_zones", geo.exclusion_zones)):
        out = []
        for i, p in enumerate(items):
            llh = _llh(p, ground)
            check_lat_lon(llh, f"geometry.{name}[{i}].vertices")
            out.append(to_bridge_uv(frame, llh, ground))
        polys.append(out)
    return build_region(to_bridge_uv(frame, _llh(geo.region, ground), ground), polys[0], polys[1])


def plan_params(req: pb.PlanFlightRequest) -> PlanParams:
    """Resolved parameters; raises GeometryError naming the field and rule."""
    geo, o = req.geometry, req.options
    top, bot = geo.deck_top_height_m, geo.deck_bottom_height_m
    if not (np.isfinite(top) and top > 0):
        raise GeometryError("geometry.deck_top_height_m", "must be positive")
    if not (np.isfinite(bot) and bot > 0):
        raise GeometryError("geometry.deck_bottom_height_m", "must be positive")
    if bot >= top:
        raise GeometryError("geometry.deck_bottom_height_m", "must be below geometry.deck_top_height_m")
    cam = camera_spec(o.camera)
    for name in ("front_overlap", "side_overlap"):
        v = getattr(o, name)
        if not (np.isfinite(v) and 0.0 <= v <= 0.95):
            raise GeometryError(f"options.{name}", "must be in [0, 0.95]")
    min_off = _positive_or_default(o.min_offset_m, 2.0, "options.min_offset_m")
    offsets = {n: _positive_or_default(getattr(o, n), d, f"options.{n}")
               for n, d in (("top_offset_m", 5.0), ("bottom_offset_m", 3.0), ("side_offset_m", 3.0))}
    if o.target_gsd_mm_per_px:
        gsd = _positive_or_default(o.target_gsd_mm_per_px, 0.0, "options.target_gsd_mm_per_px")
        if any(getattr(o, n) for n in offsets):
            raise GeometryError("options.target_gsd_mm_per_px", "set either the target GSD or the offsets, not both")
        d = cam.distance_for_gsd(gsd)
        if d < min_off:
            raise GeometryError("options.target_gsd_mm_per_px", f"{gsd:g} mm/px needs {d:.2f} m from the surface with "
                                f"this camera, closer than min_offset_m {min_off:g} m")
        offsets = dict.fromkeys(offsets, d)
    for n, v in offsets.items():
        if v < min_off:
            raise GeometryError(f"options.{n}", f"{v:g} m is closer than min_offset_m {min_off:g} m")
    lo, hi = o.gimbal_limits.min_pitch_deg, o.gimbal_limits.max_pitch_deg
    if lo == 0 and hi == 0:
        lo, hi = cam.min_pitch_deg, cam.max_pitch_deg
    if not (-90 <= lo < hi <= 90):
        raise GeometryError("options.gimbal_limits", "needs -90 <= min_pitch_deg < max_pitch_deg <= 90")
    speed = _positive_or_default(o.speed_mps, 25 / 3.6, "options.speed_mps")
    battery = _duration(o.battery_flight_time, 1200.0, "options.battery_flight_time", o.HasField("battery_flight_time"))
    reserve = _duration(o.battery_reserve, 180.0, "options.battery_reserve", o.HasField("battery_reserve"))
    if battery <= reserve:
        raise GeometryError("options.battery_flight_time", "must be longer than options.battery_reserve")
    fov = _positive_or_default(o.line_of_sight_fov_deg, 45.0, "options.line_of_sight_fov_deg")
    if fov >= 180:
        raise GeometryError("options.line_of_sight_fov_deg", "must be below 180 degrees")
    surfaces = tuple(int(s) for s in o.surfaces) or ALL_SURFACES
    if any(s not in ALL_SURFACES for s in surfaces):
        raise GeometryError("options.surfaces", "must be TOP, BOTTOM, LEFT_SIDE or RIGHT_SIDE")
    min_agl = _positive_or_default(o.min_height_agl_m, 1.5, "options.min_height_agl_m")
    max_agl = _positive_or_default(o.max_height_agl_m, 120.0, "options.max_height_agl_m")
    if min_agl >= max_agl:
        raise GeometryError("options.min_height_agl_m", "must be below options.max_height_agl_m")
    tp = o.transition_row_pitch_deg or -45.0
    if not -90 <= tp < 0:
        raise GeometryError("options.transition_row_pitch_deg", "must be in [-90, 0)")
    return PlanParams(
        deck_top_m=top, deck_bottom_m=bot, camera=cam, top_offset_m=offsets["top_offset_m"],
        bottom_offset_m=offsets["bottom_offset_m"], side_offset_m=offsets["side_offset_m"], min_offset_m=min_off,
        obstacle_margin_m=_positive_or_default(o.obstacle_margin_m, 2.0, "options.obstacle_margin_m"),
        front_overlap=o.front_overlap or 0.75, side_overlap=o.side_overlap or 0.75, min_pitch_deg=lo,
        max_pitch_deg=hi, speed_mps=speed,
        transit_speed_mps=_positive_or_default(o.transit_speed_mps, speed, "options.transit_speed_mps"),
        battery_s=battery, reserve_s=reserve,
        dwell_s=_duration(o.dwell_per_photo, 2.0, "options.dwell_per_photo", o.HasField("dwell_per_photo")),
        los_fov_deg=fov, max_operator_distance_m=_positive_or_default(o.max_operator_distance_m, 400.0,
                                                                      "options.max_operator_distance_m"),
        surfaces=surfaces, transition_pitch_deg=tp,
        max_heading_step_deg=_positive_or_default(o.max_heading_step_deg, 15.0, "options.max_heading_step_deg"),
        min_height_agl_m=min_agl, max_height_agl_m=max_agl,
    )  # fmt: skip


def stands(req: pb.PlanFlightRequest, frame: LocalFrame, ground: float, eye: float) -> tuple[list | None, np.ndarray | None]:
    """Given operator stands and home in the bridge frame (None when to be recommended)."""
    o = req.options
    ops = None
    if o.operator_positions:
        llh = np.array([[g.latitude_deg, g.longitude_deg, ground] for g in o.operator_positions])
        check_lat_lon(llh, "options.operator_positions")
        ops = [np.r_[uv, eye] for uv in to_bridge_uv(frame, llh, ground)]
    home = None
    if o.HasField("home_position"):
        g = o.home_position
        llh = np.array([[g.latitude_deg, g.longitude_deg, ground]])
        check_lat_lon(llh, "options.home_position")
        home = np.r_[to_bridge_uv(frame, llh, ground)[0], 0.0]
    return ops, home


def resolved_options(req: pb.PlanFlightRequest, p: PlanParams) -> pb.PlanFlightOptions:
    o = pb.PlanFlightOptions()
    o.CopyFrom(req.options)
    o.top_offset_m, o.bottom_offset_m, o.side_offset_m = p.top_offset_m, p.bottom_offset_m, p.side_offset_m
    o.min_offset_m, o.obstacle_margin_m = p.min_offset_m, p.obstacle_margin_m
    o.front_overlap, o.side_overlap, o.speed_mps, o.transit_speed_mps = p.front_overlap, p.side_overlap, p.speed_mps, p.transit_speed_mps
    o.gimbal_limits.min_pitch_deg, o.gimbal_limits.max_pitch_deg = p.min_pitch_deg, p.max_pitch_deg
    o.battery_flight_time.FromNanoseconds(int(p.battery_s * 1e9))
    o.battery_reserve.FromNanoseconds(int(p.reserve_s * 1e9))
    o.dwell_per_photo.FromNanoseconds(int(p.dwell_s * 1e9))
    o.line_of_sight_fov_deg, o.max_operator_distance_m = p.los_fov_deg, p.max_operator_distance_m
    del o.surfaces[:]
    o.surfaces.extend(p.surfaces)
    o.transition_row_pitch_deg, o.max_heading_step_deg = p.transition_pitch_deg, p.max_heading_step_deg
    o.min_height_agl_m, o.max_height_agl_m = p.min_height_agl_m, p.max_height_agl_m
    if not o.camera.preset and not o.camera.intrinsics.width_px:
        o.camera.preset = DEFAULT_PRESET
    return o


class PlanInputs(NamedTuple):
    """A PlanFlight request checked and converted: parameters, the ENU frame, the region in the bridge frame,
    and the given operator stands and home (None where the planner recommends them)."""

    params: PlanParams
    frame: LocalFrame
    region: Region
    operators: list[np.ndarray] | None
    home: np.ndarray | None


def check_plan_flight(req: pb.PlanFlightRequest, v: Violations) -> None:
    """The geometry rules: the first the geometry breaks is added to `v`, naming its field."""
    if req.HasField("geometry"):
        try:
            checked(req)
        except GeometryError as exc:
            v.add(exc.field, exc.rule)


def checked(req: pb.PlanFlightRequest) -> PlanInputs:
    """Region, parameters and frame of a request; raises GeometryError naming the field."""
    params = plan_params(req)
    frame, ground = frame_of(req.geometry)
    region = region_of(req.geometry, frame, ground)
    ops, home = stands(req, frame, ground, params.operator_eye_height_m)
    if req.options.optimize:
        repair_options(req.options.optimize_options)
    return PlanInputs(params, frame, region, ops, home)


@dataclass(frozen=True)
class RepairOptions:
    """OptimizeOptions resolved; 0 added waypoints or seconds leave the budget to repair (25% of the plan's
    waypoints, 50% of its flight time)."""

    max_iterations: int
    max_added_waypoints: int
    max_added_time_s: float
    require_all: bool
    connectivity: bool  # run connectivity repair after coverage repair
    min_link_share: float  # fraction; links below it get tie photos
    max_tie_photos: int  # 0: 25 % of the plan's photos


def repair_options(opt: pb.OptimizeOptions) -> RepairOptions:
    """Resolved OptimizeOptions; raises GeometryError naming the field."""
    field = "options.optimize_options"
    if not (np.isfinite(opt.min_connectivity_percent) and 0 <= opt.min_connectivity_percent <= 100):
        raise GeometryError(f"{field}.min_connectivity_percent", "must be in [0, 100] (0 means 20)")
    if opt.max_added_tie_photos < 0:
        raise GeometryError(f"{field}.max_added_tie_photos", "must not be negative (0 means 25% of the photos)")
    t = opt.max_added_flight_time
    return RepairOptions(max_iterations=opt.max_iterations or 8, max_added_waypoints=opt.max_added_waypoints,
                         max_added_time_s=t.seconds + t.nanos * 1e-9 if opt.HasField("max_added_flight_time") else 0.0,
                         require_all=opt.require_all_metrics_satisfactory,
                         connectivity=not opt.skip_connectivity_repair,
                         min_link_share=(opt.min_connectivity_percent or 100 * MIN_SHARE) / 100,
                         max_tie_photos=opt.max_added_tie_photos)  # fmt: skip
