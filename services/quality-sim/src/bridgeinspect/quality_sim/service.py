"""quality-sim service, gRPC layer: digital twin, capture simulation, point clouds and datasets.

The servicer checks each request (contract-level rules, then service rules naming the field) and starts
a long-running operation; the handlers convert the messages into the pure library's dataclasses, run it,
upload the outputs through the operation context (under the operation's prefix, removed on failure or
cancel) and return the response. EvaluatePlan grades a flight plan or pose list against an a-priori model
(seed 002 Table 4) with the `evaluation` library; flight plans become camera poses through `plans`.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import time
from datetime import UTC, datetime, timedelta
from functools import lru_cache
from pathlib import Path

import grpc
import numpy as np
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import json_format
from scipy.spatial.transform import Rotation

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.core.errors import bad_field
from bridgeinspect.core.operations import OperationContext, OperationSpec
from bridgeinspect.core.server import Runtime, ServiceDefinition
from bridgeinspect.core.servicer import Pending, start_operation, with_pending
from bridgeinspect.core.validation import Violations, check_request
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as pb
from bridgeinspect.quality_sim.v1 import quality_sim_pb2_grpc

from . import evaluation as ev
from . import plans
from .datasets import CLASSES, generate, girder_span_poses
from .pointclouds import sample_point_cloud, write_ply
from .render.cameras import SENSORS, Camera, Pose, camera_from_preset, look_at, scaled
from .render.exif import exif_bytes, jpeg_bytes
from .render.labels import frame_labels, rle_encode
from .render.raycaster import Renderer, RenderSettings
from .twin.bridges import Bridge, build_bridge, preset
from .twin.connections import connection_box
from .twin.georef import Georeference
from .twin.groundtruth import fingerprint, write_twin

SERVICE = "quality-sim"
PENDING: dict[str, Pending] = {}  # every RPC is built

PRESETS = {0: "default", 1: "default", 2: "concrete-beam", 3: "seed002-project1", 4: "seed002-project2", 5: "benchmark-35"}
CAMERA_PRESETS = {"": "phantom4pro", "dji-phantom-4-pro": "phantom4pro", "dji-mavic-3-enterprise": "mavic3e",
                  "dji-zenmuse-h20-wide": "zenmuse_h20", "generic": "generic", **{k: k for k in SENSORS}}  # fmt: skip
OBJECT_CLASS = {"bolt": common_pb2.OBJECT_CLASS_BOLT, "crack": common_pb2.OBJECT_CLASS_CRACK, "spall": common_pb2.OBJECT_CLASS_SPALL,
                "exposed_rebar": common_pb2.OBJECT_CLASS_EXPOSED_REBAR, "efflorescence": common_pb2.OBJECT_CLASS_EFFLORESCENCE,
                "corrosion": common_pb2.OBJECT_CLASS_CORROSION}  # fmt: skip
DATASET_NAMES = {1: "splice-plate", 2: "girder-span", 3: "detector-train", 4: "detector-val"}
MAX_IMAGE_PX = 8192


# --- conversions ---------------------------------------------------------------------------------------
def bridge_params(spec: pb.TwinSpec):  # noqa: ANN201
    """TwinSpec -> BridgeParams (preset, then every non-zero override)."""
    p = preset(PRESETS[spec.preset])
    q = spec.parameters
    over: dict = {}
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
        over["soffit_height"] = float(q.deck_top_height_m) - over.get("deck_thickness", p.deck_thickness)
    if spec.defects.none:
        over["defect_counts"] = tuple((c, 0) for c, _ in p.defect_counts)
    if spec.HasField("georeference"):
        g = spec.georeference
        over["georef"] = Georeference(g.origin.latitude_deg, g.origin.longitude_deg, g.origin.altitude_m, g.heading_deg)
    return dataclasses.replace(p, **over)


@lru_cache(maxsize=4)
def _bridge_cached(spec_bytes: bytes) -> Bridge:
    spec = pb.TwinSpec.FromString(spec_bytes)
    return build_bridge(bridge_params(spec), int(spec.seed))


def twin_from(source: pb.TwinSource) -> Bridge:
    return _bridge_cached(source.spec.SerializeToString(deterministic=True))


def resolve_twin(ctx: OperationContext, source: pb.TwinSource, field: str) -> None:
    """Turn a twin given as an earlier GenerateTwin's ground-truth document into the spec recorded in it
    (in place), after checking that the spec still rebuilds the same twin (fingerprint of mesh and bolts)."""
    if source.WhichOneof("source") != "ground_truth":
        return
    key = source.ground_truth.key
    try:
        doc = json.loads(ctx.store.get_bytes(key))
    except Exception as exc:  # noqa: BLE001 - missing object, not JSON: both are the caller's input
        raise bad_field(f"{field}.ground_truth", f"cannot read {key!r} as a twin ground-truth JSON: {exc}", service=SERVICE) from None
    if not isinstance(doc, dict) or not isinstance(doc.get("twin_spec"), dict):
        raise bad_field(f"{field}.ground_truth", "the document records no twin_spec (written by GenerateTwin from schema 1 with spec)", service=SERVICE)
    try:
        spec = json_format.ParseDict(doc["twin_spec"], pb.TwinSpec())
    except json_format.ParseError as exc:
        raise bad_field(f"{field}.ground_truth", f"its twin_spec is not a TwinSpec: {exc}", service=SERVICE) from None
    v = Violations(service=SERVICE)
    _check_twin(v, pb.TwinSource(spec=spec), f"{field}.ground_truth.twin_spec")
    v.raise_if_any()
    if doc.get("fingerprint") and doc["fingerprint"] != fingerprint(twin_from(pb.TwinSource(spec=spec))):
        raise bad_field(f"{field}.ground_truth", "its spec no longer rebuilds the same twin (fingerprint differs): regenerate it", service=SERVICE)
    source.spec.CopyFrom(spec)


def camera_from(cam: common_pb2.Camera | None, width: int, height: int) -> Camera:
    """Camera message (preset and/or intrinsics) -> Camera at the render size."""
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


def pose_from(p: common_pb2.CameraPose) -> Pose:
    q = p.rotation
    R = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    t = np.array([p.translation.x, p.translation.y, p.translation.z])
    if not p.HasField("translation") and p.HasField("centre_enu"):
        c = np.array([p.centre_enu.x, p.centre_enu.y, p.centre_enu.z])
        t = -R @ c
    return Pose(R, t)


def pose_from_waypoint(w: domain_pb2.Waypoint) -> Pose:
    """The planner's convention: heading / gimbal pitch -> world-to-camera (image right = the heading's right)."""
    return plans.waypoint_pose(w)


def pose_message(pose: Pose, bridge: Bridge) -> common_pb2.CameraPose:
    x, y, z, w = Rotation.from_matrix(pose.R).as_quat()
    c = pose.centre
    lat, lon, alt = bridge.params.georef.enu_to_wgs84(c[None])[0]
    return common_pb2.CameraPose(
        rotation=common_pb2.Quaternion(w=w, x=x, y=y, z=z), translation=common_pb2.Vector3(x=pose.t[0], y=pose.t[1], z=pose.t[2]),
        centre_enu=common_pb2.Vector3(x=c[0], y=c[1], z=c[2]), centre_wgs84=common_pb2.GeoPoint(latitude_deg=lat, longitude_deg=lon, altitude_m=alt),
    )  # fmt: skip


def _viewpoints(ctx: OperationContext | None, req, field: str, bridge: Bridge | None = None) -> tuple[list[Pose], list[str], common_pb2.Camera | None]:  # noqa: ANN001
    """Poses, viewpoint ids and the camera of a request's flight plan / artifact / viewpoint list."""
    which = req.WhichOneof(field)
    if which == "viewpoint_list":
        vl = req.viewpoint_list
        return [pose_from(v.pose) for v in vl.viewpoints], [v.viewpoint_id or str(i) for i, v in enumerate(vl.viewpoints)], (vl.camera if vl.HasField("camera") else None)
    if which in ("flight_plan", "flight_plan_artifact"):
        plan = req.flight_plan
        if which == "flight_plan_artifact":
            assert ctx is not None
            plan = json_format.Parse(ctx.store.get_bytes(req.flight_plan_artifact.key).decode(), domain_pb2.FlightPlan(), ignore_unknown_fields=True)
        wps = [w for w in plan.waypoints if w.take_photo]
        return [pose_from_waypoint(w) for w in wps], [str(w.index) for w in wps], (plan.camera if plan.HasField("camera") else None)
    if which == "cameras":  # a cameras JSON (SimulateCapture's cameras_ground_truth): R, t per image
        assert ctx is not None
        doc = json.loads(ctx.store.get_bytes(req.cameras.key))
        images = doc.get("images", [])
        poses = [Pose(np.asarray(im["R"], float), np.asarray(im["t"], float)) for im in images]
        camera = json_format.ParseDict(doc["camera"], common_pb2.Camera(), ignore_unknown_fields=True) if "camera" in doc else None
        return poses, [str(im.get("viewpoint_id", i)) for i, im in enumerate(images)], camera
    if which is None and field == "viewpoints" and bridge is not None:
        # No plan given: the twin's built-in planner-style path over its first span (see the contract).
        poses = girder_span_poses(bridge)
        return poses, [f"default-{i:04d}" for i in range(len(poses))], None
    return [], [], None


def connection_regions(bridge: Bridge, element_ids: set[int] | None = None) -> list[domain_pb2.ConnectionRegion]:
    """The twin's bolted connections as regions for bolt-tda (oriented plate boxes in local ENU)."""
    out = []
    for conn in bridge.connections:
        if element_ids is not None and conn.element_id not in element_ids:
            continue
        box = connection_box(conn, bridge.bolts)
        x, y, z, w = Rotation.from_matrix(box.axes).as_quat()
        c, h, n = box.centre, box.half_extents, box.axes[:, 2]
        diameters = {bridge.bolts[i].diameter for i in conn.bolt_ids}
        region = domain_pb2.ConnectionRegion(
            connection_id=f"connection-{conn.id}", element_id=str(conn.element_id),
            region=common_pb2.BoundingBox3D(centre=common_pb2.Vector3(x=c[0], y=c[1], z=c[2]),
                                            half_extents_m=common_pb2.Vector3(x=h[0], y=h[1], z=h[2]),
                                            rotation=common_pb2.Quaternion(w=w, x=x, y=y, z=z)),
            plate_normal=common_pb2.Vector3(x=n[0], y=n[1], z=n[2]),
            bolt_diameter_mm=1000 * diameters.pop() if len(diameters) == 1 else 0.0,
        )
        out.append(region)
    return out


def _check_twin(v: Violations, twin: pb.TwinSource, field: str) -> None:
    if twin.WhichOneof("source") == "ground_truth":
        if not twin.ground_truth.key:
            v.add(f"{field}.ground_truth.key", "required: the twin_ground_truth artifact of an earlier GenerateTwin")
    elif twin.WhichOneof("source") is None:
        v.add(field, "required: a twin spec")
    elif twin.spec.preset not in PRESETS:
        v.add(f"{field}.spec.preset", "unknown preset")
    elif any(s <= 0 for s in twin.spec.parameters.span_lengths_m):
        v.add(f"{field}.spec.parameters.span_lengths_m", "every span must be positive")


def _check_geometry(v: Violations, g: domain_pb2.BridgeGeometry, field: str) -> None:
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


def resolved_thresholds(t: pb.QualityThresholds) -> ev.Thresholds:
    d = ev.Thresholds()
    return ev.Thresholds(
        t.visibility_acceptable_min_observations or d.visibility_acceptable,
        t.visibility_satisfactory_min_observations or d.visibility_satisfactory,
        t.resolution_satisfactory_max_mm_per_px or d.resolution_satisfactory_mm,
        t.resolution_acceptable_max_mm_per_px or d.resolution_acceptable_mm,
        t.orientation_satisfactory_max_deg or d.orientation_satisfactory_deg,
        t.orientation_acceptable_max_deg or d.orientation_acceptable_deg,
    )


def _check_evaluate(v: Violations, req: pb.EvaluatePlanRequest) -> None:
    which = req.WhichOneof("viewpoints")
    if which is None:
        v.add("viewpoints", "required: one of flight_plan, flight_plan_artifact or viewpoint_list")
    elif which == "flight_plan":
        if not plans.photo_waypoints(req.flight_plan):
            v.add("flight_plan.waypoints", "at least one waypoint with take_photo")
        if req.flight_plan.HasField("camera") and not plans.known_camera(req.flight_plan.camera):
            v.add("flight_plan.camera", "intrinsics (width, height, fx) or a known preset")
    elif which == "flight_plan_artifact" and not req.flight_plan_artifact.key:
        v.add("flight_plan_artifact.key", "required: a flight plan JSON artifact (role flight_plan)")
    elif which == "viewpoint_list":
        if not req.viewpoint_list.viewpoints:
            v.add("viewpoint_list.viewpoints", "at least one viewpoint")
        if req.viewpoint_list.HasField("camera") and not plans.known_camera(req.viewpoint_list.camera):
            v.add("viewpoint_list.camera", "intrinsics (width, height, fx) or a known preset")
    src = req.prior_model.WhichOneof("source")
    if src == "twin":
        _check_twin(v, req.prior_model.twin, "prior_model.twin")
    elif src == "mesh":
        key = req.prior_model.mesh.key
        if not key:
            v.add("prior_model.mesh.key", "required: a PLY, OBJ or glTF mesh artifact")
        elif not key.lower().endswith(plans.MESH_SUFFIXES):
            v.add("prior_model.mesh.key", f"a mesh file ending in one of {', '.join(plans.MESH_SUFFIXES)}")
    elif src == "block_model_geometry":
        _check_geometry(v, req.prior_model.block_model_geometry, "prior_model.block_model_geometry")
    elif which == "viewpoint_list" or (which == "flight_plan" and not req.flight_plan.HasField("geometry")):
        v.add("prior_model", "required: the viewpoints carry no bridge geometry to build a block model from")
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
    t = o.thresholds
    names = ("visibility_acceptable_min_observations", "visibility_satisfactory_min_observations",
             "resolution_satisfactory_max_mm_per_px", "resolution_acceptable_max_mm_per_px",
             "orientation_satisfactory_max_deg", "orientation_acceptable_max_deg")
    bad = False
    for f in names:
        if getattr(t, f) < 0:
            v.add(f"options.thresholds.{f}", "not negative (0 means the Table 4 default)")
            bad = True
    for f in ("orientation_satisfactory_max_deg", "orientation_acceptable_max_deg"):
        if getattr(t, f) > 90:
            v.add(f"options.thresholds.{f}", "at most 90 degrees")
            bad = True
    if not bad:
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


# --- servicer ----------------------------------------------------------------------------------------
class QualitySimServicer(with_pending(quality_sim_pb2_grpc.QualitySimServiceServicer, service=SERVICE, pending=PENDING)):  # type: ignore[misc]
    """Validates each request and hands it to the operation manager."""

    def __init__(self, runtime: Runtime) -> None:
        self.runtime = runtime

    def EvaluatePlan(self, request: pb.EvaluatePlanRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        _check_evaluate(v, request)
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def SimulateCapture(self, request: pb.SimulateCaptureRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        _check_twin(v, request.twin, "twin")
        if request.WhichOneof("viewpoints") == "viewpoint_list" and not request.viewpoint_list.viewpoints:
            v.add("viewpoint_list.viewpoints", "at least one viewpoint")
        o = request.options
        if o.camera.preset and o.camera.preset not in CAMERA_PRESETS:
            v.add("options.camera.preset", f"unknown preset; one of {sorted(CAMERA_PRESETS)}")
        for f in ("width_px", "height_px"):
            if not 0 <= getattr(o, f) <= MAX_IMAGE_PX:
                v.add(f"options.{f}", f"in [0, {MAX_IMAGE_PX}]")
        if not 0 <= o.noise_sigma <= 0.2:
            v.add("options.noise_sigma", "in [0, 0.2]")
        if o.jpeg_quality and not 1 <= o.jpeg_quality <= 100:
            v.add("options.jpeg_quality", "in [1, 100]")
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def GenerateTwin(self, request: pb.GenerateTwinRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        _check_twin(v, pb.TwinSource(spec=request.spec), "spec")
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def GenerateDataset(self, request: pb.GenerateDatasetRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        if request.dataset not in DATASET_NAMES:
            v.add("dataset", "required: one of the named datasets")
        o = request.options
        for f in ("width_px", "height_px"):
            if not 0 <= getattr(o, f) <= MAX_IMAGE_PX:
                v.add(f"options.{f}", f"in [0, {MAX_IMAGE_PX}]")
        if o.image_count < 0:
            v.add("options.image_count", "not negative")
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)

    def SamplePointCloud(self, request: pb.SamplePointCloudRequest, context: grpc.ServicerContext) -> lro.Operation:  # noqa: N802
        v = check_request(request, service=SERVICE)
        _check_twin(v, request.twin, "twin")
        if request.WhichOneof("visibility") is None:
            v.add("visibility", "required: flight_plan, viewpoint_list or cameras")
        elif request.WhichOneof("visibility") == "cameras" and not request.cameras.key:
            v.add("cameras.key", "required: a cameras JSON artifact (role cameras_ground_truth)")
        for i, e in enumerate(request.options.element_ids):
            if not e.isdigit():
                v.add(f"options.element_ids[{i}]", "must be a twin element id (an integer)")
        o = request.options
        if o.point_spacing_mm < 0 or (0 < o.point_spacing_mm < 0.5):
            v.add("options.point_spacing_mm", "0 (default 3 mm) or at least 0.5 mm")
        if not 0 <= o.outlier_fraction <= 0.5:
            v.add("options.outlier_fraction", "in [0, 0.5]")
        v.raise_if_any()
        return start_operation(self.runtime, request, service=SERVICE)


# --- handlers ----------------------------------------------------------------------------------------
def simulate_capture(ctx: OperationContext, req: pb.SimulateCaptureRequest) -> pb.SimulateCaptureResponse:
    o = req.options
    ctx.progress("twin", 1, "building the twin")
    resolve_twin(ctx, req.twin, "twin")
    bridge = twin_from(req.twin)
    poses, ids, plan_cam = _viewpoints(ctx, req, "viewpoints", bridge)
    cam_msg = o.camera if o.HasField("camera") else plan_cam
    cam = camera_from(cam_msg, o.width_px, o.height_px)
    if o.disable_distortion:
        cam = dataclasses.replace(cam, k1=0.0, k2=0.0, p1=0.0, p2=0.0, k3=0.0)
    r = Renderer(bridge)
    ctx.progress("exposure", 3, "metering one exposure for the capture")
    ev = r.meter(cam, poses) + o.exposure_compensation_ev
    noise = 0.0 if o.disable_noise else (o.noise_sigma or 0.01)
    gps_h, gps_v = o.gps_horizontal_sigma_m or 1.0, o.gps_vertical_sigma_m or 2.0
    start = o.capture_start_time.ToDatetime() if o.HasField("capture_start_time") else datetime(2025, 6, 1, 10, 0, 0)
    step = o.capture_interval.ToTimedelta() if o.HasField("capture_interval") else timedelta(seconds=2)
    meta: pb.SimulateCaptureMetadata = ctx.metadata  # type: ignore[assignment]
    meta.images_total = len(poses)
    resp = pb.SimulateCaptureResponse(camera=common_pb2.Camera(camera_id="sim-camera", make=cam.make, model_name=cam.model, intrinsics=common_pb2.CameraIntrinsics(
        model=common_pb2.CAMERA_MODEL_FULL_OPENCV, width_px=cam.width, height_px=cam.height, fx_px=cam.fx, fy_px=cam.fy, cx_px=cam.cx, cy_px=cam.cy,
        k1=cam.k1, k2=cam.k2, k3=cam.k3, p1=cam.p1, p2=cam.p2, sensor_width_mm=cam.sensor_width_mm, focal_length_mm=cam.focal_length_mm)))  # fmt: skip
    records, coco_images, coco_anns, counts = [], [], [], {}
    rng = np.random.default_rng(int(req.twin.spec.seed) + 17)
    t0, rays = time.perf_counter(), 0
    for i, (pose, vid) in enumerate(zip(poses, ids, strict=True)):
        ctx.check_cancelled()
        st = RenderSettings(shadows=not o.disable_shadows, noise=noise, exposure_ev=ev, seed=i, depth=True)
        frame = r.render(cam, pose, st)
        rays += frame.rays_cast
        labels = [x for x in frame_labels(bridge, cam, pose, frame, min_pixels=o.min_visible_pixels or 6) if x.visible_fraction >= o.min_visible_fraction]
        recorded = pose.centre + rng.normal(0, 1, 3) * [gps_h, gps_h, gps_v]
        lat, lon, alt = bridge.params.georef.enu_to_wgs84(recorded[None])[0]
        taken = start + step * i
        name = f"img_{i:05d}"
        img_ref = ctx.put_bytes(jpeg_bytes(frame.image, exif_bytes(camera=cam, latitude=lat, longitude=lon, altitude=alt, taken=taken)),
                                f"images/{name}.jpg", role="image", media_type="image/jpeg")  # fmt: skip
        si = pb.SimulatedImage(viewpoint_id=vid, view=common_pb2.ImageView(image_id=name, image=img_ref, camera_id="sim-camera",
                               pose=pose_message(pose, bridge), recorded_position=common_pb2.GeoPoint(latitude_deg=lat, longitude_deg=lon, altitude_m=alt)))  # fmt: skip
        si.view.capture_time.FromDatetime(taken.replace(tzinfo=UTC) if taken.tzinfo is None else taken)
        if o.write_depth_maps:
            path = ctx.work_dir() / f"{name}.npy"
            np.save(path, frame.depth.astype(np.float32))
            si.depth_map.CopyFrom(ctx.put_file(path, f"depth/{name}.npy", role="depth_map", media_type="application/x-npy"))
        for k, lab in enumerate(labels):
            x0, y0, x1, y1 = lab.bbox
            oid = f"bolt-{lab.object_id}" if lab.kind == "bolt" else f"defect-{lab.object_id}"
            elem = bridge.bolts[lab.object_id].connection_id if lab.kind == "bolt" else bridge.defects[lab.object_id].element_id
            si.labels.add(object_id=oid, object_class=OBJECT_CLASS[lab.kind], box=common_pb2.BoundingBox2D(x_min_px=x0, y_min_px=y0, x_max_px=x1, y_max_px=y1),
                          visible_fraction=lab.visible_fraction, visible_pixels=lab.pixel_count, mask_index=k,
                          element_id=str(bridge.connections[elem].element_id if lab.kind == "bolt" else elem))  # fmt: skip
            counts.setdefault(lab.kind, [0, set()])
            counts[lab.kind][0] += 1
            counts[lab.kind][1].add(i)
            coco_anns.append({"id": len(coco_anns) + 1, "image_id": i, "category_id": CLASSES.index(lab.kind) + 1, "bbox": [x0, y0, x1 - x0, y1 - y0],
                              "area": lab.pixel_count, "iscrowd": 0, "segmentation": rle_encode(lab.mask) if o.write_masks else [],
                              "object_id": oid, "visible_fraction": lab.visible_fraction})  # fmt: skip
        coco_images.append({"id": i, "file_name": f"images/{name}.jpg", "width": cam.width, "height": cam.height})
        records.append({"image": f"images/{name}.jpg", "viewpoint_id": vid, "R": pose.R.round(9).tolist(), "t": pose.t.round(9).tolist(),
                        "centre_enu": pose.centre.round(6).tolist(), "recorded_gps": [lat, lon, alt], "taken": taken.isoformat()})  # fmt: skip
        resp.images.append(si)
        meta.images_rendered = i + 1
        meta.frames_per_second = (i + 1) / max(time.perf_counter() - t0, 1e-9)
        ctx.progress("render", 5 + 90 * (i + 1) / len(poses), f"image {i + 1} of {len(poses)}", done=i + 1, total=len(poses))
    dt = time.perf_counter() - t0
    cam_doc = {"camera": json_format.MessageToDict(resp.camera), "frame": "local ENU metres; x_cam = R x + t (OpenCV)",
               "georeference": dataclasses.asdict(bridge.params.georef), "images": records, "exposure_ev": ev}  # fmt: skip
    resp.cameras_ground_truth.CopyFrom(ctx.put_json(cam_doc, "cameras_ground_truth.json", role="cameras_ground_truth"))
    cats = [{"id": k + 1, "name": c} for k, c in enumerate(CLASSES)]
    resp.labels_coco.CopyFrom(ctx.put_json({"images": coco_images, "annotations": coco_anns, "categories": cats}, "labels_coco.json", role="labels_coco"))
    for kind, (n, imgs) in sorted(counts.items()):
        resp.label_counts.add(object_class=OBJECT_CLASS[kind], instances=n, images=len(imgs))
    resp.frames_per_second = len(poses) / max(dt, 1e-9)
    resp.rays_per_second = rays / max(dt, 1e-9)
    resp.render_duration.FromTimedelta(timedelta(seconds=dt))
    manifest = {"images": [json_format.MessageToDict(x.view.image) for x in resp.images], "exposure_ev": ev, "twin_spec": json_format.MessageToDict(req.twin.spec)}
    resp.manifest.CopyFrom(ctx.put_json(manifest, "manifest.json", role="capture_manifest"))
    return resp


def generate_twin(ctx: OperationContext, req: pb.GenerateTwinRequest) -> pb.GenerateTwinResponse:
    ctx.progress("build", 5, "building the twin")
    bridge = twin_from(pb.TwinSource(spec=req.spec))
    meta: pb.GenerateTwinMetadata = ctx.metadata  # type: ignore[assignment]
    meta.elements_built, meta.defects_placed = len(bridge.elements), len(bridge.defects)
    ctx.progress("write", 60, "writing ground truth and meshes")
    paths = write_twin(bridge, ctx.work_dir() / "twin", json_format.MessageToDict(req.spec))
    resp = pb.GenerateTwinResponse()
    resp.summary.resolved_spec.CopyFrom(req.spec)
    resp.summary.bolt_count = len(bridge.bolts)
    resp.summary.triangle_count = bridge.mesh.face_count
    resp.summary.connections.extend(connection_regions(bridge))
    resp.summary.geometry.CopyFrom(plans.twin_geometry(bridge))  # what PlanFlight plans over
    for bolt in bridge.bolts:
        if not bolt.present:
            resp.summary.missing_bolts.add(
                bolt_id=f"bolt-{bolt.id}", connection_id=f"connection-{bolt.connection_id}",
                centre_enu=common_pb2.Vector3(x=bolt.centre[0], y=bolt.centre[1], z=bolt.centre[2]),
                axis=common_pb2.Vector3(x=bolt.axis[0], y=bolt.axis[1], z=bolt.axis[2]),
                diameter_mm=1000 * bolt.diameter, present=False)
    resp.ground_truth.CopyFrom(ctx.put_file(paths["ground_truth"], "ground_truth.json", role="twin_ground_truth", media_type="application/json"))
    resp.mesh_ply.CopyFrom(ctx.put_file(paths["ply"], "twin.ply", role="twin_mesh_ply", media_type="application/x-ply"))
    resp.mesh_gltf.CopyFrom(ctx.put_file(paths["gltf"], "twin.gltf", role="twin_mesh_gltf", media_type="model/gltf+json"))
    ctx.progress("preview", 85, "rendering a preview")
    p = bridge.params
    eye = bridge.to_enu(np.array([[p.length * 0.5, -(p.deck_width + p.length * 0.6), p.soffit_height * 1.2]]))[0]
    target = bridge.to_enu(np.array([[p.length * 0.5, 0.0, p.soffit_height * 0.6]]))[0]
    r = Renderer(bridge)
    cam = camera_from_preset("generic", width=800, height=600)
    frame = r.render(cam, look_at(eye, target), RenderSettings(noise=0.0))
    from PIL import Image

    png = ctx.work_dir() / "preview.png"
    Image.fromarray(frame.image).save(png)
    resp.preview_png.CopyFrom(ctx.put_file(png, "preview.png", role="twin_preview", media_type="image/png"))
    return resp


def generate_dataset(ctx: OperationContext, req: pb.GenerateDatasetRequest) -> pb.GenerateDatasetResponse:
    name = DATASET_NAMES[req.dataset]
    o = req.options
    out = ctx.work_dir() / "dataset"
    meta: pb.GenerateDatasetMetadata = ctx.metadata  # type: ignore[assignment]

    def progress(it, total):  # noqa: ANN001, ANN202
        meta.images_total = total
        for k, rec in enumerate(it):
            meta.images_done = k + 1
            ctx.progress("render", 90 * (k + 1) / total, f"image {k + 1} of {total}", done=k + 1, total=total)
            yield rec

    generate(name, out, seed=int(req.seed), width=o.width_px or 1024, height=o.height_px or 768, limit=o.image_count or None,
             workers=max(1, o.capture.workers or 1), progress=progress)  # fmt: skip
    ctx.progress("upload", 92, "uploading")
    prefix = o.prefix.strip("/") + "/" if o.prefix else ""
    resp = pb.GenerateDatasetResponse(dataset=req.dataset, seed=req.seed, bucket=ctx.store.bucket, prefix=ctx.artifact_prefix + prefix)
    files = []
    for f in sorted(out.rglob("*")):
        if not f.is_file():
            continue
        rel = f.relative_to(out).as_posix()
        role = {"coco.json": "dataset_coco", "poses.json": "cameras_ground_truth", "ground_truth.json": "twin_ground_truth"}.get(f.name, "dataset_file")
        ref = ctx.put_file(f, prefix + rel, role=role)
        files.append({"path": rel, "sha256": ref.sha256, "size_bytes": ref.size_bytes})
        if f.name == "coco.json":
            resp.coco_annotations.CopyFrom(ref)
        elif f.name == "poses.json":
            resp.cameras_ground_truth.CopyFrom(ref)
        elif f.name == "ground_truth.json":
            resp.twin_ground_truths.append(ref)
    coco = json.loads((out / "coco.json").read_text())
    resp.image_count = len(coco["images"])
    per: dict[str, list] = {}
    for a in coco["annotations"]:
        c = CLASSES[a["category_id"] - 1]
        per.setdefault(c, [0, set()])
        per[c][0] += 1
        per[c][1].add(a["image_id"])
    for c, (n, imgs) in sorted(per.items()):
        resp.instance_counts.add(object_class=OBJECT_CLASS[c], instances=n, images=len(imgs))
    resp.manifest.CopyFrom(ctx.put_json({"dataset": name, "seed": int(req.seed), "files": files, "options": json_format.MessageToDict(o)},
                                        prefix + "manifest.json", role="dataset_manifest"))  # fmt: skip
    return resp


def sample_cloud(ctx: OperationContext, req: pb.SamplePointCloudRequest) -> pb.SamplePointCloudResponse:
    o = req.options
    resolve_twin(ctx, req.twin, "twin")
    bridge = twin_from(req.twin)
    poses, _, plan_cam = _viewpoints(ctx, req, "visibility", bridge)
    cam = camera_from(plan_cam, plan_cam.intrinsics.width_px if plan_cam else 0,
                      plan_cam.intrinsics.height_px if plan_cam else 0)
    elements = {int(e) for e in o.element_ids} or None
    crop = None
    if o.HasField("crop"):
        b = o.crop
        q = b.rotation
        axes = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix() if (q.w or q.x or q.y or q.z) else np.eye(3)
        crop = (np.array([b.centre.x, b.centre.y, b.centre.z]), axes,
                np.array([b.half_extents_m.x, b.half_extents_m.y, b.half_extents_m.z]))
    spacing = (o.point_spacing_mm or 3.0) / 1000
    ctx.progress("sample", 10, f"sampling {len(poses)} cameras' view of the twin")
    pc = sample_point_cloud(
        bridge, cam, poses, density=1.0 / spacing**2, noise_m=0.0 if o.disable_noise else (o.noise_sigma_mm or 1.0) / 1000,
        outlier_fraction=0.0 if o.disable_outliers else (o.outlier_fraction or 0.005), seed=int(req.twin.spec.seed),
        max_range_m=o.max_view_distance_m or 50.0, max_incidence_deg=o.max_view_angle_deg or 80.0, min_views=o.min_views or 2,
        element_ids=elements, crop=crop,
    )  # fmt: skip
    meta: pb.SamplePointCloudMetadata = ctx.metadata  # type: ignore[assignment]
    meta.points_sampled, meta.cameras_done = len(pc), len(poses)
    ctx.progress("write", 80, f"writing {len(pc)} points")
    path = write_ply(pc, ctx.work_dir() / "cloud.ply")
    resp = pb.SamplePointCloudResponse(point_count=len(pc), outlier_count=int(pc.outlier.sum()), mean_spacing_mm=spacing * 1000)
    seen = {int(e) for e in np.unique(pc.element_id)} if len(pc) else set()
    resp.connections.extend(connection_regions(bridge, seen if elements is None else elements & seen))
    resp.point_cloud.CopyFrom(ctx.put_file(path, "sampled_cloud.ply", role="sampled_cloud", media_type="application/x-ply"))
    legend = {"elements": {str(e.id): {"type": e.type, "name": e.name} for e in bridge.elements},
              "bolts": {str(b.id): {"connection_id": b.connection_id, "present": b.present} for b in bridge.bolts}}  # fmt: skip
    resp.labels.CopyFrom(ctx.put_json(legend, "sampled_cloud_labels.json", role="sampled_cloud_labels"))
    if len(pc):
        lo, hi = pc.points.min(0), pc.points.max(0)
        c, h = (lo + hi) / 2, (hi - lo) / 2
        resp.bounds.centre.CopyFrom(common_pb2.Vector3(x=c[0], y=c[1], z=c[2]))
        resp.bounds.half_extents_m.CopyFrom(common_pb2.Vector3(x=h[0], y=h[1], z=h[2]))
        resp.bounds.rotation.w = 1.0
    return resp


# --- EvaluatePlan ------------------------------------------------------------------------------------------
METRIC_ENUM = {"visibility": pb.QUALITY_METRIC_VISIBILITY, "resolution": pb.QUALITY_METRIC_RESOLUTION,
               "orientation": pb.QUALITY_METRIC_ORIENTATION}
CLASS_ENUM = {"not_met": pb.QUALITY_CLASS_NOT_MET, "acceptable": pb.QUALITY_CLASS_ACCEPTABLE,
              "satisfactory": pb.QUALITY_CLASS_SATISFACTORY}


def _evaluation_inputs(ctx: OperationContext, req: pb.EvaluatePlanRequest):  # noqa: ANN202
    """Frames, intrinsics, the plan's ENU frame (or None) and its bridge geometry (or None)."""
    which = req.WhichOneof("viewpoints")
    if which == "viewpoint_list":
        vl = req.viewpoint_list
        poses = [pose_from(x.pose) for x in vl.viewpoints]
        ids = [x.viewpoint_id or str(i) for i, x in enumerate(vl.viewpoints)]
        frame = plans.georef_of(vl.georeference) if vl.HasField("georeference") else None
        return plans.frames_of_poses(poses, ids), plans.intrinsics_of(vl.camera if vl.HasField("camera") else None), frame, None
    plan = req.flight_plan
    if which == "flight_plan_artifact":
        try:
            plan = json_format.Parse(ctx.store.get_bytes(req.flight_plan_artifact.key).decode(), domain_pb2.FlightPlan(),
                                     ignore_unknown_fields=True)  # fmt: skip
        except json_format.ParseError as exc:
            raise bad_field("flight_plan_artifact", f"not a flight plan JSON: {exc}", service=SERVICE) from None
        if not plans.photo_waypoints(plan):
            raise bad_field("flight_plan_artifact", "the plan has no waypoint with take_photo", service=SERVICE)
    wps = plans.photo_waypoints(plan)
    frames = plans.frames_of_poses([plans.waypoint_pose(w) for w in wps], [str(w.index) for w in wps])
    frame = plans.georef_of(plan.georeference) if plan.HasField("georeference") else None
    geometry = plan.geometry if plan.HasField("geometry") and len(plan.geometry.region.vertices) >= 3 else None
    return frames, plans.intrinsics_of(plan.camera if plan.HasField("camera") else None), frame, geometry


def _prior_model(ctx: OperationContext, req: pb.EvaluatePlanRequest, frame, geometry):  # noqa: ANN001, ANN202
    """(model, the model's ENU frame or None) of the request's prior model."""
    src = req.prior_model.WhichOneof("source")
    if src == "twin":
        resolve_twin(ctx, req.prior_model.twin, "prior_model.twin")
        bridge = twin_from(req.prior_model.twin)
        return ev.model_from_twin(bridge), bridge.params.georef
    if src == "mesh":
        ref = req.prior_model.mesh
        path = ctx.work_dir() / ("prior" + Path(ref.key).suffix.lower())
        path.write_bytes(ctx.store.get_bytes(ref.key))
        try:
            model = plans.mesh_model(path, own_elements=req.options.element_split == pb.ELEMENT_SPLIT_MODEL_ELEMENTS)
        except ValueError as exc:
            raise bad_field("prior_model.mesh", str(exc), service=SERVICE) from None
        return model, frame
    geo = req.prior_model.block_model_geometry if src == "block_model_geometry" else geometry
    if geo is None:
        raise bad_field("prior_model", "required: the flight plan carries no bridge geometry", service=SERVICE)
    f = frame or plans.geometry_frame(geo)
    return plans.block_model_of(geo, f), f


def _element_message(e: ev.ElementEvaluation) -> pb.ElementEvaluation:
    vec = lambda a: common_pb2.Vector3(x=float(a[0]), y=float(a[1]), z=float(a[2]))  # noqa: E731
    return pb.ElementEvaluation(
        element_id=e.element_id, component_type=plans.component_type(e.component), in_region_of_interest=e.in_roi,
        area_m2=e.area_m2, centroid_enu=vec(e.centroid), normal_enu=vec(e.normal), observations=e.observations,
        visible_pixels=e.visible_pixels, best_resolution_mm_per_px=e.best_resolution_mm,
        best_resolution_frame=e.best_resolution_frame, best_resolution_depth_m=e.best_resolution_depth_m,
        best_orientation_deg=e.best_orientation_deg, best_orientation_frame=e.best_orientation_frame,
        visibility_class=e.visibility_class, resolution_class=e.resolution_class, orientation_class=e.orientation_class,
    )  # fmt: skip


def summary_message(s: dict) -> pb.EvaluationSummary:
    """evaluation.summary dict -> EvaluationSummary (Table 4)."""
    out = pb.EvaluationSummary(element_count=s["element_count"], frame_count=s["frame_count"],
                               region_of_interest_element_count=s["region_of_interest_element_count"],
                               all_satisfactory=bool(s["all_satisfactory"]))  # fmt: skip
    for metric, enum in METRIC_ENUM.items():
        m = out.metrics.add(metric=enum, element_count=s[metric]["element_count"])
        for name, cls in CLASS_ENUM.items():
            m.classes.add(quality_class=cls, count=s[metric][name]["count"], percent=s[metric][name]["percent"])
    return out


def _elements_csv(result: ev.Evaluation) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["element_id", "component", "in_roi", "area_m2", "cx", "cy", "cz", "observations", "visible_pixels",
                "best_resolution_mm_per_px", "best_resolution_frame", "best_resolution_depth_m", "best_orientation_deg",
                "best_orientation_frame", "visibility", "resolution", "orientation"])  # fmt: skip
    for e in result.elements:
        w.writerow([e.element_id, e.component, int(e.in_roi), f"{e.area_m2:.4f}", *(f"{x:.3f}" for x in e.centroid), e.observations,
                    e.visible_pixels, f"{e.best_resolution_mm:.4f}", e.best_resolution_frame, f"{e.best_resolution_depth_m:.3f}",
                    f"{e.best_orientation_deg:.3f}", e.best_orientation_frame, ev.CLASS_NAMES[e.visibility_class],
                    ev.CLASS_NAMES[e.resolution_class], ev.CLASS_NAMES[e.orientation_class]])  # fmt: skip
    return buf.getvalue().encode()


def evaluate_plan(ctx: OperationContext, req: pb.EvaluatePlanRequest) -> pb.EvaluatePlanResponse:
    o = req.options
    meta: pb.EvaluatePlanMetadata = ctx.metadata  # type: ignore[assignment]
    ctx.progress("viewpoints", 1, "reading the viewpoints")
    frames, cam, frame, geometry = _evaluation_inputs(ctx, req)
    ctx.progress("model", 3, "building the a-priori model")
    model, model_frame = _prior_model(ctx, req, frame, geometry)
    frame = frame or model_frame
    if o.element_split != pb.ELEMENT_SPLIT_MODEL_ELEMENTS:
        ctx.progress("split", 6, f"splitting the model into about {o.target_element_count or 45} elements")
        model = ev.split_target_count(model, o.target_element_count or 45)
    ctx.check_cancelled()
    roi = None
    roi_poly = o.region_of_interest if o.HasField("region_of_interest") else (
        geometry.region if geometry is not None else (
            req.prior_model.block_model_geometry.region if req.prior_model.WhichOneof("source") == "block_model_geometry" else None))
    if roi_poly is not None and frame is not None:
        roi = plans.polygon_enu(roi_poly, frame)
    meta.frames_total, meta.element_count = len(frames), len(model.element_ids)

    def progress(done: int, total: int) -> None:
        ctx.check_cancelled()
        meta.frames_done = done
        ctx.progress("cast", 10 + 70 * done / max(total, 1), f"frame {done} of {total}", done=done, total=total)

    result = ev.evaluate(model, frames, cam, thresholds=resolved_thresholds(o.thresholds),
                         min_visible_pixels=o.min_visible_pixels or 500, ray_grid_columns=o.ray_grid_columns or 192,
                         full_resolution=o.full_resolution, max_depth_m=o.max_depth_m or 200.0, roi_enu=roi,
                         excluded_ids=tuple(o.excluded_element_ids), workers=o.workers, progress=progress)  # fmt: skip
    resp = pb.EvaluatePlanResponse(elements=[_element_message(e) for e in result.elements], summary=summary_message(result.summary),
                                   rays_cast=result.rays_cast)  # fmt: skip
    resp.evaluation_duration.FromTimedelta(timedelta(seconds=result.duration_s))
    ctx.progress("write", 82, "per-element table and summary")
    doc = {"summary": result.summary, "frame": "local ENU metres; x_cam = R x + t (OpenCV)",
           "camera": dataclasses.asdict(cam), "duration_s": result.duration_s, "rays_cast": result.rays_cast,
           "thresholds": dataclasses.asdict(resolved_thresholds(o.thresholds)),
           "elements": [{**{k: v for k, v in dataclasses.asdict(e).items() if k not in ("centroid", "normal")},
                         "centroid": e.centroid.round(4).tolist(), "normal": e.normal.round(5).tolist(),
                         **{f"{m}_class_name": ev.CLASS_NAMES[getattr(e, f"{m}_class")] for m in ev.METRICS}}
                        for e in result.elements]}  # fmt: skip
    resp.evaluation_json.CopyFrom(ctx.put_json(doc, "evaluation.json", role="quality_evaluation"))
    resp.elements_csv.CopyFrom(ctx.put_bytes(_elements_csv(result), "evaluation_elements.csv", role="quality_elements_csv",
                                             media_type="text/csv"))  # fmt: skip
    rng = np.random.default_rng(0)
    palette = rng.integers(40, 230, (len(model.element_ids), 3)).astype(np.uint8)
    work = ctx.work_dir()
    ev.write_coloured_ply(model, palette[model.face_element], work / "elements.ply")
    resp.elements_mesh.CopyFrom(ctx.put_file(work / "elements.ply", "evaluation_elements.ply", role="evaluation_elements_mesh",
                                             media_type="application/x-ply"))  # fmt: skip
    if not o.skip_renders:
        centres = np.array([f.centre for f in frames]) if frames else None
        for k, metric in enumerate(ev.METRICS):
            ctx.check_cancelled()
            ctx.progress("renders", 85 + 5 * k, f"{metric} mesh and render")
            colours = ev.face_colours(model, result, metric)
            r = pb.MetricRenders(metric=METRIC_ENUM[metric])
            ply = work / f"quality_{metric}.ply"
            ev.write_coloured_ply(model, colours, ply)
            r.mesh_ply.CopyFrom(ctx.put_file(ply, f"quality_{metric}.ply", role=f"quality_{metric}_ply", media_type="application/x-ply"))
            glb = work / f"quality_{metric}.glb"
            if plans.write_gltf(model, colours, glb):
                r.mesh_gltf.CopyFrom(ctx.put_file(glb, f"quality_{metric}.glb", role=f"quality_{metric}_gltf",
                                                  media_type="model/gltf-binary"))  # fmt: skip
            png = ev.render_png(model, result, metric, frame_centres=centres)
            r.render_png.CopyFrom(ctx.put_bytes(png, f"quality_{metric}.png", role=f"quality_{metric}_png", media_type="image/png"))
            resp.renders.append(r)
    s = result.summary
    ctx.progress("done", 100, "; ".join(f"{m}: " + "/".join(str(s[m][c]["count"]) for c in CLASS_ENUM) for m in ev.METRICS))
    return resp


def register(server: grpc.Server, runtime: Runtime) -> None:
    ops = runtime.operations
    ops.register(OperationSpec(pb.EvaluatePlanRequest, pb.EvaluatePlanResponse, pb.EvaluatePlanMetadata, evaluate_plan, resumable=True))
    ops.register(OperationSpec(pb.SimulateCaptureRequest, pb.SimulateCaptureResponse, pb.SimulateCaptureMetadata, simulate_capture))
    ops.register(OperationSpec(pb.GenerateTwinRequest, pb.GenerateTwinResponse, pb.GenerateTwinMetadata, generate_twin, resumable=True))
    ops.register(OperationSpec(pb.GenerateDatasetRequest, pb.GenerateDatasetResponse, pb.GenerateDatasetMetadata, generate_dataset))
    ops.register(OperationSpec(pb.SamplePointCloudRequest, pb.SamplePointCloudResponse, pb.SamplePointCloudMetadata, sample_cloud, resumable=True))
    quality_sim_pb2_grpc.add_QualitySimServiceServicer_to_server(QualitySimServicer(runtime), server)


DEFINITION = ServiceDefinition(
    name=SERVICE,
    grpc_services=(pb.DESCRIPTOR.services_by_name["QualitySimService"].full_name,),
    register=register,
)
