"""A request's viewpoints and geometry in the library's terms: camera messages as Cameras, camera poses, flight-plan
waypoints and cameras JSON as world-to-camera Poses, WGS84 polygons in local ENU, and block models of a
BridgeGeometry.

Conventions are the planner's (quality-sim does not import it): local ENU metres, z = height above the ground
under the bridge; world-to-camera x_cam = R x + t with OpenCV camera axes (x right, y down, z forward); a
waypoint's heading is degrees clockwise from north, its gimbal pitch 0 level, -90 nadir, +90 straight up.
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import NamedTuple

import numpy as np
from google.protobuf import json_format
from scipy.spatial.transform import Rotation

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.geodesy import FloatArray, LocalFrame
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb

from . import evaluation as ev
from .render.cameras import SENSORS, Camera, Pose, camera_from_preset, scaled

# Contract preset names (and the renderer's own) -> render.cameras.SENSORS keys.
CAMERA_PRESETS = {"": "phantom4pro", "dji-phantom-4-pro": "phantom4pro", "dji-mavic-3-enterprise": "mavic3e",
                  "dji-zenmuse-h20-wide": "zenmuse_h20", "generic": "generic", **{k: k for k in SENSORS}}  # fmt: skip


# -- cameras and poses ----------------------------------------------------------------------------------------
def camera_from(cam: common_pb2.Camera | None, width: int, height: int) -> Camera:
    """Camera message (preset and/or intrinsics) -> Camera at the render size (0: the camera's own)."""
    name = CAMERA_PRESETS[cam.preset if cam is not None else ""]
    base = camera_from_preset(name)
    if cam is not None and cam.intrinsics.fx_px > 0:
        i = cam.intrinsics
        base = Camera(i.width_px or base.width, i.height_px or base.height, i.fx_px, i.fy_px or i.fx_px, i.cx_px or (i.width_px or base.width) / 2,
                      i.cy_px or (i.height_px or base.height) / 2, i.k1, i.k2, i.p1, i.p2, i.k3, cam.make or base.make,
                      cam.model_name or base.model, i.focal_length_mm or base.focal_length_mm, i.sensor_width_mm or base.sensor_width_mm)  # fmt: skip
    if width:
        base = scaled(base, width / base.width)
        if height:
            base = dataclasses.replace(base, height=height, cy=base.cy * height / max(round(base.height), 1))
    return base


def intrinsics_of(cam: common_pb2.Camera | None) -> Camera:
    """The pinhole camera EvaluatePlan casts with: the message's intrinsics when width, height and fx are set,
    else its preset (default P4P) at full resolution. Lens distortion is ignored: per-element statistics do not
    need it."""
    if cam is not None and cam.intrinsics.fx_px > 0 and cam.intrinsics.width_px > 0 and cam.intrinsics.height_px > 0:
        k = cam.intrinsics
        return Camera(int(k.width_px), int(k.height_px), k.fx_px, k.fy_px or k.fx_px, k.cx_px or k.width_px / 2,
                      k.cy_px or k.height_px / 2)  # fmt: skip
    c = camera_from_preset(CAMERA_PRESETS[cam.preset if cam is not None else ""])
    return Camera(c.width, c.height, c.fx, c.fy, c.cx, c.cy)


def known_camera(cam: common_pb2.Camera) -> bool:
    """True when a camera message has usable intrinsics (width, height, fx) or names a known preset."""
    if cam.intrinsics.fx_px > 0 and cam.intrinsics.width_px > 0 and cam.intrinsics.height_px > 0:
        return True
    return cam.preset in CAMERA_PRESETS


def pose_from(p: common_pb2.CameraPose) -> Pose:
    """CameraPose (rotation, and translation or centre in ENU) -> world-to-camera Pose."""
    q = p.rotation
    R = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    t = np.array([p.translation.x, p.translation.y, p.translation.z])
    if not p.HasField("translation") and p.HasField("centre_enu"):
        c = np.array([p.centre_enu.x, p.centre_enu.y, p.centre_enu.z])
        t = -R @ c
    return Pose(R, t)


def world_to_camera(heading_deg: float, pitch_deg: float) -> FloatArray:
    """Rotation ENU -> camera (OpenCV) for a heading and a gimbal pitch; image right is the heading's right, so a
    nadir photo has its top towards the heading (the planner's convention)."""
    h, p = math.radians(heading_deg), math.radians(pitch_deg)
    f = np.array([math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p)])
    right = np.array([math.cos(h), -math.sin(h), 0.0])
    down = np.cross(f, right)
    return np.stack([right, down, f])


def waypoint_pose(w: domain_pb2.Waypoint) -> Pose:
    """A planner waypoint (ENU position, heading, gimbal pitch) -> world-to-camera Pose."""
    R = world_to_camera(w.heading_deg, w.gimbal_pitch_deg)
    c = np.array([w.position_enu.x, w.position_enu.y, w.position_enu.z])
    return Pose(R, -R @ c)


def photo_waypoints(plan: domain_pb2.FlightPlan) -> list[domain_pb2.Waypoint]:
    return [w for w in plan.waypoints if w.take_photo]


def frames_of_poses(poses: list[Pose], ids: list[str]) -> list[ev.Frame]:
    return [ev.Frame(i, p.R, p.centre) for p, i in zip(poses, ids, strict=True)]


class Viewpoints(NamedTuple):
    """Camera poses with their viewpoint ids, and the camera message that came with them (None when none)."""

    poses: list[Pose]
    ids: list[str]
    camera: common_pb2.Camera | None


def list_viewpoints(vl: domain_pb2.ViewpointList) -> Viewpoints:
    return Viewpoints([pose_from(v.pose) for v in vl.viewpoints], [v.viewpoint_id or str(i) for i, v in enumerate(vl.viewpoints)],
                      vl.camera if vl.HasField("camera") else None)  # fmt: skip


def plan_viewpoints(plan: domain_pb2.FlightPlan) -> Viewpoints:
    """A flight plan's photo waypoints as poses, ids (the waypoint index) and its camera."""
    wps = photo_waypoints(plan)
    return Viewpoints([waypoint_pose(w) for w in wps], [str(w.index) for w in wps], plan.camera if plan.HasField("camera") else None)


def cameras_viewpoints(data: bytes) -> Viewpoints:
    """A cameras JSON (SimulateCapture's cameras_ground_truth: R, t per image, and the camera)."""
    doc = json.loads(data)
    images = doc.get("images", [])
    poses = [Pose(np.asarray(im["R"], float), np.asarray(im["t"], float)) for im in images]
    camera = json_format.ParseDict(doc["camera"], common_pb2.Camera(), ignore_unknown_fields=True) if "camera" in doc else None
    return Viewpoints(poses, [str(im.get("viewpoint_id", i)) for i, im in enumerate(images)], camera)


def flight_plan_from_json(data: bytes) -> domain_pb2.FlightPlan:
    """A flight plan JSON artifact (PlanFlight's role "flight_plan"); raises json_format.ParseError."""
    return json_format.Parse(data.decode(), domain_pb2.FlightPlan(), ignore_unknown_fields=True)


# -- geometry -------------------------------------------------------------------------------------------------
def polygon_llh(poly: common_pb2.GeoPolygon) -> FloatArray:
    return np.array([[v.latitude_deg, v.longitude_deg, v.altitude_m] for v in poly.vertices], float).reshape(-1, 3)


def geometry_frame(geo: domain_pb2.BridgeGeometry) -> LocalFrame:
    """The local ENU frame of a BridgeGeometry: its georeference, else (as the planner) the region's centroid at
    the ground altitude, heading along the region's longest edge."""
    raw = polygon_llh(geo.region)
    ground = geo.ground_altitude_m or float(raw[:, 2].mean())
    if geo.HasField("georeference"):
        return LocalFrame.from_geo_reference(geo.georeference)
    return LocalFrame.along_polygon(raw, ground)


def polygon_enu(poly: common_pb2.GeoPolygon, frame: LocalFrame) -> FloatArray:
    """(N,2) local ENU of a WGS84 polygon (horizontal position only, projected at the frame's altitude)."""
    raw = polygon_llh(poly)
    return frame.geodetic_to_enu(np.c_[raw[:, :2], np.full(len(raw), frame.height_m)])[:, :2]


def block_model_of(geo: domain_pb2.BridgeGeometry, frame: LocalFrame | None = None) -> ev.ElementModel:
    """Block model (deck slab, pier prisms, ground) of a BridgeGeometry in `frame` (default: the geometry's own)."""
    frame = frame or geometry_frame(geo)
    region = polygon_enu(geo.region, frame)
    piers = [polygon_enu(p, frame) for p in geo.piers]
    return ev.block_model(region, piers, deck_top_m=geo.deck_top_height_m, deck_bottom_m=geo.deck_bottom_height_m)


class EvaluationInputs(NamedTuple):
    """What EvaluatePlan reads from its viewpoints: frames, the pinhole camera, the plan's ENU frame and its
    bridge geometry (None when the viewpoints carry none)."""

    frames: list[ev.Frame]
    camera: Camera
    frame: LocalFrame | None
    geometry: domain_pb2.BridgeGeometry | None


def list_evaluation_inputs(vl: domain_pb2.ViewpointList) -> EvaluationInputs:
    vp = list_viewpoints(vl)
    frame = LocalFrame.from_geo_reference(vl.georeference) if vl.HasField("georeference") else None
    return EvaluationInputs(frames_of_poses(vp.poses, vp.ids), intrinsics_of(vp.camera), frame, None)


def plan_evaluation_inputs(plan: domain_pb2.FlightPlan) -> EvaluationInputs:
    vp = plan_viewpoints(plan)
    frame = LocalFrame.from_geo_reference(plan.georeference) if plan.HasField("georeference") else None
    geometry = plan.geometry if plan.HasField("geometry") and len(plan.geometry.region.vertices) >= 3 else None
    return EvaluationInputs(frames_of_poses(vp.poses, vp.ids), intrinsics_of(vp.camera), frame, geometry)


def region_of_interest(req: pb.EvaluatePlanRequest, geometry: domain_pb2.BridgeGeometry | None) -> common_pb2.GeoPolygon | None:
    """The options' region of interest, else the plan's inspection region, else the block model's (None: all)."""
    if req.options.HasField("region_of_interest"):
        return req.options.region_of_interest
    if geometry is not None:
        return geometry.region
    if req.prior_model.WhichOneof("source") == "block_model_geometry":
        return req.prior_model.block_model_geometry.region
    return None
