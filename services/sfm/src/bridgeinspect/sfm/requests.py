"""sfm requests: the Reconstruct request checked (naming the field) and turned into library options, each
option default applied here once."""

from __future__ import annotations

import math
from dataclasses import dataclass

import grpc
import numpy as np

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.errors import ServiceError
from bridgeinspect.core.geodesy import LocalFrame
from bridgeinspect.core.validation import Violations
from bridgeinspect.sfm.v1 import sfm_pb2 as pb

from .control_points import ControlPoint
from .dense import DenseOptions
from .matching import PairingOptions, Strategy
from .pipeline import CameraHint
from .sparse import SparseOptions

SERVICE = "sfm"
STRATEGY = {
    pb.MATCHING_STRATEGY_UNSPECIFIED: Strategy.AUTO, pb.MATCHING_STRATEGY_AUTO: Strategy.AUTO,
    pb.MATCHING_STRATEGY_SEQUENTIAL: Strategy.SEQUENTIAL, pb.MATCHING_STRATEGY_SPATIAL: Strategy.SPATIAL,
    pb.MATCHING_STRATEGY_GPS_CLUSTERED: Strategy.GPS_CLUSTERED, pb.MATCHING_STRATEGY_EXHAUSTIVE: Strategy.EXHAUSTIVE,
    pb.MATCHING_STRATEGY_VOCAB_TREE: Strategy.VOCAB_TREE,
}
CAMERA_MODEL = {
    common_pb2.CAMERA_MODEL_UNSPECIFIED: "RADIAL", common_pb2.CAMERA_MODEL_PINHOLE: "PINHOLE",
    common_pb2.CAMERA_MODEL_SIMPLE_RADIAL: "SIMPLE_RADIAL", common_pb2.CAMERA_MODEL_RADIAL: "RADIAL",
    common_pb2.CAMERA_MODEL_OPENCV: "OPENCV", common_pb2.CAMERA_MODEL_FULL_OPENCV: "FULL_OPENCV",
}
SUFFIX = {"image/jpeg": ".jpg", "image/png": ".png", "image/tiff": ".tif"}


def cuda_available() -> bool:
    """Whether this pycolmap build has CUDA."""
    import pycolmap

    return bool(pycolmap.has_cuda)


def check_reconstruct(request: pb.ReconstructRequest, v: Violations) -> None:
    """The service rules, each bad field added to `v`."""
    v.check(len(request.images) >= 2, "images", "at least 2 images are required")
    seen: set[str] = set()
    for i, im in enumerate(request.images):
        v.check(bool(im.image_id), f"images[{i}].image_id", "is required")
        v.check(bool(im.image.key), f"images[{i}].image.key", "is required")
        if im.image_id in seen:
            v.add(f"images[{i}].image_id", f"duplicates image_id {im.image_id!r}")
        seen.add(im.image_id)
    for i, cam in enumerate(request.cameras):
        v.check(bool(cam.camera_id), f"cameras[{i}].camera_id", "is required")
        intr = cam.intrinsics
        for name in ("fx_px", "fy_px", "cx_px", "cy_px", "width_px", "height_px"):
            v.check(getattr(intr, name) >= 0, f"cameras[{i}].intrinsics.{name}", "must not be negative")
    o = request.options
    _check_control_points(request, seen, v)
    v.check(o.camera_model in CAMERA_MODEL, "options.camera_model", "must be a camera model COLMAP refines here")
    for name in ("sequential_window", "gps_cluster_count", "spatial_neighbors", "max_feature_image_size_px",
                 "max_features", "dense_image_size_px", "dense_neighbor_views", "fusion_min_views",
                 "outlier_neighbors", "outlier_min_neighbors", "poisson_depth", "max_images_per_submodel",
                 "submodel_overlap_images", "threads"):
        v.check(getattr(o, name) >= 0, f"options.{name}", "must not be negative")
    for name in ("dense_target_gsd_m", "spatial_max_distance_m", "gps_prior_horizontal_sigma_m", "gps_prior_vertical_sigma_m",
                 "georegistration_max_error_m", "dense_min_triangulation_angle_deg",
                 "fusion_max_reprojection_error_px", "outlier_std_ratio", "outlier_radius_m", "voxel_size_m"):
        v.check(getattr(o, name) >= 0, f"options.{name}", "must not be negative")
    v.check(0 <= o.poisson_trim_quantile <= 0.5, "options.poisson_trim_quantile", "must be in [0, 0.5]")
    v.check(o.poisson_depth <= 16, "options.poisson_depth", "must be at most 16")
    v.check(o.mapper in (pb.MAPPER_KIND_UNSPECIFIED, pb.MAPPER_KIND_INCREMENTAL, pb.MAPPER_KIND_GLOBAL),
            "options.mapper", "unknown mapper")
    v.check(o.matching in STRATEGY, "options.matching", "unknown matching strategy")
    if o.matching == pb.MATCHING_STRATEGY_VOCAB_TREE and o.HasField("vocab_tree"):
        v.check(bool(o.vocab_tree.key), "options.vocab_tree.key", "is required when vocab_tree is set")


def check_dense_mode(request: pb.ReconstructRequest) -> None:
    """UNIMPLEMENTED or FAILED_PRECONDITION for a dense mode this replica cannot run."""
    o = request.options
    if o.dense == pb.DENSE_MODE_CPU_PLANE_SWEEP:
        raise ServiceError(grpc.StatusCode.UNIMPLEMENTED, "PLANE_SWEEP_UNIMPLEMENTED",
                           "options.dense: DENSE_MODE_CPU_PLANE_SWEEP is not built yet; DENSE_MODE_CPU_SGM (or "
                           "DENSE_MODE_AUTO) runs the CPU multi-view stereo", service=SERVICE)
    if o.dense == pb.DENSE_MODE_CUDA_PATCH_MATCH and not cuda_available():
        raise ServiceError(grpc.StatusCode.FAILED_PRECONDITION, "CUDA_UNAVAILABLE",
                           "options.dense: DENSE_MODE_CUDA_PATCH_MATCH needs CUDA, which this replica lacks",
                           service=SERVICE)


def _check_control_points(request: pb.ReconstructRequest, image_ids: set[str], v: Violations) -> None:
    ids: set[str] = set()
    for i, g in enumerate(request.ground_control_points):
        f = f"ground_control_points[{i}]"
        v.check(bool(g.gcp_id), f"{f}.gcp_id", "is required")
        if g.gcp_id in ids:
            v.add(f"{f}.gcp_id", f"duplicates gcp_id {g.gcp_id!r}")
        ids.add(g.gcp_id)
        kind = g.WhichOneof("position")
        v.check(kind is not None, f"{f}.position", "wgs84 or local_enu_m is required")
        if kind == "wgs84":
            v.check(-90 <= g.wgs84.latitude_deg <= 90, f"{f}.wgs84.latitude_deg", "must be in [-90, 90]")
            v.check(-180 <= g.wgs84.longitude_deg <= 180, f"{f}.wgs84.longitude_deg", "must be in [-180, 180]")
        if kind == "local_enu_m":
            v.check(request.HasField("georeference"), f"{f}.local_enu_m", "needs the request's georeference (its frame)")
        v.check(g.horizontal_sigma_m >= 0, f"{f}.horizontal_sigma_m", "must not be negative")
        v.check(g.vertical_sigma_m >= 0, f"{f}.vertical_sigma_m", "must not be negative")
        seen: set[str] = set()
        for j, ob in enumerate(g.observations):
            fo = f"{f}.observations[{j}]"
            v.check(ob.image_id in image_ids, f"{fo}.image_id", f"{ob.image_id!r} is not one of the request's images")
            v.check(ob.image_id not in seen, f"{fo}.image_id", f"observes {g.gcp_id!r} in {ob.image_id!r} twice")
            seen.add(ob.image_id)
            v.check(math.isfinite(ob.x_px) and ob.x_px >= 0, f"{fo}.x_px", "must be finite and not negative")
            v.check(math.isfinite(ob.y_px) and ob.y_px >= 0, f"{fo}.y_px", "must be finite and not negative")


def control_frame(req: pb.ReconstructRequest) -> LocalFrame | None:
    """The ENU frame the control points give when nothing else does: origin at the mean latitude and longitude of
    the WGS84 ones, on the lowest of their heights (as the GPS frame is on the ground)."""
    geo = [g.wgs84 for g in req.ground_control_points if g.WhichOneof("position") == "wgs84"]
    if not geo:
        return None
    return LocalFrame(float(np.mean([p.latitude_deg for p in geo])), float(np.mean([p.longitude_deg for p in geo])),
                    float(min(p.altitude_m for p in geo)))


def control_points(req: pb.ReconstructRequest, frame: LocalFrame | None, file_names: dict[str, str]) -> list[ControlPoint]:
    """The request's ground control points in `frame` (ENU metres), observations by COLMAP file name (images that
    were not taken in are dropped), sigmas defaulted (0.02 m horizontal, 0.03 m vertical)."""
    out = []
    for g in req.ground_control_points:
        if g.WhichOneof("position") == "wgs84":
            p = g.wgs84
            assert frame is not None  # a WGS84 point gives control_frame its origin when nothing else does
            enu = frame.geodetic_to_enu(np.array([[p.latitude_deg, p.longitude_deg, p.altitude_m]]))[0]
        else:
            enu = np.array([g.local_enu_m.x, g.local_enu_m.y, g.local_enu_m.z], float)
        obs = tuple((file_names[o.image_id], o.x_px, o.y_px) for o in g.observations if o.image_id in file_names)
        out.append(ControlPoint(g.gcp_id, enu, obs, g.check_point, g.horizontal_sigma_m or 0.02,
                                g.vertical_sigma_m or 0.03))
    return out


def sparse_options(req: pb.ReconstructRequest, vocab_path: str) -> SparseOptions:
    """The sparse pipeline's options from the request, with the contract's defaults."""
    o = req.options
    return SparseOptions(
        strategy=STRATEGY[o.matching],
        pairing=PairingOptions(window=o.sequential_window or 10, cluster_count=o.gps_cluster_count or mission_count(req),
                               spatial_neighbors=o.spatial_neighbors or 30,
                               spatial_max_distance_m=o.spatial_max_distance_m or 50.0),
        max_image_size_px=o.max_feature_image_size_px or 3200, max_features=o.max_features or 8192,
        mapper="global" if o.mapper == pb.MAPPER_KIND_GLOBAL else "incremental",
        use_gps_prior=not o.disable_gps_prior, gps_sigma_h_m=o.gps_prior_horizontal_sigma_m or 3.0,
        gps_sigma_v_m=o.gps_prior_vertical_sigma_m or 5.0, georegister=not o.disable_georegistration,
        georegistration_max_error_m=o.georegistration_max_error_m or 3.0, threads=o.threads or -1,
        vocab_tree_path=vocab_path, merge=o.multi_model_policy != pb.MULTI_MODEL_POLICY_RETURN_ALL,
        max_images_per_submodel=o.max_images_per_submodel or 1500,
        submodel_overlap_images=o.submodel_overlap_images or 30,
    )


def dense_options(req: pb.ReconstructRequest, *, cuda: bool, georeferenced: bool, full_side: int) -> DenseOptions:
    """Dense options from the request: the working resolution (dense_image_size_px, default 2,000 px like COLMAP's
    dense step; full_side, the images' longest side, with dense_full_resolution) and a target GSD where the model
    is in metres."""
    o = req.options
    side = full_side if o.dense_full_resolution else (o.dense_image_size_px or 2000)
    return DenseOptions(
        image_size_px=side, target_gsd=o.dense_target_gsd_m if georeferenced and not o.dense_full_resolution else 0.0,
        neighbor_views=o.dense_neighbor_views or 4, min_triangulation_angle_deg=o.dense_min_triangulation_angle_deg or 3.0,
        min_views=o.fusion_min_views or 3, max_reprojection_error_px=o.fusion_max_reprojection_error_px or 2.0,
        threads=o.threads or 0, cuda=cuda, sgbm_mode="3way" if o.dense_fast_stereo else "sgbm",
    )


@dataclass(frozen=True)
class CloudOptions:
    """Outlier removal and meshing of the dense cloud (`surface.clean`, `surface.mesh`), defaults applied."""

    neighbors: int
    std_ratio: float
    radius_m: float  # 0: four times the median point spacing (surface.clean's own rule)
    min_neighbors: int
    voxel_m: float  # 0: no downsampling
    mesh: bool
    ball_pivoting: bool
    poisson_depth: int
    trim_quantile: float


def cloud_options(o: pb.ReconstructOptions) -> CloudOptions:
    """The dense cloud's filtering and meshing options, with the contract's defaults."""
    return CloudOptions(
        neighbors=o.outlier_neighbors or 20, std_ratio=o.outlier_std_ratio or 2.0, radius_m=o.outlier_radius_m,
        min_neighbors=o.outlier_min_neighbors or 8, voxel_m=o.voxel_size_m, mesh=o.mesh,
        ball_pivoting=o.mesh_method == pb.MESH_METHOD_BALL_PIVOTING, poisson_depth=o.poisson_depth or 11,
        trim_quantile=o.poisson_trim_quantile or 0.02,
    )


def mission_count(req: pb.ReconstructRequest) -> int:
    """Missions of the flight plan (the GPS clusters matching expects)."""
    plan = req.flight_plan
    for name in ("missions",):
        if name in plan.DESCRIPTOR.fields_by_name:
            return len(getattr(plan, name))
    return 0


def camera_hints(req: pb.ReconstructRequest) -> dict[str, CameraHint]:
    """Known intrinsics per camera id (focal length from millimetres and sensor width when not in pixels)."""
    out = {}
    for cam in req.cameras:
        i = cam.intrinsics
        fx, fy = i.fx_px, i.fy_px
        if not (fx or fy) and i.focal_length_mm and i.sensor_width_mm and i.width_px:
            fx = fy = i.focal_length_mm / i.sensor_width_mm * i.width_px
        out[cam.camera_id] = CameraHint(cam.camera_id, fx, fy, i.cx_px, i.cy_px, i.width_px, i.height_px,
                                        (i.k1, i.k2, i.p1, i.p2, i.k3))
    return out
